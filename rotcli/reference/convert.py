"""NumPy reference for every conversion: the oracle for the kernels, and the ``numpy`` device.

The math is the same as ``kernels/convert.cl`` (input -> unit quaternion -> output) written
with whole-array NumPy operations.  Quaternions are (..., 4) arrays, scalar first (w, x, y, z).
Every function takes and returns float arrays of one dtype (float64 or float32).
"""

from __future__ import annotations

import numpy as np

from ..specs import Spec

STATUS_INVALID = 1
STATUS_GIMBAL = 2


def parse_quat_spec() -> Spec:
    return Spec("quat", "wxyz")


def _eps(dtype) -> float:
    return float(np.finfo(dtype).eps)


def quat_canonical(q: np.ndarray) -> np.ndarray:
    """q or -q: w > 0, or w == 0 and the first non-zero of x, y, z positive."""
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    neg = (w < 0) | ((w == 0) & ((x < 0) | ((x == 0) & ((y < 0) | ((y == 0) & (z < 0))))))
    return np.where(neg[..., None], -q, q)


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def _normalise(q: np.ndarray) -> np.ndarray:
    return q / np.sqrt(np.sum(q * q, axis=-1, keepdims=True))


def conj_times(r: np.ndarray, g: np.ndarray, inplace: bool = False) -> np.ndarray:
    """r^-1 g for (n, 4) unit quaternions (wxyz), row by row, in their dtype (written
    into ``g`` when ``inplace`` and ``g`` is a C-contiguous float array).

    Each quaternion is read as a pair of complex numbers, w + x i + (y + z i) j, by a view
    of its row (no copy): (a + b j)(c + d j) = (a c - b conj(d)) + (a d + b conj(c)) j, and
    r^-1 = conj(r1) - r2 j, so r^-1 g = (conj(r1) g1 + r2 conj(g2)) + (conj(r1) g2 -
    r2 conj(g1)) j: a few complex operations over the rows, three temporaries.  Measured
    at 1e6 rows on the (loaded) 2-core machine: 71-82 ms in place, 111-127 ms into a new
    array with one more temporary, 240-320 ms as sixteen real products and twelve sums
    column by column.  NaN in either row gives a NaN row."""
    dtype = np.result_type(r, g)
    ctype = np.complex64 if dtype == np.float32 else np.complex128
    rc = np.ascontiguousarray(r, dtype=dtype).view(ctype)
    own = inplace and g.dtype == dtype and g.flags.c_contiguous and g.flags.writeable
    gc = (g if own else np.array(g, dtype=dtype, order="C")).view(ctype)
    a = np.conjugate(rc[:, 0])
    t = np.conjugate(gc[:, 1])
    t *= rc[:, 1]  # r2 conj(g2)
    b = np.conjugate(gc[:, 0])
    b *= rc[:, 1]  # r2 conj(g1)
    np.multiply(a, gc[:, 0], out=gc[:, 0])
    gc[:, 0] += t
    np.multiply(a, gc[:, 1], out=gc[:, 1])
    gc[:, 1] -= b
    return gc.view(dtype)


# --------------------------------------------------------------------------- to quat


def quat_from_rotmat(m: np.ndarray) -> np.ndarray:
    """Shepperd's method for orthonormal (n, 3, 3) matrices (as scipy)."""
    tr = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    choice = np.argmax(np.stack([m[:, 0, 0], m[:, 1, 1], m[:, 2, 2], tr], axis=-1), axis=-1)
    q = np.empty((m.shape[0], 4), dtype=m.dtype)  # x, y, z, w here
    cand = {
        0: (1 - tr + 2 * m[:, 0, 0], m[:, 1, 0] + m[:, 0, 1], m[:, 2, 0] + m[:, 0, 2], m[:, 2, 1] - m[:, 1, 2]),
        1: (m[:, 1, 0] + m[:, 0, 1], 1 - tr + 2 * m[:, 1, 1], m[:, 2, 1] + m[:, 1, 2], m[:, 0, 2] - m[:, 2, 0]),
        2: (m[:, 2, 0] + m[:, 0, 2], m[:, 2, 1] + m[:, 1, 2], 1 - tr + 2 * m[:, 2, 2], m[:, 1, 0] - m[:, 0, 1]),
        3: (m[:, 2, 1] - m[:, 1, 2], m[:, 0, 2] - m[:, 2, 0], m[:, 1, 0] - m[:, 0, 1], 1 + tr),
    }
    for c, comps in cand.items():
        sel = choice == c
        for i in range(4):
            q[sel, i] = comps[i][sel]
    q = q[:, [3, 0, 1, 2]]
    return _normalise(q)


