"""Analytic rates of rotcli's own slerp and squad curves (rotcli.angular_velocity /
angular_acceleration with new_times; issue 24).

Oracle: finite differences on the group of rotcli.resample's own output at fine spacing
(away from keys, where squad is C1 but not C2), and closed forms for a constant rate."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import get_converter
from rates_oracle import constant_track, uneven_times
from scipy.spatial.transform import Rotation

import rotcli
from rotcli.reference.rates import relative_rotvec, rotate

N_KEYS = 1500


@pytest.fixture(scope="module")
def keys():
    rng = np.random.default_rng(21)
    t = uneven_times(N_KEYS, 0.05, seed=22)  # steps 15-85 ms
    q = Rotation.from_rotvec(np.cumsum(rng.normal(size=(N_KEYS, 3)) * 0.15, axis=0)).as_quat(scalar_first=True)
    q[rng.random(N_KEYS) < 0.3] *= -1  # signs as exporters write them
    tn = np.sort(rng.uniform(t[0], t[-1], 4000))
    far = np.min(np.abs(tn[:, None] - t[None, :]), axis=1) > 1e-3
    return t, q, tn[far]


def fd_rates(t, q, tn, method, frame, h):
    """Central differences on the group of resample's own output at tn +- h."""
    np64 = get_converter("numpy", "double")
    q0 = rotcli.resample(t, q, tn, method=method, converter=np64)
    rp = relative_rotvec(q0, rotcli.resample(t, q, tn + h, method=method, converter=np64))
    rm = relative_rotvec(q0, rotcli.resample(t, q, tn - h, method=method, converter=np64))
    w, a = (rp - rm) / (2 * h), (rp + rm) / (h * h)
    if frame == "world":
        w, a = rotate(q0, w), rotate(q0, a)
    return w, a


@pytest.mark.parametrize("method", ["slerp", "squad"])
@pytest.mark.parametrize("frame", ["body", "world"])
def test_velocity_matches_finite_differences_of_own_output(conv, keys, method, frame):
    """1500 uneven keys: the analytic velocity (every engine) against central differences
    (h = 1e-5 s) of rotcli.resample's double output: within 1e-6 of the largest rate in
    double (measured 5e-8), 1e-5 in single.
    Planted bug caught: squad's outer slerp weight g = t(1 - t) instead of 2t(1 - t)."""
    t, q, tn = keys
    w = rotcli.angular_velocity(t, q, new_times=tn, method=method, frame=frame, converter=conv)
    assert w.dtype == conv.dtype
    w_fd, _ = fd_rates(t, q, tn, method, frame, 1e-5)
    scale = np.max(np.linalg.norm(w_fd, axis=1))
    tol = 1e-6 if conv.precision == "double" else 1e-5
    assert np.max(np.linalg.norm(w - w_fd, axis=1)) <= tol * scale


@pytest.mark.parametrize("frame", ["body", "world"])
def test_squad_acceleration_matches_finite_differences(conv, keys, frame):
    """squad's analytic second derivative (every engine) against second differences
    (h = 1e-4 s) of its own double output: within 1e-5 of the largest acceleration.
    Planted bug caught (in the kernel): the second Taylor coefficient of g as -4, not -2."""
    t, q, tn = keys
    a = rotcli.angular_acceleration(t, q, new_times=tn, frame=frame, converter=conv)
    _, a_fd = fd_rates(t, q, tn, "squad", frame, 1e-4)
    scale = np.max(np.linalg.norm(a, axis=1))
    assert np.max(np.linalg.norm(a - a_fd, axis=1)) <= 1e-5 * scale


def test_squad_rate_continuous_at_keys_slerp_jumps(conv64, keys):
    """squad: the rate at each key (next segment, t = 0) equals the limit from the left
    (previous segment, t -> 1) on uneven steps; slerp's jumps there, and its value at a
    key is the next segment's."""
    t, q, _ = keys
    inner = t[1:-1]
    left = np.nextafter(inner, -np.inf)
    for method in ("squad", "slerp"):
        at = rotcli.angular_velocity(t, q, new_times=inner, method=method, converter=conv64)
        before = rotcli.angular_velocity(t, q, new_times=left, method=method, converter=conv64)
        jump = np.linalg.norm(at - before, axis=1)
        scale = np.max(np.linalg.norm(at, axis=1))
        if method == "squad":
            assert jump.max() <= 1e-9 * scale
        else:
            assert np.median(jump) > 0.1 * np.median(np.linalg.norm(at, axis=1))
            after = rotcli.angular_velocity(t, q, new_times=0.5 * (inner + t[2:]), method="slerp",
                                            converter=conv64)
            np.testing.assert_allclose(at, after, rtol=0, atol=1e-9 * scale)


