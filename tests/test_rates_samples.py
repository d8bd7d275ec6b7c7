"""Angular velocity / acceleration of sampled rotations (rotcli.rates, issue 24), on every
engine: NumPy and OpenCL, double and single (the OpenCL cases skip without a device).

Oracles: closed forms written in tests/rates_oracle.py (constant rate, coning)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import get_converter
from rates_oracle import coning, constant_track, uneven_times
from scipy.spatial.transform import Rotation

import rotcli
from rotcli.rates import RateStream

N = 1500  # above the 1,024-row chunk floor
TOL = {"double": 1e-12, "single": 1e-5}
W_B = np.array([1.7, -2.4, 3.1])


def rel_err(got, want):
    got = np.asarray(got, dtype=np.float64)
    return float(np.nanmax(np.linalg.norm(got - want, axis=1)) / np.max(np.linalg.norm(want, axis=1)))


@pytest.mark.parametrize("frame", ["body", "world"])
def test_constant_rate_exact_on_uneven_steps(conv, frame):
    """Constant w_b on random uneven steps, random quaternion signs, NaN rows and a gap:
    exact to 1e-12 relative (single 1e-5) in every row that has a rate.  Steps of 9-51 ms
    at 4.3 rad/s (0.04-0.22 rad a step): float32 quaternions resolve ~6e-8 rad, so single
    precision's relative error is ~1e-7 / (angle per step) times the weights (docs/rates.md).
    Planted bugs caught: the relative rotation taken without the short-way sign, and
    the world rate rotated by q^-1 instead of q."""
    t = uneven_times(N, 0.03, t0=1000.0, seed=1)
    t[900:] += 0.5  # a gap of 0.5 s between rows 899 and 900
    q, rot = constant_track(t, W_B, flip_seed=2)
    q[[10, 11, 400, 1200]] = np.nan
    w = rotcli.angular_velocity(t, q, frame=frame, max_gap=0.1, converter=conv)
    want = np.tile(W_B, (N, 1)) if frame == "body" else rot.apply(W_B)
    nan = np.isnan(w[:, 0])
    assert set(np.flatnonzero(nan)) == {10, 11, 400, 1200}
    assert rel_err(w[~nan], want[~nan]) <= TOL[conv.precision]


def test_constant_rate_acceleration_is_rounding(conv):
    """Constant rate: the acceleration is 0 up to rounding: the quaternions' own error
    (eps times the angle turned so far) over the shortest step squared."""
    t = uneven_times(N, 0.01, seed=3)
    q, _ = constant_track(t, W_B)
    a = rotcli.angular_acceleration(t, q, converter=conv)
    eps = np.finfo(conv.dtype).eps
    bound = 4 * eps * np.linalg.norm(W_B) * (t[-1] - t[0]) / np.min(np.diff(t)) ** 2
    assert np.nanmax(np.abs(a)) <= bound


def coning_errors(h, conv, order, frame, seed=None, n_time=6.0):
    n = int(round(n_time / h)) + 1
    t = uneven_times(n, h, seed=seed)
    q, _, w_b, a_b, w_w, a_w = coning(t)
    f = rotcli.angular_velocity if order == 1 else rotcli.angular_acceleration
    got = f(t, q, frame=frame, converter=conv)
    want = {(1, "body"): w_b, (1, "world"): w_w, (2, "body"): a_b, (2, "world"): a_w}[order, frame]
    return float(np.max(np.linalg.norm(got - want, axis=1)))


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("frame", ["body", "world"])
def test_coning_second_order_on_uneven_steps(conv64, order, frame):
    """Coning with closed-form w and a, random steps in [0.3 h, 1.7 h]: halving the step
    divides the largest error (ends included) by 4.00 for the velocity (second order) and
    by ~8 for the acceleration (measured; at least second order is asserted).
    Planted bug caught (in the kernel): the uneven weights replaced by (r+ - r-) / (h+ + h-)."""
    e = [coning_errors(h, conv64, order, frame, seed=5) for h in (0.02, 0.01, 0.005)]
    ratios = [e[0] / e[1], e[1] / e[2]]
    if order == 1:
        assert all(3.6 < r < 4.4 for r in ratios), (e, ratios)
    else:
        assert all(r > 3.6 for r in ratios), (e, ratios)
    assert e[-1] < (5e-5 if order == 1 else 3e-6)


def test_coning_single_precision(conv):
    """Single precision agrees with double to 1e-5 relative on the coning track (steps
    9-51 ms, 0.02-0.13 rad a step)."""
    t = uneven_times(N, 0.03, seed=5)
    q = coning(t)[0]
    ref = rotcli.angular_velocity(t, q, converter=get_converter("numpy", "double"))
    got = rotcli.angular_velocity(t, q, converter=conv)
    assert rel_err(got, ref) <= TOL[conv.precision]


def test_windows_beside_nan_and_gaps(conv64):
    """Rows beside NaN rows and gaps use one-sided windows (exact for constant rate); a lone
    row between two NaN rows is NaN; acceleration needs three connected rows."""
    t = uneven_times(40, 0.01, seed=7)
    q, _ = constant_track(t, W_B)
    q[[5, 7]] = np.nan  # row 6 is alone
    q[20] = np.nan  # rows 19 and 21 are run ends
    q[[31, 33]] = np.nan  # row 32 alone; rows 34.. are a run
    q[36] = np.nan  # rows 34, 35 are a run of two
    w = rotcli.angular_velocity(t, q, converter=conv64)
    a = rotcli.angular_acceleration(t, q, converter=conv64)
    assert set(np.flatnonzero(np.isnan(w[:, 0]))) == {5, 6, 7, 20, 31, 32, 33, 36}
    assert set(np.flatnonzero(np.isnan(a[:, 0]))) == {5, 6, 7, 20, 31, 32, 33, 34, 35, 36}
    ok = ~np.isnan(w[:, 0])
    np.testing.assert_allclose(w[ok], np.tile(W_B, (ok.sum(), 1)), rtol=0, atol=1e-12)


@pytest.mark.parametrize("order", [1, 2])
def test_stream_byte_identical_for_every_chunk_size(conv, order):
    """RateStream's joined output is byte-identical to the whole track for every chunk size.
    Planted bug caught (acceleration case): rows emitted 2 rows before the end of a chunk
    instead of REACH = 3 (windows at run starts near a chunk edge differ)."""
    t = uneven_times(N, 0.01, seed=11)
    q = coning(t)[0]
    q[[100, 101, 700, 40]] = np.nan
    t[1000:] += 1.0
    t[60:] += 1.0  # a gap inside the first 100 rows too
    kw = dict(order=order, frame="world", max_gap=0.5, converter=conv)
    whole = RateStream(**kw)
    ref = np.concatenate([whole.push(t, q), whole.finish()])
    f = rotcli.angular_velocity if order == 1 else rotcli.angular_acceleration
    assert ref.tobytes() == f(t, q, frame="world", max_gap=0.5, converter=conv).tobytes()
    for size in (1, 2, 3, 4, 7, 50, 1024, N - 1):
        m = N if size > 7 else 100  # chunks of 1 to 7 rows over the first 100 rows (time)
        s = RateStream(**kw)
        parts = [s.push(t[i:min(m, i + size)], q[i:min(m, i + size)]) for i in range(0, m, size)]
        got = np.concatenate(parts + [s.finish()])
        if m < N:
            whole = RateStream(**kw)
            ref_m = np.concatenate([whole.push(t[:m], q[:m]), whole.finish()])
            assert ref_m[: m - 3].tobytes() == ref[: m - 3].tobytes()
        else:
            ref_m = ref
        assert got.shape == ref_m.shape and got.tobytes() == ref_m.tobytes(), size


def test_tracks_differentiated_one_at_a_time(np64):
    """Interleaved tracks: each one's rates are those of the track alone."""
    t = uneven_times(1200, 0.01, seed=13)
    q1, _ = constant_track(t, W_B)
    q2 = coning(t)[0]
    labels = np.where(np.arange(2400) % 2 == 0, "a", "b")
    tt = np.repeat(t, 2)
    qq = np.empty((2400, 4))
    qq[0::2], qq[1::2] = q1, q2
    w = rotcli.angular_velocity(tt, qq, track=labels, converter=np64)
    assert np.array_equal(w[0::2], rotcli.angular_velocity(t, q1, converter=np64))
    assert np.array_equal(w[1::2], rotcli.angular_velocity(t, q2, converter=np64))


