"""The clean options of convert and resample and the `rotcli mean` verb (issue #27, docs/clean.md),
through the CLI in-process, against oracles written here (scipy's sosfiltfilt, Rotation.mean,
Slerp, np.interp).  One case per option runs above the 1,024-row chunk floor."""

from __future__ import annotations

import io
import math
import sys

import numpy as np
import pandas as pd
import pytest
from scipy.signal import butter, sosfiltfilt
from scipy.spatial.transform import Rotation, Slerp

import rotcli
from clean_util import REAL, angle_between, wander
from clirun import run

RNG = np.random.default_rng(2727)
QC = ["qw", "qx", "qy", "qz"]


def _device(engine: str) -> str:
    """--device of an engine: numpy, or the machine's OpenCL device (a skip without one)."""
    if engine == "numpy":
        return "numpy"
    from conftest import _opencl_device_wanted

    dev = _opencl_device_wanted()
    if dev is None:
        pytest.skip("no OpenCL device on this machine")
    return str(dev)


def _write(path, cols: dict) -> str:
    """A CSV of the given columns (floats as their shortest round-trip text, NaN as 'nan')."""
    names = list(cols)
    n = len(next(iter(cols.values())))
    with open(path, "w") as f:
        f.write(",".join(names) + "\n")
        for i in range(n):
            f.write(",".join(repr(float(cols[c][i])) if np.asarray(cols[c]).dtype.kind == "f" else str(cols[c][i])
                             for c in names) + "\n")
    return str(path)


def _track(path, t, q, tname="t", **more) -> str:
    return _write(path, {tname: t, **{c: q[:, j] for j, c in enumerate(QC)}, **more})


def _out(res) -> pd.DataFrame:
    assert res.code == 0, res.err
    from pyarrow import csv

    return csv.read_csv(io.BytesIO(res.out)).to_pandas()  # exact doubles


def _q(df, prefix="") -> np.ndarray:
    return df[[prefix + c for c in QC]].to_numpy()


def _axis_track(n, rate, rng, flips=0.3):
    """A rotation about a fixed random axis: (t, q, axis, angle)."""
    t = np.arange(n) / rate
    ang = 2.0 * np.sin(1.3 * t) + 0.05 * rng.standard_normal(n)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    q = Rotation.from_rotvec(ang[:, None] * axis).as_quat(scalar_first=True)
    q[rng.random(n) < flips] *= -1
    return t, q, axis, ang


# ------------------------------------------------------------------------------ --smooth lowpass

def test_lowpass_is_sosfiltfilt_of_the_angle_in_chunks(tmp_path):
    """1,500 rows at 200 Hz about a fixed axis (30% sign flips), chunks of 1,024: the output is
    scipy's sosfiltfilt of the angle (order 4, 6 Hz) to 1e-12 rad, unit quaternions.
    Planted bug caught: parse_smooth ignoring ORDER (always 2)."""
    t, q, axis, ang = _axis_track(1500, 200.0, RNG)
    src = _track(tmp_path / "a.csv", t, q)
    runs = [run(["convert", src, "--to", "quat", "--smooth", "lowpass:6:4", "--chunk-rows", str(c),
                 "--device", "numpy"]) for c in (1024, 1300)]
    assert runs[0].out == runs[1].out  # read whole, written in the input's chunks: the same bytes
    df = _out(runs[0])
    sos = butter(4, 6.0, fs=200.0, output="sos")
    want = Rotation.from_rotvec(sosfiltfilt(sos, ang)[:, None] * axis).as_quat(scalar_first=True)
    got = _q(df)
    assert np.abs(np.linalg.norm(got, axis=1) - 1).max() < 1e-15
    assert angle_between(got, want).max() < 1e-12
    assert np.array_equal(df["t"].to_numpy(), t)


