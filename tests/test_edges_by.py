"""Issue 12 (part B): ``resample --by`` gives the same answer whatever the row order.

Column types are inferred over the whole column (not per track), NaN keys form one track,
and splitting into tracks is linear in the number of tracks.
"""

from __future__ import annotations

import csv
import io
import time

import numpy as np
import pyarrow as pa
import pytest

from clirun import run
from test_hostile_cli import write

ARGS = ["--time", "t", "--rate", "4", "-q", "--device", "numpy"]


def rows_of(out: bytes):
    return list(csv.reader(io.StringIO(out.decode())))


def _file(tmp_path, name, rows, interleave):
    if interleave:  # a, b, a, b, ...: the same rows in another order
        by = {}
        for r in rows:
            by.setdefault(r[0], []).append(r)
        groups = list(by.values())
        rows = [g[i] for i in range(max(map(len, groups))) for g in groups if i < len(g)]
    return write(tmp_path, name, "s,t,qw,qx,qy,qz,v\n" + "".join(",".join(r) + "\n" for r in rows))


def _both(tmp_path, rows, *extra):
    a = run(["resample", _file(tmp_path, "together.csv", rows, False), *ARGS, "--by", "s", *extra])
    b = run(["resample", _file(tmp_path, "mixed.csv", rows, True), *ARGS, "--by", "s", *extra])
    assert a.code == 0 and b.code == 0, (a.err, b.err)
    return a, b


def test_a_float_column_is_interpolated_alike_contiguous_or_interleaved(tmp_path):
    # v looks like integers in track a (1, 3) but is a float column over the whole file
    rows = [["a", "0.0", "1", "0", "0", "0", "1"], ["a", "1.0", "1", "0", "0", "0", "3"],
            ["b", "0.0", "1", "0", "0", "0", "0.5"], ["b", "1.0", "1", "0", "0", "0", "1.5"]]
    a, b = _both(tmp_path, rows)
    assert a.out == b.out
    got = rows_of(a.out)
    va = [float(r[-1]) for r in got[1:] if r[0] == "a"]
    assert va == [1.0, 1.5, 2.0, 2.5, 3.0]  # interpolated, not held at 1
    # the same with stdin (read whole there too)
    c = run(["resample", "-", *ARGS, "--by", "s"], stdin=open(tmp_path / "mixed.csv", "rb").read())
    assert c.code == 0 and c.out == a.out, c.err


def test_an_int_column_in_one_track_and_text_in_another_is_held_as_text(tmp_path):
    rows = [["a", "0.0", "1", "0", "0", "0", "7"], ["a", "1.0", "1", "0", "0", "0", "8"],
            ["b", "0.0", "1", "0", "0", "0", "low"], ["b", "1.0", "1", "0", "0", "0", "high"]]
    a, b = _both(tmp_path, rows)
    assert a.out == b.out
    got = rows_of(a.out)
    assert [r[-1] for r in got[1:]] == ["7"] * 4 + ["8"] + ["low"] * 4 + ["high"]


def test_nan_keys_form_one_track_labelled_nan(tmp_path):
    body = "trial,t,qw,qx,qy,qz\n1,0.0,1,0,0,0\nnan,0.0,1,0,0,0\n1,1.0,1,0,0,0\nNaN,1.0,1,0,0,0\n"
    f = write(tmp_path, "nan.csv", body)
    r = run(["resample", f, *ARGS, "--by", "trial"])
    assert r.code == 0, r.err
    got = rows_of(r.out)
    assert [row[0] for row in got[1:]] == ["1"] * 5 + ["nan"] * 5  # two tracks, not three
    # an error inside the NaN track names it
    bad = write(tmp_path, "bad.csv", body.replace("NaN,1.0,", "NaN,0.0,"))
    e = run(["resample", bad, *ARGS, "--by", "trial"])
    assert e.code == 1 and "trial=nan" in e.err and "row 4" in e.err, e.err


