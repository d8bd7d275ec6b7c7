"""compare: how far a rotation track (EST) is from its reference (REF) (docs/compare.md).

The array-level math and the Python API, and the command's file-level function:

- :mod:`.sync`: times of both tracks in seconds from one origin (exact integer offsets),
  EST interpolated by slerp at REF's times, the rows left out, and the time offset found
  by cross-correlating the two angular-speed signals;
- :mod:`.align`: constant rotations A (world), B (body), both, or a yaw about an up axis,
  optimal in the chordal metric (quaternion eigenvector method), and Umeyama's SE(3)/Sim(3)
  for positions;
- :mod:`.metrics`: per-row errors, relative errors over a delta, statistics;
- :mod:`.api`: :func:`compare`, which runs them in order (the sync and per-row errors on
  the engine: kernels/compare.cl, or rotcli.reference.compare);
- :mod:`.reading`, :mod:`.files`, :mod:`.report`: ``rotcli compare REF EST`` from files
  (:class:`files.CompareJob`, :func:`files.compare_files`), its table, JSON, rows and figure.
"""