def test_slerp_constant_per_segment_last_key_last_segment(keys):
    t, q, _ = keys
    mids = [t[3] + f * (t[4] - t[3]) for f in (0.0, 0.1, 0.5, 0.9)]
    w = rotcli.angular_velocity(t, q, new_times=mids, method="slerp", frame="world", device="numpy")
    np.testing.assert_allclose(w, np.tile(w[0], (4, 1)), rtol=0, atol=1e-12 * np.abs(w).max())
    end = rotcli.angular_velocity(t, q, new_times=[t[-1], 0.5 * (t[-2] + t[-1])], method="slerp",
                                  device="numpy")
    np.testing.assert_allclose(end[0], end[1], rtol=0, atol=1e-12 * np.abs(end).max())
    assert np.all(rotcli.angular_acceleration(t, q, new_times=mids, method="slerp", device="numpy") == 0)


@pytest.mark.parametrize("method", ["slerp", "squad"])
@pytest.mark.parametrize("frame", ["body", "world"])
def test_constant_rate_curves_exact(conv, method, frame):
    """A constant-rate track (where squad's control points lie on the path and its outer
    slerp has angle 0): both curves give the closed-form rate to 1e-12 relative (single:
    1e-5) and a zero acceleration, on every engine."""
    w_b = np.array([0.4, 1.9, -0.8])
    t = uneven_times(1100, 0.02, seed=23)
    q, _ = constant_track(t, w_b, flip_seed=24)
    tn = np.linspace(t[0], t[-1], 3001)
    w = rotcli.angular_velocity(t, q, new_times=tn, method=method, frame=frame, converter=conv)
    _, rot_n = constant_track(np.concatenate([[t[0]], tn]), w_b)
    want = np.tile(w_b, (tn.size, 1)) if frame == "body" else rot_n[1:].apply(w_b)
    tol = 1e-12 if conv.precision == "double" else 1e-5
    assert np.max(np.linalg.norm(w - want, axis=1)) <= tol * np.linalg.norm(w_b)
    a = rotcli.angular_acceleration(t, q, new_times=tn, method=method, frame=frame, converter=conv)
    # rounding: the keys' own error (eps times the angle turned) over the shortest segment
    # squared (measured: double 9.2e-10, PoCL single 4.4e-3 rad/s^2)
    eps = np.finfo(conv.dtype).eps
    bound = 10 * eps * np.linalg.norm(w_b) * (t[-1] - t[0]) / np.min(np.diff(t)) ** 2
    assert np.max(np.abs(a)) <= bound


def test_gaps_and_extrapolation(conv64):
    """Inside a gap longer than max_gap the rates are NaN (resample writes NaN there); the
    key that starts the gap takes the segment before it; clamp gives 0 outside, nan NaN,
    error raises."""
    w_b = np.array([0.0, 0.0, 1.0])
    t = np.concatenate([np.arange(10) * 0.1, 3.0 + np.arange(10) * 0.1])
    q, _ = constant_track(t, w_b)
    tn = np.array([0.45, 0.9, 1.5, 3.0, -1.0, 5.0])
    w = rotcli.angular_velocity(t, q, new_times=tn, max_gap=0.5, extrapolate="clamp", converter=conv64)
    np.testing.assert_allclose(w[[0, 1, 3]], np.tile(w_b, (3, 1)), rtol=0, atol=1e-12)
    assert np.isnan(w[2]).all() and np.all(w[[4, 5]] == 0)
    wn = rotcli.angular_velocity(t, q, new_times=tn, max_gap=0.5, extrapolate="nan", converter=conv64)
    assert np.isnan(wn[[2, 4, 5]]).all()
    with pytest.raises(rotcli.RotcliError, match="outside the input time range"):
        rotcli.angular_velocity(t, q, new_times=tn, device="numpy")
