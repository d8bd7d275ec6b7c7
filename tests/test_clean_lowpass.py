"""Low-pass on SO(3) (rotcli/clean/filtering.py) against scipy.signal.sosfiltfilt."""

from __future__ import annotations

import sys

import numpy as np
import pytest
import scipy.signal as ss
from scipy.spatial.transform import Rotation

import rotcli
from rotcli.clean.filtering import MIN_BLOCK, design
from rotcli.errors import RotcliError, RotcliUsageError
from clean_util import angle_between, wander

RNG = np.random.default_rng(2727)


def _fixed_axis(n, fs, turns):
    t = np.arange(n) / fs
    th = np.cumsum(RNG.normal(0, 0.05, n))
    th += np.linspace(0, 2 * np.pi * turns, n)
    ax = RNG.normal(size=3)
    ax /= np.linalg.norm(ax)
    q = Rotation.from_rotvec(th[:, None] * ax).as_quat(scalar_first=True)
    q[RNG.random(n) < 0.3] *= -1  # sign flips change nothing
    return t, th, ax, q


@pytest.mark.parametrize("n,fs,fc,order", [(400, 100.0, 5.0, 2), (3000, 100.0, 20.0, 1),
                                           (12000, 200.0, 3.0, 4), (9000, 250.0, 40.0, 6)])
def test_fixed_axis_is_sosfiltfilt_of_the_angle(n, fs, fc, order):
    """About a fixed axis the result is scipy's sosfiltfilt of the unwrapped angle to 1e-12 rad,
    over several turns, on one chart (400 rows) and on many blocks (12,000 rows: 6 blocks of
    2,048 with 1,949-row margins).  Planted bug caught: margins of 0 rows (each block filtered
    alone) give 2.2e-2 rad at the block edges."""
    t, th, ax, q = _fixed_axis(n, fs, turns=3)
    out = rotcli.lowpass(t, q, fc, order)
    ref = ss.sosfiltfilt(ss.butter(order, fc, fs=fs, output="sos"), th)
    err = angle_between(Rotation.from_rotvec(ref[:, None] * ax).as_quat(scalar_first=True), out)
    assert err.max() < 1e-12, err.max()
    assert np.abs(np.linalg.norm(out, axis=1) - 1).max() <= 4.5e-16
    assert np.all(np.einsum("ij,ij->i", out, q) >= 0)  # signed like the input rows
    if n == 12000:
        assert n > MIN_BLOCK + 2 * design(fc, order, fs)[2]


def test_one_chart_is_the_documented_method_written_with_scipy():
    """A 3-D track of 600 rows (one chart): the chart at the chordal mean, written with scipy
    (Rotation.mean, as_rotvec, sosfiltfilt, from_rotvec), gives the same rotations to 1e-12 rad.
    Planted bug caught: the chart at the first row instead of the chordal mean: 6e-4 rad."""
    n, fs = 600, 100.0
    q = wander(n, RNG, step=0.03)
    t = np.arange(n) / fs
    out = rotcli.lowpass(t, q, 8.0, 3)
    r = Rotation.from_quat(q, scalar_first=True)
    c = r.mean()
    v = (c.inv() * r).as_rotvec()
    f = ss.sosfiltfilt(ss.butter(3, 8.0, fs=fs, output="sos"), v, axis=0)
    ref = (c * Rotation.from_rotvec(f)).as_quat(scalar_first=True)
    assert angle_between(ref, out).max() < 1e-12


