"""The fast paths of issue #27's speed work (rotcli/clean, kernels/clean.cl), each against an
independent oracle on inputs above the 1,024-row chunk floor."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import rotcli
from clean_util import angle_between, wander

RNG = np.random.default_rng(2027)


def _scipy_box(q, i, size):
    lo, hi = max(i - (size - 1) // 2, 0), min(i + size // 2 + 1, len(q))
    ok = np.all(np.isfinite(q[lo:hi]), axis=1)
    return Rotation.from_quat(q[lo:hi][ok], scalar_first=True).mean().as_quat(scalar_first=True)


@pytest.mark.parametrize("step, size", [(0.01, 5), (0.3, 25), (1.5, 7)])
def test_device_power_iteration_is_numpys_and_scipys(step, size):
    """kernels/clean.cl's window_means runs the power iteration of clean/common.py on the
    device: narrow windows (all rows converge there), wide ones and nearly uniform ones (rows
    the trace bound does not accept go to eigh on the host).  Box means: byte-identical to the
    NumPy path, and scipy's Rotation.mean to 1e-12 rad, on 1,500 rows with NaN rows.
    Planted bugs caught (the bytes differ): 7 steps instead of 8 in the kernel; every row
    accepted as done (no trace bound in the kernel)."""
    from conftest import get_converter

    conv = get_converter("opencl", "double")
    n = 1500
    t = np.arange(n) * 0.01
    q = wander(n, RNG, step=step)
    q[RNG.choice(n, 20, replace=False)] = np.nan
    ref = rotcli.moving_mean(t, q, "mean", size)
    got = rotcli.moving_mean(t, q, "mean", size, converter=conv)
    assert got.tobytes() == ref.tobytes()
    some = np.arange(0, n, 11)
    sc = np.array([_scipy_box(q, i, size) for i in some])
    assert angle_between(sc, got[some]).max() < 1e-12


# ------------------------------------------------------------------------------ --tare streamed

def _csv(path, t, q) -> str:
    import pyarrow as pa
    import pyarrow.csv as pacsv

    pacsv.write_csv(pa.table({"t": t, "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2], "qz": q[:, 3]}), path)
    return str(path)


def _quats(res) -> np.ndarray:
    import io

    from pyarrow import csv

    assert res.code == 0, res.err
    tab = csv.read_csv(io.BytesIO(res.out))
    return np.column_stack([tab.column(c).to_numpy() for c in ("qw", "qx", "qy", "qz")])


@pytest.fixture(scope="module")
def tare_track(tmp_path_factory):
    n = 3000
    t = np.arange(n) * 0.01
    q = wander(n, np.random.default_rng(8), step=0.03)
    q[[5, 2100, 2999]] = np.nan
    return t, q, _csv(tmp_path_factory.mktemp("tare") / "t.csv", t, q)


@pytest.mark.parametrize("window", ["20:25", "29.5:40"])
def test_streamed_tare_against_scipy_for_every_chunk_size(tare_track, window):
    """--tare alone streams once its window is read (rotcli/clean/streamtare.py): a window in
    the middle of 3,000 rows (the batches before it wait, the later ones stream) and one that
    ends after the track (everything waits): scipy's Rotation.mean of the window, then M^-1 R,
    to 1e-12 rad, byte-identical for --chunk-rows 1,024, 1,025, 1,777 and 5,000, on both engines.
    Planted bug caught: the batches released once the time passes START instead of END (the
    mean of a part of the window: 0.62 rad off scipy)."""
    from clirun import run

    t, q, src = tare_track
    start, end = (float(v) for v in window.split(":"))
    r = Rotation.from_quat(q[np.isfinite(q).all(axis=1)], scalar_first=True)
    tv = t[np.isfinite(q).all(axis=1)]
    m = r[(tv >= start) & (tv <= end)].mean()
    want = (m.inv() * r).as_quat(scalar_first=True)
    from conftest import _opencl_device_wanted

    dev = _opencl_device_wanted()
    outs = set()
    for device in ("numpy",) + ((str(dev),) if dev is not None else ()):
        for cs in (1024, 1025, 1777, 5000):
            res = run(["convert", src, "--to", "quat", "--tare", window, "--chunk-rows", str(cs), "--device", device])
            got = _quats(res)
            assert np.isnan(got[[5, 2100, 2999]]).all()
            ok = np.isfinite(q).all(axis=1)
            assert angle_between(got[ok], want).max() < 1e-12, (device, cs)
            outs.add((device, res.out))
    assert len({o for d, o in outs if d == "numpy"}) == 1 and len({o for d, o in outs if d != "numpy"}) <= 1


def test_streamed_tare_window_without_rows_names_the_whole_track(tare_track):
    """A window between two rows has no rows: the error names the whole track's span, as the
    whole-track path did (the batches wait to the end).  Planted bug caught: the waiting
    batches released at END without a valid row in the window (a different error, from a
    part of the track)."""
    from clirun import run

    res = run(["convert", tare_track[2], "--to", "quat", "--tare", "10.001:10.009", "--chunk-rows", "1024"])
    assert res.code == 1 and len(res.error_lines) == 1, res.err
    assert f"has no rows (the track spans [0.0, {float(tare_track[0][-1])!r}]" in res.error_lines[0], res.err


def test_streamed_tare_holds_only_its_window_within_the_memory_budget(tare_track, monkeypatch):
    """With memory for a part of the file only: a window near the start streams the file, a
    window at its end is refused (one line naming the window's end), as the whole track was.
    Planted bug caught: the upfront estimate of the whole file kept (the first refused too)."""
    from clirun import run

    monkeypatch.setenv("ROTCLI_MEMORY_AVAILABLE", "300000")
    src = tare_track[2]
    ok = run(["convert", src, "--to", "quat", "--tare", "0:1", "--chunk-rows", "1024"])
    assert ok.code == 0, ok.err
    late = run(["convert", src, "--to", "quat", "--tare", "29:30", "--chunk-rows", "1024"])
    assert late.code == 1 and len(late.error_lines) == 1, late.err
    assert "(up to the window's end) reads the whole file, over" in late.error_lines[0], late.err
    whole = run(["convert", src, "--to", "quat", "--tare", "0:1", "--despike", "1e6", "--chunk-rows", "1024"])
    assert whole.code == 1 and "reads the whole file, about" in whole.err, whole.err


def test_device_gaussian_weights_four_at_a_time(tmp_path):
    """window_means takes the gaussian's weights four at a time (a vector exp; the terms still
    added one by one): 1,500 uneven rows with NaN rows, windows of 5 to 40 rows (so every
    remainder of four) against the NumPy path (1e-14 rad: the device's exp) and scipy's
    weighted Rotation.mean (1e-12 rad), byte-identical for chunks of 1,024 and 1,025 rows.
    Planted bug caught: the second lane's weight used for the third term (7.7e-2 rad off)."""
    from conftest import get_converter

    conv = get_converter("opencl", "double")
    n = 1500
    t = np.cumsum(RNG.uniform(0.5, 1.5, n))
    q = wander(n, RNG)
    q[RNG.choice(n, 15, replace=False)] = np.nan
    for size in (0.6, 4.5):
        ref = rotcli.moving_mean(t, q, "gaussian", size)
        got = rotcli.moving_mean(t, q, "gaussian", size, converter=conv)
        ok = np.isfinite(got).all(axis=1)
        assert np.array_equal(ok, np.isfinite(ref).all(axis=1))
        assert angle_between(ref[ok], got[ok]).max() < 1e-14
        for i in range(3, n, 29):
            rows = np.flatnonzero((np.abs(t - t[i]) <= 4 * size) & np.isfinite(q).all(axis=1))
            w = np.exp(-0.5 * ((t[rows] - t[i]) / size) ** 2)
            want = Rotation.from_quat(q[rows], scalar_first=True).mean(weights=w).as_quat(scalar_first=True)
            assert angle_between(want[None], got[i:i + 1])[0] < 1e-12, (size, i)
        for cs in (1024, 1025):
            mm = rotcli.MovingMean("gaussian", size, converter=conv)
            parts = [mm.push(t[s:s + cs], q[s:s + cs]) for s in range(0, n, cs)] + [mm.finish()]
            assert np.concatenate(parts).tobytes() == got.tobytes(), (size, cs)


# ------------------------------------------------------------------------------ --despike streamed

def _oracle_glitches(t, q, limit_deg):
    """Row i is a glitch when both steps from its nearest valid rows are too fast and the
    neighbours agree (docs/clean.md), with scipy's rotation angles, row by row."""
    ok = np.flatnonzero(np.isfinite(q).all(axis=1))
    r = Rotation.from_quat(q[ok], scalar_first=True)
    lim = np.radians(limit_deg)
    out = np.zeros(len(t), dtype=bool)
    for j in range(1, len(ok) - 1):
        a, b, c = ok[j - 1], ok[j], ok[j + 1]
        s1 = (r[j - 1].inv() * r[j]).magnitude() / (t[b] - t[a])
        s2 = (r[j].inv() * r[j + 1]).magnitude() / (t[c] - t[b])
        across = (r[j - 1].inv() * r[j + 1]).magnitude() / (t[c] - t[a])
        out[b] = s1 > lim and s2 > lim and across <= lim
    return out


@pytest.fixture(scope="module")
def spiky(tmp_path_factory):
    """3,000 rows, two groups: glitches of 45 to 180 degrees planted in every 7th row (first
    group) and every 11th (second), NaN rows beside some of them, 30% sign flips."""
    rng = np.random.default_rng(31)
    n = 3000
    t = np.cumsum(rng.uniform(0.008, 0.012, n))
    groups = []
    for every, off in ((7, 3), (11, 5)):
        q = wander(n, rng, step=0.004)
        rows = np.arange(off, n - 1, every)
        bad = Rotation.from_rotvec(rng.normal(size=(rows.size, 3)))
        ang = rng.uniform(np.radians(45), np.pi, rows.size)
        bad = Rotation.from_rotvec(bad.as_rotvec() / np.linalg.norm(bad.as_rotvec(), axis=1)[:, None] * ang[:, None])
        q[rows] = (Rotation.from_quat(q[rows], scalar_first=True) * bad).as_quat(scalar_first=True)
        q[rows[::13] + 1] = np.nan
        groups.append(q)
    import pyarrow as pa
    import pyarrow.csv as pacsv

    cols = {"t": t}
    for prefix, q in zip(("", "b_"), groups):
        cols.update({f"{prefix}{c}": q[:, j] for j, c in enumerate(("qw", "qx", "qy", "qz"))})
    path = tmp_path_factory.mktemp("spiky") / "s.csv"
    pacsv.write_csv(pa.table(cols), path)
    return t, groups, str(path)


def test_streamed_despike_is_the_whole_tracks_for_every_chunk_size(spiky):
    """--despike alone streams (rotcli/clean/streamspike.py): on two groups with planted
    glitches and NaN rows beside some, the rejected rows (--mark) are the oracle's (scipy's
    angles, row by row) exactly, the other rows are the input's rotations (1e-15 rad), the
    warning counts and names the first glitch, and the output is byte-identical for
    --chunk-rows 1,024, 1,025, 1,777 and 5,000.  Planted bug caught: a batch's last valid row
    decided without its right neighbour (a glitch at a chunk's end kept: the outputs of the
    chunk sizes differ)."""
    import io

    from pyarrow import csv

    from clirun import run

    t, groups, src = spiky
    outs = set()
    for cs in (1024, 1025, 1777, 5000):
        res = run(["convert", src, "--to", "quat", "--despike", "300", "--mark", "--chunk-rows", str(cs),
                   "--device", "numpy"])
        assert res.code == 0, res.err
        outs.add(res.out)
    assert len(outs) == 1
    tab = csv.read_csv(io.BytesIO(res.out))
    for prefix, q in zip(("", "b_"), groups):
        want = _oracle_glitches(t, q, 300)
        marks = np.array(tab.column(f"{prefix}mark").to_pylist())
        assert np.array_equal(marks == "rejected", want)
        assert np.array_equal(marks == "gap", ~np.isfinite(q).all(axis=1))
        got = np.column_stack([tab.column(f"{prefix}{c}").to_numpy() for c in ("qw", "qx", "qy", "qz")])
        keep = marks == "key"
        assert np.isnan(got[~keep]).all()
        assert angle_between(got[keep], q[keep]).max() < 1e-15
        first = int(np.flatnonzero(want)[0])
        assert f"{int(want.sum())} row(s) rejected as single-sample glitches (first: row {first + 1}, " \
               f"time {float(t[first])!r})" in res.err, res.err


# ------------------------------------------------------------------------------ --fill near keys

@pytest.mark.parametrize("engine", ["numpy", "opencl"])
def test_fill_from_the_keys_near_its_gaps_is_resample_of_every_key(engine, monkeypatch):
    """A few rows to fill resample from the keys around them only (clean/gaps.py _near_keys):
    3,000 rows of 0.3 rad steps (keys far apart disagree in sign), 30% sign flips, unnormalised
    keys, 1% missing rows (the first and last among them), 12 rejected rows: the filled rows
    are the bytes of rotcli.resample of every key, squad and slerp, with and without --max-gap;
    slerp also against scipy's Slerp (1e-12 rad).
    Planted bug caught: the result's sign not set back across the runs of kept keys (38 of 85
    rows negated, measured on 20,000 rows)."""
    from scipy.spatial.transform import Slerp

    from conftest import get_converter
    from rotcli.clean import gaps

    conv = get_converter(engine, "double")
    rng = np.random.default_rng(29)
    n = 3000
    t = np.cumsum(rng.uniform(0.005, 0.015, n))
    q = wander(n, rng, step=0.3) * rng.uniform(0.5, 2.0, n)[:, None]
    missing = rng.random(n) < 0.01
    missing[[0, 1, n - 1]] = True
    q_in = q.copy()
    q_in[missing] = np.nan
    rej = np.zeros(n, dtype=bool)
    rej[rng.choice(np.flatnonzero(~missing), 12, replace=False)] = True
    key = ~missing & ~rej
    todo = np.flatnonzero(~key)
    taken = []
    near = gaps._near_keys
    monkeypatch.setattr(gaps, "_near_keys", lambda *a: taken.append(near(*a)) or taken[-1])
    for method in ("squad", "slerp"):
        for gap in (None, 0.05):
            out, marks = rotcli.fill(t, q_in, method, max_gap=gap, rejected=rej, converter=conv)
            ref = rotcli.resample(t[key], q[key], t[todo], method=method, extrapolate="nan", max_gap=gap,
                                  converter=conv)
            assert taken[-1] is not None and taken[-1][0].size < key.sum() / 2
            assert out[todo].tobytes() == ref.tobytes(), (method, gap)
            assert np.isnan(out[[0, 1, n - 1]]).all()
    inner = np.isfinite(out[todo, 0])
    ss = Slerp(t[key], Rotation.from_quat(q[key], scalar_first=True))
    assert angle_between(ss(t[todo][inner]).as_quat(scalar_first=True), out[todo][inner]).max() < 1e-12