def polar_factor(m: np.ndarray) -> np.ndarray:
    """The orthogonal polar factor (nearest rotation) of (n, 3, 3) matrices with det > 0."""
    if m.shape[0] == 0:
        return m
    u, _, vt = np.linalg.svd(m.astype(np.float64))
    return (u @ vt).astype(m.dtype)


def _rotmat_to_quat_checked(m: np.ndarray, bad: np.ndarray) -> np.ndarray:
    eps = _eps(m.dtype)
    m = np.where(bad[:, None, None], np.eye(3, dtype=m.dtype), m)
    # The nearest rotation to c M (c > 0) is that of M: a matrix far from unit size is
    # divided by its largest entry first, or its det and M^T M overflow or underflow
    # (1e160 times a rotation came out as a zero quaternion counted as valid).  The
    # bounds are the kernel's (convert.cl, MATRIX_SIZE_LO/HI).
    lo, hi = (1e-30, 1e30) if m.dtype == np.float64 else (1e-5, 1e5)
    big = np.max(np.abs(m), axis=(1, 2))
    far = ~((big > lo) & (big < hi))
    if np.any(far):
        m = m.copy()  # a zero matrix stays zero (det 0: invalid)
        m[far] = m[far] / np.where(big[far] > 0, big[far], 1)[:, None, None]
    det = np.linalg.det(m.astype(np.float64))
    bad |= ~(det > 0)
    m = np.where(bad[:, None, None], np.eye(3, dtype=m.dtype), m)
    gram = np.einsum("nki,nkj->nij", m, m)
    err = np.max(np.abs(gram - np.eye(3, dtype=m.dtype)), axis=(1, 2))
    need = ~(err <= 16 * eps)
    if np.any(need):
        m = m.copy()
        m[need] = polar_factor(m[need])
    return quat_from_rotmat(m)


def _axis_quat(axis: int, angle: np.ndarray) -> np.ndarray:
    q = np.zeros(angle.shape + (4,), dtype=angle.dtype)
    q[..., 0] = np.cos(angle * 0.5)
    q[..., 1 + axis] = np.sin(angle * 0.5)
    return q


