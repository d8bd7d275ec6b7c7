"""Issue 12 (part B): absurd option values are usage errors, and the work has a bound.

Every case ends as the SPEC contract says: one ``Error: ...`` line naming the option (or
the BVH line), exit 2, no output file, an existing
output untouched.  The CLI runs in-process.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from clirun import run
from test_hostile_cli import assert_clean_error, check_failure, write

from rotcli.errors import RotcliUsageError
from rotcli.timebase import MAX_SAMPLES, time_base

QCSV = "t,qw,qx,qy,qz\n0,1,0,0,0\n0.5,0.9,0.1,0.2,0.3\n1,0.8,0.2,0.3,0.1\n"
RES = ["--time", "t", "-q"]


@pytest.mark.parametrize("args,option", [
    (["--rate", "0"], "--rate"),
    (["--rate", "-1"], "--rate"),
    (["--rate", "nan"], "--rate"),
    (["--rate", "inf"], "--rate"),
    (["--rate", "1e-300"], "--rate"),
    (["--rate", "1e308"], "--rate"),
    (["--step", "1e400"], "--step"),
    (["--step", "-0"], "--step"),
    (["--step", "1e-400"], "--step"),
    (["--rate", "10", "--max-gap", "1e400"], "--max-gap"),
    (["--rate", "10", "--max-gap", "0"], "--max-gap"),
    (["--rate", "10", "--max-gap", "nan"], "--max-gap"),
    (["--rate", "10", "--chunk-rows", "0"], "--chunk-rows"),
    (["--rate", "10", "--chunk-rows", "-1"], "--chunk-rows"),
    (["--rate", "10", "--chunk-rows", "1e20"], "--chunk-rows"),
    (["--rate", "10", "--chunk-rows", "100000000000000000000"], "--chunk-rows"),
    (["--rate", "10", "--max-samples", "0"], "--max-samples"),
])
def test_absurd_resample_values_are_usage_errors_naming_the_option(tmp_path, args, option):
    f = write(tmp_path, "in.csv", QCSV)
    res = check_failure(tmp_path, ["resample", f, *RES, *args], 2, option)
    assert "np.float64" not in res.err and "Traceback" not in res.err


@pytest.mark.parametrize("value", ["0", "-1", "1e20", "2.5"])
def test_absurd_chunk_rows_in_convert(tmp_path, value):
    f = write(tmp_path, "in.csv", QCSV)
    check_failure(tmp_path, ["convert", f, "--to", "matrix", "-q", "--chunk-rows", value], 2, "--chunk-rows")


def test_start_and_end_messages_show_numbers_not_reprs(tmp_path):
    f = write(tmp_path, "in.csv", QCSV)
    res = check_failure(tmp_path, ["resample", f, *RES, "--rate", "10", "--start", "nan"], 2, "--start")
    assert "np.float64" not in res.err and "got nan, 1.0" in res.err
    res = check_failure(tmp_path, ["resample", f, *RES, "--rate", "10", "--end", "1e400"], 2, "1e400")
    assert "np.float64" not in res.err


@pytest.mark.parametrize("frame_time", ["1e400", "1e-400", "1e16", "1e-16", "1e999999999"])
def test_bvh_frame_time_out_of_range_names_the_line(tmp_path, frame_time):
    """A value in the file is a data error, exit 1 (planted bug: the old usage=True, exit 2)."""
    from test_io_bvh import MOCAPBANK

    lines = open(MOCAPBANK, "rb").read().split(b"\n")
    k = next(i for i, ln in enumerate(lines) if ln.startswith(b"Frame Time"))
    lines[k] = b"Frame Time: " + frame_time.encode()
    f = write(tmp_path, "ft.bvh", b"\n".join(lines))
    res = check_failure(tmp_path, ["convert", f, "--to", "quat", "-q"], 1, f"line {k + 1}:", "Frame Time", frame_time)
    assert "out of range" in res.err


def test_whole_int64_range_at_1_hz_is_refused_at_once_naming_the_count(tmp_path):
    lo, hi = np.iinfo(np.int64).min, np.iinfo(np.int64).max
    f = write(tmp_path, "ns.csv", f"t,qw,qx,qy,qz\n{lo},1,0,0,0\n0,1,0,0,0\n{hi},1,0,0,0\n")
    t0 = time.perf_counter()
    res = check_failure(tmp_path, ["resample", f, *RES, "--time-unit", "ns", "--rate", "1"], 2,
                        "18,446,744,074 output samples", "--max-samples")
    assert time.perf_counter() - t0 < 20  # no 23 GB allocation: refused before any grid exists
    assert len(res.error_lines[0]) < 320


def test_a_femtosecond_scale_step_is_refused_by_the_sample_bound(tmp_path):
    f = write(tmp_path, "in.csv", QCSV)
    check_failure(tmp_path, ["resample", f, *RES, "--step", "1e-12"], 2, "1e+12 output samples", "--max-samples")


def test_max_samples_moves_the_bound(tmp_path):
    f = write(tmp_path, "in.csv", QCSV)
    check_failure(tmp_path, ["resample", f, *RES, "--rate", "1000", "--max-samples", "1000"], 2,
                  "1,001 output samples", "bound of 1,000")
    ok = run(["resample", f, *RES, "--rate", "1000", "--max-samples", "1001"])
    assert ok.code == 0, ok.err
    assert len(ok.text.splitlines()) == 1 + 1001


def test_the_bound_counts_every_by_track_together(tmp_path):
    rows = "".join(f"{s},{t},1,0,0,0\n" for s in ("a", "b", "c") for t in ("0.0", "1.0"))
    f = write(tmp_path, "by.csv", "s,t,qw,qx,qy,qz\n" + rows)
    # 3 tracks of 11 samples: 33 rows
    check_failure(tmp_path, ["resample", f, *RES, "--rate", "10", "--by", "s", "--max-samples", "32"], 2,
                  "3 tracks", "33 output samples")
    ok = run(["resample", f, *RES, "--rate", "10", "--by", "s", "--max-samples", "33"])
    assert ok.code == 0 and len(ok.text.splitlines()) == 34, ok.err


def test_time_base_checks_the_bound_before_allocating(monkeypatch):
    def no_arange(*a, **k):
        raise AssertionError("allocated a grid")

    monkeypatch.setattr(np, "arange", no_arange)
    with pytest.raises(RotcliUsageError, match="output samples"):
        time_base(np.int64(-2**63), np.int64(2**63 - 1), rate=1, time_unit="ns", dtype=np.int64)
    with pytest.raises(RotcliUsageError, match="output samples"):
        time_base(0.0, 1.0, step="1e-12")
    with pytest.raises(RotcliUsageError, match="bound of 10"):
        time_base(0.0, 1.0, rate=10, max_samples=10)
    assert MAX_SAMPLES == 10**9


def test_chunk_rows_1_is_raised_to_a_floor_and_gives_the_same_output(tmp_path, monkeypatch):
    """--chunk-rows 1 used to convert a row per device call (about 7 ms a row)."""
    from rotcli.conversion.tables import TableConverter

    n = 3000
    rng = np.random.default_rng(3)
    q = rng.normal(size=(n, 4))
    body = "".join(f"{i * 0.01!r},{a!r},{b!r},{c!r},{d!r}\n" for i, (a, b, c, d) in enumerate(q.tolist()))
    f = write(tmp_path, "in.csv", "t,qw,qx,qy,qz\n" + body)
    calls = []
    orig = TableConverter.convert_batch

    def counting(self, batch):
        calls.append(batch.num_rows)
        return orig(self, batch)

    monkeypatch.setattr(TableConverter, "convert_batch", counting)
    one = run(["convert", f, "--to", "matrix", "-q", "--chunk-rows", "1"])
    assert one.code == 0, one.err
    assert calls == [1024, 1024, 952]  # chunks of the floor, not 3000 chunks of one row
    calls.clear()
    default = run(["convert", f, "--to", "matrix", "-q"])
    assert calls == [3000] and one.out == default.out


@pytest.mark.parametrize("value", ["1e" + "9" * 400, "1e-" + "9" * 400, "9" * 2000])
def test_numbers_with_huge_exponents_are_refused_at_once(tmp_path, value):
    f = write(tmp_path, "in.csv", QCSV)
    t0 = time.perf_counter()
    for option in ("--rate", "--step", "--max-gap"):
        args = [option, value] if option != "--max-gap" else ["--rate", "10", option, value]
        res = run(["resample", f, *RES, *args])
        assert_clean_error(res, 2, option)
        assert len(res.error_lines[0]) <= 320
    assert time.perf_counter() - t0 < 10
