"""`rotcli resample` end to end on the sample track and small files."""

from __future__ import annotations

import numpy as np
import pyarrow.parquet as pq
import pytest
from scipy.spatial.transform import Rotation as R
from scipy.spatial.transform import Slerp

from clirun import SAMPLE_CSV, SAMPLE_PARQUET, run
from test_cli_convert import angle_between, column, read_csv_text


def sample(body="Hips"):
    header, rows = read_csv_text(open(SAMPLE_CSV, "rb").read())
    t = column(header, rows, "time")
    q = np.column_stack([column(header, rows, f"{body}_q{c}") for c in "wxyz"])
    return header, rows, t, q / np.linalg.norm(q, axis=1, keepdims=True)


def test_slerp_matches_scipy_and_columns_follow_the_rules(tmp_path):
    out = tmp_path / "r.csv"
    r = run(["resample", SAMPLE_CSV, "--time", "time", "--rate", "100", "--method", "slerp", "-o", out])
    assert r.code == 0, r.err
    in_header, in_rows, t, q = sample()
    header, rows = read_csv_text(out.read_bytes())
    assert header == in_header
    tn = column(header, rows, "time")
    assert tn[0] == 0.0 and np.allclose(np.diff(tn), 0.01, rtol=0, atol=1e-12)
    got = np.column_stack([column(header, rows, f"Hips_q{c}") for c in "wxyz"])
    want = Slerp(t, R.from_quat(q, scalar_first=True))(tn).as_quat(scalar_first=True)
    assert angle_between(got, want).max() < 1e-12
    # an integer counter is interpolated and rounded (half up), float columns linearly
    frames = column(header, rows, "frame", int)
    in_frames = column(in_header, in_rows, "frame", int)
    assert np.array_equal(frames, np.floor(np.interp(tn, t, in_frames) + 0.5 + 1e-6).astype(int))
    held = in_frames[np.searchsorted(t, tn, side="right") - 1]
    assert (frames != held).sum() > len(tn) // 4  # not held at the previous key
    x = column(header, rows, "Head_x")
    assert np.allclose(x, np.interp(tn, t, column(in_header, in_rows, "Head_x")), rtol=0, atol=1e-9)
    # 19-digit ns timestamps stay integers (a second timestamp: interpolated, rounded, exact text)
    ns = [row[header.index("timestamp_ns")] for row in rows]
    assert all(s.isdigit() and len(s) == 19 for s in ns)


def test_squad_passes_through_keys_and_is_smooth(tmp_path):
    _, _, t, q = sample("RightHand")
    times = tmp_path / "times.csv"
    tn = np.concatenate([t[10:20], (t[30:40] + t[31:41]) / 2])
    times.write_text("time\n" + "\n".join(repr(float(v)) for v in tn) + "\n")
    r = run(["resample", SAMPLE_CSV, "--time", "time", "--times", times, "-q"])
    assert r.code == 0, r.err
    header, rows = read_csv_text(r.out)
    got = np.column_stack([column(header, rows, f"RightHand_q{c}") for c in "wxyz"])
    assert angle_between(got[:10], q[10:20]).max() < 1e-15  # keys exactly
    mid = Slerp(t, R.from_quat(q, scalar_first=True))(tn[10:]).as_quat(scalar_first=True)
    assert angle_between(got[10:], mid).max() < 0.01  # close to the slerp path


def test_integer_nanoseconds_stay_exact_and_convert_in_the_same_pass(tmp_path):
    out = tmp_path / "r.parquet"
    r = run(["resample", SAMPLE_PARQUET, "--time", "timestamp_ns", "--time-unit", "ns", "--rate", "50",
             "--to", "euler:ZYX:deg", "-o", out, "-q"])
    assert r.code == 0, r.err
    tab = pq.read_table(out)
    ns = tab.column("timestamp_ns").to_numpy()
    assert tab.schema.field("timestamp_ns").type == "int64"
    assert np.all(np.diff(ns) == 20_000_000)
    assert ns[0] == pq.read_table(SAMPLE_PARQUET).column("timestamp_ns")[0].as_py()
    assert "Hips_Z1_deg" in tab.column_names and "Hips_qw" not in tab.column_names


