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
        v = resample(t[key], out[key], t[todo], method=method, extrapolate="nan", max_gap=max_gap, device=device,
                     converter=converter)
        out[todo] = v
        got[todo] = np.all(np.isfinite(v), axis=1)
    marks = np.full(q.shape[0], "key", dtype="<U8")
    marks[~key & ~rej] = np.where(got[~key & ~rej], "filled", "gap")
    marks[rej] = "rejected"
    return out, marks
