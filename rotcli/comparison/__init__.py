"""compare: how far a rotation track (EST) is from its reference (REF) (docs/compare.md).

The array-level math and the Python API, in NumPy (the reference implementation):

- :mod:`.sync`: times of both tracks in seconds from one origin (exact integer offsets),
  EST interpolated by slerp at REF's times, the rows left out, and the time offset found
  by cross-correlating the two angular-speed signals;
- :mod:`.align`: constant rotations A (world), B (body), both, or a yaw about an up axis,
  optimal in the chordal metric (quaternion eigenvector method), and Umeyama's SE(3)/Sim(3)
  for positions;
- :mod:`.metrics`: per-row errors, relative errors over a delta, statistics;
- :mod:`.api`: :func:`compare`, which runs them in order.

The ``rotcli compare`` command comes with issue #23 (a file-level function per verb).
"""