def test_by_max_gap_and_bad_times(tmp_path):
    lines = []
    for subject in ("a", "b"):
        for i, tt in enumerate([0.0, 0.1, 0.2, 0.3, 1.3, 1.4]):
            ang = 0.1 * i + (0.5 if subject == "b" else 0)
            lines.append(f"{subject},{tt},{float(np.cos(ang / 2))!r},0,0,{float(np.sin(ang / 2))!r}")
    p = tmp_path / "trials.csv"
    p.write_text("subject,t,qw,qx,qy,qz\n" + "\n".join(lines) + "\n")
    r = run(["resample", p, "--time", "t", "--step", "0.05", "--by", "subject", "--max-gap", "0.5",
             "--method", "slerp", "-q"])
    assert r.code == 0, r.err
    header, rows = read_csv_text(r.out)
    subj = [row[0] for row in rows]
    assert subj == ["a"] * 29 + ["b"] * 29
    t = column(header, rows, "t")
    qw = column(header, rows, "qw")
    inside_gap = (t > 0.3 + 1e-9) & (t < 1.3 - 1e-9)
    assert np.all(np.isnan(qw[inside_gap])) and not np.any(np.isnan(qw[~inside_gap]))
    # unsorted times: an error naming the row, unless --sort
    p2 = tmp_path / "unsorted.csv"
    p2.write_text("t,qw,qx,qy,qz\n0,1,0,0,0\n0.2,1,0,0,0\n0.1,1,0,0,0\n0.3,1,0,0,0\n")
    r = run(["resample", p2, "--time", "t", "--rate", "10", "-q"])
    assert r.code == 1 and r.err.startswith("Error: ") and "row 3" in r.err
    r = run(["resample", p2, "--time", "t", "--rate", "10", "--sort", "-q"])
    assert r.code == 0, r.err
    p3 = tmp_path / "dup.csv"
    p3.write_text("t,qw,qx,qy,qz\n0,1,0,0,0\n0.1,1,0,0,0\n0.1,0,1,0,0\n0.3,1,0,0,0\n")
    r = run(["resample", p3, "--time", "t", "--rate", "10", "-q"])
    assert r.code == 1 and "row 3" in r.err
    r = run(["resample", p3, "--time", "t", "--rate", "10", "--dedupe", "last", "-q"])
    assert r.code == 0, r.err


@pytest.mark.parametrize("args,code,needle", [
    (["--rate", "100", "--step", "0.1"], 2, "exactly one"),
    ([], 2, "exactly one"),
    (["--rate", "100", "--start", "-1"], 1, "--extrapolate"),
    (["--rate", "-5"], 2, "--rate"),
    (["--rate", "100", "--method", "cubic"], 2, "--method"),
    # only one end given: the other is the input's own, and the message says so
    (["--rate", "100", "--start", "9"], 2, "--start 9 is after the input's last time 5.000211"),
    (["--rate", "100", "--end", "-3"], 2, "--end -3 is before the input's first time 0"),
    (["--rate", "100", "--start", "4", "--end", "3"], 2, "--end 3 is before --start 4"),
    (["--rate", "100", "--start", "1702540805123667679", "--time", "timestamp_ns"], 2,
     "--start 1702540805123667679 is after the input's last time 1702540805123667678"),
])
def test_usage_and_range_errors(args, code, needle):
    r = run(["resample", SAMPLE_CSV, "--time", "time", *args, "-q"])
    assert r.code == code, r.err
    assert r.err.startswith("Error: ") and needle in r.err and len(r.err.strip().splitlines()) == 1


def test_extrapolate_clamp_and_nan():
    r = run(["resample", SAMPLE_CSV, "--time", "time", "--step", "0.5", "--start", "-0.5", "--end", "5.5",
             "--extrapolate", "nan", "-q"])
    assert r.code == 0, r.err
    header, rows = read_csv_text(r.out)
    qw = column(header, rows, "Head_qw")
    assert np.isnan(qw[0]) and np.isnan(qw[-1]) and not np.any(np.isnan(qw[1:-1]))
    r = run(["resample", SAMPLE_CSV, "--time", "time", "--step", "0.5", "--start", "-0.5",
             "--extrapolate", "clamp", "-q"])
    assert r.code == 0, r.err
    header, rows = read_csv_text(r.out)
    _, _, _, q = sample("Head")
    got = np.column_stack([column(header, rows, f"Head_q{c}") for c in "wxyz"])
    assert angle_between(got[:1], q[:1]).max() < 1e-15