def test_resample_smooth_runs_on_the_new_grid(tmp_path):
    """Jittered input times in milliseconds; `resample --rate 100 --smooth lowpass:4` is
    sosfiltfilt of the angle of the plain resample's output (the new, uniform grid), 1e-12 rad;
    convert of the jittered file is the usage error that suggests resample.
    Planted bug caught: the time column's unit not applied (ms taken as s: rate 0.1 Hz, so
    the cutoff is above Nyquist, exit 2)."""
    n = 400
    t = (np.arange(n) + RNG.uniform(-0.2, 0.2, n)) * 10.0  # ms
    ang = np.sin(t / 300.0) + 0.02 * RNG.standard_normal(n)
    q = Rotation.from_rotvec(ang[:, None] * [0.0, 0.6, 0.8]).as_quat(scalar_first=True)
    src = _track(tmp_path / "j.csv", t, q, tname="time_ms")
    base = ["resample", src, "--time", "time_ms", "--rate", "100", "--method", "slerp", "--to", "quat",
            "--start", "10", "--end", "3980", "--device", "numpy"]
    plain = _out(run(base))
    smooth = _out(run(base + ["--smooth", "lowpass:4"]))
    a = Rotation.from_quat(_q(plain), scalar_first=True).as_rotvec() @ np.array([0.0, 0.6, 0.8])
    want = Rotation.from_rotvec(sosfiltfilt(butter(2, 4.0, fs=100.0, output="sos"), a)[:, None] * [0.0, 0.6, 0.8])
    assert angle_between(_q(smooth), want.as_quat(scalar_first=True)).max() < 1e-12
    bad = run(["convert", src, "--to", "quat", "--smooth", "lowpass:4", "--time", "time_ms"])
    assert bad.code == 2 and "uniform time steps" in bad.err and "rotcli resample --rate" in bad.err


# ------------------------------------------------------------------------------ --smooth mean / gaussian

@pytest.mark.parametrize("smooth", ["mean:5", "gaussian:0.03"])
def test_moving_means_are_rotation_mean_over_each_window(tmp_path, smooth):
    """300 rows at uneven times in ms (NaN rows, sign flips), --pre euler first: each row is
    scipy's Rotation.mean(weights=...) of its window of the framed rotations, 1e-12 rad.
    Planted bug caught (gaussian case): TrackTimes ignoring the unit (ms read as s)."""
    n = 300
    t = np.cumsum(RNG.uniform(5.0, 15.0, n))  # ms
    q = wander(n, RNG, step=0.08)
    q[[40, 41, 150]] = np.nan
    src = _track(tmp_path / "m.csv", t, q, tname="time_ms")
    pre = Rotation.from_euler("ZYX", [30, -10, 5], degrees=True)
    df = _out(run(["convert", src, "--to", "quat", "--smooth", smooth, "--pre", "euler:ZYX:deg=30,-10,5",
                   "--device", "numpy"]))
    framed = pre * Rotation.from_quat(np.nan_to_num(q, nan=1.0), scalar_first=True)
    ok = np.isfinite(q).all(axis=1)
    kind, size = smooth.split(":")
    want = np.empty((n, 4))
    for i in range(n):
        if kind == "mean":
            rows = np.arange(max(0, i - 2), min(n, i + 3))
            w = np.ones(rows.size)
        else:
            s = float(size)
            rows = np.flatnonzero(np.abs(t - t[i]) / 1000 <= 4 * s)
            w = np.exp(-0.5 * ((t[rows] - t[i]) / 1000 / s) ** 2)
        rows, w = rows[ok[rows]], w[ok[rows]]
        want[i] = framed[rows].mean(weights=w).as_quat(scalar_first=True) if ok[i] else np.nan
    got = _q(df)
    assert np.array_equal(np.isnan(got).any(axis=1), ~ok)  # smoothing fills no missing row
    assert angle_between(got[ok], want[ok]).max() < 1e-12


