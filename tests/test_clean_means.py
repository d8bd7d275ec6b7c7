"""Chordal means (rotcli/clean/means.py) against scipy's Rotation.mean, window by window."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import rotcli
from rotcli.errors import RotcliError, RotcliUsageError
from clean_util import angle_between, wander

RNG = np.random.default_rng(27)


def _scipy_window(t, q, i, kind, size):
    n = len(t)
    if kind == "mean":
        lo, hi = max(i - (size - 1) // 2, 0), min(i + size // 2 + 1, n)
        w = np.ones(hi - lo)
    else:
        rows = np.flatnonzero(np.abs(t - t[i]) <= 4 * size)
        lo, hi = rows[0], rows[-1] + 1
        w = np.exp(-0.5 * ((t[lo:hi] - t[i]) / size) ** 2)
    ok = np.all(np.isfinite(q[lo:hi]), axis=1)
    return Rotation.from_quat(q[lo:hi][ok], scalar_first=True).mean(weights=w[ok]).as_quat(scalar_first=True)


@pytest.mark.parametrize("kind,size", [("mean", 1), ("mean", 4), ("mean", 9), ("gaussian", 1.5)])
def test_moving_mean_is_scipys_mean_of_each_window(kind, size):
    """Every window's mean against scipy's Rotation.mean(weights=...), on 2,000 uneven rows with
    sign flips and NaN rows.  Planted bug caught: the offsets' range stopping one short
    (range(lo, hi - 1)) drops each window's last row: errors of 9e-2 rad."""
    n = 2000
    t = np.cumsum(RNG.uniform(0.5, 1.5, n))
    q = wander(n, RNG)
    q[RNG.choice(n, 40, replace=False)] = np.nan
    m = rotcli.moving_mean(t, q, kind, size)
    ok = np.all(np.isfinite(q), axis=1)
    has = np.all(np.isfinite(m), axis=1)
    assert np.array_equal(has, ok) if size == 1 else has.all()  # mean:1 keeps the NaN rows NaN
    assert np.abs(np.linalg.norm(m[has], axis=1) - 1).max() < 1e-15
    ref = np.array([_scipy_window(t, q, i, kind, size) for i in np.flatnonzero(has)])
    err = angle_between(ref, m[has])
    assert err.max() < 1e-12, err.max()
    assert np.all(np.einsum("ij,ij->i", m[ok], q[ok]) >= 0)  # signed like the row


@pytest.mark.parametrize("kind,size", [("mean", 5), ("mean", 8), ("gaussian", 3.0)])
def test_streaming_is_byte_identical_for_every_chunk_size(kind, size):
    """MovingMean in chunks of 1 .. 5,000 rows gives the bytes of the whole-track call (3,000 rows,
    above the 1,024-row chunk floor; chunks of 1 and 2 rows on its first 400, which is where
    their time goes).  Planted bug caught: a row written one row (or one second) before its
    window is complete changes the rows at chunk boundaries."""
    n = 3000
    t = np.cumsum(RNG.uniform(0.2, 1.8, n))
    q = wander(n, RNG)
    q[RNG.choice(n, 30, replace=False)] = np.nan
    for rows, sizes in ((400, (1, 2, 7)), (n, (7, 1000, 1024, 1025, 2999, 5000))):
        whole = rotcli.moving_mean(t[:rows], q[:rows], kind, size).tobytes()
        for cs in sizes:
            mm = rotcli.MovingMean(kind, size)
            parts = [mm.push(t[s:min(s + cs, rows)], q[s:min(s + cs, rows)]) for s in range(0, rows, cs)]
            assert np.concatenate(parts + [mm.finish()]).tobytes() == whole, (rows, cs)


def test_a_window_without_valid_rows_is_nan():
    q = np.tile([1.0, 0, 0, 0], (10, 1))
    q[3:7] = np.nan
    m = rotcli.moving_mean(np.arange(10.0), q, "mean", 3)
    assert np.isnan(m[4:6]).all() and np.isfinite(m[[0, 1, 2, 3, 6, 7, 8, 9]]).all()


