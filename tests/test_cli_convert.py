"""`rotcli convert` and `rotcli devices` end to end, on the sample track and small files."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pyarrow.parquet as pq
import pytest
from scipy.spatial.transform import Rotation as R

import oracle
from clirun import SAMPLE_CSV, SAMPLE_PARQUET, run, run_process

BODIES = ("Hips", "Chest", "Head", "RightHand")


def read_csv_text(data: bytes):
    rows = list(csv.reader(io.StringIO(data.decode("utf-8"))))
    return rows[0], rows[1:]


def column(header, rows, name, dtype=float):
    i = header.index(name)
    return np.array([dtype(r[i]) for r in rows])


def sample_quats(body):
    header, rows = read_csv_text(open(SAMPLE_CSV, "rb").read())
    q = np.column_stack([column(header, rows, f"{body}_q{c}") for c in "wxyz"])
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def angle_between(q1, q2):
    """Rotation angle between quaternions (normalised here), sign-blind and exact for tiny
    angles (2*arccos(|dot|) would lose half the digits): :func:`oracle.quat_angle`."""
    q1 = q1 / np.linalg.norm(q1, axis=1, keepdims=True)
    q2 = q2 / np.linalg.norm(q2, axis=1, keepdims=True)
    return oracle.quat_angle(q1, q2)


def test_sample_round_trip_through_euler_degrees(tmp_path):
    out1 = tmp_path / "euler.csv"
    r = run(["convert", SAMPLE_CSV, "--to", "euler:ZYX:deg", "-o", out1])
    assert r.code == 0, r.err
    assert "found 4 rotation groups" in r.err
    out2 = tmp_path / "back.csv"
    r = run(["convert", out1, "--from", "euler:ZYX:deg", "-c", "Hips_Z1_deg,Hips_Y2_deg,Hips_X3_deg",
             "--to", "quat", "-o", out2])
    assert r.code == 0, r.err
    header, rows = read_csv_text(out2.read_bytes())
    back = np.column_stack([column(header, rows, f"Hips_q{c}") for c in "wxyz"])
    # the angle between a quaternion and its round trip: far below 1e-12 rad
    err = R.from_quat(back, scalar_first=True) * R.from_quat(sample_quats("Hips"), scalar_first=True).inv()
    assert err.magnitude().max() < 1e-12


def test_values_match_scipy_and_passthrough_is_exact(tmp_path):
    out = tmp_path / "m.csv"
    r = run(["convert", SAMPLE_CSV, "--to", "matrix:col", "-o", out])
    assert r.code == 0, r.err
    in_header, in_rows = read_csv_text(open(SAMPLE_CSV, "rb").read())
    header, rows = read_csv_text(out.read_bytes())
    assert len(rows) == len(in_rows) == 600
    # passthrough columns: same text, same place relative to each other
    passthrough = [c for c in in_header if "_q" not in c]
    for c in passthrough:
        assert [row[in_header.index(c)] for row in in_rows] == [row[header.index(c)] for row in rows]
    # rotation columns replaced where they stood
    i = header.index("Hips_z")
    assert header[i + 1: i + 10] == [f"Hips_r{a}{b}" for b in (1, 2, 3) for a in (1, 2, 3)]
    for body in BODIES:
        m = np.column_stack([column(header, rows, f"{body}_r{a}{b}") for b in (1, 2, 3) for a in (1, 2, 3)])
        want = R.from_quat(sample_quats(body), scalar_first=True).as_matrix().transpose(0, 2, 1).reshape(-1, 9)
        assert np.abs(m - want).max() < 1e-14


def test_explicit_groups_out_columns_and_keep_input(tmp_path):
    out = tmp_path / "rv.csv"
    r = run(["convert", SAMPLE_CSV, "--from", "quat",
             "-c", "Head_qw,Head_qx,Head_qy,Head_qz", "--out-columns", "head_rx,head_ry,head_rz",
             "-c", "Hips_qw,Hips_qx,Hips_qy,Hips_qz", "--out-columns", "hips_rx,hips_ry,hips_rz",
             "--to", "rotvec", "--keep-input", "-o", out])
    assert r.code == 0, r.err
    header, rows = read_csv_text(out.read_bytes())
    i = header.index("Head_qz")
    assert header[i + 1: i + 4] == ["head_rx", "head_ry", "head_rz"]
    assert "Hips_qw" in header and "Chest_qw" in header  # kept / untouched
    rv = np.column_stack([column(header, rows, f"hips_r{c}") for c in "xyz"])
    want = R.from_quat(sample_quats("Hips"), scalar_first=True).as_rotvec()
    assert np.abs(rv - want).max() < 1e-13


def test_parquet_to_parquet(tmp_path):
    out = tmp_path / "e.parquet"
    r = run(["convert", SAMPLE_PARQUET, "--to", "euler:xyz", "-o", out])
    assert r.code == 0, r.err
    t = pq.read_table(out)
    src = pq.read_table(SAMPLE_PARQUET)
    assert t.column("timestamp_ns").to_pylist() == src.column("timestamp_ns").to_pylist()
    assert str(t.schema.field("timestamp_ns").type) == "int64"
    e = np.column_stack([t.column(f"Chest_{c}{i}").to_numpy() for i, c in enumerate("xyz", 1)])
    q = np.column_stack([src.column(f"Chest_q{c}").to_numpy() for c in "wxyz"])
    got = R.from_euler("xyz", e)
    assert (got * R.from_quat(q, scalar_first=True).inv()).magnitude().max() < 1e-12


def test_stdin_to_stdout_and_single_precision():
    data = open(SAMPLE_CSV, "rb").read()
    r = run(["convert", "-", "--to", "quat:xyzw", "--precision", "single", "-q"], stdin=data)
    assert r.code == 0, r.err
    header, rows = read_csv_text(r.out)
    assert header[6:10] == ["Hips_qx", "Hips_qy", "Hips_qz", "Hips_qw"]
    q = np.column_stack([column(header, rows, f"Hips_q{c}") for c in "wxyz"])
    assert angle_between(q, sample_quats("Hips")).max() < 1e-5
    # float32 results are written in float32's shortest form, not with float64 noise
    cells = [r[i] for r in rows for i, name in enumerate(header) if "_q" in name]
    assert len(cells) == 16 * len(rows)
    shortest = [np.format_float_positional(np.float32(c), unique=True, trim="-") for c in cells]
    assert cells == shortest, next((c, s) for c, s in zip(cells, shortest) if c != s)


def _small_csv(tmp_path, rows, header="t,qw,qx,qy,qz"):
    p = tmp_path / "small.csv"
    p.write_text(header + "\n" + "\n".join(rows) + "\n")
    return p


def test_nan_rows_are_kept_counted_and_strict_names_the_row(tmp_path):
    p = _small_csv(tmp_path, ["0,1,0,0,0", "1,0,0,0,0", "2,nan,0,0,1", "3,0,0,0,1"])
    r = run(["convert", p, "--from", "quat", "-c", "qw,qx,qy,qz", "--to", "matrix"])
    assert r.code == 0, r.err
    assert "2 row(s)" in r.err and "rows 2, 3" in r.err
    header, rows = read_csv_text(r.out)
    assert rows[1][1] == "nan" or rows[1][1].lower() == "nan"
    assert column(header, rows, "r11")[3] == -1.0
    out = tmp_path / "strict.csv"
    r = run(["convert", p, "--from", "quat", "-c", "qw,qx,qy,qz", "--to", "matrix", "--strict", "-o", out])
    assert r.code == 1
    assert r.err.startswith("Error: ") and "row 2" in r.err and len(r.err.strip().splitlines()) == 1
    assert not out.exists()


def test_gimbal_lock_is_counted(tmp_path):
    p = _small_csv(tmp_path, ["0,30,90,10", "1,10,20,30", "2,-45,-90,5"], header="t,a,b,c")
    r = run(["convert", p, "--from", "euler:ZYX:deg", "-c", "a,b,c", "--to", "euler:ZYX:deg"])
    assert r.code == 0, r.err
    assert "2 row(s)" in r.err and "gimbal lock" in r.err
    header, rows = read_csv_text(r.out)
    third = column(header, rows, "c")  # the same spec in and out keeps the input names (issue 33)
    assert third[0] == 0.0 and third[2] == 0.0


def test_sign_continuous_across_chunks(tmp_path, monkeypatch):
    monkeypatch.setattr("rotcli.cli.io_options.MIN_CHUNK_ROWS", 1)  # chunks of 37 rows, as asked
    rng = np.random.default_rng(3)
    steps = R.from_rotvec(rng.normal(scale=0.05, size=(500, 3)))
    track = steps[0]
    quats = []
    for s in steps:
        track = s * track
        q = track.as_quat(scalar_first=True)
        quats.append(q if rng.random() < 0.5 else -q)  # random sign flips
    lines = [",".join(repr(float(v)) for v in q) for q in quats]
    p = _small_csv(tmp_path, lines, header="qw,qx,qy,qz")
    r = run(["convert", p, "--from", "quat", "--to", "quat", "--sign", "continuous", "--chunk-rows", "37", "-q"])
    assert r.code == 0, r.err
    header, rows = read_csv_text(r.out)
    q = np.array([[float(v) for v in row] for row in rows])
    assert np.all(np.sum(q[1:] * q[:-1], axis=1) >= 0)
    assert angle_between(q, np.array(quats)).max() < 1e-12


def test_usage_errors_are_one_line_exit_2(tmp_path):
    r = run(["convert", SAMPLE_CSV, "--to", "euler:XXY"])
    assert r.code == 2 and r.err.startswith("Error: ") and "valid forms" in r.err
    assert len(r.err.strip().splitlines()) == 1
    for bad in ("eulr:ZYX", "quat:zyxw", "matrix:diag"):  # one line of about 300 characters at most
        r = run(["convert", SAMPLE_CSV, "--to", bad])
        assert r.code == 2 and len(r.err.strip().splitlines()) == 1 and len(r.err.strip()) <= 310, r.err
    r = run(["convert", SAMPLE_CSV, "-c", "Hips_qw,Hips_qx,Hips_qy,Hips_qz", "--to", "matrix"])
    assert r.code == 2 and "--from" in r.err
    r = run(["convert", SAMPLE_CSV, "--from", "quat", "-c", "Hips_qw,Hips_qx,Hips_qy", "--to", "matrix"])
    assert r.code == 2 and "4" in r.err
    r = run(["convert", SAMPLE_CSV, "--to", "matrix", "--device", "no-such-device"])
    assert r.code == 2 and "--device" in r.err
    out = tmp_path / "exists.csv"
    out.write_text("keep me\n")
    r = run(["convert", SAMPLE_CSV, "--to", "matrix", "-o", out])
    assert r.code == 2 and "--overwrite" in r.err
    assert out.read_text() == "keep me\n"


@pytest.mark.parametrize("verb", ["convert", "resample"])
def test_overwrite_replaces_the_output_and_keeps_its_permissions(tmp_path, verb):
    import os
    import stat

    from scipy.spatial.transform import Slerp

    q = R.from_rotvec([[0.1, 0.2, 0.3], [-0.5, 0.4, 1.2], [2.0, -1.0, 0.5]])
    src = tmp_path / "in.csv"
    src.write_text("t,qw,qx,qy,qz\n" + "".join(
        f"{t},{','.join(repr(float(v)) for v in row)}\n" for t, row in zip((0.0, 1.0, 2.0), q.as_quat(scalar_first=True))))
    ext = ".csv" if verb == "convert" else ".parquet"
    out = tmp_path / f"old{ext}"
    out.write_bytes(b"old,contents\n1,2\n")
    os.chmod(out, 0o640)  # not what a new file gets (0o666 less the umask)
    args = ["--to", "matrix"] if verb == "convert" else ["--time", "t", "--step", "0.5", "--method", "slerp"]
    r = run([verb, src, *args, "-o", out, "--overwrite"])
    assert r.code == 0, r.err
    assert stat.S_IMODE(out.stat().st_mode) == 0o640
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.csv", out.name]  # no temporary left
    if verb == "convert":
        header, rows = read_csv_text(out.read_bytes())
        assert header == ["t", "r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33"]
        got = np.array(rows, dtype=float)
        assert np.array_equal(got[:, 0], [0, 1, 2])
        assert np.allclose(got[:, 1:], q.as_matrix().reshape(3, 9), rtol=0, atol=1e-12)
    else:
        t = pq.read_table(out)
        assert t.column_names == ["t", "qw", "qx", "qy", "qz"]
        tn = t.column("t").to_numpy()
        assert np.array_equal(tn, [0, 0.5, 1, 1.5, 2])
        got = np.column_stack([t.column(c).to_numpy() for c in ("qw", "qx", "qy", "qz")])
        want = Slerp([0, 1, 2], q)(tn).as_quat(scalar_first=True)
        assert oracle.quat_angle(got, want).max() <= 1e-12


def test_devices_lists_and_json():
    r = run(["devices"])
    assert r.code == 0
    text = r.text
    assert "numpy" in text
    r = run(["devices", "--json"])
    assert r.code == 0
    payload = json.loads(r.out)
    assert payload["fallback"] == "numpy"
    for d in payload["devices"]:
        assert {"index", "platform", "name", "type", "compute_units", "global_mem_bytes",
                "max_work_group_size", "fp64", "opencl_c_version", "default"} <= set(d)
    if payload["devices"]:
        assert sum(d["default"] for d in payload["devices"]) == 1
    r = run(["devices"], env={"ROTCLI_NO_OPENCL": "1"})
    assert r.code == 0 and "No OpenCL platform" in r.text


def test_python_m_rotcli_version_and_help():
    r = run_process(["--version"])
    assert r.code == 0 and r.out.decode().startswith("rotcli ")
    r = run_process(["convert", "--help"])
    assert r.code == 0 and b"Example" in r.out


@pytest.mark.parametrize("device", ["numpy", None])
def test_numpy_device_gives_the_same_file(tmp_path, device):
    args = ["convert", SAMPLE_CSV, "--to", "axisangle:deg", "-q"]
    a = run(args + ["--device", "numpy"])
    b = run(args + (["--device", device] if device else []))
    assert a.code == b.code == 0
    ha, ra = read_csv_text(a.out)
    hb, rb = read_csv_text(b.out)
    assert ha == hb
    x = np.array([[float(v) for v in row] for row in ra])
    y = np.array([[float(v) for v in row] for row in rb])
    assert np.allclose(x, y, rtol=0, atol=1e-11)


def test_discovered_groups_keep_their_own_sequences(tmp_path):
    """Two Euler groups in rotcli's own naming, of different sequences: each is read
    with its own (forcing the first group's sequence on the second was silently wrong)."""
    rng = np.random.default_rng(5)
    a = R.random(20, random_state=1)
    b = R.random(20, random_state=2)
    ea, eb = a.as_euler("ZYX"), b.as_euler("xyz", degrees=True)
    p = tmp_path / "two.csv"
    rows = [",".join(repr(float(v)) for v in (*x, *y)) for x, y in zip(ea, eb)]
    p.write_text("Arm_Z1,Arm_Y2,Arm_X3,Leg_x1_deg,Leg_y2_deg,Leg_z3_deg\n" + "\n".join(rows) + "\n")
    r = run(["convert", p, "--to", "quat"])
    assert r.code == 0, r.err
    assert "euler:ZYX" in r.err and "euler:xyz:deg" in r.err
    header, out = read_csv_text(r.out)
    qa = np.column_stack([column(header, out, f"Arm_q{c}") for c in "wxyz"])
    qb = np.column_stack([column(header, out, f"Leg_q{c}") for c in "wxyz"])
    assert angle_between(qa, a.as_quat(scalar_first=True)).max() < 1e-12
    assert angle_between(qb, b.as_quat(scalar_first=True)).max() < 1e-12
    del rng
