"""Analytic angular velocity and acceleration of rotcli's own slerp and squad curves.

The curves are exactly those of :mod:`rotcli.reference.resample` (same aligned keys, the
same control points from ``squad_controls``, the same segment search).  On segment k
(keys k -> k+1, duration D, local time t = (tau - t_k) / D):

slerp
    q(t) = q_k exp(t L_k), L_k = log(q_k^-1 q_k+1): the body rate is w_b = 2 L_k / D,
    constant on the segment, and so is w_w = R(q_k) w_b (w_b is along L_k, which
    exp(t L_k) leaves fixed); the acceleration is 0 inside segments.  At a key the rate
    jumps; the value given there is the next segment's (the segment resample evaluates
    there), and at the last key the last segment's.

squad
    S(t) = slerp(p, r, g) = p exp(g log(p^-1 r)), p = q_k exp(t L_k), r = a_k exp(t M_k)
    (M_k = log(a_k^-1 b_k)), g = 2 t (1 - t): the same curve as rotcli's sin-weight form,
    which takes no shortest-path flip either.  S is evaluated on second-order Taylor
    jets (value, first and second Taylor coefficient in t), so w_b = 2 Im(S^-1 S_1) / D
    and a_b = 4 Im(S^-1 S_2) / D^2 are exact derivatives (to rounding), not finite
    differences.  The jets of exp and log use functions that are analytic at the
    identity (cos sqrt(y), sin sqrt(y) / sqrt(y), acos(w) / sqrt(1 - w^2)), with series
    near it, so a constant-rate track (where p = r and the outer slerp has angle 0)
    works too.

Outside the keys, ``clamp`` holds the end key (rates 0), ``nan`` gives NaN; inside a
gap longer than ``max_gap`` (where resample writes NaN) the rates are NaN, and a key
that starts a gap takes the segment before it.
"""

from __future__ import annotations

import math

import numpy as np

from .convert import quat_multiply
from .rates import rotate
from .resample import find_segments, quat_conj, quat_log, segment_logs, squad_controls


class Jet:
    """a0 + a1 e + a2 e^2 (arrays that broadcast), truncated after e^2."""

    __slots__ = ("a0", "a1", "a2")

    def __init__(self, a0, a1, a2):
        self.a0, self.a1, self.a2 = a0, a1, a2

    def __add__(self, o):
        return Jet(self.a0 + o.a0, self.a1 + o.a1, self.a2 + o.a2)

    def __sub__(self, o):
        return Jet(self.a0 - o.a0, self.a1 - o.a1, self.a2 - o.a2)

    def __mul__(self, o):  # elementwise (scalar jets, or a scalar jet times a vector jet)
        return Jet(self.a0 * o.a0, self.a0 * o.a1 + self.a1 * o.a0,
                   self.a0 * o.a2 + self.a1 * o.a1 + self.a2 * o.a0)

    def col(self, i):
        return Jet(self.a0[..., i], self.a1[..., i], self.a2[..., i])

    def expand(self):
        """A scalar jet as a (..., 1) jet, to scale vector jets."""
        return Jet(self.a0[..., None], self.a1[..., None], self.a2[..., None])


def jdot(a: Jet, b: Jet) -> Jet:
    def d(x, y):
        return np.einsum("...i,...i->...", x, y)

    return Jet(d(a.a0, b.a0), d(a.a0, b.a1) + d(a.a1, b.a0),
               d(a.a0, b.a2) + d(a.a1, b.a1) + d(a.a2, b.a0))


def jqmul(a: Jet, b: Jet) -> Jet:
    m = quat_multiply
    return Jet(m(a.a0, b.a0), m(a.a0, b.a1) + m(a.a1, b.a0),
               m(a.a0, b.a2) + m(a.a1, b.a1) + m(a.a2, b.a0))


def compose(f0, f1, f2, y: Jet) -> Jet:
    """f(y) for a scalar jet y, given f, f', f'' at y.a0."""
    return Jet(f0, f1 * y.a1, f1 * y.a2 + 0.5 * f2 * y.a1 * y.a1)