@pytest.mark.parametrize("engine", ["numpy", "opencl"])
def test_gaussian_streams_byte_identical_for_every_chunk_rows(tmp_path, engine):
    """3,000 rows, --smooth gaussian:0.05 --mark, Parquet-free CSV: the same bytes for chunks of
    1,024, 1,025, 1,777 and 5,000 rows, and the rows are rotcli.moving_mean of the whole track
    (NumPy, 1e-12 rad), on both engines (OpenCL: the window sums in kernels/clean.cl).
    Planted bug caught: the moving means finished at every batch (windows cut at the chunk edges)."""
    n = 3000
    t = np.cumsum(RNG.uniform(0.008, 0.012, n))
    q = wander(n, RNG)
    q[1500] = np.nan
    src = _track(tmp_path / "g.csv", t, q, px=RNG.normal(size=n))
    outs = [run(["convert", src, "--to", "euler:ZYX", "--smooth", "gaussian:0.05", "--mark", "--chunk-rows", str(c),
                 "--device", _device(engine), "--precision", "double"]) for c in (1024, 1025, 1777, 5000)]
    assert all(o.code == 0 for o in outs), outs[0].err
    assert len({o.out for o in outs}) == 1
    df = _out(outs[0])
    want = rotcli.moving_mean(t - t[0], q, "gaussian", 0.05)
    e = df[["Z1", "Y2", "X3"]].to_numpy()
    assert np.isnan(e[1500]).all() and np.isfinite(np.delete(e, 1500, axis=0)).all()
    got = Rotation.from_euler("ZYX", np.delete(e, 1500, axis=0)).as_quat(scalar_first=True)
    assert angle_between(got, np.delete(want, 1500, axis=0)).max() < 1e-12
    assert df["mark"].tolist() == ["key"] * 1500 + ["gap"] + ["key"] * 1499


# ------------------------------------------------------------------------------ --despike / --fill / --mark

@pytest.mark.parametrize("engine", ["numpy", "opencl"])
def test_filled_rows_equal_resample_of_the_same_keys(tmp_path, engine):
    """1,200 rows at uneven times with NaN runs, chunks of 1,024: squad-filled rows are
    rotcli.resample of the keys (the same doubles), slerp-filled rows scipy's Slerp (1e-12
    rad), keys untouched, and the px column of the filled rows np.interp of the keys' (1e-12).
    Planted bug caught: interpolate_others at the row numbers instead of the times."""
    n = 1200
    t = np.cumsum(RNG.uniform(0.005, 0.015, n))
    q = wander(n, RNG)
    miss = np.zeros(n, dtype=bool)
    for s in (5, 300, 1020, 1100):
        miss[s:s + 4] = True
    q[miss] = np.nan
    px = np.cumsum(RNG.normal(size=n))
    src = _track(tmp_path / "f.csv", t, q, px=px)
    keys = ~miss
    dev = ["--device", _device(engine), "--precision", "double"]
    squad = _out(run(["convert", src, "--to", "quat", "--fill", "squad", "--chunk-rows", "1024"] + dev))
    got = _q(squad)
    want = rotcli.resample(t[keys], got[keys], t[miss], method="squad", device=dev[1], precision="double")
    assert np.array_equal(got[miss], want)
    assert angle_between(got[keys], q[keys]).max() < 1e-15  # the keys: the input's rows, normalised
    slerp = _out(run(["convert", src, "--to", "quat", "--fill", "slerp"] + dev))
    ref = Slerp(t[keys], Rotation.from_quat(q[keys], scalar_first=True))(t[miss]).as_quat(scalar_first=True)
    assert angle_between(_q(slerp)[miss], ref).max() < 1e-12
    assert np.abs(squad["px"].to_numpy()[miss] - np.interp(t[miss], t[keys], px[keys])).max() < 1e-12
    assert np.array_equal(squad["px"].to_numpy()[keys], px[keys])


def test_marks_are_exact(tmp_path):
    """A glitch (row 10), a short dropout (rows 15-16), a long one (20-24, over --max-gap), a
    missing first row: key/filled/rejected/gap exactly, the warning counts 1 glitch and names
    row 11; the glitch row is filled, the long gap and the first row stay NaN through
    --smooth mean:3 (smoothing fills nothing).
    Planted bugs caught: --fill not told the rejected rows (the glitch row marked filled);
    clean_track's smoothing without keep_missing (the gap's edge rows get a mean)."""
    n = 40
    t = np.arange(n) * 0.01
    a = 0.2 * t
    q = np.column_stack([np.cos(a), 0 * a, 0 * a, np.sin(a)])
    q[10] = Rotation.from_rotvec([1.5, 0, 0]).as_quat(scalar_first=True)
    q[[0, 15, 16, 20, 21, 22, 23, 24]] = np.nan
    src = _track(tmp_path / "k.csv", t, q)
    res = run(["convert", src, "--to", "quat", "--despike", "100", "--fill", "slerp", "--max-gap", "0.035",
               "--mark", "--smooth", "mean:3", "--device", "numpy"])
    df = _out(res)
    want = ["gap"] + ["key"] * 9 + ["rejected"] + ["key"] * 4 + ["filled"] * 2 + ["key"] * 3 + ["gap"] * 5
    want += ["key"] * (n - len(want))
    assert df["mark"].tolist() == want
    assert "1 row(s) rejected" in res.err and "first: row 11, time 0.1" in res.err
    assert np.isfinite(_q(df)[10]).all() and np.isnan(_q(df)[20:25]).all() and np.isnan(_q(df)[0]).all()
    assert list(df.columns) == ["t", "qw", "qx", "qy", "qz", "mark"]


