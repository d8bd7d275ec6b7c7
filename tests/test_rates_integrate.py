"""rotcli.integrate (issue 24): orientation from angular velocity samples, on every engine.

Oracles: closed forms (constant rate, coning; tests/rates_oracle.py) and the sequential
product of the same increments (rotcli.reference.rates.integrate_sequential, a plain loop)."""

from __future__ import annotations

import numpy as np
import pytest
from rates_oracle import angle_between, coning, constant_track, uneven_times

import rotcli
from rotcli.reference import rates as R

N = 1500
TOL = {"double": 1e-12, "single": 1e-5}
W_B = np.array([0.7, -1.1, 1.6])
METHODS = ("zoh", "midpoint", "magnus4")


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("frame", ["body", "world"])
def test_constant_rate_exact(conv, method, frame):
    """A constant rate on uneven steps, every method and frame: the closed-form track to
    1e-12 rad (single precision: 1e-5 rad over 1500 steps)."""
    t = uneven_times(N, 0.01, seed=1)
    q, rot = constant_track(t, W_B)
    w = np.tile(W_B, (N, 1)) if frame == "body" else rot.apply(W_B)
    got = rotcli.integrate(t, w, frame=frame, method=method, initial=q[0], converter=conv)
    assert angle_between(got, q).max() <= TOL[conv.precision] * (1 if conv.precision == "double" else 2)


@pytest.mark.parametrize("frame", ["body", "world"])
@pytest.mark.parametrize("method, ratio", [("zoh", (1.8, 2.3)), ("midpoint", (3.6, 4.4)),
                                           ("magnus4", (12.0, 24.0))])
def test_coning_orders(conv64, frame, method, ratio):
    """Coning with closed-form w on random uneven steps: halving the step divides the
    largest angle error by ~2 (zoh), ~4 (midpoint), ~16 (magnus4; measured 13.5-22.7).
    Planted bug caught: magnus4's commutator with the wrong sign (body and world)."""
    errs = []
    for h in (0.02, 0.01, 0.005):
        n = int(round(6.0 / h)) + 1
        t = uneven_times(n, h, seed=5)
        q, _, w_b, _, w_w, _ = coning(t)
        got = rotcli.integrate(t, w_b if frame == "body" else w_w, frame=frame, method=method,
                               initial=q[0], converter=conv64)
        errs.append(angle_between(got, q).max())
    ratios = [errs[0] / errs[1], errs[1] / errs[2]]
    assert all(ratio[0] < r < ratio[1] for r in ratios), (errs, ratios)


def test_round_trip_constant_rate_exact(conv):
    """integrate(angular_velocity(track)) gives the track back for a constant rate."""
    t = uneven_times(N, 0.02, seed=3)
    q, _ = constant_track(t, W_B, flip_seed=4)
    w = rotcli.angular_velocity(t, q, converter=conv)
    got = rotcli.integrate(t, w, initial=q[0], converter=conv)
    tol = 1e-12 if conv.precision == "double" else 1e-5
    assert angle_between(got, q).max() <= tol * (1 if conv.precision == "double" else 2)


def test_round_trip_coning_second_order(conv64):
    """integrate(angular_velocity(coning), midpoint): second order (ratio ~4)."""
    errs = []
    for h in (0.02, 0.01, 0.005):
        n = int(round(6.0 / h)) + 1
        t = uneven_times(n, h, seed=5)
        q = coning(t)[0]
        got = rotcli.integrate(t, rotcli.angular_velocity(t, q, converter=conv64), initial=q[0],
                               converter=conv64)
        errs.append(angle_between(got, q).max())
    ratios = [errs[0] / errs[1], errs[1] / errs[2]]
    assert all(3.5 < r < 4.5 for r in ratios), (errs, ratios)


