"""``rotcli plot``: rotation tracks drawn over time, to PNG, SVG or PDF.

- :mod:`rotcli.plot.series`: unwrapped Euler angles, angular speed, sign flips, gaps (NumPy);
- :mod:`rotcli.plot.decimate`: the M4 reduction to pixel columns and merged mark spans (NumPy);
- :mod:`rotcli.plot.data`: reading the files and computing what is drawn (rotcli.io + Converter);
- :mod:`rotcli.plot.figure`: the matplotlib figure (needs ``pip install "rotcli[plot]"``).

Only :mod:`rotcli.plot.figure` imports matplotlib, and only when a figure is drawn.
"""