def test_nan_keys_in_the_library_and_nulls_apart():
    import rotcli

    t = pa.table({"k": pa.array([1.0, np.nan, None, np.nan, 1.0, None]),
                  "t": [0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
                  "qw": [1.0] * 6, "qx": [0.0] * 6, "qy": [0.0] * 6, "qz": [0.0] * 6})
    out = rotcli.resample_table(t, "t", rate=1, by="k", groups=[(["qw", "qx", "qy", "qz"], "quat")],
                                device="numpy")
    k = out.column("k").to_pylist()
    assert k[0] == 1.0 and np.isnan(k[2]) and k[4] is None and len(k) == 6


@pytest.mark.slow  # a wall-clock ratio: flaky on a loaded machine; benchmarks/bench_by.py measures it too
def test_many_tracks_split_in_linear_time():
    from rotcli.resampling.tables import _tracks

    def split(n_tracks):
        keys = np.tile(np.arange(n_tracks), 2)
        table = pa.table({"s": pa.array([f"s{k}" for k in keys]), "x": np.arange(2 * n_tracks)})
        t0 = time.perf_counter()
        tracks = _tracks(table, ["s"])
        dt = time.perf_counter() - t0
        assert len(tracks) == n_tracks
        assert all(tr.tolist() == [i, i + n_tracks] for i, tr in enumerate(tracks[:50]))
        return dt

    split(1000)
    small, big = min(split(10_000) for _ in range(2)), min(split(100_000) for _ in range(2))
    assert big < 1.0 and big < 25 * small, (small, big)


def test_thousands_of_interleaved_tracks_match_contiguous(tmp_path):
    rng = np.random.default_rng(5)
    n = 1000
    q = rng.normal(size=(2 * n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    rows = [[f"s{i % n}", repr(0.0 if i < n else 1.0), *map(repr, q[i].tolist()), repr(float(i))]
            for i in range(2 * n)]
    mixed = write(tmp_path, "mixed.csv", "s,t,qw,qx,qy,qz,v\n" + "".join(",".join(r) + "\n" for r in rows))
    together = write(tmp_path, "together.csv", "s,t,qw,qx,qy,qz,v\n" + "".join(
        ",".join(r) + "\n" for r in sorted(rows, key=lambda r: int(r[0][1:]))))
    t0 = time.perf_counter()
    a = run(["resample", mixed, *ARGS, "--by", "s"])
    took = time.perf_counter() - t0
    b = run(["resample", together, *ARGS, "--by", "s"])
    assert a.code == 0 and b.code == 0, (a.err, b.err)
    assert a.out == b.out and len(rows_of(a.out)) == 1 + 5 * n
    assert took < 30, took


@pytest.mark.parametrize("interleave", [False, True])
def test_by_output_equals_each_track_alone(tmp_path, interleave):
    rows = []
    rng = np.random.default_rng(2)
    for s in ("x", "y", "z"):
        for k in range(4):
            q = rng.normal(size=4)
            q /= np.linalg.norm(q)
            rows.append([s, repr(k * 0.5), *map(repr, q.tolist()), repr(float(k))])
    f = _file(tmp_path, "t.csv", rows, interleave)
    both = rows_of(run(["resample", f, *ARGS, "--by", "s"]).out)
    for s in ("x", "y", "z"):
        alone = write(tmp_path, f"{s}.csv", "s,t,qw,qx,qy,qz,v\n" + "".join(
            ",".join(r) + "\n" for r in rows if r[0] == s))
        one = rows_of(run(["resample", alone, *ARGS]).out)
        assert [r for r in both[1:] if r[0] == s] == one[1:]


def test_the_benchmark_runs_and_reports_a_row_per_track_count():
    import os
    import sys

    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # the repo root
    from benchmarks import bench_by

    times = bench_by.measure((10, 100), device="numpy", log=lambda *_: None)
    md = bench_by.markdown(times)
    assert "| 10 |" in md and "| 100 |" in md and "x |" in md.splitlines()[-1]