def _series(coef, x):
    """sum_k coef[k] x^k and its first two derivatives (Horner)."""
    p = np.zeros_like(x)
    d1 = np.zeros_like(x)
    d2 = np.zeros_like(x)
    for c in coef[::-1]:
        d2 = d2 * x + 2.0 * d1
        d1 = d1 * x + p
        p = p * x + c
    return p, d1, d2


# sin(sqrt y) / sqrt y = sum (-y)^k / (2k+1)!, cos sqrt y = sum (-y)^k / (2k)!
_SN = [(-1.0) ** k / math.factorial(2 * k + 1) for k in range(14)]
_CS = [(-1.0) ** k / math.factorial(2 * k) for k in range(14)]
# acos(w) / sqrt(1 - w^2) = sum b_k x^k, x = 1 - w, b_0 = 1, b_k = k b_k-1 / (2k + 1)
_B = [1.0]
for _k in range(1, 18):
    _B.append(_k * _B[-1] / (2 * _k + 1))


def jexp(v: Jet) -> Jet:
    """exp of a pure-quaternion jet (..., 3) -> unit quaternion jet (..., 4)."""
    y = jdot(v, v)
    small = y.a0 < 1.0
    ys = np.where(small, y.a0, 0.0)
    s0, s1, s2 = _series(_SN, ys)
    c0, c1, c2 = _series(_CS, ys)
    with np.errstate(invalid="ignore", divide="ignore"):
        yl = np.where(small, 1.0, y.a0)
        r = np.sqrt(yl)
        sn, cs = np.sin(r) / r, np.cos(r)
        sn1 = (cs - sn) / (2.0 * yl)
        sn2 = (-0.5 * sn - 3.0 * sn1) / (2.0 * yl)
    s0, s1, s2 = np.where(small, s0, sn), np.where(small, s1, sn1), np.where(small, s2, sn2)
    c0, c1, c2 = np.where(small, c0, cs), np.where(small, c1, -0.5 * sn), np.where(small, c2, -0.5 * sn1)
    cj = compose(c0, c1, c2, y)
    sj = compose(s0, s1, s2, y).expand() * v
    return Jet(np.concatenate([cj.a0[..., None], sj.a0], axis=-1),
               np.concatenate([cj.a1[..., None], sj.a1], axis=-1),
               np.concatenate([cj.a2[..., None], sj.a2], axis=-1))


def jlog(q: Jet) -> Jet:
    """log of a unit quaternion jet (..., 4) -> half-angle vector jet (..., 3)."""
    w = q.col(0)
    x = 1.0 - w.a0
    near = x < 0.1
    b0, b1, b2 = _series(_B, np.where(near, x, 0.0))
    b1 = -b1  # d/dw = -d/dx
    with np.errstate(invalid="ignore", divide="ignore"):
        wf = np.where(near, 0.0, w.a0)
        s2 = (1.0 - wf) * (1.0 + wf)
        bf = np.arccos(wf) / np.sqrt(s2)
        bf1 = (wf * bf - 1.0) / s2
        bf2 = (bf + 3.0 * wf * bf1) / s2
    bj = compose(np.where(near, b0, bf), np.where(near, b1, bf1), np.where(near, b2, bf2), w)
    v = Jet(q.a0[..., 1:], q.a1[..., 1:], q.a2[..., 1:])
    return bj.expand() * v


def _const(a):
    z = np.zeros_like(a)
    return Jet(a, z, z)


ROW_WIDTH = 16  # per segment: q_k (4), a_k (4), L_k (3), M_k (3), 2 unused


def segment_rows(times, q, method: str = "squad", controls=None) -> np.ndarray:
    """(n-1, 16) float64 per-segment data of the curve (the layout of kernels/rates.cl's
    ``curve``): the first key, squad's outgoing control a_k, L_k = log(q_k^-1 q_k+1) and
    M_k = log(a_k^-1 b_k)."""
    n = q.shape[0]
    rows = np.zeros((n - 1, ROW_WIDTH), dtype=np.float64)
    rows[:, 0:4] = q[:-1]
    rows[:, 8:11] = segment_logs(q)
    if method == "squad":
        a, b = controls if controls is not None else squad_controls(times, q)
        rows[:, 4:8] = a
        rows[:, 11:14] = quat_log(quat_multiply(quat_conj(a), b))
    return rows