def test_planted_glitches_found_in_a_clean_real_track(tmp_path):
    """EuRoC V102 (2,000 rows at 200 Hz, ns times), through the CLI in chunks of 1,024 with
    --despike 200 --mark: no row rejected on the clean file; 285 glitches of 45-180 degrees
    planted every 7th row (30% of rows sign-flipped): all 285 rejected, no other.
    Planted bug caught: despike given the time column's ns instead of seconds (finds none)."""
    path = REAL / "euroc_V102_groundtruth_first2000.csv"
    if not path.is_file():
        pytest.skip(f"{path} is absent (set ROTCLI_REALDATA)")
    raw = pd.read_csv(path)
    args = ["--to", "quat", "--despike", "200", "--mark", "--chunk-rows", "1024", "--device", "numpy"]
    clean = run(["convert", str(path)] + args)
    assert clean.code == 0 and "rejected" not in clean.err
    marks_col = [c for c in _out(clean).columns if c.endswith("mark")]
    assert _out(clean)[marks_col[0]].eq("key").all()
    qcols = list(raw.columns[4:8])
    q = raw[qcols].to_numpy()
    rows = np.arange(3, len(q) - 2, 7)
    ang = np.radians(RNG.uniform(45.0, 180.0, rows.size))
    ax = RNG.normal(size=(rows.size, 3))
    ax /= np.linalg.norm(ax, axis=1)[:, None]
    bad = q.copy()
    bad[rows] = (Rotation.from_quat(q[rows], scalar_first=True) * Rotation.from_rotvec(ax * ang[:, None])
                 ).as_quat(scalar_first=True)
    bad[RNG.random(len(q)) < 0.3] *= -1
    planted = raw.copy()
    planted[qcols] = bad
    dst = tmp_path / "planted.csv"
    planted.to_csv(dst, index=False)
    res = run(["convert", str(dst)] + args)
    marks = _out(res)[marks_col[0]].to_numpy()
    assert rows.size == 285 and np.array_equal(np.flatnonzero(marks == "rejected"), rows)
    assert "285 row(s) rejected" in res.err and "first: row 4," in res.err


# ------------------------------------------------------------------------------ --tare

@pytest.mark.parametrize("mode", ["world", "body", "heading"])
def test_tare_against_scipy_and_its_printed_spec(tmp_path, mode):
    """500 rows with --pre first (1,100 rows in chunks of 1,024 for world): M is scipy's
    Rotation.mean of the framed window; world M^-1 R, body R M^-1, heading H^-1 R (H: M's twist
    about y, from_rotvec), 1e-12 rad; converting the file again with the printed spec (after
    the same --pre) gives the same rotations, 1e-12.
    Planted bug caught: frame_quats without the frame (M and R of the input's rows, not the framed)."""
    n = 1100 if mode == "world" else 500
    t = np.arange(n) * 0.01
    q = wander(n, RNG, step=0.03)
    src = _track(tmp_path / "t.csv", t, q)
    pre = ["--pre", "euler:XYZ:deg=20,40,-10"]
    res = run(["convert", src, "--to", "quat", "--tare", f"1:2:{mode}", "--up", "y", "--chunk-rows", "1024",
               "--device", "numpy"] + pre)
    got = _q(_out(res))
    r = Rotation.from_euler("XYZ", [20, 40, -10], degrees=True) * Rotation.from_quat(q, scalar_first=True)
    win = (t >= 1) & (t <= 2)
    m = r[win].mean()
    if mode == "heading":
        w, v = m.as_quat(scalar_first=True)[0], m.as_quat(scalar_first=True)[1:]
        m = Rotation.from_rotvec([0, 2 * math.atan2(v[1], w), 0])
    want = (m.inv() * r) if mode != "body" else (r * m.inv())
    assert angle_between(got, want.as_quat(scalar_first=True)).max() < 1e-12
    line = next(ln for ln in res.err.splitlines() if "--tare" in ln)
    option, spec = line.split("is ")[-1].split(" ")
    assert option == ("--post" if mode == "body" else "--pre")
    frames = [option, spec] + pre if option == "--pre" else pre + [option, spec]
    again = _q(_out(run(["convert", src, "--to", "quat", "--device", "numpy"] + frames)))
    assert angle_between(again, got).max() < 1e-12


