"""NumPy reference for angular rates of sampled rotations, and for integrating them back.

The oracle for ``kernels/rates.cl`` and the ``numpy`` device (docs/rates.md has the
formulas and the measured orders).  Quaternions are (n, 4), (w, x, y, z), Hamilton, unit.

Frames
    body:  q' = 1/2 q (x) (0, w_b)        (what a gyro strapped to the body measures)
    world: q' = 1/2 (0, w_w) (x) q,  w_w = R(q) w_b

Differentiation on the group
    For row i, f_i(s) = 2 log(q_i^-1 q(t_i + s)) is the rotation vector of the rotation
    from row i to the track at t_i + s, seen in the body frame of row i.  It is smooth,
    f_i(0) = 0, f_i'(0) = w_b(t_i) and f_i''(0) = a_b(t_i) (the body frame's angular
    acceleration; a_w = R a_b, because d/dt (R w_b) = R (w_b x w_b) + R a_b).  rotcli
    samples f_i at the neighbours in a window [lo, hi] of row offsets around i (the
    relative rotation is taken the short way, so q and -q are the same row) and
    differentiates the Lagrange polynomial through those nodes at s = 0:

        w_b,i = sum_j c1_j f_i(s_j)         a_b,i = sum_j c2_j f_i(s_j)

    with s_j = t_i+j - t_i.  The weights reproduce polynomials up to the window's degree
    exactly, so a track at constant angular velocity (f_i(s) = w s) gives w to rounding,
    whatever the steps; on a smooth track the velocity (3 nodes) and the acceleration (4
    or 5 nodes) are second order in the step, uneven steps included.

Windows (:func:`windows`)
    A row's usable neighbours are the rows joined to it by steps that are finite,
    positive, no longer than ``max_gap``, between valid rows ("connected").  velocity:
    [-1, 1]; at the end of a connected run the one-sided [0, 2] or [-2, 0]; a run of two
    rows: [0, 1] / [-1, 0]; a lone row: NaN.  acceleration: [-2, 2]; near an end [-1, 2],
    [0, 3], ...; a run of three rows: [-1, 1] (first order); shorter: NaN.  Offsets of a
    row's window never pass 3, which is the overlap a stream needs (:data:`REACH`).
    Each offset s_j is a sum of the row steps dt_k = t_k+1 - t_k in a fixed order, so a
    row's result depends only on its own neighbours: byte-identical for any chunking.

Integration
    Each step k (row k -> k+1, duration h_k) gets a rotation vector theta_k and the exact
    exponential of it: q_k+1 = q_k (x) exp(theta_k / 2) (body) or exp(theta_k / 2) (x) q_k
    (world), renormalised.  zoh: theta = h w_k (first order).  midpoint: theta =
    h (w_k + w_k+1) / 2 (second order).  magnus4: the fourth-order Magnus expansion with
    the two Gauss-Legendre points of the cubic through the samples k-1 .. k+2 (one-sided
    at run ends): theta = h (w1 + w2) / 2 +- sqrt(3)/12 h^2 (w1 x w2) (+ body, - world).
    A step that is not connected (NaN sample, gap) is held: no rotation, counted; rows
    whose own sample is NaN are NaN in the output.
"""

from __future__ import annotations

import numpy as np

from .convert import quat_multiply
from .resample import quat_conj, quat_exp, quat_log

FRAMES = ("body", "world")
METHODS = ("zoh", "midpoint", "magnus4")
REACH = 3  # rows a window may reach on either side
OFFSETS = np.arange(-REACH, REACH + 1)  # window columns: offsets -3 .. 3
SQRT3_12 = np.sqrt(3.0) / 12.0


# --------------------------------------------------------------------------- runs and windows


def connected_steps(dt: np.ndarray, valid: np.ndarray, max_gap: float | None = None) -> np.ndarray:
    """(n-1,) bool: step k (row k -> k+1) joins two valid rows by a positive finite step
    no longer than ``max_gap``."""
    ok = valid[:-1] & valid[1:] & np.isfinite(dt) & (dt > 0)
    if max_gap is not None:
        ok &= dt <= max_gap
    return ok


