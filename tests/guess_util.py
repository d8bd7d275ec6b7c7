"""Synthetic tracks for the guess tests: a closed-form rotation, its closed-form angular
velocity, and the track written in any candidate convention with scipy (the oracle)."""

from __future__ import annotations

import warnings

import numpy as np
from scipy.spatial.transform import Rotation

EULER = [s for s in ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zxz", "zyz")]
CONVENTIONS = (["quat:wxyz", "quat:xyzw", "quat:wxyz --invert", "quat:xyzw --invert", "matrix:row", "matrix:col",
                "rotvec", "rotvec:deg"]
               + [f"euler:{s}{u}" for u in ("", ":deg") for seq in EULER for s in (seq.upper(), seq)])


def angles(t, amp=1.0):
    """ZYX intrinsic angles (psi, theta, phi) and their time derivatives, closed form."""
    psi = amp * (1.2 * np.sin(0.9 * t) + 0.5 * t)
    theta = amp * 0.6 * np.sin(1.3 * t + 0.4)
    phi = amp * 0.9 * np.sin(1.7 * t + 1.0)
    d = (amp * (1.08 * np.cos(0.9 * t) + 0.5), amp * 0.78 * np.cos(1.3 * t + 0.4), amp * 1.53 * np.cos(1.7 * t + 1.0))
    return (psi, theta, phi), d


def rotation(t, amp=1.0) -> Rotation:
    (psi, theta, phi), _ = angles(t, amp)
    return Rotation.from_euler("ZYX", np.stack([psi, theta, phi], axis=1))


def body_rate(t, amp=1.0) -> np.ndarray:
    """w_b of R = Rz(psi) Ry(theta) Rx(phi): Rx^T Ry^T (0, 0, psi') + Rx^T (0, theta', 0) + (phi', 0, 0)."""
    (psi, theta, phi), (dpsi, dtheta, dphi) = angles(t, amp)
    z = np.zeros_like(t)
    rx_t = Rotation.from_euler("x", phi[:, None]).inv()
    ry_t = Rotation.from_euler("y", theta[:, None]).inv()
    return (rx_t.apply(ry_t.apply(np.stack([z, z, dpsi], axis=1))) + rx_t.apply(np.stack([z, dtheta, z], axis=1))
            + np.stack([dphi, z, z], axis=1))


def rate(t, frame="body", amp=1.0) -> np.ndarray:
    w = body_rate(t, amp)
    return w if frame == "body" else rotation(t, amp).apply(w)


def written(r: Rotation, convention: str) -> np.ndarray:
    """The values a file in ``convention`` holds for the rotations ``r`` (scipy: the inverse of
    what rotcli convert --from reads)."""
    spec, _, flag = convention.partition(" ")
    if flag == "--invert":
        r = r.inv()
    kind, _, rest = spec.partition(":")
    n = len(r)
    if kind == "quat":
        return r.as_quat(scalar_first=(rest == "wxyz"))
    if kind == "matrix":
        m = r.as_matrix()
        return (m if rest == "row" else np.swapaxes(m, 1, 2)).reshape(n, 9)
    if kind == "rotvec":
        return r.as_rotvec(degrees=(rest == "deg"))
    seq, _, unit = rest.partition(":")
    with warnings.catch_warnings():  # a gimbal-lock row is written with its third angle 0: the same rotation
        warnings.simplefilter("ignore", UserWarning)
        return r.as_euler(seq, degrees=(unit == "deg"))


def expected_options(convention: str, columns) -> list:
    spec, _, flag = convention.partition(" ")
    return ["-c", ",".join(columns), "--from", spec] + ([flag] if flag else [])


def gyro(t, frame="body", unit="rad/s", bias=(0.0, 0.0, 0.0), offset=0.0, noise=0.0, amp=1.0, seed=0):
    """What a gyro stamped ``t`` records: the rate at t + offset, in ``unit``, plus bias and noise."""
    s = 1.0 if unit == "rad/s" else 180.0 / np.pi
    rng = np.random.default_rng(seed)
    return s * rate(t + offset, frame, amp) + np.asarray(bias) + rng.normal(0.0, noise, (t.shape[0], 3))


def columns_for(convention: str) -> list:
    n = written(Rotation.identity(2), convention).shape[1]
    return [f"r{i}" for i in range(n)]
