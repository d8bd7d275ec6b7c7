"""Errors for compare: per row, over a delta, and their statistics (docs/compare.md).

Rotations are (n, 4) unit quaternions (wxyz); angles are radians here (the API converts).

- The error rotation of a row: ``REF^-1 . EST`` (``body``) or ``EST . REF^-1`` (``world``).
  Its geodesic angle ``2 atan2(|v|, |w|)`` is the same in both frames; its Euler angles in a
  sequence are not.
- The relative error of a pair (i, j): ``(REF_i^-1 REF_j)^-1 (EST_i^-1 EST_j)``, and for
  positions ``|s EST_i^T (p_est_j - p_est_i) - REF_i^T (p_ref_j - p_ref_i)|`` with the
  Sim(3) scale s (1 otherwise) and EST's own orientations: the translation part of evo's
  RPE, which no SE(3)/Sim(3) alignment of the whole pose changes but for s.
- Pairs for a delta of k samples (over the rows used): ``consecutive`` (0-k, k-2k, ...,
  evo's default) or ``all`` (every row i with i + k, evo's ``--all_pairs``).  For a delta
  of d seconds, row j is the row whose time is nearest to t_i + d, taken only when it is
  within half REF's median step of it; ``all`` starts a pair at every row, ``consecutive``
  chains them (the next pair starts at the previous j).  rotcli's default is ``all``.
- Statistics: rmse, mean, median, std (population, ``ddof=0``, as evo's ``np.std``), min,
  max, p95 (linear interpolation between order statistics, NumPy's default), count.
"""

from __future__ import annotations

import numpy as np

from ..errors import RotcliError, RotcliUsageError
from ..reference.convert import from_quat, quat_multiply, quat_to_rotmat
from ..reference.resample import quat_conj
from ..specs import parse_spec

ERROR_FRAMES = ("body", "world")
PAIRS = ("all", "consecutive")
STATISTICS = ("rmse", "mean", "median", "std", "min", "max", "p95", "count")


def error_quats(ref_q: np.ndarray, est_q: np.ndarray, error_frame: str = "body") -> np.ndarray:
    """REF^-1 EST (body) or EST REF^-1 (world), row by row."""
    if error_frame == "body":
        return quat_multiply(quat_conj(ref_q), est_q)
    if error_frame == "world":
        return quat_multiply(est_q, quat_conj(ref_q))
    raise RotcliUsageError(f"error_frame {error_frame!r}: use body or world", option="--error-frame")


def quat_angle(q: np.ndarray) -> np.ndarray:
    """Rotation angle in [0, pi] of unit quaternions: 2 atan2(|v|, |w|)."""
    return 2.0 * np.arctan2(np.sqrt(np.einsum("ij,ij->i", q[:, 1:], q[:, 1:])), np.abs(q[:, 0]))


def euler_names(seq: str) -> list:
    """Column names of an Euler error in ``seq``: ``rot_z, rot_y, rot_x`` for ZYX (a repeated
    axis gets its position: ``rot_z1, rot_y, rot_z3`` for ZYZ)."""
    low = seq.lower()
    return [f"rot_{c}" + (str(i + 1) if low.count(c) > 1 else "") for i, c in enumerate(low)]


def euler_errors(err_q: np.ndarray, seq: str) -> np.ndarray:
    """(n, 3) Euler angles (radians) of the error rotations in ``seq`` (as rotcli's euler:SEQ)."""
    spec = parse_spec(f"euler:{seq}", "axes_error")
    out, _ = from_quat(np.ascontiguousarray(err_q, dtype=np.float64), spec)
    return out


def pairs_by_samples(m: int, delta: int, pairs: str = "all") -> tuple[np.ndarray, np.ndarray]:
    """(i, j) index arrays into the m rows for a delta of ``delta`` samples."""
    _check_pairs(pairs)
    delta = int(delta)
    if delta < 1:
        raise RotcliUsageError(f"delta {delta} samples: must be at least 1", option="--delta")
    if delta >= m:
        raise RotcliError(f"delta of {delta} samples is longer than the track's {m} matched rows; "
                          "give a shorter delta")
    if pairs == "all":
        i = np.arange(m - delta)
    else:
        i = np.arange(0, m - delta, delta)
    return i, i + delta