def run_reach(conn: np.ndarray, n: int, cap: int = REACH):
    """(left, right) int8 (n,): connected steps on each side of a row, at most ``cap``."""
    pad = np.zeros(n - 1 + 2 * cap, dtype=bool)
    pad[cap: cap + n - 1] = conn
    left = np.zeros(n, dtype=np.int8)
    right = np.zeros(n, dtype=np.int8)
    go_l = np.ones(n, dtype=bool)
    go_r = np.ones(n, dtype=bool)
    for k in range(1, cap + 1):
        go_l &= pad[cap - k: cap - k + n]  # step i-k (rows i-k -> i-k+1)
        go_r &= pad[cap + k - 1: cap + k - 1 + n]  # step i+k-1
        left += go_l
        right += go_r
    return left, right


def windows(left: np.ndarray, right: np.ndarray, order: int):
    """(lo, hi) int8 offsets of each row's window for derivative ``order`` (1 or 2);
    lo == hi (no window) where the run is too short: those rows get NaN."""
    left = left.astype(np.int8)
    right = right.astype(np.int8)
    half = 1 if order == 1 else 2
    size = 3 if order == 1 else 4  # the smallest window of the full order
    lo = -np.minimum(left, half)
    hi = np.minimum(right, half).astype(np.int8)
    short = (hi - lo + 1) < size
    ext_r = short & (lo == 0) & (right >= size - 1)
    hi = np.where(ext_r, size - 1, hi).astype(np.int8)
    ext_l = short & (hi == 0) & (left >= size - 1)
    lo = np.where(ext_l, -(size - 1), lo).astype(np.int8)
    too_short = (hi - lo + 1) < order + 1
    lo = np.where(too_short, 0, lo).astype(np.int8)
    hi = np.where(too_short, 0, hi).astype(np.int8)
    return lo, hi


def offsets(dt: np.ndarray) -> np.ndarray:
    """(n, 7) time offsets s_j = t_i+j - t_i for j = -3 .. 3, as sums of row steps in a
    fixed order (outward from i); entries past the ends are 0 (never inside a window).

    ``dt``: (n,) steps, dt[i] = t_i+1 - t_i (the last is unused)."""
    n = dt.shape[0]
    s = np.zeros((n, OFFSETS.size), dtype=dt.dtype)
    acc_r = np.zeros(n, dtype=dt.dtype)
    acc_l = np.zeros(n, dtype=dt.dtype)
    for k in range(1, REACH + 1):
        fwd = np.zeros(n, dtype=dt.dtype)
        fwd[: n - k] = dt[k - 1: n - 1] if n - k > 0 else fwd[: n - k]
        acc_r = acc_r + fwd
        s[:, REACH + k] = acc_r
        back = np.zeros(n, dtype=dt.dtype)
        back[k:] = dt[: n - k] if n - k > 0 else back[k:]
        acc_l = acc_l + back
        s[:, REACH - k] = -acc_l
    return s


def lagrange_weights(s: np.ndarray, inc: np.ndarray, order: int) -> np.ndarray:
    """(n, 7) weights of the derivative of ``order`` at s = 0 of the polynomial through
    the included nodes (the node s = 0, column 3, is always one; its weight is not
    needed since f(0) = 0 and is left 0).

    For node k: L_k(x) = x P_k(x) / (s_k P_k(s_k)), P_k = prod over the other nonzero
    included nodes of (x - s_j); L_k'(0) = P_k(0) / den, L_k''(0) = 2 P_k'(0) / den."""
    n, m = s.shape
    w = np.zeros_like(s)
    for k in range(m):
        if k == REACH:
            continue
        c0 = np.ones(n, dtype=s.dtype)
        c1 = np.zeros(n, dtype=s.dtype)
        den = s[:, k].copy()
        for j in range(m):
            if j == k or j == REACH:
                continue
            use = inc[:, j]
            n0, n1 = -s[:, j] * c0, c0 - s[:, j] * c1
            c0 = np.where(use, n0, c0)
            c1 = np.where(use, n1, c1)
            den = np.where(use, den * (s[:, k] - s[:, j]), den)
        num = c0 if order == 1 else 2.0 * c1
        ok = inc[:, k]
        w[:, k] = np.where(ok, num / np.where(ok, den, 1.0), 0.0)
    return w


