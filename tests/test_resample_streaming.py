"""Issue 29: the streamed resample (rotcli/resampling/streaming.py) writes the same bytes as the
whole-file path, for every window size, slerp and squad, --by, gaps, NaN rows, integer ns and
exact decimal times, Euler input, a device and --extrapolate; unsorted input keeps the whole-file
path with a note; an option the streamed path does not know keeps the whole-file path.

Planted bugs caught here: windows._accepted allowing a window's second-to-last segment
(``<= rel_k.shape[0] - 2``: squad's end tangent there is the window's, not the track's) failed
the squad identity at every window size; the hemisphere parity not carried from window to
window (``g.parity`` left False) failed slerp and squad on the flipped keys; an all-empty chunk
not counted as nulls (scan.ColumnStats.add) interpolated the counter the whole file holds.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pyarrow as pa
import pyarrow.csv as pcsv
import pytest
from scipy.spatial.transform import Rotation, Slerp

from rotcli.errors import RotcliError
from rotcli.io.options import ReadOptions
from rotcli.resampling.files import ResampleJob, resample_file

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _track(rng, n, t0=0.0):
    t = t0 + np.cumsum(rng.uniform(0.005, 0.012, n))
    q = np.cumsum(rng.standard_normal((n, 4)) * 0.05 + [1, 0, 0, 0], axis=0)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[rng.random(n) < 0.3] *= -1  # sign flips: the keys' hemisphere parity crosses windows
    return t, q


def _write(path, n=300, by=False, times="float", euler=False, seed=4, two=False):
    rng = np.random.default_rng(seed)
    parts = []
    for k, (m, t0) in enumerate([(n, 0.0), (4, 9.0), (n // 2, 2.0)] if by else [(n, 0.0)]):
        t, q = _track(rng, m, t0)
        if m > 100:
            q[40:47] = np.nan  # rows without a key
            t[120:] += 0.4  # a gap of about 50 steps (the long-gap warning, --max-gap)
        d = {}
        if times == "ns":
            d["t"] = (1702540800000000000 + np.round(t * 1e9)).astype(np.int64)
        elif times == "decimal":  # TUM's nine decimals: beyond a double, read as exact ns
            d["t"] = pa.array([f"{1403715524 + x:.9f}" for x in t])
        else:
            d["t"] = t
        if by:
            d["subj"], d["trial"] = [f"s{k}"] * m, [k % 2] * m
        if euler:
            ok = np.isfinite(q).all(axis=1)
            e = np.full((m, 3), np.nan)
            e[ok] = Rotation.from_quat(q[ok][:, [1, 2, 3, 0]]).as_euler("ZYX", degrees=True)
            d["yaw"], d["pitch"], d["roll"] = e.T
        else:
            d.update(qw=q[:, 0], qx=q[:, 1], qy=q[:, 2], qz=q[:, 3])
        if two:  # a second group whose keys stop for 100 rows (the window grows past them)
            _, q2 = _track(rng, m)
            q2[150:250] = np.nan
            q2[3] = 0.0  # not a rotation: not a key
            d.update(aw=q2[:, 0], ax=q2[:, 1], ay=q2[:, 2], az=q2[:, 3])
        d["x"] = rng.standard_normal(m)  # linear
        d["heading"] = rng.uniform(0, 360, m).round(1)  # on the circle, in its own range
        d["course_deg"] = rng.integers(0, 360, m)  # whole degrees on the circle (an int angle)
        d["seq"] = np.arange(m) * 2 + 7  # a counter (constant step)
        d["mode"] = rng.integers(0, 3, m)  # held
        d["tag"] = pa.array(rng.choice(["a", "b,c", ""], m))  # text, quoted where needed
        parts.append(pa.table(d))
    pcsv.write_csv(pa.concat_tables(parts), str(path))
    return path


def _write_gappy(path, n=400, seed=6):
    """Empty cells in runs longer than a chunk: an all-empty chunk of an int and of a float
    column (nulls once typed: the int column is then held, as the whole-file path holds it)."""
    rng = np.random.default_rng(seed)
    t, q = _track(rng, n)
    with open(path, "w") as f:
        f.write("t,qw,qx,qy,qz,yaw,cnt,label\n")
        for i in range(n):
            yaw = "" if 128 <= i < 256 else repr(round(float(rng.uniform(0, 360)), 1))
            cnt = "" if 128 <= i < 320 else str(i)  # whole chunks of 64 rows, no partial one
            f.write(",".join([repr(float(v)) for v in (t[i], *q[i])] + [yaw, cnt, "x" if i < 350 else ""]) + "\n")
    return path


def _run(path, out, stream, chunk, **kw):
    if os.path.exists(out):
        os.remove(out)
    job = ResampleJob(stream=stream, read=ReadOptions(chunk_rows=chunk), **kw)
    notes = []
    try:
        resample_file(str(path), str(out), job, on_note=notes.append)
    except RotcliError as exc:
        return f"error: {exc}", notes
    with open(out, "rb") as f:
        return f.read(), notes


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("stream")
    return {
        "float": _write(d / "float.csv"),
        "big": _write(d / "big.csv", n=2600, seed=7),  # the case above the 1,024-row chunk floor
        "by": _write(d / "by.csv", by=True),
        "ns": _write(d / "ns.csv", times="ns"),
        "decimal": _write(d / "decimal.csv", times="decimal"),
        "euler": _write(d / "euler.csv", euler=True),
        "two": _write(d / "two.csv", two=True),
        "gappy": _write_gappy(d / "gappy.csv"),
        "dir": d,
    }


CASES = [
    ("float", dict(time="t", rate=100, method="squad")),
    ("float", dict(time="t", rate=150, max_gap=0.1, start=-0.05, end=2.0, extrapolate="nan")),
    ("big", dict(time="t", rate=100, method="squad")),
    ("by", dict(time="t", rate=60, by="subj,trial", method="squad")),
    ("by", dict(time="t", rate=60, by="subj,trial", method="slerp", max_gap=0.05)),
    ("ns", dict(time="t", rate=100, method="squad")),  # int64 ns, the unit from the values
    ("decimal", dict(time="t", step="0.0125", method="squad")),
    ("euler", dict(time="t", rate=100, from_spec="euler:ZYX:deg", columns=[["yaw", "pitch", "roll"]])),
    ("float", dict(time="t", rate=100, to_spec="euler:zyx", axes="unity-to-ros")),
    ("gappy", dict(time="t", rate=90, from_spec="quat", columns=[["qw", "qx", "qy", "qz"]])),
    ("two", dict(time="t", rate=100, from_spec="quat", columns=[["qw", "qx", "qy", "qz"], ["aw", "ax", "ay", "az"]])),
]


@pytest.mark.parametrize("name,kw", CASES, ids=[f"{n}-{i}" for i, (n, _) in enumerate(CASES)])
def test_streamed_bytes_equal_the_whole_file_path(inputs, name, kw):
    kw = dict(kw, device="numpy")
    out = inputs["dir"] / f"out_{name}.csv"
    whole, notes = _run(inputs[name], out, False, 1 << 20, **kw)
    assert isinstance(whole, bytes), whole
    for chunk in ((7, 64) if name != "big" else (1024,)):
        got, got_notes = _run(inputs[name], out, True, chunk, **kw)
        assert got == whole, (name, chunk)
        assert got_notes == notes, (name, chunk)


def test_streamed_on_the_device_and_single_precision(inputs):
    """The kernels (segments, resample, conversion) in windows: the same bytes as the whole track."""
    kw = dict(time="t", rate=60, by="subj,trial", to_spec="matrix", precision="single")
    out = inputs["dir"] / "out_cl.csv"
    whole, _ = _run(inputs["by"], out, False, 1 << 20, **kw)
    got, _ = _run(inputs["by"], out, True, 50, **kw)
    assert isinstance(whole, bytes) and got == whole


def test_streamed_slerp_against_scipy(inputs):
    """Independent oracle: scipy's Slerp of the keys (NaN rows left out) at the output times."""
    src = pcsv.read_csv(str(inputs["big"]))
    t = src["t"].to_numpy()
    q = np.stack([src[c].to_numpy() for c in ("qw", "qx", "qy", "qz")], axis=1)
    ok = np.isfinite(q).all(axis=1)
    out = inputs["dir"] / "out_scipy.csv"
    got, _ = _run(inputs["big"], out, True, 1024, time="t", rate=100, method="slerp", device="numpy")
    res = pcsv.read_csv(str(out))
    nt = res["t"].to_numpy()
    want = Slerp(t[ok], Rotation.from_quat(q[ok][:, [1, 2, 3, 0]]))(nt)
    have = Rotation.from_quat(np.stack([res[c].to_numpy() for c in ("qx", "qy", "qz", "qw")], axis=1))
    err = (want.inv() * have).magnitude()
    np.testing.assert_allclose(err, 0.0, rtol=0, atol=1e-12)


