"""Gap filling and row marks (``--fill slerp|squad [--max-gap DT]``, ``--mark``, docs/clean.md).

The valid rows that were not rejected are the keys; every other row (NaN or not a
rotation in the input, or rejected by :func:`rotcli.despike`) is interpolated at its own
time from the keys with :func:`rotcli.resample` (slerp or rotcli's C1 squad, the same
code, so the filled rows are exactly what ``resample`` gives for those keys and times).
A row inside a gap between keys longer than ``max_gap``, or before the first or after the
last key, stays NaN.

Marks, one per row:

    ``key``       the input row, unchanged
    ``filled``    missing in the input (NaN, not a rotation), interpolated
    ``rejected``  a glitch that was rejected: interpolated when it could be, else NaN
    ``gap``       missing in the input and left NaN (gap too long, or outside the keys)
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import RotcliError, RotcliUsageError
from ..resampling.arrays import resample
from .common import as_quats, as_times

MARKS = ("key", "filled", "rejected", "gap")


def fill(times, quats, method: str = "squad", max_gap=None, rejected=None, device: str = "numpy", converter=None):
    """Interpolate the missing and rejected rows of a track from the keys around them.

    Parameters
    ----------
    times : array_like, shape (n,)
        Increasing times (any unit; ``max_gap`` in the same unit).
    quats : array_like, shape (n, 4)
        Quaternions (w, x, y, z); NaN rows are the missing ones.
    method : {"squad", "slerp"}
    max_gap : float, optional
        Rows strictly inside a gap between keys longer than this stay NaN.
    rejected : array_like of bool, shape (n,), optional
        Rows rejected by :func:`rotcli.despike` (they are not keys).
    device : str
        As ``--device``: where the interpolation runs ("numpy" by default).
    converter : rotcli.Converter, optional
        Reuse this converter's device (and precision) instead.

    Returns
    -------
    quats : ndarray, shape (n, 4)
        Keys unchanged (the input's values), the other rows interpolated (unit
        quaternions) or NaN.
    marks : ndarray of str, shape (n,)
        ``key``, ``filled``, ``rejected`` or ``gap`` (see the module notes).

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> a = np.array([0.0, np.nan, 0.2, 0.3, np.nan, np.nan, np.nan, 0.7])
    >>> q = np.column_stack([np.cos(a), 0 * a, 0 * a, np.sin(a)])
    >>> out, marks = rotcli.fill(np.arange(8.0), q, "slerp", max_gap=3)
    >>> np.round(np.arctan2(out[:3, 3], out[:3, 0]), 12).tolist(), marks.tolist()
    ([0.0, 0.1, 0.2], ['key', 'filled', 'key', 'key', 'gap', 'gap', 'gap', 'key'])
    """
    if max_gap is not None:
        try:
            max_gap = float(max_gap)
        except (TypeError, ValueError):
            max_gap = math.nan
        if not max_gap > 0:
            raise RotcliUsageError("--max-gap: must be a positive time", option="--max-gap")
    q, ok = as_quats(quats)
    t = as_times(times, q.shape[0])
    rej = np.zeros(q.shape[0], dtype=bool) if rejected is None else np.asarray(rejected, dtype=bool).reshape(-1)
    if rej.shape[0] != q.shape[0]:
        raise RotcliError(f"rejected has {rej.shape[0]} values but the rotations have {q.shape[0]} rows")
    key = ok & ~rej
    todo = np.flatnonzero(~key)
    out = np.array(quats, dtype=np.float64, copy=True)  # the keys as given
    out[todo] = np.nan
    got = np.zeros(q.shape[0], dtype=bool)
    if todo.size and key.sum() >= 2:
        keys = np.flatnonzero(key)
        near = _near_keys(out, q, t, keys, t[todo])
        if near is None:
            v = resample(t[key], out[key], t[todo], method=method, extrapolate="nan", max_gap=max_gap,
                         device=device, converter=converter)
        else:  # the keys around the gaps only: the same bits (see _near_keys)
            sub, sign = near
            v = resample(t[keys[sub]], out[keys[sub]], t[todo], method=method, extrapolate="nan",
                         max_gap=max_gap, device=device, converter=converter)
            v *= sign[:, None]
        out[todo] = v
        got[todo] = np.all(np.isfinite(v), axis=1)
    marks = np.full(q.shape[0], "key", dtype="<U8")
    marks[~key & ~rej] = np.where(got[~key & ~rej], "filled", "gap")
    marks[rej] = "rejected"
    return out, marks


CONTEXT = (-3, 3)  # keys kept around each filled row's segment [j-1, j]: squad's reach is j-2 .. j+1
BLOCK = 65536  # keys per block of _near_keys' norms and signs (row by row: the same bits)


def _near_keys(raw, qn, t, keys, tq):
    """The keys (rows ``keys``) that :func:`rotcli.resample` needs for the rows to fill at
    ``tq``, when they are few: (indices into ``keys``, the sign of each row's result), or
    None to resample from every key.

    A filled row of segment [j-1, j] depends on keys j-2 .. j+1 only (squad's tangents at
    its two keys) and on the times relative to the first key; so keys j-3 .. j+2 of every
    row, with the first key and the last (what lies outside them stays NaN), give the same
    bits up to the sign that resample's alignment gives the keys.  That sign differs from
    the whole track's where the parity of negative dot products of consecutive unit keys
    (``qn``: ``raw`` normalised as rotcli.resampling does it, for norms inside (1e-150,
    1e150)) differs: across each gap between runs of kept keys, by whether the two keys
    that meet there disagree once aligned over the whole track.  Every step of slerp and
    squad is odd in the keys (the same bits, negated), so the result's sign is set back."""
    nk = keys.shape[0]
    if tq.shape[0] * (CONTEXT[1] - CONTEXT[0]) * 4 > nk:
        return None
    neg = np.empty(max(nk - 1, 0), dtype=bool)  # the whole track's alignment (align_keys)
    for s in range(0, nk, BLOCK):  # in blocks of keys: a few MB of temporaries, not 32 MB mappings
        kb = keys[s:s + BLOCK + 1]
        rb = raw[kb]
        n2 = np.einsum("ij,ij->i", rb, rb)  # resample normalises keys of other sizes otherwise
        if not np.all((n2 > 1e-300) & (n2 < 1e300)):
            return None
        qb = qn[kb]
        neg[s:s + kb.shape[0] - 1] = np.einsum("ij,ij->i", qb[1:], qb[:-1]) < 0
    j = np.searchsorted(t[keys], tq, side="right")
    keep = np.zeros(nk, dtype=bool)
    keep[[0, nk - 1]] = True
    for off in range(CONTEXT[0], CONTEXT[1]):
        keep[np.clip(j + off, 0, nk - 1)] = True
    sub = np.flatnonzero(keep)
    flip = np.zeros(nk, dtype=bool)
    flip[1:] = (np.cumsum(neg) & 1).astype(bool)
    qa = qn[keys[sub]] * np.where(flip[sub], -1.0, 1.0)[:, None]
    apart = np.flatnonzero(np.diff(sub) > 1)  # the kept key before each gap between runs
    turn = np.zeros(sub.shape[0], dtype=bool)
    turn[apart + 1] = np.einsum("ij,ij->i", qa[apart + 1], qa[apart]) < 0
    runs = np.where((np.cumsum(turn) & 1).astype(bool), -1.0, 1.0)
    left = np.clip(np.searchsorted(sub, j, side="left") - 1, 0, sub.shape[0] - 1)  # the row's segment
    return sub, runs[left]
