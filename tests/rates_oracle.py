"""Closed-form rotation tracks for the rate tests (independent of rotcli's math: scipy only).

Constant rate: q(t) = q0 exp(w_b t / 2) (body) -- the same family as a constant world rate.

Coning: R(t) = Rz(a t) Rx(b t): a spin b about the body x axis whose axis precesses at a
about the world z axis.  With A = Rz(a t), B = Rx(b t):
    R^T R' = B^T A^T (A' B + A B') = B^T [a z]x B + [b x]x
so w_b = b x + a B^T z = (b, a sin bt, a cos bt)   (B^T z = Rx(-bt) z = (0, sin bt, cos bt)),
   a_b = dw_b/dt = (0, a b cos bt, -a b sin bt),
and w_w = R w_b, a_w = R a_b (d/dt (R w_b) = R (w_b x w_b) + R a_b).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

A_RATE, B_RATE = 0.9, 2.3
Q0 = Rotation.from_euler("ZYX", [0.3, -0.5, 1.1])


def uneven_times(n, h, t0=0.0, seed=None):
    """n times with steps h (1 + 0.45 sin(2.3 k)) (a fixed jitter pattern), or random
    steps in [0.3 h, 1.7 h] with ``seed``."""
    k = np.arange(n - 1)
    if seed is None:
        steps = h * (1.0 + 0.45 * np.sin(2.3 * k))
    else:
        steps = h * np.random.default_rng(seed).uniform(0.3, 1.7, n - 1)
    return t0 + np.concatenate([[0.0], np.cumsum(steps)])


def constant_track(t, w_b, flip_seed=None):
    """(q wxyz with random signs, R) of q0 exp(w_b t / 2)."""
    rot = Q0 * Rotation.from_rotvec(np.outer(t - t[0], w_b))
    q = rot.as_quat(scalar_first=True)
    if flip_seed is not None:
        q[np.random.default_rng(flip_seed).random(len(t)) < 0.5] *= -1
    return q, rot


def coning(t, a=A_RATE, b=B_RATE):
    """(q wxyz, rot, w_b, a_b, w_w, a_w) of R(t) = Rz(a t) Rx(b t)."""
    z = np.zeros_like(t)
    rot = Rotation.from_rotvec(np.c_[z, z, a * t]) * Rotation.from_rotvec(np.c_[b * t, z, z])
    w_b = np.c_[b + z, a * np.sin(b * t), a * np.cos(b * t)]
    a_b = np.c_[z, a * b * np.cos(b * t), -a * b * np.sin(b * t)]
    return rot.as_quat(scalar_first=True), rot, w_b, a_b, rot.apply(w_b), rot.apply(a_b)


def angle_between(q1, q2):
    """Rotation angle between (n, 4) wxyz quaternions (q and -q alike), float64, NaN kept."""
    q1 = np.asarray(q1, dtype=np.float64)
    q2 = np.asarray(q2, dtype=np.float64)
    q1 = q1 / np.linalg.norm(q1, axis=1, keepdims=True)
    q2 = q2 / np.linalg.norm(q2, axis=1, keepdims=True)
    # 4 atan2(|q1 - s q2|, |q1 + s q2|) stays exact for tiny angles
    s = np.sign(np.einsum("ij,ij->i", q1, q2))[:, None]
    s[s == 0] = 1
    dn = np.linalg.norm(q1 - s * q2, axis=1)
    sn = np.linalg.norm(q1 + s * q2, axis=1)
    return 4.0 * np.arctan2(dn, sn)