def test_errors_are_the_whole_file_paths(inputs):
    for kw in (dict(start=-0.5), dict(end=99.0)):
        kw = dict(kw, time="t", rate=100, device="numpy")
        whole, _ = _run(inputs["float"], inputs["dir"] / "e.csv", False, 1 << 20, **kw)
        got, _ = _run(inputs["float"], inputs["dir"] / "e.csv", True, 64, **kw)
        assert whole.startswith("error: ") and "outside the input time range" in whole
        assert got == whole


def test_unsorted_input_is_resampled_whole_with_a_note(inputs):
    """--sort/--dedupe keep working: the first read finds the order, the whole-file path sorts."""
    rng = np.random.default_rng(2)
    t, q = _track(rng, 300)
    t[[100, 101]] = t[[101, 100]]
    t[200] = t[199]
    path = inputs["dir"] / "unsorted.csv"
    pcsv.write_csv(pa.table(dict(t=t, qw=q[:, 0], qx=q[:, 1], qy=q[:, 2], qz=q[:, 3])), str(path))
    kw = dict(time="t", rate=100, device="numpy", sort=True, dedupe="last")
    whole, notes = _run(path, inputs["dir"] / "u.csv", False, 1 << 20, **kw)
    got, got_notes = _run(path, inputs["dir"] / "u.csv", True, 64, **kw)
    assert got == whole
    extra = [n for n in got_notes if n not in notes]
    assert len(extra) == 1 and "not streamed: the times do not increase strictly" in extra[0]
    # without --sort the whole-file path's own error, and no note before it
    kw = dict(time="t", rate=100, device="numpy")
    got, got_notes = _run(path, inputs["dir"] / "u.csv", True, 64, **kw)
    assert got.startswith("error: ") and "use --sort" in got and not any("streamed" in n for n in got_notes)


