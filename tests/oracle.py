"""scipy.spatial.transform as the oracle: any rotcli Spec to and from a scipy Rotation.

Conventions (SPEC section 1): axisangle = unit axis then angle, gibbs = v / w,
6d = the first two matrix columns (r11 r21 r31 r12 r22 r32), read back by Gram-Schmidt.
Everything here is float64 and independent of rotcli's own math.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.spatial.transform import Rotation

from rotcli.specs import Spec, parse_spec


def spec_id(spec: Spec) -> str:
    return spec.text


def to_values(spec, rot: Rotation) -> np.ndarray:
    """The rotations ``rot`` written in ``spec`` as scipy would write them: (n, k) float64."""
    spec = parse_spec(spec)
    k = spec.kind
    if k == "quat":
        return rot.as_quat(scalar_first=(spec.layout == "wxyz")).reshape(-1, 4)
    if k == "matrix":
        m = rot.as_matrix().reshape(-1, 3, 3)
        if spec.layout == "col":
            m = m.transpose(0, 2, 1)
        return m.reshape(-1, 9)
    if k == "euler":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return rot.as_euler(spec.layout, degrees=spec.degrees).reshape(-1, 3)
    if k == "rotvec":
        return rot.as_rotvec(degrees=spec.degrees).reshape(-1, 3)
    if k == "axisangle":
        rv = rot.as_rotvec().reshape(-1, 3)
        ang = np.linalg.norm(rv, axis=1)
        axis = np.where(ang[:, None] > 0, rv / np.where(ang > 0, ang, 1)[:, None], [1.0, 0.0, 0.0])
        if spec.degrees:
            ang = np.degrees(ang)
        return np.concatenate([axis, ang[:, None]], axis=1)
    if k == "mrp":
        return rot.as_mrp().reshape(-1, 3)
    if k == "gibbs":
        q = rot.as_quat(scalar_first=True).reshape(-1, 4)
        with np.errstate(divide="ignore", invalid="ignore"):
            return q[:, 1:] / q[:, :1]
    if k == "6d":
        m = rot.as_matrix().reshape(-1, 3, 3)
        return np.concatenate([m[:, :, 0], m[:, :, 1]], axis=1)
    raise ValueError(k)


def from_values(spec, a) -> Rotation:
    """The rotations that (n, k) values in ``spec`` describe, read by scipy (float64)."""
    spec = parse_spec(spec)
    a = np.array(a, dtype=np.float64).reshape(-1, spec.ncols)  # a copy: scipy wants writable input
    k = spec.kind
    if k == "quat":
        return Rotation.from_quat(a, scalar_first=(spec.layout == "wxyz"))
    if k == "matrix":
        m = a.reshape(-1, 3, 3)
        if spec.layout == "col":
            m = m.transpose(0, 2, 1)
        return Rotation.from_matrix(m)
    if k == "euler":
        return Rotation.from_euler(spec.layout, a, degrees=spec.degrees)
    if k == "rotvec":
        return Rotation.from_rotvec(a, degrees=spec.degrees)
    if k == "axisangle":
        axis = a[:, :3] / np.linalg.norm(a[:, :3], axis=1, keepdims=True)
        ang = np.radians(a[:, 3]) if spec.degrees else a[:, 3]
        return Rotation.from_rotvec(axis * ang[:, None])
    if k == "mrp":
        return Rotation.from_mrp(a)
    if k == "gibbs":
        return Rotation.from_quat(np.concatenate([np.ones((a.shape[0], 1)), a], axis=1), scalar_first=True)
    if k == "6d":
        e1 = a[:, 0:3] / np.linalg.norm(a[:, 0:3], axis=1, keepdims=True)
        c2 = a[:, 3:6] - np.sum(e1 * a[:, 3:6], axis=1, keepdims=True) * e1
        e2 = c2 / np.linalg.norm(c2, axis=1, keepdims=True)
        return Rotation.from_matrix(np.stack([e1, e2, np.cross(e1, e2)], axis=-1))
    raise ValueError(k)


def quat_angle(q1, q2) -> np.ndarray:
    """Angle (rad, in [0, pi]) of the rotation between unit quaternions (either order, same
    layout), exact for tiny angles: 4 atan2(|q1 - s q2|, |q1 + s q2|), s the sign of q1.q2.

    The two quaternions are 4-vectors an angle ``phi`` apart on the unit sphere, with
    ``|q1 - q2| = 2 sin(phi/2)`` and ``|q1 + q2| = 2 cos(phi/2)``; the rotation between them
    turns by ``2 phi``.  (``2 atan2(...)`` would be ``phi``, half the rotation angle.)"""
    q1 = np.asarray(q1, dtype=np.float64)
    q2 = np.asarray(q2, dtype=np.float64)
    s = np.where(np.sum(q1 * q2, axis=-1) < 0, -1.0, 1.0)[..., None]
    return 4 * np.arctan2(np.linalg.norm(q1 - s * q2, axis=-1), np.linalg.norm(q1 + s * q2, axis=-1))


def angle_between(r1: Rotation, r2: Rotation) -> np.ndarray:
    """Angular distance (rad) between two stacks of scipy rotations."""
    return quat_angle(r1.as_quat(), r2.as_quat())


def angular_error(spec, values, truth: Rotation) -> np.ndarray:
    """Per row: the angle between the rotation ``values`` describe in ``spec`` and ``truth``."""
    return angle_between(from_values(spec, values), truth)


def random_rotations(n: int, seed: int) -> Rotation:
    return Rotation.random(n, random_state=np.random.default_rng(seed))


def polar_rotation(m: np.ndarray) -> np.ndarray:
    """The nearest rotation (orthogonal polar factor U @ Vt) of (n, 3, 3) matrices, via SVD."""
    u, _, vt = np.linalg.svd(np.asarray(m, dtype=np.float64))
    return u @ vt


def euler_bounds(spec) -> tuple[float, float]:
    """scipy's range of the middle angle (radians): [-pi/2, pi/2] or [0, pi]."""
    spec = parse_spec(spec)
    s = spec.layout.lower()
    return (0.0, np.pi) if s[0] == s[2] else (-np.pi / 2, np.pi / 2)


def wrap_diff(a, b) -> np.ndarray:
    """a - b wrapped to (-pi, pi]: angles equal up to a whole turn compare as 0."""
    d = np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)
    return np.abs((d + np.pi) % (2 * np.pi) - np.pi)