def squad_jet(rows: np.ndarray, t: np.ndarray) -> Jet:
    """The squad curve of the segments ``rows`` (one per sample) at local times ``t``, as
    a jet in t."""
    tj = Jet(t[:, None], np.ones_like(t)[:, None], np.zeros_like(t)[:, None])
    p = jqmul(_const(rows[:, 0:4]), jexp(tj * _const(rows[:, 8:11])))
    r = jqmul(_const(rows[:, 4:8]), jexp(tj * _const(rows[:, 11:14])))
    g = Jet(2.0 * t * (1.0 - t), 2.0 - 4.0 * t, np.full_like(t, -2.0))
    pc = Jet(quat_conj(p.a0), quat_conj(p.a1), quat_conj(p.a2))
    d = jlog(jqmul(pc, r))
    return jqmul(p, jexp(g.expand() * d))


def locate(times, new_times, extrapolate: str = "clamp", max_gap: float | None = None):
    """(segment, local time in [0, 1], segment duration, rows held at 0, rows NaN) of
    each output time, as resample places them (a key that starts a gap takes the
    segment before it)."""
    idx, t = find_segments(times, new_times)
    dt = np.diff(times)
    gap = np.zeros(dt.shape, dtype=bool) if max_gap is None else dt > max_gap
    back = gap[idx] & (t == 0) & (idx > 0)
    idx = np.where(back, idx - 1, idx)
    t = np.where(back, 1.0, t)
    outside = (t < 0) | (t > 1)
    tc = np.clip(t, 0.0, 1.0)
    zero = outside if extrapolate != "nan" else np.zeros_like(outside)
    bad = gap[idx] & (tc > 0) & (tc < 1)
    if extrapolate == "nan":
        bad |= outside
    return idx, tc, dt[idx], zero, bad


def evaluate(rows: np.ndarray, t: np.ndarray, span: np.ndarray, method: str, frame: str):
    """(velocity, acceleration) of the curve on segments ``rows`` (one per sample) at
    local times ``t``, each segment ``span`` long."""
    if method == "slerp":
        vel = 2.0 * rows[:, 8:11] / span[:, None]
        acc = np.zeros_like(vel)
        if frame == "world":  # the body rate is constant on the segment: rotate with q_k
            vel = rotate(rows[:, 0:4], vel)
        return vel, acc
    jet = squad_jet(rows, t)
    s0 = jet.a0 / np.sqrt(np.einsum("ij,ij->i", jet.a0, jet.a0))[:, None]
    sc = quat_conj(s0)
    vel = 2.0 * quat_multiply(sc, jet.a1)[:, 1:] / span[:, None]
    acc = 4.0 * quat_multiply(sc, jet.a2)[:, 1:] / (span * span)[:, None]
    if frame == "world":
        vel, acc = rotate(s0, vel), rotate(s0, acc)
    return vel, acc


def mask(vel, acc, zero, bad):
    """Rates 0 where the end rotation is held, NaN in gaps and (``nan``) outside."""
    for a in (vel, acc):
        a[zero] = 0.0
        a[bad] = np.nan
    return vel, acc


def interpolant_rates(times, q, new_times, method: str = "squad", extrapolate: str = "clamp",
                      max_gap: float | None = None, frame: str = "body", controls=None):
    """(velocity, acceleration), each (m, 3), of the curve ``resample_quat`` draws through
    aligned keys ``q`` at ``times`` (relative float64), at ``new_times`` (same origin)."""
    times = np.asarray(times, dtype=np.float64)
    new_times = np.asarray(new_times, dtype=np.float64)
    idx, tc, span, zero, bad = locate(times, new_times, extrapolate, max_gap)
    rows = segment_rows(times, q, method, controls)[idx]
    vel, acc = evaluate(rows, tc, span, method, frame)
    return mask(vel, acc, zero, bad)