# --------------------------------------------------------------------------- differentiation


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R(q) v for unit quaternions (n, 4) and vectors (n, 3)."""
    u = q[:, 1:]
    t = 2.0 * np.cross(u, v)
    return v + q[:, :1] * t + np.cross(u, t)


def relative_rotvec(qi: np.ndarray, qj: np.ndarray) -> np.ndarray:
    """2 log(qi^-1 qj), the short way (the sign of qi^-1 qj chosen with w >= 0)."""
    r = quat_multiply(quat_conj(qi), qj)
    r = np.where(r[:, :1] < 0, -r, r)
    return 2.0 * quat_log(r)


def differentiate(q: np.ndarray, dt: np.ndarray, lo: np.ndarray, hi: np.ndarray, order: int,
                  frame: str = "body") -> np.ndarray:
    """(n, 3) angular velocity (order 1) or acceleration (order 2) of the rows of ``q``
    with windows (lo, hi) (:func:`windows`); rows without a window are NaN."""
    q = np.asarray(q)
    n = q.shape[0]
    s = offsets(np.asarray(dt, dtype=q.dtype))
    inc = (OFFSETS[None, :] >= lo[:, None]) & (OFFSETS[None, :] <= hi[:, None])
    w = lagrange_weights(s, inc, order)
    out = np.zeros((n, 3), dtype=q.dtype)
    rows = np.arange(n)
    for col, j in enumerate(OFFSETS):
        if j == 0:
            continue
        use = np.flatnonzero(inc[:, col])
        if use.size == 0:
            continue
        r = relative_rotvec(q[use], q[rows[use] + j])
        out[use] += w[use, col, None] * r
    if frame == "world":
        with np.errstate(invalid="ignore"):
            out = rotate(q, out)
    out[lo == hi] = np.nan
    return out


# --------------------------------------------------------------------------- integration


def cubic_at(u: np.ndarray, inc: np.ndarray, x: np.ndarray) -> np.ndarray:
    """(n, m) Lagrange basis values at x (n,) of the included nodes u (n, m)."""
    n, m = u.shape
    out = np.zeros_like(u)
    for k in range(m):
        val = np.ones(n, dtype=u.dtype)
        for j in range(m):
            if j == k:
                continue
            use = inc[:, j] & inc[:, k]
            f = (x - u[:, j]) / np.where(use, u[:, k] - u[:, j], 1.0)
            val = np.where(use, val * f, val)
        out[:, k] = np.where(inc[:, k], val, 0.0)
    return out


STEP_OFFSETS = np.arange(-2, 4)  # samples a magnus4 step may use, relative to its first row


def step_windows(left: np.ndarray, right: np.ndarray):
    """(lo, hi) sample offsets (relative to row k) used by step k -> k+1 in magnus4:
    [-1, 2], one-sided [0, 3] / [-2, 1] at run ends, fewer nodes in runs under 4 rows."""
    lk = left[:-1].astype(np.int8)
    rk = right[1:].astype(np.int8)
    lo = -np.minimum(lk, 1)
    hi = (1 + np.minimum(rk, 1)).astype(np.int8)
    short = (hi - lo + 1) < 4
    hi = np.where(short & (lo == 0) & (rk >= 2), 3, hi).astype(np.int8)
    lo = np.where(short & (hi == 1) & (lk >= 2), -2, lo).astype(np.int8)
    return lo, hi


def step_vectors(omega: np.ndarray, dt: np.ndarray, conn: np.ndarray, method: str, frame: str,
                 left=None, right=None) -> np.ndarray:
    """(n-1, 3) rotation vectors theta_k of the steps (0 where a step is held)."""
    n = omega.shape[0]
    h = dt[: n - 1]
    with np.errstate(invalid="ignore", over="ignore"):
        if method == "zoh":
            th = omega[:-1] * h[:, None]
        elif method == "midpoint":
            th = 0.5 * (omega[:-1] + omega[1:]) * h[:, None]
        else:
            th = _magnus4(omega, dt, frame, left, right)
    th = np.where(conn[:, None], th, 0.0)
    return th


def _magnus4(omega, dt, frame, left, right):
    n = omega.shape[0]
    lo, hi = step_windows(left, right)
    rows = np.arange(n - 1)
    inc = (STEP_OFFSETS[None, :] >= lo[:, None]) & (STEP_OFFSETS[None, :] <= hi[:, None])
    idx = np.clip(rows[:, None] + STEP_OFFSETS[None, :], 0, n - 1)
    u = _node_times(dt, n, rows, inc)
    h = dt[: n - 1]
    g1 = (0.5 - np.sqrt(3.0) / 6.0) * h
    g2 = (0.5 + np.sqrt(3.0) / 6.0) * h
    b1 = cubic_at(u, inc, g1)
    b2 = cubic_at(u, inc, g2)
    w_nodes = omega[idx]  # (n-1, m, 3)
    w_nodes = np.where(inc[:, :, None], w_nodes, 0.0)
    w1 = np.einsum("km,kmc->kc", b1, w_nodes)
    w2 = np.einsum("km,kmc->kc", b2, w_nodes)
    sign = 1.0 if frame == "body" else -1.0
    return 0.5 * h[:, None] * (w1 + w2) + sign * SQRT3_12 * (h * h)[:, None] * np.cross(w1, w2)


def _node_times(dt, n, rows, inc):
    """(n-1, 6) times of samples k-2 .. k+3 relative to t_k, as sums of steps outward."""
    m = STEP_OFFSETS.size
    u = np.zeros((n - 1, m), dtype=dt.dtype)
    d = np.where(np.isfinite(dt), dt, 0.0)

    def step(i):
        return d[np.clip(i, 0, n - 1)]

    acc = np.zeros(n - 1, dtype=dt.dtype)
    for j in range(1, 4):  # offsets 1, 2, 3
        acc = acc + step(rows + j - 1)
        u[:, 2 + j] = acc
    acc = np.zeros(n - 1, dtype=dt.dtype)
    for j in range(1, 3):  # offsets -1, -2
        acc = acc + step(rows - j)
        u[:, 2 - j] = -acc
    return np.where(inc, u, 0.0)


def increments(theta: np.ndarray) -> np.ndarray:
    """exp(theta / 2): (n-1, 4) unit quaternions of the steps' rotation vectors."""
    return quat_exp(0.5 * theta)