def test_specs_units_and_errors(np64):
    t = uneven_times(50, 0.01, seed=17)
    q, rot = constant_track(t, W_B)
    w_deg = rotcli.angular_velocity(t, rot.as_euler("ZYX", degrees=True), "euler:ZYX:deg", unit="deg",
                                    converter=np64)
    np.testing.assert_allclose(w_deg, np.tile(np.degrees(W_B), (50, 1)), rtol=0, atol=1e-9)
    ns = np.round((t - t[0]) * 1e9).astype(np.int64) + 1_700_000_000_000_000_000
    q_ns, _ = constant_track((ns - ns[0]) * 1e-9, W_B)
    w_ns = rotcli.angular_velocity(ns, q_ns, time_unit="ns", converter=np64)
    np.testing.assert_allclose(w_ns, np.tile(W_B, (50, 1)), rtol=0, atol=1e-9)
    # datetime64 in its own unit (planted: days read as ns, the first version did)
    days = (np.arange(50) * 2).astype("datetime64[D]")
    w_day = W_B / 86400.0 / 100  # 0.09 rad a step of 2 days
    q_d, _ = constant_track(np.arange(50) * 2 * 86400.0, w_day)
    w_d = rotcli.angular_velocity(days, q_d, converter=np64)
    np.testing.assert_allclose(w_d, np.tile(w_day, (50, 1)), rtol=0, atol=1e-18)
    with pytest.raises(rotcli.RotcliError, match="track and new_times"):
        rotcli.angular_velocity(t, q, new_times=t, track=np.zeros(50), converter=np64)
    bad = t.copy()
    bad[30] = bad[29]
    with pytest.raises(rotcli.RotcliError, match="row 31"):
        rotcli.angular_velocity(bad, q, converter=np64)
    with pytest.raises(rotcli.RotcliError, match="frame"):
        rotcli.angular_velocity(t, q, frame="space", converter=np64)


