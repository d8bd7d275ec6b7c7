"""Frames: axis conventions, handedness, constant offsets, inversion (docs/frames.md).

A :class:`Frame` is what ``--axes``, ``--pre``, ``--post`` and ``--invert`` ask for, folded
into one constant linear map of quaternions::

    R' = (PRE . (P R P^T) . POST) ^ (-1 if invert)

``P`` is the signed axis permutation of ``--axes`` (det +1 or -1); ``PRE``/``POST`` are the
products of the ``--pre``/``--post`` rotations in command-line order.  For a proper
``P'`` (``P' = det(P) P``, since ``P R P^T = P' R P'^T``) with quaternion ``p``, and
quaternions ``a``/``b`` of PRE/POST, the quaternion of R' is ``L q R`` with the constants
``L = a p`` and ``R = p^-1 b``, conjugated for ``--invert``.  Left and right
multiplication are linear in ``q``, so all of it is one 4x4 matrix ``M``: ``q' = M q``, the
same for every row.  The conversion kernel applies ``M`` between its input and output
stages (kernels/convert.cl), so a frame costs no second pass over the data and no new
program.  ``M`` is orthogonal: it keeps ``|q|``.

``--relative-to`` (a second, per-row product) lives in :mod:`rotcli.conversion.relative`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Sequence

import numpy as np

from ..errors import RotcliUsageError
from ..reference.convert import STATUS_INVALID, convert, quat_from_rotmat, quat_multiply, quat_to_rotmat
from ..specs import parse_spec

# Presets of --axes: name -> MAP (new axis i = the old axis written at position i).
AXES_PRESETS = {
    # Unity (x right, y up, z forward; left-handed) -> ROS REP 103 (x forward, y left,
    # z up; right-handed): x_ros = z_unity, y_ros = -x_unity, z_ros = y_unity
    "unity-to-ros": "z,-x,y",
    "ros-to-unity": "-y,z,x",
    # ENU (x east, y north, z up) <-> NED (x north, y east, z down); its own inverse
    "enu-to-ned": "y,x,-z",
    "ned-to-enu": "y,x,-z",
}

_MAP_HELP = ("MAP is a signed axis permutation such as x,z,y or -y,x,z (new axis i = the old axis "
             f"written at position i) or a preset: {', '.join(AXES_PRESETS)}")


def axes_matrix(text: str, option: str = "--axes") -> np.ndarray:
    """The 3x3 signed permutation matrix P of an --axes MAP or preset: v_new = P v_old."""
    raw = str(text).strip()
    spelled = AXES_PRESETS.get(raw.lower(), raw)
    parts = [s.strip().lower() for s in spelled.split(",")]
    if len(parts) != 3:
        raise RotcliUsageError(f"{option} {raw!r}: give three axes; {_MAP_HELP}", option=option)
    p = np.zeros((3, 3))
    seen = []
    for i, s in enumerate(parts):
        sign = 1.0
        if s[:1] in "+-" and s:
            sign = -1.0 if s[0] == "-" else 1.0
            s = s[1:].strip()
        if s not in ("x", "y", "z"):
            what = f"{parts[i]!r} is not an axis" if parts[i] else "an axis is empty"
            raise RotcliUsageError(f"{option} {raw!r}: {what} (use x, y or z, each with an optional sign); {_MAP_HELP}",
                                   option=option)
        if s in seen:
            letters = [t.lstrip("+-").strip() for t in parts]
            missing = [a for a in "xyz" if a not in letters]
            raise RotcliUsageError(
                f"{option} {raw!r}: axis {s} appears twice" + (f" and {missing[0]} is missing" if missing else "")
                + f" (each of x, y, z must appear once); {_MAP_HELP}",
                option=option,
            )
        seen.append(s)
        p[i, "xyz".index(s)] = sign
    return p


def _quat_of_proper(m: np.ndarray) -> np.ndarray:
    """Unit quaternion (wxyz) of a 3x3 rotation matrix given exactly (Shepperd)."""
    return quat_from_rotmat(np.asarray(m, dtype=np.float64)[None])[0]


def parse_rotation(text: str, option: str) -> np.ndarray:
    """A constant rotation ``SPEC=VALUES`` (``euler:XYZ:deg=90,0,30``, ``quat=1,0,0,0``,
    ``rotvec=0.1,-0.2,0.3``) -> its unit quaternion (wxyz, float64)."""
    raw = str(text).strip()
    example = "such as euler:XYZ:deg=90,0,30, quat=1,0,0,0 or rotvec=0.1,-0.2,0.3"
    if "=" not in raw:
        raise RotcliUsageError(f"{option} {raw!r}: give SPEC=VALUES, {example}", option=option)
    spec_text, values = raw.split("=", 1)
    spec = parse_spec(spec_text.strip(), option)
    cells = [c.strip() for c in values.split(",")]
    if cells == [""]:
        cells = []
    if len(cells) != spec.ncols:
        raise RotcliUsageError(
            f"{option} {raw!r}: {spec.text} takes {spec.ncols} values "
            f"({', '.join(spec.default_suffixes())}), got {len(cells)}",
            option=option,
        )
    try:
        a = np.array([float(c) for c in cells], dtype=np.float64)
    except ValueError:
        bad = next(c for c in cells if not _is_float(c))
        raise RotcliUsageError(f"{option} {raw!r}: {bad!r} is not a number", option=option) from None
    q, status = convert(a[None, :], spec, parse_spec("quat"))
    if status[0] & STATUS_INVALID or not np.all(np.isfinite(a)):
        raise RotcliUsageError(f"{option} {raw!r}: these values are not a rotation", option=option)
    return q[0] / np.linalg.norm(q[0])


def _is_float(c: str) -> bool:
    try:
        float(c)
        return True
    except ValueError:
        return False


def quat_mul(a, b) -> np.ndarray:
    """Hamilton product of two quaternions (wxyz), broadcast over leading axes."""
    return quat_multiply(np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64))


def quat_conj(q) -> np.ndarray:
    q = np.array(q, dtype=np.float64, copy=True)
    q[..., 1:] *= -1
    return q


def left_matrix(a) -> np.ndarray:
    """4x4 matrix of q -> a q."""
    w, x, y, z = a
    return np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]], dtype=np.float64)


def right_matrix(b) -> np.ndarray:
    """4x4 matrix of q -> q b."""
    w, x, y, z = b
    return np.array([[w, -x, -y, -z], [x, w, z, -y], [y, -z, w, x], [z, y, -x, w]], dtype=np.float64)


_IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


@dataclass(frozen=True)
class Frame:
    """A change of frame applied to every rotation: q -> L q R, then conjugated when
    ``invert`` (rotcli.frames.constant's module notes; docs/frames.md).  Make one with
    :meth:`Frame.build` from the options ``--axes``, ``--pre``, ``--post``, ``--invert``.

    Parameters
    ----------
    left, right : tuple of 4 float
        The unit quaternions L and R (wxyz).
    invert : bool
        Conjugate after the products (R^-1).
    handed : float
        det(P) of ``--axes`` (-1 for a handedness change): positions take P itself.

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> f = rotcli.Frame.build(pre=["euler:ZYX:deg=90,0,0"])
    >>> np.round(f.left, 6)
    array([0.707107, 0.      , 0.      , 0.707107])
    >>> np.round(rotcli.convert([[1.0, 0, 0, 0]], "quat", "euler:ZYX:deg", frame=f), 6)
    array([[90.,  0.,  0.]])
    """

    left: tuple = (1.0, 0.0, 0.0, 0.0)
    right: tuple = (1.0, 0.0, 0.0, 0.0)
    invert: bool = False
    handed: float = 1.0  # det(P) of --axes: positions take P itself (rotcli.reference.positions)

    @classmethod
    def build(cls, axes: str | None = None, pre: Sequence = (), post: Sequence = (),
              invert: bool = False) -> "Frame | None":
        """The frame of ``--axes``/``--pre``/``--post``/``--invert`` (None when there is
        none).  ``pre``/``post``: SPEC=VALUES strings or unit quaternions (wxyz), in order:
        ``pre=[A, B]`` is A . B . R, ``post=[C, D]`` is R . C . D."""
        if axes is None and not pre and not post and not invert:
            return None
        p = _IDENTITY
        det = 1.0
        if axes is not None:
            m = axes_matrix(axes)
            det = float(np.round(np.linalg.det(m)))
            p = _quat_of_proper(det * m)  # det is +-1: P' = det(P) P is proper
        a = _IDENTITY
        for item in pre:
            a = quat_mul(a, _as_quat(item, "--pre"))
        b = _IDENTITY
        for item in post:
            b = quat_mul(b, _as_quat(item, "--post"))
        left = quat_mul(a, p)
        right = quat_mul(quat_conj(p), b)
        return cls(tuple(float(v) for v in left / np.linalg.norm(left)),
                   tuple(float(v) for v in right / np.linalg.norm(right)), bool(invert), det)

    @property
    def matrix(self) -> np.ndarray:
        """The 4x4 matrix M of the whole map on quaternions (wxyz): q' = M q."""
        return self._matrix.copy()

    @cached_property
    def _matrix(self) -> np.ndarray:
        m = left_matrix(self.left) @ right_matrix(self.right)
        if self.invert:
            m[1:] *= -1
        return m

    @property
    def moves_positions(self) -> bool:
        """Whether a position changes: --axes, --pre or --invert (--post alone keeps t)."""
        return self.invert or self.handed != 1.0 or tuple(self.left) != (1.0, 0.0, 0.0, 0.0)

    @cached_property
    def position_matrix(self) -> np.ndarray:
        """The 3x3 map of positions before --invert, PRE . P (t' = PRE P t): ``left`` is the
        quaternion of PRE . det(P) P."""
        m = quat_to_rotmat(np.array([self.left], dtype=np.float64))[0] * self.handed
        return np.where(np.abs(m - np.round(m)) < 1e-15, np.round(m), m)  # a permutation stays exact

    @cached_property
    def _kernel_args(self) -> dict:
        return {}

    def apply(self, q: np.ndarray) -> np.ndarray:
        """(n, 4) quaternions (wxyz) -> M q, in their own dtype (the NumPy path)."""
        q = np.asarray(q)
        m = self._matrix.astype(q.dtype if q.dtype.kind == "f" else np.float64)
        return q @ m.T

    def kernel_args(self, dtype) -> tuple:
        """The kernel's FRAME_PARAMS: the flag 1, then M row by row in ``dtype``."""
        key = np.dtype(dtype)
        args = self._kernel_args.get(key)
        if args is None:  # made once per frame and dtype (a 1e4-row call takes ~0.1 ms)
            args = self._kernel_args[key] = (np.int32(1),) + tuple(key.type(v) for v in self._matrix.reshape(16))
        return args

    def then_relative(self) -> "Frame":
        """The frame of a group written relative to a reference that had this frame too:
        (L r R)^-1 (L g R) = R^-1 (r^-1 g) R, so the group's own map is q -> R^-1 q R
        applied to r^-1 g (then conjugated for --invert)."""
        return Frame(tuple(float(v) for v in quat_conj(self.right)), self.right, self.invert)


def _as_quat(item, option) -> np.ndarray:
    if isinstance(item, str):
        return parse_rotation(item, option)
    q = np.asarray(item, dtype=np.float64).reshape(-1)
    nrm = np.linalg.norm(q) if q.shape == (4,) else 0.0
    if q.shape != (4,) or not np.isfinite(nrm) or not nrm > 0:
        raise RotcliUsageError(f"{option}: expected SPEC=VALUES or a quaternion (w, x, y, z), got {item!r}",
                               option=option)
    return q / nrm