def to_quat(a: np.ndarray, spec: Spec):
    """(n, k) values in ``spec`` -> ((n, 4) unit quaternions wxyz, bad-row mask)."""
    dt = a.dtype
    one = dt.type(1.0)
    bad = ~np.all(np.isfinite(a), axis=1)
    a = np.where(bad[:, None], dt.type(0.0), a)
    kind = spec.kind
    with np.errstate(all="ignore"):
        if kind == "quat":
            q = a if spec.layout == "wxyz" else a[:, [3, 0, 1, 2]]
            big = np.max(np.abs(q), axis=1)
            bad |= ~(big > 0)
            q = q / np.where(bad, one, big)[:, None]
            q = _normalise(q)
        elif kind == "matrix":
            m = a.reshape(-1, 3, 3)
            if spec.layout == "col":
                m = m.transpose(0, 2, 1)
            q = _rotmat_to_quat_checked(np.ascontiguousarray(m), bad)
        elif kind == "6d":
            c1, c2 = a[:, 0:3], a[:, 3:6]
            na = np.linalg.norm(c1, axis=1)
            bad |= ~(na > 0)
            e1 = c1 / na[:, None]
            c2 = c2 - np.sum(e1 * c2, axis=1)[:, None] * e1
            nb = np.linalg.norm(c2, axis=1)
            bad |= ~(nb > 0) | ~np.isfinite(1 / nb)
            e2 = c2 / nb[:, None]
            e3 = np.cross(e1, e2)
            m = np.stack([e1, e2, e3], axis=-1)
            m = np.where(bad[:, None, None], np.eye(3, dtype=dt), m)
            q = quat_from_rotmat(m)
        elif kind == "euler":
            ang = a * dt.type(spec.angle_scale)
            axes = spec.euler_axes
            qs = [_axis_quat(ax, ang[:, i]) for i, ax in enumerate(axes)]
            if spec.extrinsic:
                q = quat_multiply(qs[2], quat_multiply(qs[1], qs[0]))
            else:
                q = quat_multiply(quat_multiply(qs[0], qs[1]), qs[2])
        elif kind == "axisangle":
            # divided by its largest component first: huge or tiny axes must neither
            # overflow nor underflow in the norm
            big = np.max(np.abs(a[:, :3]), axis=1)
            zero = ~(big > 0)
            axis = a[:, :3] / np.where(zero, one, big)[:, None]
            ang = a[:, 3] * dt.type(spec.angle_scale)
            na = np.sqrt(np.sum(axis * axis, axis=1))
            bad |= zero & (ang != 0)
            f = np.where(zero, dt.type(0.0), np.sin(ang * 0.5) / na)
            q = np.concatenate([np.cos(ang * 0.5)[:, None], axis * f[:, None]], axis=1)
        elif kind == "rotvec":
            v = a * dt.type(spec.angle_scale)
            ang = np.linalg.norm(v, axis=1)
            small = ang <= 1e-3
            a2 = ang * ang
            f = np.where(small, 0.5 - a2 / 48 + a2 * a2 / 3840, np.sin(ang * 0.5) / np.where(small, one, ang))
            q = np.concatenate([np.cos(ang * 0.5)[:, None], v * f[:, None].astype(dt)], axis=1)
        elif kind == "mrp":
            s = np.sum(a * a, axis=1)
            d = one / (one + s)
            q = np.concatenate([((one - s) * d)[:, None], 2 * a * d[:, None]], axis=1)
            q = _normalise(q)
        elif kind == "gibbs":
            # (1, g) normalised, divided by max(1, |g_i|) first: the huge vectors of
            # rotations near 180 degrees must not overflow
            iw = one / np.maximum(one, np.max(np.abs(a), axis=1))
            g = a * iw[:, None]
            s = one / np.sqrt(iw * iw + np.sum(g * g, axis=1))
            q = np.concatenate([(iw * s)[:, None], g * s[:, None]], axis=1)
        else:  # pragma: no cover - specs.py admits no other kind
            raise ValueError(kind)
        q = q.astype(dt, copy=False)
        bad |= ~np.all(np.isfinite(q), axis=1)
    return q, bad


# ------------------------------------------------------------------------- from quat


