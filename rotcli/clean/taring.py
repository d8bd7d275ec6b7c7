"""Tare: make the mean orientation over a time window the identity (``--tare
START:END[:world|body|heading]``, docs/clean.md).

M is the chordal mean (:func:`rotcli.rotation_mean`) of the rows in the window.

    ``world``    R' = M^-1 R         (the same as ``--pre quat=<M^-1>``)
    ``body``     R' = R M^-1         (the same as ``--post quat=<M^-1>``)
    ``heading``  R' = H^-1 R         (``--pre quat=<H^-1>``), H the twist of M about the
                 up axis: H = (w, (v . u) u) / |.| for M = (w, v) and the unit up axis u,
                 so H^-1 M has no rotation about u left (swing-twist decomposition).  With
                 M level, H is M; with M tilted, H differs from the Z of a ZYX yaw by a
                 term of the order of the tilt squared.

The tare is returned as the option and spec of rotcli's ``--pre``/``--post`` syntax
(``quat=w,x,y,z`` with each number's shortest round-trip text), so that the same tare
applies to the other files of the recording.  rotcli applies the clean operations after
the frames options, so the spec gives the same result on a file converted without other
frame options; with other ``--pre`` options the tare's ``--pre`` goes first (leftmost),
with other ``--post`` options the tare's ``--post`` goes last, and it does not commute
with ``--invert``.
"""

from __future__ import annotations

import numpy as np

from ..errors import RotcliUsageError
from ..reference.convert import quat_multiply
from ..reference.resample import quat_conj
from .common import as_quats
from .means import rotation_mean

MODES = ("world", "body", "heading")
_AXES = {"x": 0, "y": 1, "z": 2}


def up_axis(up) -> np.ndarray:
    """The unit up axis of ``--up``: x, y, z with an optional sign, or three numbers X,Y,Z."""
    hint = f"--up {up!r}: give x, y, z (optionally signed) or three numbers X,Y,Z"
    if isinstance(up, str):
        s = up.strip().lower()
        axis = s[1:] if s[:1] in "+-" else s
        if axis in _AXES:
            u = np.zeros(3)
            u[_AXES[axis]] = -1.0 if s.startswith("-") else 1.0
            return u
        try:
            up = [float(c) for c in s.split(",")]
        except ValueError:
            raise RotcliUsageError(hint, option="--up") from None
    u = np.asarray(up, dtype=np.float64).reshape(-1)
    nrm = np.linalg.norm(u) if u.shape == (3,) else 0.0
    if not (np.isfinite(nrm) and nrm > 0):
        raise RotcliUsageError(hint, option="--up")
    return u / nrm


def heading_of(m: np.ndarray, up) -> np.ndarray:
    """The twist of the unit quaternion m about the unit axis ``up``: (w, (v . u) u) / |.|;
    the identity when m is a half turn about an axis perpendicular to up."""
    u = up_axis(up)
    h = np.concatenate([[m[0]], (m[1:] @ u) * u])
    nrm = np.linalg.norm(h)
    return h / nrm if nrm > 0 else np.array([1.0, 0.0, 0.0, 0.0])


def spec_text(q: np.ndarray) -> str:
    """``quat=w,x,y,z`` with each number's shortest round-trip text."""
    return "quat=" + ",".join(repr(float(v)) for v in q)


def tare(times, quats, window, mode: str = "world", up="z", weights=None):
    """Make the mean orientation over a time window the identity.

    Parameters
    ----------
    times : array_like, shape (n,)
        Increasing times.
    quats : array_like, shape (n, 4)
        Unit quaternions (w, x, y, z); NaN rows are left out of the mean and stay NaN.
    window : (START, END)
        The time window of the mean (both ends included); it must hold a valid row.
    mode : {"world", "body", "heading"}
        R' = M^-1 R, R' = R M^-1, or only M's rotation about ``up`` removed.
    up : str or array_like
        The up axis of ``heading``: "z" (default), "-y", ... or three numbers.
    weights : array_like, optional
        Weights of the rows in the mean.

    Returns
    -------
    quats : ndarray, shape (n, 4)
        The tared track.
    option, spec : str
        The same tare as a frames option: ("--pre" or "--post", "quat=w,x,y,z").

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> a = np.array([0.3, 0.3, 0.5])                  # half-angles about z
    >>> q = np.column_stack([np.cos(a), 0 * a, 0 * a, np.sin(a)])
    >>> out, option, spec = rotcli.tare([0.0, 1.0, 2.0], q, (0, 1))
    >>> np.round(out, 6).tolist()[2], option
    ([0.980067, 0.0, 0.0, 0.198669], '--pre')
    """
    _check_mode(mode)
    qn, _ = as_quats(quats)  # invalid rows NaN
    inv = tare_of(times, qn, window, mode, up, weights)
    return apply_tare(qn, inv, mode), ("--post" if mode == "body" else "--pre"), spec_text(inv)


def tare_of(times, qn, window, mode: str = "world", up="z", weights=None) -> np.ndarray:
    """The inverse of the tare's rotation (M, or H for ``heading``) of the rows ``qn`` (as
    :func:`rotcli.clean.common.as_quats` gives them) in ``window``: what :func:`apply_tare`
    applies, and the tare's ``--pre``/``--post`` spec."""
    _check_mode(mode)
    m, _, _, _ = rotation_mean(qn, weights, times, window, option="--tare")
    if mode == "heading":
        m = heading_of(m, up)
    return quat_conj(m)


def _check_mode(mode: str) -> None:
    if mode not in MODES:
        raise RotcliUsageError(f"--tare ...:{mode}: the mode is one of {', '.join(MODES)}", option="--tare")


def apply_tare(qn: np.ndarray, inv: np.ndarray, mode: str) -> np.ndarray:
    """R' = inv R (``world``, ``heading``) or R inv (``body``), row by row (any rows of a track:
    the same bits as the whole track's)."""
    if mode == "body":
        return quat_multiply(qn, np.broadcast_to(inv, qn.shape))
    return quat_multiply(np.broadcast_to(inv, qn.shape), qn)
