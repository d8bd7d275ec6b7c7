"""Resample: rotation tracks onto new times with slerp or squad.

``arrays``: :func:`~rotcli.resampling.arrays.resample` (keys at times -> rotations at new
times); ``tables``: :func:`~rotcli.resampling.tables.resample_table` (tracks of a table, its
other columns).  Time handling shared with other verbs is :mod:`rotcli.timebase`.
"""
