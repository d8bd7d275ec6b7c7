"""Screen-resolution reduction of long series (NumPy only).

:func:`m4_indices` keeps, for each pixel column, the first, last, lowest and highest sample
(the M4 reduction of Jugel et al., VLDB 2014): a line through those rows covers the same
pixels as a line through every row, at no more than four points a pixel column.  A NaN in a
column is kept too (its first one), so a line still breaks where the data does.

:func:`spans` turns marked rows (NaN rows, sign flips) or intervals (gaps) into a few
merged ``(start, width)`` spans at least one pixel column wide, for a bar collection.
"""

from __future__ import annotations

import numpy as np


class Bins:
    """``n`` equal pixel columns over [lo, hi] of x."""

    def __init__(self, lo: float, hi: float, n: int):
        if not (np.isfinite(lo) and np.isfinite(hi)):
            raise ValueError("the x range must be finite")
        if hi <= lo:
            hi = lo + 1.0
        self.lo, self.hi, self.n = float(lo), float(hi), max(1, int(n))
        self.width = (self.hi - self.lo) / self.n

    def of(self, x: np.ndarray) -> np.ndarray:
        """Column of each x (int64; NaN x -> -1)."""
        x = np.asarray(x, dtype=float)
        with np.errstate(invalid="ignore"):
            b = np.floor((x - self.lo) / self.width)
        b = np.clip(np.nan_to_num(b, nan=-1.0), -1, self.n - 1).astype(np.int64)
        b[~np.isfinite(x)] = -1
        return b


def _first_per_segment(pos: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """The first of the positions ``pos`` (sorted) in each segment (``seg[pos]``)."""
    if pos.size == 0:
        return pos
    s = seg[pos]
    return pos[np.concatenate(([True], s[1:] != s[:-1]))]


class M4:
    """The M4 reduction of series that share one x: the columns are found once, then
    :meth:`indices` costs a few passes over each y."""

    def __init__(self, x: np.ndarray, bins: Bins, min_rows: int | None = None):
        x = np.asarray(x, dtype=float)
        self.n = x.shape[0]
        self.whole = self.n <= (4 * bins.n if min_rows is None else min_rows)
        if self.whole:
            self.keep = np.flatnonzero(np.isfinite(x))  # rows with a NaN x have no place on the axis
            return
        b = bins.of(x)
        order = np.flatnonzero(b >= 0)
        bo = b[order]
        increasing = not (bo.size and np.any(bo[1:] < bo[:-1]))
        if not increasing:  # group rows by column
            k = np.argsort(bo, kind="stable")
            order, bo = order[k], bo[k]
        self.identity = increasing and order.size == self.n  # no NaN x either: y needs no gather
        self.order = order
        if order.size == 0:
            self.starts = self.ends = self.counts = order
            return
        self.starts = np.flatnonzero(np.concatenate(([True], bo[1:] != bo[:-1])))
        self.ends = np.concatenate((self.starts[1:], [order.size])) - 1
        self.counts = self.ends - self.starts + 1
        self.seg = np.repeat(np.arange(self.starts.size), self.counts)

    def indices(self, y: np.ndarray) -> np.ndarray:
        """Sorted rows to draw of the series ``y`` (same length as x)."""
        if self.whole:
            return self.keep
        if self.order.size == 0:
            return self.order
        y = np.asarray(y, dtype=float)
        ys = y if self.identity else y[self.order]
        seg = self.seg
        with np.errstate(invalid="ignore"):
            lo = np.fmin.reduceat(ys, self.starts)  # NaN only where the whole column is NaN
            hi = np.fmax.reduceat(ys, self.starts)
            at_lo = _first_per_segment(np.flatnonzero(ys == np.repeat(lo, self.counts)), seg)
            at_hi = _first_per_segment(np.flatnonzero(ys == np.repeat(hi, self.counts)), seg)
        at_nan = _first_per_segment(np.flatnonzero(np.isnan(ys)), seg)
        keep = np.concatenate((self.starts, self.ends, at_lo, at_hi, at_nan))
        return np.unique(keep if self.identity else self.order[keep])


def m4_indices(x: np.ndarray, y: np.ndarray, bins: Bins, min_rows: int | None = None) -> np.ndarray:
    """Sorted row indices of (x, y) to draw at the resolution of ``bins``: per pixel column
    the first, last, lowest and highest row and the first NaN.  Rows with a NaN x are
    dropped.  A series no longer than ``min_rows`` (default: four per pixel column) is kept
    whole.  For several series over one x, use :class:`M4` once."""
    return M4(x, bins, min_rows).indices(y)


def spans(x: np.ndarray, rows: np.ndarray, bins: Bins, to_next: bool = False,
          pad: int = 0) -> list[tuple[float, float]]:
    """Merged ``(start, width)`` x spans covering the given rows.

    ``to_next``: each row i stands for the interval x[i]..x[i+1] (a gap), else for the
    point x[i].  Every span is at least one pixel column wide (plus ``pad`` columns on
    each side), and spans that touch the same or neighbouring columns are merged, so a
    million marked rows stay a few bars."""
    x = np.asarray(x, dtype=float)
    rows = np.asarray(rows, dtype=np.int64)
    if rows.size == 0:
        return []
    if to_next:
        rows = rows[rows + 1 < x.shape[0]]
        a, z = x[rows], x[rows + 1]
    else:
        a = z = x[rows]
    ok = np.isfinite(a) & np.isfinite(z)
    a, z = a[ok], z[ok]
    if a.size == 0:
        return []
    lo, hi = np.minimum(a, z), np.maximum(a, z)
    ba, bz = bins.of(lo), bins.of(hi)
    ba[lo < bins.lo] = 0
    bz[hi > bins.hi] = bins.n - 1
    if pad:
        ba = np.maximum(ba - pad, 0)
        bz = np.minimum(bz + pad, bins.n - 1)
    order = np.argsort(ba, kind="stable")
    ba, bz = ba[order], bz[order]
    # merge runs of columns: a new span starts where a column lies beyond the reach so far
    reach = np.maximum.accumulate(bz)
    new = np.concatenate(([True], ba[1:] > reach[:-1] + 1))
    first = np.flatnonzero(new)
    last = np.concatenate((first[1:], [ba.size])) - 1
    s0 = ba[first]
    s1 = reach[last]
    out = []
    for c0, c1 in zip(s0.tolist(), s1.tolist()):
        start = bins.lo + c0 * bins.width
        out.append((start, (c1 - c0 + 1) * bins.width))
    if to_next:  # gaps at least a column wide keep their exact ends
        lo, hi = lo[order], hi[order]
        for k, (f, l) in enumerate(zip(first.tolist(), last.tolist())):
            a, z = float(lo[f:l + 1].min()), float(hi[f:l + 1].max())
            if z - a >= bins.width:
                out[k] = (a, z - a)
    return out


def with_breaks(keep: np.ndarray, x: np.ndarray, y: np.ndarray, after: np.ndarray):
    """(x, y) of the rows ``keep`` with a NaN point after each row of ``after`` (a gap) that
    falls between two kept rows, so the line breaks there instead of bridging the gap."""
    xs, ys = x[keep], y[keep]
    after = np.asarray(after, dtype=np.int64)
    if after.size == 0 or keep.size < 2:
        return xs, ys
    at = np.unique(np.searchsorted(keep, after, side="right"))
    at = at[(at > 0) & (at < keep.size)]
    return np.insert(xs, at, np.nan), np.insert(ys, at, np.nan)