def test_against_numpy_quaternion_and_scipy(np64):
    """On the smooth coning track (h = 0.01 s): numpy-quaternion's angular_velocity (a
    cubic spline through the components; world frame) and scipy's RotationSpline(t, q)(t, 1)
    (body frame) agree with rotcli to what their methods allow: measured in the interior
    (rows 10 from the ends), where their spline end conditions do not reach."""
    import quaternion

    from scipy.spatial.transform import RotationSpline

    t = np.arange(0, 6.0001, 0.01)
    q, rot, w_b, _, w_w, _ = coning(t)
    mine_b = rotcli.angular_velocity(t, q, converter=np64)
    mine_w = rotcli.angular_velocity(t, q, frame="world", converter=np64)
    nq = quaternion.angular_velocity(quaternion.as_quat_array(q), t)
    sp = RotationSpline(t, Rotation.from_quat(q, scalar_first=True))(t, 1)
    inner = slice(10, -10)

    def err(x, want):
        return float(np.max(np.linalg.norm(x[inner] - want[inner], axis=1)))

    e_mine, e_nq, e_sp = err(mine_w, w_w), err(nq, w_w), err(sp, w_b)
    assert e_mine < 1e-4 and err(mine_b, w_b) < 1e-4
    assert err(mine_w, nq) < e_mine + e_nq + 1e-12
    assert err(mine_b, sp) < e_mine + e_sp + 1e-12
    assert e_nq < 1e-6 and e_sp < 1e-4  # fourth- and third-order-ish splines at h = 0.01