def quat_to_rotmat(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    r = np.empty((q.shape[0], 3, 3), dtype=q.dtype)
    r[:, 0, 0] = 1 - 2 * (y * y + z * z)
    r[:, 0, 1] = 2 * (x * y - z * w)
    r[:, 0, 2] = 2 * (x * z + y * w)
    r[:, 1, 0] = 2 * (x * y + z * w)
    r[:, 1, 1] = 1 - 2 * (x * x + z * z)
    r[:, 1, 2] = 2 * (y * z - x * w)
    r[:, 2, 0] = 2 * (x * z - y * w)
    r[:, 2, 1] = 2 * (y * z + x * w)
    r[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return r


def quat_to_euler(q: np.ndarray, spec: Spec):
    """Bernardes & Viollet (2022), as scipy; returns (angles in radians, gimbal mask).

    Gimbal lock is a distance to the singularity of at most 10 epsilons, measured
    directly (2*atan2 of the small half over the large), so the angles keep full
    accuracy even 1e-9 rad from the singularity.
    """
    dt = q.dtype
    s0, s1, s2 = spec.euler_axes
    extrinsic = spec.extrinsic
    i, j, k = (s0, s1, s2) if extrinsic else (s2, s1, s0)
    symmetric = i == k
    if symmetric:
        k = 3 - i - j
    sgn = (i - j) * (j - k) * (k - i) // 2
    w = q[:, 0]
    qi, qj, qk = q[:, 1 + i], q[:, 1 + j], q[:, 1 + k] * sgn
    if symmetric:
        a, b, c, d = w, qi, qj, qk
    else:
        a, b, c, d = w - qj, qi + qk, qj + w, qk - qi
    hs = np.arctan2(b, a)
    hd = np.arctan2(d, c)
    hab, hcd = np.hypot(a, b), np.hypot(c, d)
    mid = 2 * np.arctan2(hcd, hab)
    tol = 10 * _eps(dt)
    case1 = mid <= tol
    # pi - mid = 2 atan2(hab, hcd) <= tol, tested without cancellation (as the kernel does)
    case2 = (2 * hab <= tol * hcd) & ~case1
    case0 = ~(case1 | case2)
    e = np.zeros((q.shape[0], 3), dtype=dt)
    e[:, 1] = mid
    e[:, 0] = np.where(case1, 2 * hs, 2 * hd * (-1 if extrinsic else 1))
    first, third = (0, 2) if extrinsic else (2, 0)
    e[:, first] = np.where(case0, hs - hd, e[:, first])
    a3 = np.where(case0, hs + hd, e[:, third])
    if not symmetric:
        a3 = a3 * sgn
        e[:, 1] -= dt.type(np.pi / 2)
    e[:, third] = a3
    # wrap to [-pi, pi] as scipy does: one turn added or taken where outside (the raw
    # angles lie in [-2 pi, 2 pi]); a floor-based wrap would turn a middle angle of pi
    # (proper Euler sequences, range [0, pi]) into -pi
    pi = dt.type(np.pi)
    e = np.where(e < -pi, e + 2 * pi, np.where(e > pi, e - 2 * pi, e))
    return e, ~case0


def from_quat(q: np.ndarray, spec: Spec, positive: bool = False):
    """(n, 4) unit quaternions -> ((n, k) values in ``spec``, gimbal mask)."""
    dt = q.dtype
    n = q.shape[0]
    gimbal = np.zeros(n, dtype=bool)
    kind = spec.kind
    with np.errstate(all="ignore"):
        if kind == "quat":
            if positive:
                q = quat_canonical(q)
            out = q if spec.layout == "wxyz" else q[:, [1, 2, 3, 0]]
        elif kind == "matrix":
            r = quat_to_rotmat(q)
            if spec.layout == "col":
                r = r.transpose(0, 2, 1)
            out = r.reshape(n, 9)
        elif kind == "6d":
            r = quat_to_rotmat(q)
            out = np.concatenate([r[:, :, 0], r[:, :, 1]], axis=1)
        elif kind == "euler":
            e, gimbal = quat_to_euler(q, spec)
            out = e / dt.type(spec.angle_scale) if spec.degrees else e
        else:
            q = quat_canonical(q)
            v = q[:, 1:]
            s = np.linalg.norm(v, axis=1)
            if kind == "axisangle":
                zero = ~(s > 0)
                axis = np.where(zero[:, None], np.array([1, 0, 0], dtype=dt), v / np.where(zero, 1, s)[:, None])
                ang = 2 * np.arctan2(s, q[:, 0]) / dt.type(spec.angle_scale)
                out = np.concatenate([axis, ang[:, None]], axis=1)
            elif kind == "rotvec":
                ang = 2 * np.arctan2(s, q[:, 0])
                small = ang <= 1e-3
                a2 = ang * ang
                f = np.where(
                    small, 2 + a2 / 12 + 7 * a2 * a2 / 2880, ang / np.sin(np.where(small, 1, ang) * 0.5)
                )
                out = v * (f / dt.type(spec.angle_scale))[:, None]
            elif kind == "mrp":
                out = v / (1 + q[:, :1])
            else:  # gibbs
                out = np.where(v == 0, dt.type(0.0), v / q[:, :1])
    return np.ascontiguousarray(out, dtype=dt), gimbal


def convert(a: np.ndarray, src: Spec, dst: Spec, positive: bool = False, frame=None, ref=None):
    """(n, src.ncols) -> ((n, dst.ncols) values, uint8 status per row).

    status bit 0: the row is not a rotation (its output is NaN); bit 1: gimbal lock.
    ``frame``: a :class:`rotcli.frames.Frame` applied to the unit quaternions between
    the input and output stages (as the kernel does).
    ``ref``: (n, 4) unit quaternions (wxyz) of a --relative-to reference: each row
    becomes ref^-1 q before the frame (``src`` then is quat:wxyz).
    """
    a = np.ascontiguousarray(a)
    q, bad = to_quat(a, src)
    if ref is not None:  # --relative-to: ref^-1 q, row by row
        r, bad_r = to_quat(np.ascontiguousarray(ref, dtype=a.dtype), parse_quat_spec())
        q = conj_times(r, q, inplace=True)
        bad = bad | bad_r
    if frame is not None:
        q = frame.apply(q)
    out, gimbal = from_quat(q, dst, positive=positive)
    out[bad] = np.nan
    status = (bad.astype(np.uint8) * STATUS_INVALID) | ((gimbal & ~bad).astype(np.uint8) * STATUS_GIMBAL)
    return out, status