# ------------------------------------------------------------------------------ rotcli mean

def test_mean_verb_per_track_against_scipy(tmp_path):
    """3 tracks (--by subject) of 1,200 rows together, --window 0.5:1.5 and --weights: one row
    per track, scipy's Rotation.mean(weights=...) of the window's rows, 1e-12 rad; the printed
    spread is scipy's rms (weighted) and max angle from the mean, to the printed 6 digits.
    Planted bug caught: the window's rows taken by row number instead of time."""
    n = 400
    parts = []
    for k, start in enumerate((0.0, 0.4, 0.1)):
        t = start + np.arange(n) * 0.005
        parts.append((t, wander(n, RNG, step=0.02), RNG.uniform(0.1, 2.0, n), np.full(n, f"s{k}")))
    t, q, w, s = (np.concatenate(x) for x in zip(*parts))
    src = _write(tmp_path / "b.csv", {"subject": s, "t": t, **{c: q[:, j] for j, c in enumerate(QC)}, "w": w})
    res = run(["mean", src, "--by", "subject", "--window", "0.5:1.5", "--weights", "w", "--to", "quat",
               "--device", "numpy"])
    df = _out(res)
    assert df["subject"].tolist() == ["s0", "s1", "s2"]
    for k, (tk, qk, wk, _) in enumerate(parts):
        win = (tk >= 0.5) & (tk <= 1.5)
        r = Rotation.from_quat(qk[win], scalar_first=True)
        m = r.mean(weights=wk[win])
        assert angle_between(_q(df)[k:k + 1], m.as_quat(scalar_first=True)[None]).max() < 1e-12
        ang = (m.inv() * r).magnitude()
        rms = math.degrees(math.sqrt(np.sum(wk[win] * ang ** 2) / np.sum(wk[win])))
        assert (f"subject=s{k}: group qw,qx,qy,qz: mean of {win.sum()} row(s); spread rms {rms:.6g} deg, "
                f"max {math.degrees(ang.max()):.6g} deg") in res.err


# ------------------------------------------------------------------------------ bad input

