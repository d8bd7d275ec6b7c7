"""Property tests (hypothesis, bounded and deterministic) of resampling (issue 6).

Random tracks with uneven steps (jitter, dropped frames, step ratios up to ~50) and
awkward rotations: both methods pass exactly through the keys, the output stays on unit
quaternions, output times from ``rate`` increase strictly and stay in range, and slerp
stays on the great arc between its two keys.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pyarrow as pa
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from oracle import quat_angle as _angle
from rotcli import resample, resample_table

SETTINGS = settings(max_examples=40, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@st.composite
def tracks(draw, min_keys=2, max_keys=12):
    n = draw(st.integers(min_keys, max_keys))
    steps = draw(st.lists(st.one_of(st.floats(1e-3, 1.0), st.sampled_from([0.01, 0.5, 0.02])),
                          min_size=n - 1, max_size=n - 1))
    t0 = draw(st.floats(-100, 100))
    t = t0 + np.concatenate([[0.0], np.cumsum(steps)])
    # on a grid of 2**-20 (steps stay uneven): the offsets from the first key that rotcli
    # takes are then exact, so what is checked below is the rotation math, not the
    # rounding of times (worth 1e-12 rad already at 3000 rad/s and 1e-14 s)
    t = np.unique(np.round(t * 2.0**20) / 2.0**20)
    comp = st.one_of(st.floats(-1, 1), st.sampled_from([0.0, 1.0, -1.0, 1e-9]))
    q = np.array([[draw(comp) for _ in range(4)] for _ in range(len(t))])
    q[np.linalg.norm(q, axis=1) < 1e-3] = [1, 0, 0, 0]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    # the exporter habit of w >= 0, which flips the vector part between frames
    if draw(st.booleans()):
        q[q[:, 0] < 0] *= -1
    return t, q


@SETTINGS
@given(tracks(), st.sampled_from(["slerp", "squad"]))
def test_keys_are_reproduced(track, method):
    t, q = track
    if len(t) < 2:
        return
    out = resample(t, q, t, method=method, device="numpy")
    assert out.shape == q.shape
    assert np.all(_angle(out, q) <= 1e-12), (_angle(out, q), method)


@SETTINGS
@given(tracks(), st.sampled_from(["slerp", "squad"]), st.integers(2, 60))
def test_output_is_unit_and_finite(track, method, m):
    t, q = track
    if len(t) < 2:
        return
    nt = np.linspace(t[0], t[-1], m)
    out = resample(t, q, nt, method=method, device="numpy")
    assert np.isfinite(out).all()
    assert np.allclose(np.linalg.norm(out, axis=1), 1, rtol=0, atol=1e-12)


@SETTINGS
@given(tracks(), st.integers(0, 10))
def test_slerp_stays_on_the_arc_between_keys(track, k):
    t, q = track
    if len(t) < 2:
        return
    i = k % (len(t) - 1)
    nt = t[i] + np.array([0.1, 0.37, 0.5, 0.9]) * (t[i + 1] - t[i])
    # the fraction of the way at the times asked for (rounded as they are), exactly
    frac = np.array([float((Fraction(x) - Fraction(t[i])) / (Fraction(t[i + 1]) - Fraction(t[i]))) for x in nt])
    out = resample(t, q, nt, method="slerp", device="numpy")
    whole = _angle(q[i : i + 1], q[i + 1 : i + 2])[0]
    a = _angle(np.repeat(q[i : i + 1], 4, 0), out)
    b = _angle(out, np.repeat(q[i + 1 : i + 2], 4, 0))
    # on the short great arc, at the time fraction of the way
    assert np.allclose(a + b, whole, rtol=0, atol=1e-12), (a + b - whole)
    assert np.allclose(a, frac * whole, rtol=0, atol=1e-12), (a - frac * whole)


# the tracks' step ratios (up to ~1000) make long gaps on purpose: their warning is expected
@pytest.mark.filterwarnings("ignore:.*a gap of .* between keys:UserWarning")
@SETTINGS
@given(tracks(min_keys=3), st.sampled_from([1.0, 7.5, 50.0, 333.0]), st.sampled_from(["slerp", "squad"]))
def test_output_times_from_a_rate_increase_and_stay_in_range(track, rate, method):
    t, q = track
    if len(t) < 2:
        return
    table = pa.table({"t": t, "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2], "qz": q[:, 3]})
    out = resample_table(table, time="t", rate=rate, method=method, device="numpy",
                         groups=[(["qw", "qx", "qy", "qz"], "quat")])
    nt = out.column("t").to_numpy()
    assert len(nt) >= 1 and nt[0] == t[0]
    assert np.all(np.diff(nt) > 0)
    assert nt[-1] <= t[-1] + 1e-9 * max(1.0, abs(t[-1]))
    assert np.allclose(np.diff(nt), 1 / rate, rtol=1e-6, atol=1e-9)
    vals = np.column_stack([out.column(c).to_numpy() for c in ("qw", "qx", "qy", "qz")])
    assert np.allclose(np.linalg.norm(vals, axis=1), 1, rtol=0, atol=1e-12)
