"""Single-sample glitch rejection (``--despike DEG_PER_S``, docs/clean.md).

Row i (with valid neighbours i-1 and i+1, the nearest valid rows before and after it) is a
glitch when the rotation from each neighbour to it implies an angular speed above the
limit while the neighbours agree with each other:

    angle(q_i-1, q_i) / (t_i - t_i-1) > L,   angle(q_i, q_i+1) / (t_i+1 - t_i) > L,
    angle(q_i-1, q_i+1) / (t_i+1 - t_i-1) <= L

The angles are rotation angles (q and -q are one rotation, 4 atan2(min, max) of
|p - r|, |p + r|), so a sign flip of a quaternion is never a glitch.  The first and last
valid rows have one neighbour and are never glitches; two glitches in a row are not
single-sample glitches and are kept (their neighbours do not agree with each other).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import RotcliUsageError
from ..reference.resample import rotation_angle
from .common import as_quats, as_times

# Valid rows per call of glitches(): its temporaries (a dozen arrays of the rows) stay a few
# MB, which the allocator reuses; over a whole 1e6-row track each was a fresh 8-32 MB mapping
# whose page faults cost more system time than the arithmetic (0.1-0.3 s).  Every angle is
# row by row (see glitches), so the blocks give the whole track's bits.
BLOCK = 65536


def despike(times, quats, deg_per_s) -> tuple[np.ndarray, np.ndarray, int, int | None]:
    """Single-sample glitches of a track become NaN.

    Parameters
    ----------
    times : array_like, shape (n,)
        Increasing times in seconds.
    quats : array_like, shape (n, 4)
        Quaternions (w, x, y, z), any signs; NaN rows are skipped (not neighbours).
    deg_per_s : float
        The largest angular speed of the motion, degrees per second (> 0).

    Returns
    -------
    quats : ndarray, shape (n, 4)
        The input (normalised) with the glitch rows NaN.
    rejected : ndarray of bool, shape (n,)
        The glitch rows.
    count : int
        How many.
    first : int or None
        The first glitch row (0-based), None when there is none.

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> a = np.array([0.0, 0.01, 1.5, 0.03, 0.04])     # half-angles about z; row 2 jumps
    >>> q = np.column_stack([np.cos(a), 0 * a, 0 * a, np.sin(a)])
    >>> q[3] *= -1                                       # a sign flip is not a glitch
    >>> _, mask, count, first = rotcli.despike(np.arange(5) / 100, q, 360.0)
    >>> mask.tolist(), count, first
    ([False, False, True, False, False], 1, 2)
    """
    try:
        limit = float(deg_per_s)
    except (TypeError, ValueError):
        limit = math.nan
    if not (math.isfinite(limit) and limit > 0):
        raise RotcliUsageError(f"--despike {deg_per_s!r}: DEG_PER_S must be a positive angular speed",
                               option="--despike")
    q, ok = as_quats(quats)
    t = as_times(times, q.shape[0])
    rows = np.flatnonzero(ok)
    rejected = np.zeros(q.shape[0], dtype=bool)
    for s in range(0, rows.shape[0] - 2, BLOCK):  # the valid rows in blocks, each with its two neighbours
        r = rows[s:s + BLOCK + 2]
        rejected[r[1:-1][glitches(q[r], t[r], math.radians(limit))]] = True
    q[rejected] = np.nan
    count = int(rejected.sum())
    return q, rejected, count, (int(np.flatnonzero(rejected)[0]) if count else None)


def glitches(v: np.ndarray, tv: np.ndarray, lim: float) -> np.ndarray:
    """Which of the valid rows v[1:-1] (times tv, in a row: each one's neighbours are the rows
    beside it) are glitches at ``lim`` rad/s.  Every angle is computed row by row, so any run
    of the rows (as a stream cuts them, with a neighbour on each side) gives the same bits."""
    if v.shape[0] < 3:
        return np.zeros(max(v.shape[0] - 2, 0), dtype=bool)
    step = rotation_angle(v[:-1], v[1:]) / np.diff(tv)
    # the neighbours' agreement only where both steps are too fast
    both = np.flatnonzero((step[:-1] > lim) & (step[1:] > lim))
    across = rotation_angle(v[both], v[both + 2]) / (tv[both + 2] - tv[both])
    out = np.zeros(v.shape[0] - 2, dtype=bool)
    out[both[across <= lim]] = True
    return out