def integrate_sequential(q0: np.ndarray, inc: np.ndarray, frame: str = "body") -> np.ndarray:
    """(n, 4): q0, then each step's product, renormalised, one after another (the
    definition the scans are checked against)."""
    n = inc.shape[0] + 1
    out = np.empty((n, 4), dtype=np.float64)
    q = np.asarray(q0, dtype=np.float64)
    out[0] = q
    body = frame == "body"
    for k in range(n - 1):
        d = inc[k]
        a, b = (q, d) if body else (d, q)
        q = np.array([
            a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
            a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
            a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
            a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
        ])
        q /= np.sqrt(q @ q)
        out[k + 1] = q
    return out


def prefix_products(inc: np.ndarray, frame: str = "body") -> np.ndarray:
    """Inclusive running products of (m, 4) quaternions, in blocks (vectorised over
    blocks, then over the block prefixes): P_k = inc_0 ... inc_k (body) or
    inc_k ... inc_0 (world)."""
    m = inc.shape[0]
    if m == 0:
        return inc.copy()
    b = max(1, int(np.ceil(np.sqrt(m))))
    nb = -(-m // b)
    x = np.zeros((nb * b, 4), dtype=inc.dtype)
    x[:, 0] = 1.0
    x[:m] = inc
    x = x.reshape(nb, b, 4)

    def mul(a, c):  # a first in time, then c
        return quat_multiply(a, c) if frame == "body" else quat_multiply(c, a)

    for j in range(1, b):
        x[:, j] = mul(x[:, j - 1], x[:, j])
    tot = x[:, -1].copy()
    for j in range(1, nb):
        tot[j] = mul(tot[j - 1][None], tot[j][None])[0]
    if nb > 1:
        x[1:] = mul(np.broadcast_to(tot[:-1, None, :], x[1:].shape), x[1:])
    return x.reshape(nb * b, 4)[:m]


def apply_initial(q0: np.ndarray, prod: np.ndarray, frame: str = "body") -> np.ndarray:
    """(m + 1, 4): q0 then q0 P_k (body) or P_k q0 (world), renormalised."""
    q0 = np.asarray(q0, dtype=prod.dtype)
    b = np.broadcast_to(q0, prod.shape)
    out = quat_multiply(b, prod) if frame == "body" else quat_multiply(prod, b)
    out /= np.sqrt(np.einsum("ij,ij->i", out, out))[:, None]
    return np.concatenate([q0[None, :], out], axis=0)