@pytest.mark.parametrize("frame", ["body", "world"])
def test_scan_equals_sequential_product(conv, frame):
    """The block scan (NumPy blocks, or the OpenCL work-efficient scan, recursive over
    block totals: 20,001 steps is 10 blocks of 2,048) against the plain sequential product.
    Planted bug caught: the down-sweep's right child as left then parent (order swapped)."""
    rng = np.random.default_rng(7)
    m = 20001
    theta = rng.normal(size=(m, 3)) * 0.05
    q0 = np.array([0.5, -0.5, 0.5, 0.5])
    seq = R.integrate_sequential(q0, R.increments(theta), frame)
    h = 2.0 ** -7  # binary steps: t, dt and theta = w h are exact, so both get the same increments
    t = np.arange(m + 1) * h
    w = np.concatenate([theta / h, np.zeros((1, 3))])  # zoh: theta_k = w_k h
    got = rotcli.integrate(t, w, frame=frame, method="zoh", initial=q0, converter=conv)
    tol = 1e-12 if conv.precision == "double" else 1e-5  # single: 2e4 float32 products (measured 3-8e-6)
    assert angle_between(got, seq).max() <= tol


@pytest.mark.slow
def test_scan_million_steps_double(cl64):
    """1e6 steps in double: the device scan against the sequential product, 1e-12 rad."""
    rng = np.random.default_rng(8)
    m = 1_000_000
    theta = rng.normal(size=(m, 3)) * 0.01
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    seq = R.integrate_sequential(q0, R.increments(theta), "body")
    from rotcli.engine.rates import integrate_cl

    got = integrate_cl(cl64._ctx, theta, q0, "body")
    assert angle_between(got, seq).max() <= 1e-12


def test_nan_samples_and_gaps_held_and_counted(np64):
    """NaN samples: the steps beside them hold the rotation, their rows are NaN, and a
    warning gives the count; a gap longer than max_gap is held too."""
    t = uneven_times(2000, 0.01, seed=9)
    t[1500:] += 2.0
    q, rot = constant_track(t, W_B)
    w = np.tile(W_B, (2000, 1))
    w[[100, 101, 700]] = np.nan
    with pytest.warns(RuntimeWarning, match="6 step"):
        got, info = rotcli.integrate(t, w, initial=q[0], max_gap=1.0, converter=np64, return_info=True)
    # midpoint: steps 99, 100, 101 | 699, 700 | the gap 1499: 6 steps held
    assert info.held_steps == 6 and info.nan_rows == 3
    assert set(np.flatnonzero(np.isnan(got[:, 0]))) == {100, 101, 700}
    # exact before the first held step; after it, the truth less exactly the rotation of
    # the held steps 99..101 (t[99] -> t[102]): nothing else is lost or invented
    assert angle_between(got[:100], q[:100]).max() <= 1e-12
    from scipy.spatial.transform import Rotation

    missing = Rotation.from_rotvec(W_B * (t[102] - t[99]))
    want = (rot[102:699] * missing.inv()).as_quat(scalar_first=True)
    assert angle_between(got[102:699], want).max() <= 1e-12


def test_bias_units_and_spec(np64):
    """bias is subtracted, deg/s is read as such, and the output spec is honoured."""
    t = uneven_times(1200, 0.01, seed=10)
    q, rot = constant_track(t, W_B)
    bias = np.array([0.01, -0.02, 0.03])
    w = np.degrees(np.tile(W_B, (1200, 1))) + bias
    got = rotcli.integrate(t, w, unit="deg", bias=bias, initial=rot[0], to="matrix", converter=np64)
    np.testing.assert_allclose(got, rot.as_matrix().reshape(-1, 9), rtol=0, atol=1e-11)
    with pytest.raises(rotcli.RotcliError, match="omega must have shape"):
        rotcli.integrate(t, w[:, :2], converter=np64)
    with pytest.raises(rotcli.RotcliError, match="method"):
        rotcli.integrate(t, w, method="rk4", converter=np64)


def test_faster_than_nothing_numpy_blocks_match_sequential():
    """The NumPy engine's blocked scan equals the sequential loop to 1e-13 rad."""
    rng = np.random.default_rng(12)
    inc = R.increments(rng.normal(size=(5000, 3)) * 0.1)
    q0 = np.array([0.0, 1.0, 0.0, 0.0])
    for frame in ("body", "world"):
        blocks = R.apply_initial(q0, R.prefix_products(inc, frame), frame)
        assert angle_between(blocks, R.integrate_sequential(q0, inc, frame)).max() < 1e-13