def test_never_leaves_the_group_and_is_bi_invariant():
    """3-D motion on many blocks: unit quaternions to 4.5e-16, and lowpass(G q H) = G lowpass(q) H
    to 1e-12 rad for constant G, H (the charts move with the track, so no frame is special)."""
    n, fs = 9000, 200.0
    t = np.arange(n) / fs
    # its own generator: drawn from the shared RNG, the track depended on which tests ran before it
    # on the same xdist worker, and a third of the draws wander less than the 1 rad asked below
    q = wander(n, np.random.default_rng(1), step=0.01)
    out = rotcli.lowpass(t, q, 5.0, 4)
    assert np.abs(np.linalg.norm(out, axis=1) - 1).max() <= 4.5e-16
    g, h = Rotation.random(2, random_state=5)
    moved = (g * Rotation.from_quat(q, scalar_first=True) * h).as_quat(scalar_first=True)
    out2 = rotcli.lowpass(t, moved, 5.0, 4)
    ref = (g * Rotation.from_quat(out, scalar_first=True) * h).as_quat(scalar_first=True)
    assert angle_between(ref, out2).max() < 1e-12
    # smoothing, not moving: 0.06 rad at most from a track that wanders 1 rad and more
    assert angle_between(q, out).max() < 0.1 and angle_between(q[:1], q[-1:])[0] > 1.0


def test_bad_input_is_a_clear_error():
    t = np.arange(200) / 100.0
    q = wander(200, RNG)
    uneven = t.copy()
    uneven[50:] += 0.003
    with pytest.raises(RotcliUsageError, match=r"needs uniform time steps: the step after row 50 .*rotcli resample --rate"):
        rotcli.lowpass(uneven, q, 5.0)
    with pytest.raises(RotcliUsageError, match=r"at or above the Nyquist frequency 50.0 Hz"):
        rotcli.lowpass(t, q, 50.0)
    with pytest.raises(RotcliUsageError, match="Nyquist"):
        rotcli.lowpass(t, q, 80.0)
    for order in (0, -1, 1.5, float("inf"), "two"):
        with pytest.raises(RotcliUsageError, match="ORDER must be a whole number >= 1"):
            rotcli.lowpass(t, q, 5.0, order)
    for hz in (0.0, -3.0, "fast", float("nan")):
        with pytest.raises(RotcliUsageError, match="HZ must be a positive frequency"):
            rotcli.lowpass(t, q, hz)
    bad = q.copy()
    bad[17] = np.nan
    with pytest.raises(RotcliError, match="row 18 is not a valid rotation; fill"):
        rotcli.lowpass(t, bad, 5.0)
    with pytest.raises(RotcliError, match="the track has 10 rows; this filter needs more than"):
        rotcli.lowpass(t[:10], q[:10], 5.0, 4)


def test_a_tumbling_track_beyond_the_chart_is_an_error_not_a_distortion():
    """Fast tumbling about changing axes within the filter's memory (0.2 rad steps, 0.5 Hz cutoff
    at 100 Hz): the log map would distort, so it is an error naming the row."""
    n = 3000
    q = wander(n, RNG, step=0.2, flips=0)
    with pytest.raises(RotcliError, match="too far from its chart's centre .* raise the cutoff"):
        rotcli.lowpass(np.arange(n) / 100.0, q, 0.5, 4)


def test_without_scipy_one_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "scipy.signal", None)
    with pytest.raises(RotcliError, match=r"needs scipy .*pip install rotcli\[clean\]"):
        rotcli.lowpass(np.arange(100) / 100.0, wander(100, RNG), 5.0)


def test_the_distortion_check_skips_only_rows_that_cannot_distort(monkeypatch):
    """The chart check computes rotation angles only for steps with a lifted tangent of 1.4 or
    more (clean/filtering.py SAFE: closer rows cannot distort by 2); on 8 tumbling tracks the
    error names the same row as the check of every step (SAFE = 0), and a track that passes
    gives the same bits.  Planted bug caught: SAFE = 2.0, past pi/2, where the log map's ball
    is no longer convex (2 of the 8 errors name a later row)."""
    from rotcli.clean import filtering

    def outcome(seed, step):
        rng = np.random.default_rng(seed)
        q = wander(3000, rng, step=step, flips=0.3)
        try:
            return rotcli.lowpass(np.arange(3000) / 100.0, q, 0.5, 4).tobytes()
        except RotcliError as exc:
            return str(exc)

    cases = [(seed, 0.2) for seed in range(8)] + [(8, 0.01)]
    got = [outcome(*c) for c in cases]
    monkeypatch.setattr(filtering, "SAFE", 0.0)
    want = [outcome(*c) for c in cases]
    assert sum("too far from its chart" in str(g) for g in got) == 8
    assert got == want
