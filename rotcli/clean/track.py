"""One track's clean operations in their order (docs/clean.md):

    --despike -> --fill -> --tare -> --smooth     (after the frames, before the output spec)

``t_sec``: times in seconds (from any origin); ``t_units``: the same times in the time
column's own units (the window of ``--tare``, as ``resample --start/--end``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .filtering import lowpass
from .gaps import fill
from .glitches import despike
from .means import moving_mean
from .taring import tare


@dataclass
class TrackResult:
    """One group's cleaned track: ``quats`` (n, 4), ``marks`` (n,) key/filled/rejected/gap,
    ``filled`` (n,) rows missing in the input whose rotation was interpolated (their other
    columns follow; a rejected row keeps its other columns)."""

    quats: np.ndarray
    marks: np.ndarray
    filled: np.ndarray


def keep_missing(smoothed, q):
    """``smoothed`` with the rows missing in ``q`` NaN: smoothing fills nothing (--fill does)."""
    smoothed[~np.isfinite(q).all(axis=1)] = np.nan
    return smoothed


def clean_track(opts, t_sec, t_units, q, where: str = "", row_label=None, say=None,
                converter=None) -> TrackResult:
    """Run the clean operations of ``opts`` (a :class:`rotcli.CleanOptions`) on one group's
    track, in the order of docs/clean.md.

    ``row_label(i)``: how a message names row i (default 'row i+1'); ``say(line)``: hears the
    despike warning and the tare's reusable spec; ``converter``: the device of --fill's
    interpolation and of the moving mean's window sums (rotcli.Converter)."""
    label = row_label or (lambda i: f"row {i + 1}")
    q = np.asarray(q, dtype=np.float64)
    rejected = np.zeros(q.shape[0], dtype=bool)
    if opts.limit is not None:
        q, rejected, count, first = despike(t_sec, q, opts.limit)
        if count and say is not None:
            say(f"warning: {where}--despike {opts.despike}: {count} row(s) rejected as single-sample glitches "
                f"(first: {label(first)}, time {float(t_units[first])!r})"
                + ("; --fill interpolates them" if opts.fill is None else ""))
    if opts.fill is not None:
        q, marks = fill(t_sec, q, opts.fill, max_gap=opts.gap, rejected=rejected, converter=converter)
    else:
        valid = np.isfinite(q).all(axis=1) & (np.einsum("ij,ij->i", np.nan_to_num(q), np.nan_to_num(q)) > 0)
        marks = np.where(valid, "key", "gap").astype("<U8")
        marks[rejected] = "rejected"
    filled = marks == "filled"
    if opts.taring is not None:
        start, end, mode = opts.taring
        q, option, spec = tare(t_units, q, (start, end), mode, up=opts.up)
        if say is not None:
            say(f"note: {where}--tare {opts.tare}: the same tare on the recording's other files is "
                f"{option} {spec}")
    if opts.smoothing is not None:
        kind, size = opts.smoothing[0], opts.smoothing[1]
        if kind == "lowpass":
            q = lowpass(t_sec, q, size, opts.smoothing[2])
        else:
            times = t_sec if t_sec is not None else np.arange(q.shape[0], dtype=np.float64)
            q = keep_missing(moving_mean(times, q, kind, size, converter=converter), q)
    return TrackResult(q, marks, filled)
