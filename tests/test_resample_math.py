"""The interpolation math of rotcli.reference.resample against scipy and numpy-quaternion.

- slerp equals scipy's Slerp (1e-12 rad); keys come back bit for bit.
- squad equals Shoemake's squad (numpy-quaternion) on uniform steps (1e-10 rad).
- On uneven steps (ratios up to 250, dropped frames) squad is C1 at every key, measured
  by one-sided finite differences, where slerp jumps by O(1); and it never wraps: inside
  every segment it stays closer to the slerp path than the largest rotation angle of that
  segment and its neighbours.  numpy-quaternion's non-uniform squad fails that.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from rotcli.reference import resample as R

import quaternion  # noqa: E402  (the test extra: a missing one is an error, not a skip)


def random_track(rng, n, step_sigma=0.3, flip=True):
    """Keys of a random walk in rotation space, with random quaternion signs."""
    rv = np.cumsum(rng.normal(size=(n, 3)) * step_sigma, axis=0)
    q = Rotation.from_rotvec(rv).as_quat(scalar_first=True)
    if flip:
        q[rng.random(n) < 0.4] *= -1
    return q


def uneven_times(rng, n):
    """Steps of 4 ms, 10 ms and 1 s mixed (ratios up to 250), plus dropped frames."""
    dt = rng.choice([0.004, 0.01, 1.0], size=n - 1)
    dt[3], dt[4] = 0.004, 1.0  # fast short next to slow long
    dt[8], dt[9] = 1.0, 0.004
    dt[12] = 0.05  # dropped frames in a 10 ms run
    dt[11] = dt[13] = 0.01
    return np.concatenate([[0.0], np.cumsum(dt)])


def nq_squad(t, q, tn):
    return quaternion.as_float_array(quaternion.squad(quaternion.as_quat_array(q), t, tn))


def angular_velocity_jumps(f, t, q):
    """|omega(t_i+) - omega(t_i-)| / (faster adjacent segment's mean angular speed), per key.

    omega by second-order one-sided differences of 2 log(q(t_i)^-1 q(t)), step 1e-4 of
    the shorter adjacent segment.
    """
    dt = np.diff(t)
    speed = 2 * np.linalg.norm(R.segment_logs(q), axis=1) / dt
    out = []
    for i in range(1, len(t) - 1):
        h = 1e-4 * min(dt[i - 1], dt[i])
        Q = f(t[i] + np.array([-2 * h, -h, 0.0, h, 2 * h]))
        x = 2 * R.quat_log(R.quat_multiply(R.quat_conj(np.broadcast_to(Q[2], Q.shape)), Q))
        w_plus = (4 * x[3] - x[4]) / (2 * h)
        w_minus = (-4 * x[1] + x[0]) / (2 * h)
        out.append(np.linalg.norm(w_plus - w_minus) / max(speed[i - 1], speed[i]))
    return np.array(out)


# --------------------------------------------------------------------------- helpers


def test_log_exp_roundtrip_and_tiny_angles():
    rng = np.random.default_rng(3)
    u = rng.normal(size=(500, 3))
    u *= (rng.uniform(0, np.pi / 2, 500) / np.linalg.norm(u, axis=1))[:, None]
    u[:5] *= 1e-12
    u[5] = 0
    np.testing.assert_allclose(R.quat_log(R.quat_exp(u)), u, rtol=1e-12, atol=1e-15)
    # rotation angle is exact for tiny angles where acos(dot) returns 0
    p = np.array([[1.0, 0, 0, 0]])
    r = R.quat_exp(np.array([[1e-10, 0, 0]]))
    assert R.rotation_angle(p, r)[0] == pytest.approx(2e-10, rel=1e-12)


# --------------------------------------------------------------------------- slerp


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_slerp_equals_scipy_on_random_tracks(seed):
    rng = np.random.default_rng(seed)
    n = 300
    t = np.cumsum(rng.uniform(0.001, 0.2, n))
    q = random_track(rng, n, step_sigma=0.5)
    tn = rng.uniform(t[0], t[-1], 5000)
    out = R.resample_quat(t, R.align_keys(q), tn, "slerp")
    ref = Slerp(t, Rotation.from_quat(q, scalar_first=True))(tn).as_quat(scalar_first=True)
    assert R.rotation_angle(out, ref).max() <= 1e-12


def test_slerp_tiny_steps_equal_scipy():
    rng = np.random.default_rng(5)
    n = 50
    t = np.arange(n, dtype=float)
    rv = np.cumsum(rng.normal(size=(n, 3)) * 1e-9, axis=0)  # nanoradian steps
    q = Rotation.from_rotvec(rv).as_quat(scalar_first=True)
    tn = rng.uniform(0, n - 1, 2000)
    out = R.resample_quat(t, R.align_keys(q), tn, "slerp")
    ref = Slerp(t, Rotation.from_rotvec(rv))(tn).as_quat(scalar_first=True)
    assert R.rotation_angle(out, ref).max() <= 1e-15


@pytest.mark.parametrize("method", ["slerp", "squad"])
def test_keys_reproduced_exactly(method):
    rng = np.random.default_rng(7)
    n = 60
    t = uneven_times(rng, n)
    q = R.align_keys(random_track(rng, n))
    out = R.resample_quat(t, q, t, method)
    assert np.array_equal(out, q)


def test_hemisphere_alignment():
    rng = np.random.default_rng(11)
    q = random_track(rng, 200)
    a = R.align_keys(q)
    assert np.all(np.einsum("ij,ij->i", a[1:], a[:-1]) >= 0)
    assert np.all((a == q).all(axis=1) | (a == -q).all(axis=1))  # each key kept or negated, exactly
    assert np.array_equal(a[0], q[0])


# --------------------------------------------------------------------------- squad


@pytest.mark.parametrize("seed", [0, 1])
def test_squad_equals_shoemake_on_uniform_steps(seed):
    rng = np.random.default_rng(seed)
    n = 80
    t = 2.0 + 0.01 * np.arange(n)
    # steps under 90 degrees
    q = R.align_keys(random_track(rng, n, step_sigma=0.45))
    assert (2 * np.linalg.norm(R.segment_logs(q), axis=1)).max() < np.pi / 2
    tn = np.sort(rng.uniform(t[1], t[-2], 4000))  # interior segments
    out = R.resample_quat(t, q, tn, "squad")
    ref = nq_squad(t, q, tn)
    assert R.rotation_angle(out, ref).max() <= 1e-10
    # and Shoemake's control point formula itself, key by key
    a, b = R.squad_controls(t, q)
    for i in range(1, n - 1):
        qi = q[i]
        ci = R.quat_log(R.quat_multiply(R.quat_conj(qi), q[i + 1])) + R.quat_log(R.quat_multiply(R.quat_conj(qi), q[i - 1]))
        s = R.quat_multiply(qi, R.quat_exp(-ci / 4))
        assert R.rotation_angle(a[i], s) <= 1e-12
        assert R.rotation_angle(b[i - 1], s) <= 1e-12


def test_squad_c1_on_uneven_steps_where_slerp_jumps():
    rng = np.random.default_rng(1)
    n = 40
    t = uneven_times(rng, n)
    q = R.align_keys(random_track(rng, n, step_sigma=0.4))
    dt = np.diff(t)
    assert (np.maximum(dt[1:] / dt[:-1], dt[:-1] / dt[1:])).max() == pytest.approx(250)
    squad = angular_velocity_jumps(lambda x: R.resample_quat(t, q, x, "squad"), t, q)
    slerp = angular_velocity_jumps(lambda x: R.resample_quat(t, q, x, "slerp"), t, q)
    assert squad.max() <= 1e-3
    assert np.median(slerp) > 0.3  # slerp's jump at a key is of order 1
    assert slerp.max() > 1.0


def test_squad_tangent_is_the_common_one_on_both_sides():
    rng = np.random.default_rng(4)
    n = 30
    t = uneven_times(rng, n)
    q = R.align_keys(random_track(rng, n))
    logs = R.segment_logs(q)
    a, b = R.squad_controls(t, q)
    tan = R.squad_tangents(t, logs)
    dt = np.diff(t)
    # body-frame derivative of squad (per unit time) at both ends of each segment
    out_v = (logs + 2 * R.quat_log(R.quat_multiply(R.quat_conj(q[:-1]), a))) / dt[:, None]
    in_v = (logs - 2 * R.quat_log(R.quat_multiply(R.quat_conj(q[1:]), b))) / dt[:, None]
    np.testing.assert_allclose(out_v, tan[:-1], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(in_v, tan[1:], rtol=1e-9, atol=1e-9)


def _deviation_ratio(f, t, q, per=60):
    """max over samples of angle(f, slerp) / (largest step angle of the segment and neighbours)."""
    n = len(t)
    tn = np.concatenate([np.linspace(t[i], t[i + 1], per, endpoint=False)[1:] for i in range(n - 1)])
    seg = np.repeat(np.arange(n - 1), per - 1)
    ang = 2 * np.linalg.norm(R.segment_logs(q), axis=1)
    lim = np.array([ang[max(0, i - 1): i + 2].max() for i in range(n - 1)])
    dev = R.rotation_angle(f(tn), R.resample_quat(t, q, tn, "slerp"))
    return (dev / lim[seg]).max()


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_squad_never_wraps_on_uneven_steps(seed):
    rng = np.random.default_rng(seed)
    n = 40
    t = uneven_times(rng, n)
    q = R.align_keys(random_track(rng, n, step_sigma=0.4))
    assert _deviation_ratio(lambda x: R.resample_quat(t, q, x, "squad"), t, q) < 1.0
    # control points stay within half the larger adjacent step of their key
    a, b = R.squad_controls(t, q)
    ang = 2 * np.linalg.norm(R.segment_logs(q), axis=1)
    near = np.maximum(ang, np.concatenate([[0], ang[:-1]]))
    assert np.all(R.rotation_angle(q[:-1], a) <= 0.5 * near + 1e-12)
    near_b = np.maximum(ang, np.concatenate([ang[1:], [0]]))
    assert np.all(R.rotation_angle(q[1:], b) <= 0.5 * near_b + 1e-12)


def test_numpy_quaternion_squad_wraps_on_uneven_steps():
    """The reason for the bounded tangent: the step-ratio correction wraps."""
    rng = np.random.default_rng(1)
    n = 40
    t = uneven_times(rng, n)
    q = R.align_keys(random_track(rng, n, step_sigma=0.4))
    assert _deviation_ratio(lambda x: nq_squad(t, q, x), t, q) > 1.0


def test_squad_huge_steps_and_wild_ratios_stay_bounded():
    rng = np.random.default_rng(9)
    n = 60
    t = np.concatenate([[0.0], np.cumsum(10 ** rng.uniform(-4, 1, n - 1))])  # ratios up to 1e5
    q = R.align_keys(Rotation.random(n, random_state=9).as_quat(scalar_first=True))  # steps up to 180 deg
    out = R.resample_quat(t, q, np.linspace(0, t[-1], 20000), "squad")
    assert np.all(np.isfinite(out))
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0, rtol=0, atol=1e-12)
    assert _deviation_ratio(lambda x: R.resample_quat(t, q, x, "squad"), t, q) < 1.0


def test_two_keys_squad_is_slerp():
    q = R.align_keys(Rotation.from_rotvec([[0, 0, 0], [0.3, -0.2, 1.0]]).as_quat(scalar_first=True))
    t = np.array([0.0, 2.0])
    tn = np.linspace(0, 2, 101)
    assert R.rotation_angle(R.resample_quat(t, q, tn, "squad"), R.resample_quat(t, q, tn, "slerp")).max() < 1e-14


def test_extrapolation_and_gaps():
    rng = np.random.default_rng(2)
    t = np.array([0.0, 1.0, 2.0, 5.0, 6.0])
    q = R.align_keys(random_track(rng, 5))
    tn = np.array([-1.0, 0.0, 0.5, 3.0, 5.0, 6.0, 7.0])
    c = R.resample_quat(t, q, tn, "squad", "clamp", max_gap=2.5)
    assert np.array_equal(c[0], q[0]) and np.array_equal(c[-1], q[-1])
    assert np.isnan(c[3]).all()  # inside the 3 s gap
    assert np.array_equal(c[4], q[3]) and np.array_equal(c[1], q[0])  # keys at the gap's ends
    nn = R.resample_quat(t, q, tn, "slerp", "nan")
    assert np.isnan(nn[0]).all() and np.isnan(nn[-1]).all()
    assert np.isfinite(nn[1:-1]).all()
