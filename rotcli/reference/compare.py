"""The NumPy reference of kernels/compare.cl: EST slerped at REF's times and the per-row
error rotations and angles of compare (docs/compare.md), in one pass.

- ``key_t``, ``key_q``: EST's keys (seconds, increasing; unit quaternions wxyz brought into
  one hemisphere, rotcli.reference.resample.align_keys); ``tau``: REF's times (seconds)
  inside the keys' span; ``ref_q``: REF's rotations there.
- EST at tau: slerp between the bracketing keys (rotcli.reference.resample.slerp, the
  fraction clamped to [0, 1]), then the constant alignment A . EST . B.
- The error rotation REF^-1 . EST (``world`` false) or EST . REF^-1 (``world`` true) and its
  angle 2 atan2(|v|, |w|) in [0, pi].
"""

from __future__ import annotations

import numpy as np

from .convert import quat_multiply
from .resample import find_segments, quat_conj, slerp

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def error_angle(q: np.ndarray) -> np.ndarray:
    """Rotation angle in [0, pi] of unit quaternions: 2 atan2(|v|, |w|)."""
    return 2.0 * np.arctan2(np.sqrt(np.einsum("ij,ij->i", q[:, 1:], q[:, 1:])), np.abs(q[:, 0]))


def sync_errors(key_t, key_q, tau, ref_q, world: bool = False, a=None, b=None):
    """(EST at tau (m, 4), error rotations (m, 4), error angles (m,) in radians)."""
    key_t = np.asarray(key_t, dtype=np.float64)
    idx, h = find_segments(key_t, np.asarray(tau, dtype=np.float64))
    est = slerp(key_q[idx], key_q[idx + 1], np.clip(h, 0.0, 1.0))
    if a is not None and np.any(np.asarray(a) != IDENTITY):
        est = quat_multiply(np.asarray(a, dtype=np.float64), est)
    if b is not None and np.any(np.asarray(b) != IDENTITY):
        est = quat_multiply(est, np.asarray(b, dtype=np.float64))
    rc = quat_conj(ref_q)
    err = quat_multiply(est, rc) if world else quat_multiply(rc, est)
    return est, err, error_angle(err)
