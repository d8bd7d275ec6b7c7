"""squad on uneven steps against an independent high-precision oracle (issue 20).

Away from the keys nothing else pins squad's values on uneven steps: scipy has no squad,
and numpy-quaternion's non-uniform squad is a different curve (it wraps).  Here the
control-point formula documented in :mod:`rotcli.reference.resample` is evaluated on its
own, in mpmath at 40 significant digits, from the equations alone (no rotcli code):

    L_k = log(q_k^-1 q_k+1),   T_i = (L_i-1 + L_i) / (dt_i-1 + dt_i)   (T_0 = L_0 / dt_0,
    T_n-1 = L_n-2 / dt_n-2),   a_i = q_i exp((T_i dt_i - L_i) / 2),
    b_i+1 = q_i+1 exp((L_i - T_i+1 dt_i) / 2),
    S(t) = slerp(slerp(q_i, q_i+1, t), slerp(a_i, b_i+1, t), 2t(1-t)),

keys first brought into one hemisphere (each dot product with the previous key >= 0).
Both engines must agree with it to 1e-12 rad at times between the keys.  The oracle is
itself checked against numpy-quaternion's classic squad on uniform steps, where the two
curves are the same.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import get_converter
from scipy.spatial.transform import Rotation

import oracle
from rotcli import resample

import mpmath  # noqa: E402  (the test extra: a missing one is an error, not a skip)

mp = mpmath.mp.clone()
mp.dps = 40


# ------------------------------------------------------------- quaternions in mpmath (w, x, y, z)

def _q(v):
    return [mp.mpf(float(c)) for c in v]


def _mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return [aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw]


def _conj(a):
    return [a[0], -a[1], -a[2], -a[3]]


def _norm(v):
    return mp.sqrt(mp.fsum(c * c for c in v))


def _log(a):
    """The half-angle vector u of a unit quaternion a = exp(u)."""
    s = _norm(a[1:])
    if s == 0:
        return [mp.mpf(0)] * 3
    f = mp.atan2(s, a[0]) / s
    return [c * f for c in a[1:]]


def _exp(u):
    n = _norm(u)
    if n == 0:
        return [mp.mpf(1), mp.mpf(0), mp.mpf(0), mp.mpf(0)]
    f = mp.sin(n) / n
    return [mp.cos(n)] + [c * f for c in u]


def _slerp(p, r, h):
    """From p (h = 0) to r (h = 1) on the great circle through them, no sign flip."""
    w = 2 * mp.atan2(_norm([x - y for x, y in zip(p, r)]), _norm([x + y for x, y in zip(p, r)]))
    if w == 0:
        return list(p)
    s = mp.sin(w)
    wa, wb = mp.sin((1 - h) * w) / s, mp.sin(h * w) / s
    return [wa * x + wb * y for x, y in zip(p, r)]


def squad_oracle(times, quats, new_times) -> np.ndarray:
    """The documented squad at ``new_times`` (inside [times[0], times[-1]]), float64 (m, 4)."""
    t = [mp.mpf(float(x)) for x in times]
    q = []
    for row in quats:
        v = _q(row)
        n = _norm(v)
        v = [c / n for c in v]
        if q and mp.fsum(x * y for x, y in zip(v, q[-1])) < 0:
            v = [-c for c in v]
        q.append(v)
    n = len(q)
    dt = [t[k + 1] - t[k] for k in range(n - 1)]
    L = [_log(_mul(_conj(q[k]), q[k + 1])) for k in range(n - 1)]
    T = [None] * n
    T[0] = [c / dt[0] for c in L[0]]
    T[-1] = [c / dt[-1] for c in L[-1]]
    for i in range(1, n - 1):
        T[i] = [(x + y) / (dt[i - 1] + dt[i]) for x, y in zip(L[i - 1], L[i])]
    a = [_mul(q[i], _exp([(T[i][c] * dt[i] - L[i][c]) / 2 for c in range(3)])) for i in range(n - 1)]
    b = [_mul(q[i + 1], _exp([(L[i][c] - T[i + 1][c] * dt[i]) / 2 for c in range(3)])) for i in range(n - 1)]
    out = []
    for tau in new_times:
        tau = mp.mpf(float(tau))
        i = max(k for k in range(n - 1) if t[k] <= tau) if tau < t[-1] else n - 2
        h = (tau - t[i]) / dt[i]
        s = _slerp(_slerp(q[i], q[i + 1], h), _slerp(a[i], b[i], h), 2 * h * (1 - h))
        out.append([float(c) for c in s])
    return np.array(out)


# ------------------------------------------------------------------------------- the tracks

def _walk(rng, n, sigma):
    return Rotation.from_rotvec(np.cumsum(rng.normal(size=(n, 3)) * sigma, axis=0))


def _tracks():
    rng = np.random.default_rng(20)
    out = {}
    # jitter and dropped frames on a 100 Hz track, exporter signs (w >= 0, so flips)
    t = np.cumsum(np.r_[0.0, rng.uniform(0.008, 0.012, 9)])
    t[5:] += 0.03
    q = _walk(rng, 10, 0.3).as_quat(scalar_first=True)
    q[q[:, 0] < 0] *= -1
    out["jitter-dropped"] = (3.7 + t, q)
    # step ratios up to 250: 4 ms next to 1 s, large turns (up to ~150 degrees a step)
    dt = np.array([0.004, 1.0, 0.01, 0.004, 1.0, 1.0, 0.004, 0.05])
    rv = np.array([[0.02, 0, 0], [1.5, 1.0, -1.2], [0.1, -0.05, 0.02], [0.01, 0.01, 0],
                   [-2.0, 0.6, 0.9], [0.3, -1.1, 0.2], [0.005, 0.0, -0.01], [0.2, 0.3, -0.1]])
    q = Rotation.from_rotvec(np.cumsum(np.r_[[[0.2, -0.1, 0.4]], rv], axis=0)).as_quat(scalar_first=True)
    q[1::3] *= -1  # random signs: the hemisphere alignment is part of the formula
    out["ratios-250"] = (np.r_[0.0, np.cumsum(dt)], q)
    # tiny turns (1e-7 rad a step) with uneven steps, and one standstill
    t = np.r_[0.0, np.cumsum(rng.choice([0.001, 0.013, 0.2], size=7))]
    rv = np.cumsum(rng.normal(size=(8, 3)) * 1e-7, axis=0) + [0.4, 0.1, -0.3]
    rv[4] = rv[3]
    out["tiny-turns"] = (t, Rotation.from_rotvec(rv).as_quat(scalar_first=True))
    # three keys only: one interior key between a short and a long step
    out["three-keys"] = (np.array([0.0, 0.01, 0.51]), _walk(rng, 3, 0.8).as_quat(scalar_first=True))
    return out


TRACKS = _tracks()
FRACTIONS = np.array([1e-6, 0.1, 0.37, 0.5, 0.83, 1 - 1e-6])


def _sample_times(t):
    """Fractions of every segment, from its start (the output times lie between keys)."""
    return (t[:-1, None] + FRACTIONS[None, :] * np.diff(t)[:, None]).ravel()


@pytest.fixture(scope="module")
def expected():
    return {name: squad_oracle(t, q, _sample_times(t)) for name, (t, q) in TRACKS.items()}


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
@pytest.mark.parametrize("name", list(TRACKS))
def test_squad_between_uneven_keys_matches_the_high_precision_formula(backend, name, expected):
    conv = get_converter(backend, "double")
    t, q = TRACKS[name]
    tn = _sample_times(t)
    got = resample(t, q, tn, method="squad", converter=conv)
    err = oracle.quat_angle(got, expected[name])
    assert err.max() <= 1e-12, (name, float(err.max()), tn[err.argmax()])


def test_the_oracle_is_shoemakes_squad_on_uniform_steps():
    """The oracle checked against an independent implementation where the curves coincide
    (interior segments of uniform steps, numpy-quaternion)."""
    import quaternion

    rng = np.random.default_rng(7)
    t = 0.5 + 0.01 * np.arange(8)
    q = _walk(rng, 8, 0.4).as_quat(scalar_first=True)
    tn = np.sort(rng.uniform(t[1], t[-2], 12))
    nq = quaternion.as_float_array(quaternion.squad(quaternion.as_quat_array(q), t, tn))
    assert oracle.quat_angle(squad_oracle(t, q, tn), nq).max() <= 1e-10