def test_time_column_must_exist_and_be_numeric(tmp_path):
    r = run(["resample", SAMPLE_CSV, "--time", "nope", "--rate", "10"])
    assert r.code == 2 and "--time" in r.err
    p = tmp_path / "t.csv"
    p.write_text("t,qw,qx,qy,qz\na,1,0,0,0\nb,1,0,0,0\n")
    r = run(["resample", p, "--time", "t", "--rate", "10"])
    assert r.code == 1 and "not numeric" in r.err


def _two_tracks(interleave: bool) -> str:
    rows = []
    for i, tt in enumerate([0.0, 0.1, 0.2, 0.3]):
        for subject in ("a", "b"):
            ang = 0.2 * i + (1.0 if subject == "b" else 0.0)
            rows.append((subject, f"{subject},{tt},{float(np.cos(ang / 2))!r},0,{float(np.sin(ang / 2))!r},0,{i}"))
    if not interleave:
        rows.sort(key=lambda r: r[0])
    return "subject,t,qw,qx,qy,qz,n\n" + "\n".join(r[1] for r in rows) + "\n"


def test_by_gives_the_same_answer_for_contiguous_and_interleaved_tracks(tmp_path):
    together, mixed = tmp_path / "together.csv", tmp_path / "mixed.csv"
    together.write_text(_two_tracks(False))
    mixed.write_text(_two_tracks(True))
    args = ["--time", "t", "--step", "0.05", "--by", "subject", "-q", "--chunk-rows", "3"]
    a = run(["resample", together, *args])
    b = run(["resample", mixed, *args])
    assert a.code == 0 and b.code == 0, (a.err, b.err)
    assert a.out == b.out
    header, rows = read_csv_text(a.out)
    assert [r[0] for r in rows] == ["a"] * 7 + ["b"] * 7
    # the counter n (0..3 at 10 Hz) is interpolated and rounded half up at 20 Hz
    assert column(header, rows, "n", int).tolist() == [0, 1, 1, 2, 2, 3, 3] * 2
    # the table is read whole, on stdin too: interleaved tracks need no second read
    c = run(["resample", "-", *args], stdin=mixed.read_bytes())
    assert c.code == 0 and c.out == a.out, c.err
    d = run(["resample", "-", *args], stdin=together.read_bytes())
    assert d.code == 0 and d.out == a.out
    # a bad time inside the second track is reported with its row in the file
    bad = together.read_text().splitlines()
    bad[6] = bad[6].replace(",0.1,", ",0.25,")  # b's second key now after its third
    (tmp_path / "bad.csv").write_text("\n".join(bad) + "\n")
    e = run(["resample", tmp_path / "bad.csv", *args])
    assert e.code == 1 and "subject='b'" in e.err and "row 7" in e.err, e.err


def test_progress_shows_each_step_when_asked(tmp_path, monkeypatch):
    """--progress: reading (rows), interpolating and writing, on stderr; stdout stays data."""
    n = 3000
    f = tmp_path / "t.csv"
    f.write_text("t,qw,qx,qy,qz\n" + "".join(f"{i / 100},1,0,0,0\n" for i in range(n)))
    from rotcli.cli import progress as progress_mod

    monkeypatch.setattr(progress_mod, "DELAY", 0.0)  # show at once, not after a second
    res = run(["resample", f, "--time", "t", "--rate", "50", "--progress", "-q"])
    assert res.code == 0, res.err
    assert "resample: reading" in res.err and "resample: interpolating 3,000 rows" in res.err
    assert "resample: writing 1,500 rows" in res.err
    assert res.text.splitlines()[0] == "t,qw,qx,qy,qz" and len(res.text.splitlines()) == 1501
    quiet = run(["resample", f, "--time", "t", "--rate", "50", "--no-progress", "-q"])
    assert quiet.code == 0 and quiet.err == "" and quiet.out == res.out