def _check_pairs(pairs):
    if pairs not in PAIRS:
        raise RotcliUsageError(f"pairs {pairs!r}: use all or consecutive", option="--all-pairs")


def _nearest(t: np.ndarray, target: np.ndarray) -> np.ndarray:
    j = np.clip(np.searchsorted(t, target), 1, t.shape[0] - 1)
    return np.where(np.abs(t[j - 1] - target) <= np.abs(t[j] - target), j - 1, j)


def pairs_by_seconds(t: np.ndarray, delta: float, pairs: str = "all") -> tuple[np.ndarray, np.ndarray]:
    """(i, j) index arrays into the rows at seconds ``t`` for a delta of ``delta`` seconds."""
    _check_pairs(pairs)
    delta = float(delta)
    if not delta > 0:
        raise RotcliUsageError(f"delta {delta!r} s: must be positive", option="--delta")
    span = float(t[-1] - t[0])
    if delta > span:
        raise RotcliError(f"delta of {delta:g} s is longer than the matched track ({span:g} s); "
                          "give a shorter delta")
    tol = 0.5 * float(np.median(np.diff(t)))
    j = _nearest(t, t + delta)
    ok = np.abs(t[j] - (t + delta)) <= tol
    if pairs == "all":
        i = np.flatnonzero(ok)
        return i, j[i]
    starts, ends = [], []
    k = 0
    while k < t.shape[0]:
        if ok[k]:
            starts.append(k)
            ends.append(int(j[k]))
            k = int(j[k])
        else:
            k += 1
    return np.array(starts, dtype=np.intp), np.array(ends, dtype=np.intp)


def relative_rotation_errors(ref_q, est_q, i, j) -> np.ndarray:
    """Angles (radians) of (REF_i^-1 REF_j)^-1 (EST_i^-1 EST_j) for the pairs (i, j)."""
    dr = quat_multiply(quat_conj(ref_q[i]), ref_q[j])
    de = quat_multiply(quat_conj(est_q[i]), est_q[j])
    return quat_angle(quat_multiply(quat_conj(dr), de))


def relative_translation_errors(ref_q, ref_p, est_q, est_p, i, j, scale: float = 1.0) -> np.ndarray:
    """|s EST_i^T (p_est_j - p_est_i) - REF_i^T (p_ref_j - p_ref_i)| for the pairs (i, j)."""
    def local(q, p):
        r = quat_to_rotmat(np.ascontiguousarray(q[i]))
        return np.einsum("nki,nk->ni", r, p[j] - p[i])

    d = scale * local(est_q, est_p) - local(ref_q, ref_p)
    return np.sqrt(np.einsum("ij,ij->i", d, d))


def statistics(x: np.ndarray) -> dict:
    """rmse, mean, median, std (ddof=0, as evo), min, max, p95 and count of the values ``x``.

    Parameters
    ----------
    x : array_like, shape (n,)

    Returns
    -------
    dict
        The statistics as floats (``count`` an int); NaN for all but ``count`` when n = 0.

    Examples
    --------
    >>> import rotcli
    >>> s = rotcli.error_statistics([3.0, 4.0])
    >>> round(s["rmse"] ** 2, 12), s["mean"], s["std"], s["count"]
    (12.5, 3.5, 0.5, 2)
    """
    x = np.asarray(x, dtype=np.float64)
    if x.shape[0] == 0:
        return {k: (0 if k == "count" else float("nan")) for k in STATISTICS}
    return {
        "rmse": float(np.sqrt(np.mean(x * x))),
        "mean": float(np.mean(x)),
        "median": float(np.median(x)),
        "std": float(np.std(x)),
        "min": float(np.min(x)),
        "max": float(np.max(x)),
        "p95": float(np.percentile(x, 95)),
        "count": int(x.shape[0]),
    }