def test_an_option_the_stream_does_not_know_keeps_the_whole_file_path(inputs):
    """The one predicate (streaming.whole_file_reason): a field added to ResampleJob by another
    change, away from its default, selects the whole-file path."""
    import dataclasses

    from rotcli.resampling import streaming

    @dataclasses.dataclass(frozen=True)
    class Job(ResampleJob):
        smooth: str | None = None

    class Plan:
        layout, unwrap, output = None, False, "out.csv"

    class Source:
        positions, linear, time, time_parts, rotation_columns = [], [], "t", ["t"], ["qw"]

    base = dict(time="t", rate=100, stream=True)
    path = str(inputs["float"])
    assert streaming.whole_file_reason(Job(**base), path, object(), Plan, Source) is None
    assert streaming.whole_file_reason(Job(smooth="gauss", **base), path, object(), Plan, Source) == "smooth is given"
    assert streaming.whole_file_reason(Job(times="f.csv", time="t", stream=True), path, object(), Plan, Source)
    assert streaming.whole_file_reason(Job(**base), "-", object(), Plan, Source)

    class ToStdout(Plan):
        output = None

    assert streaming.whole_file_reason(Job(**base), path, object(), ToStdout, Source) == "the output is stdout"


PEAK = ("import sys\nfrom rotcli.io.options import ReadOptions\n"
        "from rotcli.resampling.files import ResampleJob, resample_file\n"
        "resample_file(sys.argv[1], sys.argv[2], ResampleJob(time='t', rate=60, device='numpy', quiet=True,"
        " stream=True, read=ReadOptions(chunk_rows=65536)))\n"
        "print([ln for ln in open('/proc/self/status') if ln.startswith('VmHWM')][0].split()[1])\n")


def _sorted_csv(path, n):
    rng = np.random.default_rng(5)
    with open(path, "wb") as f:
        f.write(b"t,qw,qx,qy,qz\n")
        for start in range(0, n, 1 << 20):
            m = min(1 << 20, n - start)
            q = rng.standard_normal((m, 4))
            q /= np.linalg.norm(q, axis=1, keepdims=True)
            pcsv.write_csv(pa.table({"t": (start + np.arange(m)) / 120.0, "qw": q[:, 0], "qx": q[:, 1],
                                     "qy": q[:, 2], "qz": q[:, 3]}), f, pcsv.WriteOptions(include_header=False))


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="VmHWM: Linux")
def test_peak_rss_of_a_streamed_resample_is_flat_in_the_rows(tmp_path):
    """Planted: the windows never trimmed (keep = 0) grew the peak from 342 to 813 MB between the
    two sizes, caught by the bound; measured here without it: 240 and 263 MB (loaded 2-core VM)."""
    peaks = []
    for n in (6 * 65536, 24 * 65536):
        src = tmp_path / f"s{n}.csv"
        _sorted_csv(src, n)
        p = subprocess.run([sys.executable, "-c", PEAK, str(src), str(tmp_path / "o.csv")], capture_output=True,
                           text=True, cwd=ROOT, timeout=900)
        assert p.returncode == 0, p.stderr
        peaks.append(int(p.stdout.split()[-1]) / 1024)
        os.remove(tmp_path / "o.csv")
    print(f"peak RSS of a streamed resample: {6 * 65536:,} rows {peaks[0]:.0f} MB, {24 * 65536:,} rows {peaks[1]:.0f} MB")
    assert peaks[1] - peaks[0] < 40, peaks