@pytest.mark.parametrize("size", [0, -1, 2.5, "x"])
def test_n_below_one_is_a_usage_error(size):
    with pytest.raises(RotcliUsageError, match="mean:.*N must be a whole number of rows >= 1"):
        rotcli.moving_mean(np.arange(3.0), np.tile([1.0, 0, 0, 0], (3, 1)), "mean", size)
    for bad in (0, -1.0, "wide"):
        with pytest.raises(RotcliUsageError, match="gaussian.*SECONDS must be a positive time"):
            rotcli.MovingMean("gaussian", bad)


def test_track_mean_and_spread_against_scipy():
    """rotation_mean with weights and a window against scipy's Rotation.mean, the spread against
    the angles written out.  Planted bug caught: an unweighted rms with weights given (0.2600 for 0.2618 rad)."""
    n = 1500
    t = np.arange(n) * 0.01
    q = wander(n, RNG, step=0.02)
    w = RNG.uniform(0, 2, n)
    m, rms, mx, count = rotcli.rotation_mean(q, w, t, (3.0, 9.5))
    sel = (t >= 3.0) & (t <= 9.5)
    ref = Rotation.from_quat(q[sel], scalar_first=True).mean(weights=w[sel])
    assert count == sel.sum() == 651
    assert angle_between(ref.as_quat(scalar_first=True)[None], m[None])[0] < 1e-12
    ang = (ref.inv() * Rotation.from_quat(q[sel], scalar_first=True)).magnitude()
    assert abs(rms - np.sqrt(np.sum(w[sel] * ang**2) / np.sum(w[sel]))) < 1e-12
    assert abs(mx - ang.max()) < 1e-12
    m2, rms2, _, _ = rotcli.rotation_mean(q)
    ref2 = Rotation.from_quat(q, scalar_first=True).mean()
    assert angle_between(ref2.as_quat(scalar_first=True)[None], m2[None])[0] < 1e-12
    assert abs(rms2 - np.sqrt(np.mean((ref2.inv() * Rotation.from_quat(q, scalar_first=True)).magnitude() ** 2))) < 1e-12


def test_track_means_per_track():
    n = 1200
    q = wander(n, RNG)
    lab = np.array(["b", "a", "c"])[RNG.integers(0, 3, n)]
    lab[0] = "c"
    out = rotcli.track_means(lab, q)
    first = {}
    for i, v in enumerate(lab):
        first.setdefault(v, i)
    assert [o[0] for o in out] == sorted(first, key=first.get)  # tracks in the order of their first row
    for name, m, rms, mx, count in out:
        sel = lab == name
        ref = Rotation.from_quat(q[sel], scalar_first=True).mean()
        assert count == sel.sum()
        assert angle_between(ref.as_quat(scalar_first=True)[None], m[None])[0] < 1e-12


def test_windows_outside_or_empty_are_clear_errors():
    t = np.arange(100) * 0.01
    q = wander(100, RNG)
    with pytest.raises(RotcliError, match=r"--window 5.0:6.0 is outside the track: the track spans \[0.0, 0.99\]"):
        rotcli.rotation_mean(q, times=t, window=(5, 6))
    with pytest.raises(RotcliError, match="has no rows"):
        rotcli.rotation_mean(q, times=t, window=(0.101, 0.109))
    with pytest.raises(RotcliUsageError, match="START must not be after END"):
        rotcli.rotation_mean(q, times=t, window=(0.5, 0.2))
    with pytest.raises(RotcliError, match="track 'x': .*outside the track"):
        rotcli.track_means(np.array(["x"] * 100), q, times=t, window=(5, 6))


def test_doc_examples_run():
    import doctest
    import importlib

    for name in ("means", "filtering", "glitches", "gaps", "taring"):
        res = doctest.testmod(importlib.import_module(f"rotcli.clean.{name}"))
        assert res.failed == 0 and res.attempted > 0, name


