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
def test_velocity_matches_finite_differences_of_own_output(keys, method, frame):
    """1500 uneven keys: the analytic velocity against central differences (h = 1e-5 s)
    of rotcli.resample's output: within 1e-6 of the largest rate (measured 5e-8).
    Planted bug caught: squad's outer slerp weight g = t(1 - t) instead of 2t(1 - t)."""
    t, q, tn = keys
    w = rotcli.angular_velocity(t, q, new_times=tn, method=method, frame=frame, device="numpy")
    w_fd, _ = fd_rates(t, q, tn, method, frame, 1e-5)
    scale = np.max(np.linalg.norm(w, axis=1))
    assert np.max(np.linalg.norm(w - w_fd, axis=1)) <= 1e-6 * scale


@pytest.mark.parametrize("frame", ["body", "world"])
def test_squad_acceleration_matches_finite_differences(keys, frame):
    """squad's analytic second derivative against second differences (h = 1e-4 s) of its
    own output: within 1e-5 of the largest acceleration."""
    t, q, tn = keys
    a = rotcli.angular_acceleration(t, q, new_times=tn, frame=frame, device="numpy")
    _, a_fd = fd_rates(t, q, tn, "squad", frame, 1e-4)
    scale = np.max(np.linalg.norm(a, axis=1))
    assert np.max(np.linalg.norm(a - a_fd, axis=1)) <= 1e-5 * scale


def test_squad_rate_continuous_at_keys_slerp_jumps(keys):
    """squad: the rate at each key (next segment, t = 0) equals the limit from the left
    (previous segment, t -> 1) on uneven steps; slerp's jumps there, and its value at a
    key is the next segment's."""
    t, q, _ = keys
    inner = t[1:-1]
    left = np.nextafter(inner, -np.inf)
    for method in ("squad", "slerp"):
        at = rotcli.angular_velocity(t, q, new_times=inner, method=method, device="numpy")
        before = rotcli.angular_velocity(t, q, new_times=left, method=method, device="numpy")
        jump = np.linalg.norm(at - before, axis=1)
        scale = np.max(np.linalg.norm(at, axis=1))
        if method == "squad":
            assert jump.max() <= 1e-9 * scale
        else:
            assert np.median(jump) > 0.1 * np.median(np.linalg.norm(at, axis=1))
            after = rotcli.angular_velocity(t, q, new_times=0.5 * (inner + t[2:]), method="slerp",
                                            device="numpy")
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
def test_constant_rate_curves_exact(method, frame):
    """A constant-rate track (where squad's control points lie on the path and its outer
    slerp has angle 0): both curves give the closed-form rate to 1e-12 relative and a
    zero acceleration."""
    w_b = np.array([0.4, 1.9, -0.8])
    t = uneven_times(1100, 0.02, seed=23)
    q, _ = constant_track(t, w_b, flip_seed=24)
    tn = np.linspace(t[0], t[-1], 3001)
    w = rotcli.angular_velocity(t, q, new_times=tn, method=method, frame=frame, device="numpy")
    _, rot_n = constant_track(np.concatenate([[t[0]], tn]), w_b)
    want = np.tile(w_b, (tn.size, 1)) if frame == "body" else rot_n[1:].apply(w_b)
    assert np.max(np.linalg.norm(w - want, axis=1)) <= 1e-12 * np.linalg.norm(w_b)
    a = rotcli.angular_acceleration(t, q, new_times=tn, method=method, frame=frame, device="numpy")
    assert np.max(np.abs(a)) <= 1e-9


def test_gaps_and_extrapolation():
    """Inside a gap longer than max_gap the rates are NaN (resample writes NaN there); the
    key that starts the gap takes the segment before it; clamp gives 0 outside, nan NaN,
    error raises."""
    w_b = np.array([0.0, 0.0, 1.0])
    t = np.concatenate([np.arange(10) * 0.1, 3.0 + np.arange(10) * 0.1])
    q, _ = constant_track(t, w_b)
    tn = np.array([0.45, 0.9, 1.5, 3.0, -1.0, 5.0])
    w = rotcli.angular_velocity(t, q, new_times=tn, max_gap=0.5, extrapolate="clamp", device="numpy")
    np.testing.assert_allclose(w[[0, 1, 3]], np.tile(w_b, (3, 1)), rtol=0, atol=1e-12)
    assert np.isnan(w[2]).all() and np.all(w[[4, 5]] == 0)
    wn = rotcli.angular_velocity(t, q, new_times=tn, max_gap=0.5, extrapolate="nan", device="numpy")
    assert np.isnan(wn[[2, 4, 5]]).all()
    with pytest.raises(rotcli.RotcliError, match="outside the input time range"):
        rotcli.angular_velocity(t, q, new_times=tn, device="numpy")