@pytest.fixture(scope="module")
def small(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    t = np.arange(100) * 0.01
    q = wander(100, np.random.default_rng(5))
    two = {f"b_{c}": q[::-1, j] for j, c in enumerate(QC)}
    return _track(d / "s.csv", t, q), _track(d / "u.csv", t + np.r_[0, 0.003, np.zeros(98)], q), \
        _track(d / "two.csv", t, q, **two)


@pytest.mark.parametrize("args, code, text", [
    (["--smooth", "lowpass:5"], 2, "needs uniform time steps"),  # u.csv
    (["--smooth", "lowpass:50"], 2, "at or above the Nyquist frequency 50.0 Hz"),
    (["--smooth", "lowpass:60:2"], 2, "at or above the Nyquist"),
    (["--smooth", "lowpass:5:0"], 2, "ORDER must be a whole number >= 1"),
    (["--smooth", "mean:0"], 2, "N must be a whole number of rows >= 1"),
    (["--smooth", "mean:2.5"], 2, "N must be a whole number of rows >= 1"),
    (["--smooth", "gaussian:0"], 2, "SECONDS must be a positive time"),
    (["--smooth", "box:3"], 2, "expected lowpass:HZ[:ORDER], mean:N or gaussian:SECONDS"),
    (["--tare", "5:6"], 1, "--tare 5.0:6.0 is outside the track: the track spans [0.0, 0.99]"),
    (["--tare", "0.501:0.509"], 1, "has no rows"),
    (["--tare", "2:1"], 2, "START must be a time not after END"),
    (["--tare", "0:1:sideways"], 2, "the mode is one of world, body, heading"),
    (["--despike", "-3"], 2, "DEG_PER_S must be a positive angular speed"),
    (["--max-gap", "0.1"], 2, "--max-gap says where the gaps of --angvel/--angacc or --fill are"),
    (["--mark", "--output-format", "tum"], 2, "--mark adds a column"),
    (["--smooth", "mean:3", "--relative-to", "b_"], 2, "do not work with --relative-to"),
])
def test_bad_input_is_one_line(small, args, code, text):
    """Each bad value is one 'Error:' line naming the option, with its exit status.
    Planted bug caught: window_rows without the span check (a window past the end said
    'has no rows', not 'is outside the track')."""
    src = small[1] if "lowpass:5" in args else small[2] if "--relative-to" in args else small[0]
    to = [] if "--output-format" in args else ["--to", "quat"]
    res = run(["convert", src, "--device", "numpy"] + to + args)
    assert res.code == code, res.err
    assert len(res.error_lines) == 1 and text in res.error_lines[0], res.err
    assert "Traceback" not in res.err


def test_mean_window_outside_the_track(small):
    res = run(["mean", small[0], "--window", "3:4", "--to", "quat"])
    assert res.code == 1 and "--window 3.0:4.0 is outside the track" in res.error_lines[0]


def test_scipy_missing_is_one_error(small, monkeypatch):
    """Without scipy.signal, --smooth lowpass is one error naming pip install rotcli[clean];
    the other clean options do not need scipy."""
    monkeypatch.setitem(sys.modules, "scipy.signal", None)
    res = run(["convert", small[0], "--to", "quat", "--smooth", "lowpass:5", "--device", "numpy"])
    assert res.code == 1 and len(res.error_lines) == 1 and "pip install rotcli[clean]" in res.error_lines[0]
    assert run(["convert", small[0], "--to", "quat", "--smooth", "mean:3", "--device", "numpy"]).code == 0


def test_the_library_and_folders_get_the_options(small, tmp_path):
    """convert_file / resample_file with a job's CleanOptions, and a folder run (--jobs 1),
    write what the one-file command writes, byte for byte.
    Planted bug caught: ConvertJob's clean field dropped by convert_file (plain output)."""
    args = ["--to", "quat", "--despike", "300", "--fill", "squad", "--smooth", "mean:3", "--mark", "--device", "numpy"]
    one = run(["convert", small[0]] + args)
    assert one.code == 0, one.err
    plain = _q(_out(run(["convert", small[0], "--to", "quat", "--device", "numpy"])))
    assert one.out.splitlines()[0].endswith(b",qz,mark")  # the options applied
    assert angle_between(_q(_out(one)), plain).max() > 1e-3
    opts = rotcli.CleanOptions(despike=300, fill="squad", smooth="mean:3", mark=True)
    rotcli.convert_file(small[0], str(tmp_path / "lib.csv"), rotcli.ConvertJob(to_spec="quat", device="numpy",
                                                                               clean=opts, quiet=True))
    assert (tmp_path / "lib.csv").read_bytes() == one.out
    folder = tmp_path / "in"
    folder.mkdir()
    (folder / "a.csv").write_bytes(open(small[0], "rb").read())
    res = run(["convert", str(folder), "-o", str(tmp_path / "out"), "--jobs", "1"] + args)
    assert res.code == 0, res.err
    assert (tmp_path / "out" / "a.csv").read_bytes() == one.out
    rs = ["--time", "t", "--rate", "50", "--to", "quat", "--smooth", "lowpass:5", "--device", "numpy"]
    cli = run(["resample", small[0]] + rs)
    job = rotcli.ResampleJob(time="t", rate=50, to_spec="quat", device="numpy", quiet=True,
                             clean=rotcli.CleanOptions(smooth="lowpass:5"))
    rotcli.resample_file(small[0], str(tmp_path / "r.csv"), job)
    assert cli.code == 0 and (tmp_path / "r.csv").read_bytes() == cli.out
