"""What `rotcli plot` computes before drawing (no matplotlib): the M4 reduction, mark spans,
unwrapping, angular speed, sign flips and gaps, checked against brute force and scipy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as R

from rotcli.plot.decimate import Bins, m4_indices, spans, with_breaks
from rotcli.plot.series import angular_speed, gaps, sign_flips, unwrap_angles


def _brute_m4(x, y, bins):
    """Per pixel column: first, last, argmin, argmax (first of ties) and first NaN, by a loop."""
    col = bins.of(x)
    keep = set()
    for c in np.unique(col[col >= 0]):
        rows = np.flatnonzero(col == c)
        keep.update((rows[0], rows[-1]))
        yy = y[rows]
        fin = np.isfinite(yy)
        if fin.any():
            keep.add(rows[np.flatnonzero(yy == np.nanmin(yy))[0]])
            keep.add(rows[np.flatnonzero(yy == np.nanmax(yy))[0]])
        if (~fin).any():
            keep.add(rows[np.flatnonzero(~fin)[0]])
    return np.array(sorted(keep))


def test_m4_keeps_first_last_min_max_and_a_nan_per_column():
    rng = np.random.default_rng(3)
    n = 50_000
    x = np.cumsum(rng.uniform(0.5, 1.5, n))
    y = np.cumsum(rng.standard_normal(n))
    y[rng.integers(0, n, 40)] = np.nan
    y[1000:1400] = np.nan  # a whole stretch
    bins = Bins(x[0], x[-1], 300)
    keep = m4_indices(x, y, bins)
    assert np.array_equal(keep, _brute_m4(x, y, bins))
    assert keep.size <= 5 * 300
    assert keep[0] == 0 and keep[-1] == n - 1
    # the drawn range of each column is the data's
    col = bins.of(x)
    for c in (0, 17, 150, 299):
        rows = col == c
        sel = keep[col[keep] == c]
        assert np.nanmax(y[sel]) == np.nanmax(y[rows]) and np.nanmin(y[sel]) == np.nanmin(y[rows])


def test_m4_unsorted_x_and_short_series():
    rng = np.random.default_rng(4)
    x = rng.uniform(0, 100, 20_000)  # not increasing: rows are grouped by column
    y = rng.standard_normal(20_000)
    bins = Bins(0, 100, 200)
    assert np.array_equal(m4_indices(x, y, bins), _brute_m4(x, y, bins))
    xn = np.linspace(0, 100, 20_000)
    xn[[5, 700, 19_999]] = np.nan  # increasing, with rows that have no place on the axis
    assert np.array_equal(m4_indices(xn, y, bins), _brute_m4(xn, y, bins))
    short = np.arange(10.0)
    assert np.array_equal(m4_indices(short, short, bins), np.arange(10))
    xs = short.copy()
    xs[3] = np.nan  # no place on the axis
    assert 3 not in m4_indices(xs, short, bins)


def test_m4_points_per_line_bounded_at_two_million_rows():
    n = 2_000_000
    x = np.arange(n) / 1000.0
    y = np.sin(x) + 1e-3 * np.cos(x * 977.0)
    keep = m4_indices(x, y, Bins(x[0], x[-1], 1200))
    assert keep.size <= 4 * 1200


def test_spans_merge_and_have_a_minimum_width():
    x = np.arange(1000.0)
    bins = Bins(0, 1000, 100)  # 10 x units a column
    assert spans(x, np.array([], dtype=int), bins) == []
    one = spans(x, np.array([500]), bins)
    assert one == [(500.0, 10.0)]
    assert spans(x, np.array([500]), bins, pad=1) == [(490.0, 30.0)]
    # a million-row style run: rows 100..399 are one span; 405 touches it, 700 does not
    many = spans(x, np.r_[np.arange(100, 400), 405, 700], bins)
    assert many == [(100.0, 310.0), (700.0, 10.0)]
    # gaps are intervals to the next row; a wide one keeps its exact ends
    xg = np.r_[np.arange(10.0), 55.5 + np.arange(10.0)]
    g = spans(xg, np.array([9]), Bins(0, 65, 65), to_next=True)
    assert g == [(9.0, 46.5)]


def test_with_breaks_puts_nan_across_gaps():
    x = np.arange(10.0)
    y = x * 2
    keep = np.array([0, 2, 5, 9])
    xs, ys = with_breaks(keep, x, y, np.array([3]))  # the gap 3 -> 4 lies between kept rows 2 and 5
    assert np.array_equal(np.isnan(xs), [False, False, True, False, False])
    assert np.array_equal(xs[~np.isnan(xs)], x[keep])
    xs, _ = with_breaks(keep, x, y, np.array([], dtype=int))
    assert np.array_equal(xs, x[keep])


def test_unwrap_skips_nan_rows():
    deg = np.array([170.0, 179.0, np.nan, -175.0, -165.0, 170.0])[:, None]
    out = unwrap_angles(deg, degrees=True)
    assert np.isnan(out[2, 0])
    assert np.allclose(out[[0, 1, 3, 4, 5], 0], [170, 179, 185, 195, 170], rtol=0, atol=1e-12)
    rad = unwrap_angles(np.radians(deg), degrees=False)
    assert np.allclose(np.degrees(rad[[0, 1, 3, 4], 0]), [170, 179, 185, 195], rtol=0, atol=1e-12)


def test_angular_speed_matches_scipy_with_flips_and_tiny_steps():
    rng = np.random.default_rng(5)
    n = 2000
    rots = R.random(n, random_state=6)
    q = rots.as_quat(scalar_first=True)
    q[::3] *= -1  # sign flips do not change the angle between rows
    t = np.cumsum(rng.uniform(0.001, 0.02, n))
    mid, speed = angular_speed(q, t)
    ref = np.degrees((rots[1:] * rots[:-1].inv()).magnitude()) / np.diff(t)
    assert np.allclose(mid, 0.5 * (t[1:] + t[:-1]), rtol=0, atol=1e-15)
    assert np.allclose(speed, ref, rtol=1e-10, atol=0)
    # steps of 1e-10 rad: arccos(dot) would give 0, the atan2 form gives the angle
    tiny = R.from_rotvec(np.outer(np.arange(5) * 1e-10, [0, 0, 1])).as_quat(scalar_first=True)
    _, s = angular_speed(tiny, np.arange(5.0))
    assert np.allclose(s, np.degrees(1e-10), rtol=1e-6)


def test_angular_speed_nan_for_invalid_rows_and_bad_steps():
    q = np.tile([1.0, 0, 0, 0], (5, 1))
    valid = np.array([True, True, False, True, True])
    t = np.array([0.0, 1.0, 2.0, 2.0, 3.0])  # a repeated time
    _, s = angular_speed(q, t, valid)
    assert np.array_equal(np.isnan(s), [False, True, True, False])


def test_sign_flips_and_gaps():
    q = np.array([[1, 0, 0, 0], [-1, 0, 0, 0], [-1, 0, 0, 0], [np.nan] * 4, [1, 0, 0, 0], [1, 0, 0, 0.0]])
    valid = ~np.isnan(q).any(axis=1)
    assert sign_flips(q, valid).tolist() == [1]  # row 4 follows a NaN row: no flip counted
    t = np.r_[np.arange(10) * 0.01, 0.09 + 0.5 + np.arange(5) * 0.01]
    assert gaps(t).tolist() == [9]  # 0.5 s after steps of 0.01 s
    assert gaps(np.r_[t[:10], t[9] + 0.05]).tolist() == []  # 5x the median step is not a gap
    assert gaps(np.arange(2.0)).tolist() == []


@pytest.mark.parametrize("n", [0, 1])
def test_speed_of_tiny_tracks(n):
    mid, s = angular_speed(np.ones((n, 4)) / 2, np.arange(float(n)))
    assert mid.size == 0 and s.size == 0