def test_the_clean_api_keeps_import_rotcli_cheap():
    """import rotcli and every clean name resolve without scipy, pandas or OpenCL (scipy comes
    on the first lowpass call only)."""
    import subprocess
    import sys

    code = ("import sys, rotcli\n"
            "fs = [getattr(rotcli, n) for n in ('lowpass', 'moving_mean', 'MovingMean', 'despike', 'fill',"
            " 'rotation_mean', 'track_means', 'tare')]\n"
            "heavy = [m for m in ('scipy', 'pandas', 'pyarrow', 'pyopencl') if m in sys.modules]\n"
            "assert not heavy, heavy\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=str(__import__("pathlib").Path(__file__).parents[1]))
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("kind,size", [("mean", 6), ("gaussian", 2.0)])
def test_opencl_window_sums_against_numpy_and_scipy(kind, size):
    """kernels/clean.cl's window sums (double): the box means are NumPy's to the bit, the
    gaussian's within 1e-14 rad (measured 1.7e-15: the device's exp differs by ulps), and
    scipy's Rotation.mean to 1e-12 rad; the streamed form on the device is byte-identical for
    every chunk size (3,000 rows).  Planted bug caught: the kernel's loop stopping at hi - 1
    (2.5e-2 rad)."""
    from conftest import get_converter

    conv = get_converter("opencl", "double")
    n = 3000
    t = np.cumsum(RNG.uniform(0.5, 1.5, n))
    q = wander(n, RNG)
    q[RNG.choice(n, 30, replace=False)] = np.nan
    ref = rotcli.moving_mean(t, q, kind, size)
    got = rotcli.moving_mean(t, q, kind, size, converter=conv)
    if kind == "mean":
        assert got.tobytes() == ref.tobytes()
    assert angle_between(ref, got).max() < 1e-14
    some = np.arange(0, n, 37)
    sc = np.array([_scipy_window(t, q, i, kind, size) for i in some])
    assert angle_between(sc, got[some]).max() < 1e-12
    for cs in (1, 1024, 1777):
        mm = rotcli.MovingMean(kind, size, converter=conv)
        parts = [mm.push(t[s:s + cs], q[s:s + cs]) for s in range(0, n, cs)] + [mm.finish()]
        assert np.concatenate(parts).tobytes() == got.tobytes(), cs


@pytest.mark.parametrize("step, size", [(0.01, 5), (0.3, 25), (1.5, 7)])
def test_power_iteration_or_eigh_is_scipys_mean(step, size):
    """The top eigenvector (clean/common.py): power iteration where the trace bound proves it
    converged, eigh elsewhere.  Narrow windows (0.01 rad steps), wide ones (0.3 rad steps over
    25 rows) and nearly uniform ones (1.5 rad steps): scipy's Rotation.mean to 1e-12 rad, and
    each row the same as numpy's eigh of the same sums to 1e-14.
    Planted bug caught: every row accepted after the 8 steps (no bound): off by 5.7e-5 rad
    (0.3 rad steps) and 1.45 rad (1.5 rad steps)."""
    from rotcli.clean.common import _top_eigvec
    from rotcli.clean.means import _window_k, _windows

    n = 400
    t = np.arange(n) * 0.01
    q = wander(n, RNG, step=step)
    got = rotcli.moving_mean(t, q, "mean", size)
    some = np.arange(0, n, 7)
    sc = np.array([_scipy_window(t, q, i, "mean", size) for i in some])
    assert angle_between(sc, got[some]).max() < 1e-12
    lo, hi = _windows(t, "mean", size)
    k = _window_k(t, q, np.ones(n, dtype=bool), np.arange(n), lo, hi, "mean", size)
    _, vec = np.linalg.eigh(k)
    assert angle_between(_top_eigvec(k, q), vec[:, :, -1]).max() < 1e-14
