"""Glitch rejection and gap filling (rotcli/clean/glitches.py, gaps.py): planted glitches in
clean real tracks, filled rows against resample and scipy's Slerp, exact marks."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

import rotcli
from conftest import get_converter
from rotcli.errors import RotcliUsageError
from clean_util import angle_between, export_tracks, opensense_tracks, real_tracks

RNG = np.random.default_rng(270)


def _plant(q, rows, lo_deg=45.0):
    """Rotate the given rows by random rotations of 45..180 degrees, and flip the sign of a
    random 30% of all rows (sign flips are not glitches)."""
    bad = q.copy()
    ang = np.radians(RNG.uniform(lo_deg, 180.0, rows.size))
    ax = RNG.normal(size=(rows.size, 3))
    ax /= np.linalg.norm(ax, axis=1)[:, None]
    kick = Rotation.from_rotvec(ax * ang[:, None])
    bad[rows] = (Rotation.from_quat(q[rows], scalar_first=True) * kick).as_quat(scalar_first=True)
    bad[RNG.random(len(q)) < 0.3] *= -1
    return bad


def _check_track(t, q, limit, expected):
    """No false positive on the clean track (sign flips added), every planted glitch found."""
    flipped = q * np.where(RNG.random(len(q)) < 0.3, -1.0, 1.0)[:, None]
    _, mask, count, first = rotcli.despike(t, flipped, limit)
    assert count == 0 and first is None and not mask.any()
    rows = np.arange(3, len(q) - 2, 7)
    assert rows.size == expected
    _, mask, count, first = rotcli.despike(t, _plant(q, rows), limit)
    assert count == expected and first == 3
    assert np.array_equal(np.flatnonzero(mask), rows)
    return mask


def test_planted_glitches_in_the_opensense_imus():
    """8 IMUs x 100 rows at 100 Hz (fastest real step 67 deg/s), limit 300 deg/s: 14 glitches
    planted in each, 112 in all, every one found, and none on the clean tracks.
    Planted bug caught: the quaternions' sphere angle instead of the rotation angle (q and -q
    apart by 360 degrees) takes the 30% sign flips for glitches."""
    total = 0
    for name, (t, q) in opensense_tracks().items():
        total += _check_track(t, q, 300.0, 14).sum()
    assert total == 112


def test_planted_glitches_in_the_exports():
    """The quaternion exports of tests/data/exports (20 to 40 rows each): 5 + 4 + 5 + 4 + 3 = 21
    glitches planted, all found, none on the clean files."""
    expected = {"tumvi": 5, "ros1_imu": 4, "px4": 5, "ios_coremotion": 4, "ros2": 3}
    tracks = export_tracks()
    for name, (t, q, limit) in tracks.items():
        _check_track(t, q, limit, expected[name])
    assert sum(expected.values()) == 21
    # the limit of the rule: TUM-VI's row 30 follows a 1 s dropout, so a 57-degree glitch there
    # implies only 57 deg/s from that side and is kept (say so in docs/clean.md)
    t, q, limit = tracks["tumvi"]
    assert np.flatnonzero(np.diff(t) > 0.5).tolist() == [29]
    bad = q.copy()
    bad[30] = (Rotation.from_quat(q[30], scalar_first=True) * Rotation.from_rotvec([0, 0, 1.0])).as_quat(scalar_first=True)
    assert rotcli.despike(t, bad, limit)[2] == 0


def test_planted_glitches_in_the_real_tracks():
    """EuRoC (2,000 rows, 200 Hz, limit 200 deg/s): 285 planted; TUM (3,000 rows, limit
    500 deg/s): 428; iOS fall (3,000 rows, limit 3,000 deg/s): 428; all found, no false
    positive.  The filled glitches come back within 1.2 degrees of the clean rows."""
    expected = {"euroc": 285, "tum": 428, "ios": 428}
    tracks = real_tracks()
    for name, (t, q, limit) in tracks.items():
        _check_track(t, q, limit, expected[name])
    t, q, limit = tracks["euroc"]
    rows = np.arange(3, len(q) - 2, 7)
    cleaned, mask, _, _ = rotcli.despike(t, _plant(q, rows), limit)
    filled, marks = rotcli.fill(t, cleaned, "squad", rejected=mask)
    assert (marks == "rejected").sum() == 285 and (marks == "key").sum() == 2000 - 285
    assert np.degrees(angle_between(filled[rows], q[rows])).max() < 1.2


def test_neighbours_that_disagree_are_not_a_glitch():
    """Two bad rows in a row, and a real fast turn, stay (they are not single-sample glitches)."""
    a = np.zeros(20)
    a[8:10] = 1.0  # two rows off
    a[14:] = 1.5  # a step that stays
    q = np.column_stack([np.cos(a), 0 * a, 0 * a, np.sin(a)])
    _, mask, count, _ = rotcli.despike(np.arange(20) / 100.0, q, 100.0)
    assert count == 0
    for bad in (0, -5, "fast", float("nan")):
        with pytest.raises(RotcliUsageError, match="DEG_PER_S must be a positive angular speed"):
            rotcli.despike(np.arange(20.0), q, bad)
    for bad in (0, -1, "long"):
        with pytest.raises(RotcliUsageError, match="--max-gap: must be a positive time"):
            rotcli.fill(np.arange(20.0), q, max_gap=bad)


@pytest.mark.parametrize("engine", ["numpy", "opencl"])
@pytest.mark.parametrize("method", ["slerp", "squad"])
def test_filled_rows_are_resample_of_the_same_keys(method, engine):
    """3,000 rows with 400 NaN rows, 60 rejected rows and a 0.5 s hole: the filled rows are the bytes
    of rotcli.resample of the keys at those times, on both engines (double); slerp against
    scipy's Slerp to 1e-12 rad.
    Planted bug caught: rejected rows kept as keys (the glitch interpolated from itself)."""
    n = 3000
    t = np.cumsum(RNG.uniform(0.005, 0.015, n))
    q = Rotation.from_rotvec(np.cumsum(RNG.normal(0, 0.03, (n, 3)), axis=0)).as_quat(scalar_first=True)
    q[RNG.random(n) < 0.3] *= -1
    missing = RNG.random(n) < 0.13
    missing[[0, 1]] = False
    missing[1500:1550] = True
    q_in = q.copy()
    q_in[missing] = np.nan
    rej = np.zeros(n, dtype=bool)
    rej[RNG.choice(np.flatnonzero(~missing[:-1]), 60, replace=False)] = True
    q_in[rej] = [0.0, 1.0, 0.0, 0.0]  # what the rejected rows held: not keys
    conv = get_converter(engine, "double")
    out, marks = rotcli.fill(t, q_in, method, max_gap=0.3, rejected=rej, converter=conv)
    key = ~missing & ~rej
    todo = np.flatnonzero(~key)
    ref = rotcli.resample(t[key], q[key], t[todo], method=method, extrapolate="nan", max_gap=0.3, converter=conv)
    assert out[todo].tobytes() == ref.tobytes()
    assert out[key].tobytes() == q[key].tobytes()
    hole = (t > t[1499]) & (t < t[1550])
    assert np.isnan(out[hole]).all() and np.all(marks[hole & ~rej] == "gap")
    inner = np.isfinite(out[todo, 0])
    if method == "slerp":
        ss = Slerp(t[key], Rotation.from_quat(q[key], scalar_first=True))
        assert angle_between(ss(t[todo][inner]).as_quat(scalar_first=True), out[todo][inner]).max() < 1e-12


def test_marks_are_exact():
    """Every mark of a hand-made track.  Planted bug caught: rejected rows marked 'filled'."""
    a = np.array([np.nan, 0.0, np.nan, 0.2, 9.9, 0.4, np.nan, np.nan, np.nan, np.nan, 1.0, 9.9, 1.2, np.nan])
    q = np.column_stack([np.cos(a), 0 * a, 0 * a, np.sin(a)])
    rej = np.zeros(a.size, dtype=bool)
    rej[[4, 11]] = True
    out, marks = rotcli.fill(np.arange(a.size, dtype=float), q, "slerp", max_gap=3.0, rejected=rej)
    assert marks.tolist() == ["gap", "key", "filled", "key", "rejected", "key", "gap", "gap", "gap", "gap",
                              "key", "rejected", "key", "gap"]
    half = np.arctan2(out[:, 3], out[:, 0])
    exp = [np.nan, 0.0, 0.1, 0.2, 0.3, 0.4, np.nan, np.nan, np.nan, np.nan, 1.0, 1.1, 1.2, np.nan]
    np.testing.assert_allclose(half, exp, rtol=0, atol=1e-15)
    _, marks = rotcli.fill(np.arange(a.size, dtype=float), q, "slerp", rejected=rej)
    assert marks[6:10].tolist() == ["filled"] * 4  # no max_gap: the long gap is filled too
