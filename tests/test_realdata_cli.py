"""`rotcli convert` end to end on every real export in ../shared/realdata (and the tests/data copies).

Each file is read here a second time by hand (plain str.split on its known layout, no rotcli
code), the rotation cells are converted with scipy, and the CLI's CSV output is checked
against that: values within 1e-12, every other cell byte-identical (EuRoC's 19-digit ns
timestamps, Xsens' '00472' counters and empty cells, OpenSim's space-padded numbers), rows
that are not rotations (OptiTrack's untracked frames) NaN and counted in the warning.
Files that live only in ../shared skip when it is absent; the Apache-2.0 copies in tests/data
always run.
"""

from __future__ import annotations

import csv
import io
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from clirun import run

HERE = Path(__file__).parent
REAL = Path(os.environ.get("ROTCLI_REALDATA", HERE.parents[1] / "shared" / "realdata"))
DATA = HERE / "data"
TOL = 1e-12


# ------------------------------------------------------------------ independent raw readers
def _lines(path):
    return [ln.rstrip("\r") for ln in Path(path).read_text(encoding="utf-8").split("\n")]


def raw_optitrack(path):
    ls = _lines(path)
    assert ls[6].startswith("Frame,Time")
    return [ln.split(",") for ln in ls[7:] if ln]


def raw_qualisys(path):
    ls = _lines(path)
    assert ls[10].startswith("Frame\tTime")
    rows = [ln.split("\t") for ln in ls[11:] if ln]
    assert all(r[-1] == "" for r in rows)  # trailing TAB: no column
    return [r[:-1] for r in rows]


def raw_tab_after(path, marker_line):
    ls = _lines(path)
    k = next(i for i, ln in enumerate(ls) if marker_line(ln))
    return [ln.split("\t") for ln in ls[k + 2:] if ln.strip()]


def raw_xsens(path):
    return raw_tab_after(path, lambda ln: ln.startswith("// Firmware"))


def raw_opensim(path):
    return raw_tab_after(path, lambda ln: ln.strip() == "endheader")


def raw_csv_after_header(path):
    return [ln.split(",") for ln in _lines(path)[1:] if ln]


def raw_whitespace(path, skip=0):
    return [ln.split() for ln in _lines(path)[skip:] if ln.strip()]


def raw_sto(path):
    """OpenSense .sto: 'w,x,y,z' in each IMU cell -> flat row: time, w, x, y, z, w, x, ..."""
    return [[r[0]] + [v for cell in r[1:] for v in cell.split(",")] for r in raw_opensim(path)]


# ------------------------------------------------------------------ scipy oracle
def scipy_rotation(vals, src):
    kind, _, rest = src.partition(":")
    if kind == "quat":
        return Rotation.from_quat(vals, scalar_first=(rest in ("", "wxyz")))
    if kind == "matrix":
        m = vals.reshape(-1, 3, 3)
        return Rotation.from_matrix(m.transpose(0, 2, 1) if rest == "col" else m)
    if kind == "euler":
        seq, _, unit = rest.partition(":")
        return Rotation.from_euler(seq, vals, degrees=unit == "deg")
    raise AssertionError(src)


def scipy_values(rot, dst):
    kind, _, rest = dst.partition(":")
    if kind == "quat":
        return rot.as_quat(scalar_first=(rest in ("", "wxyz")))
    if kind == "matrix":
        m = rot.as_matrix()
        return (m.transpose(0, 2, 1) if rest == "col" else m).reshape(-1, 9)
    if kind == "euler":
        seq, _, unit = rest.partition(":")
        return rot.as_euler(seq, degrees=unit == "deg")
    if kind == "rotvec":
        return rot.as_rotvec()
    raise AssertionError(dst)


def angle_between(a, b):
    return (a.inv() * b).magnitude()


# ------------------------------------------------------------------ the cases
@dataclass
class Case:
    file: str
    raw: object  # path -> list of rows (lists of cell text)
    to: str
    groups: list  # (raw column indices in src order, src spec, output names)
    args: list = field(default_factory=list)
    copy: str | None = None  # the same file (or an excerpt) in tests/data
    nan_rows: dict = field(default_factory=dict)  # group index -> expected NaN row count


def _names(prefix, suffixes):
    return [prefix + s for s in suffixes]


Q = ("qw", "qx", "qy", "qz")
M = ("r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33")

CASES = {
    "optitrack": Case(
        "optitrack_motive_pathviewr_example.csv", raw_optitrack, "matrix",
        [(list(range(b, b + 4)), "quat:xyzw", _names(f"device0{d} ", M)) for b, d in ((2, 2), (10, 3), (18, 5))],
        nan_rows={0: 1, 1: 2, 2: 186},
    ),
    "qualisys": Case(
        "qualisys_6D_PSVH_frames3001-6000.tsv", raw_qualisys, "euler:XYZ:deg",
        [(list(range(9, 18)), "matrix:col", ["X1_deg", "Y2_deg", "Z3_deg"])],
    ),
    "xsens": Case(
        "xsens_mtmanager_rotmatrix_00B421E6.txt", raw_xsens, "quat",
        # file order Mat[1][1] Mat[2][1] Mat[3][1] Mat[1][2] ...: column-major
        [(list(range(17, 26)), "matrix:col", list(Q))],
        copy="xsens_mtmanager_rotmatrix_excerpt.txt",
    ),
    "opensense": Case(
        "opensense_xsens_quaternions_RHJCSwinger.sto", raw_sto, "rotvec",
        [(list(range(1 + 4 * j, 5 + 4 * j)), "quat:wxyz", _names(f"{imu}_imu_", ("rvx", "rvy", "rvz")))
         for j, imu in enumerate(["torso", "pelvis", "tibia_r", "femur_r", "tibia_l", "femur_l", "calcn_r", "calcn_l"])],
        copy="opensense_quaternions_excerpt.sto",
    ),
    # OpenSim gait models: pelvis and hip are body-fixed Z (tilt/flexion), X (list/adduction),
    # Y (rotation) sequences -> intrinsic ZXY in degrees ("Angles are in degrees.").
    "opensim": Case(
        "opensim_subject01_walk1_ik.mot", raw_opensim, "quat",
        [([1, 2, 3], "euler:ZXY:deg", _names("pelvis_", Q)),
         ([7, 8, 9], "euler:ZXY:deg", _names("hip_r_", Q)),
         ([14, 15, 16], "euler:ZXY:deg", _names("hip_l_", Q))],
        args=["--from", "euler:ZXY:deg", "-c", "pelvis_tilt,pelvis_list,pelvis_rotation",
              "-c", "hip_flexion_r,hip_adduction_r,hip_rotation_r", "-c", "hip_flexion_l,hip_adduction_l,hip_rotation_l",
              "--out-columns", ",".join(_names("pelvis_", Q)), "--out-columns", ",".join(_names("hip_r_", Q)),
              "--out-columns", ",".join(_names("hip_l_", Q))],
        copy="opensim_subject01_walk1_ik.mot",
    ),
    "euroc": Case(
        "euroc_V102_groundtruth_first2000.csv", raw_csv_after_header, "matrix",
        [([4, 5, 6, 7], "quat:wxyz", _names("q_RS_", M))],
    ),
    "tum": Case(
        "tum_freiburg1_xyz-groundtruth.txt", lambda p: raw_whitespace(p, 3), "matrix",
        [([4, 5, 6, 7], "quat:xyzw", list(M))],
    ),
    "kitti": Case(
        "kitti_00_gt_poses.txt", raw_whitespace, "quat",
        [([0, 1, 2, 4, 5, 6, 8, 9, 10], "matrix:row", list(Q))],
    ),
    "sensorlogger_android": Case(  # qz,qy,qx,qw: mapped by name
        "sensorlogger_skiing_Orientation.csv", raw_csv_after_header, "matrix",
        [([4, 3, 2, 5], "quat:xyzw", list(M))],
    ),
    "sensorlogger_ios": Case(  # yaw,qx,qz,roll,qw,qy,pitch: shuffled
        "sensorlogger_ios_fall_Orientation_first3000.csv", raw_csv_after_header, "matrix",
        [([6, 3, 7, 4], "quat:wxyz", list(M))],
    ),
}

PARAMS = [pytest.param(k, "real", id=f"{k}-real") for k in CASES] + \
    [pytest.param(k, "copy", id=f"{k}-copy") for k, c in CASES.items() if c.copy]


def _path(case, where):
    p = (DATA / case.copy) if where == "copy" else (REAL / case.file)
    if not p.exists():
        pytest.skip(f"{p} is absent")
    return p


def _parse_csv(data: bytes):
    rows = list(csv.reader(io.StringIO(data.decode("utf-8"))))
    return rows[0], rows[1:]


def _floats(rows, idx):
    def f(c):
        c = c.strip()
        return float(c) if c else np.nan

    return np.array([[f(r[i]) for i in idx] for r in rows], dtype=float)


def _convert(case, path, *extra):
    r = run(["convert", path, "--to", case.to, *case.args, *extra])
    assert r.code == 0, r.err
    assert "Traceback" not in r.err
    return r


@pytest.mark.parametrize("key,where", PARAMS)
def test_convert_values_and_passthrough(key, where):
    case = CASES[key]
    path = _path(case, where)
    raw = case.raw(path)
    r = _convert(case, path)
    head, out = _parse_csv(r.out)
    assert len(out) == len(raw)
    if not case.args:  # found by discovery: the stderr line says what
        assert f"found {len(case.groups)} rotation group" in r.err
    in_rot = sorted(i for idx, _, _ in case.groups for i in idx)
    out_rot = []
    for gi, (idx, src, names) in enumerate(case.groups):
        pos = [head.index(n) for n in names]
        assert pos == list(range(pos[0], pos[0] + len(names))), "group outputs stand together"
        out_rot += pos
        vals = _floats(raw, idx)
        bad = ~np.isfinite(vals).all(axis=1)
        got = _floats(out, pos)
        assert np.isnan(got[bad]).all() and np.isfinite(got[~bad]).all()
        assert bad.sum() == case.nan_rows.get(gi, 0)
        if bad.any():  # counted in one warning line naming the group and its first row (1-based)
            first = int(np.flatnonzero(bad)[0]) + 1
            assert re.search(rf"warning: .*: {int(bad.sum())} row\(s\) of {re.escape(names[0][:-3])}.* "
                             rf"written as NaN \(rows {first}[,)]", r.err), r.err
        rot = scipy_rotation(vals[~bad], src)
        want = scipy_values(rot, case.to)
        got = got[~bad]
        if case.to.startswith("quat"):
            sign = np.where(np.sum(got * want, axis=1) < 0, -1.0, 1.0)
            assert np.abs(got - sign[:, None] * want).max() < TOL
        elif case.to.startswith("euler"):
            seq, _, unit = case.to.partition(":")[2].partition(":")
            assert angle_between(Rotation.from_euler(seq, got, degrees=unit == "deg"), rot).max() < TOL
            assert np.abs(got - want).max() < 1e-9  # the same angles as scipy (ranges, branch)
        else:
            assert np.abs(got - want).max() < TOL
    # every other cell is byte-identical to the input cell, in order
    keep_in = [i for i in range(len(raw[0])) if i not in in_rot]
    keep_out = [i for i in range(len(head)) if i not in out_rot]
    assert len(keep_in) == len(keep_out)
    for a, b in zip(raw, out):
        assert [a[i] for i in keep_in] == [b[i] for i in keep_out]


def test_every_text_file_is_covered():
    if not REAL.is_dir():
        pytest.skip("../shared/realdata is absent")
    text = {p.name for p in REAL.iterdir() if p.suffix in (".csv", ".tsv", ".txt", ".sto", ".mot")}
    covered = {c.file for c in CASES.values()} | {"README.txt", "kitti_00_gt_times.txt"}
    assert text == covered


def test_kitti_times_file_has_no_rotations_clean_error():
    p = REAL / "kitti_00_gt_times.txt"
    if not p.exists():
        pytest.skip(f"{p} is absent")
    r = run(["convert", p, "--to", "quat"])
    assert r.code == 1 and r.out == b""
    lines = r.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: ") and "no rotation columns" in lines[0]


def test_qualisys_euler_output_matches_the_files_own_angles():
    """Rot[0..8] (column-major) -> euler:XYZ:deg reproduces the file's Roll/Pitch/Yaw."""
    case = CASES["qualisys"]
    path = _path(case, "real")
    raw = case.raw(path)
    head, out = _parse_csv(_convert(case, path).out)
    got = _floats(out, [head.index(n) for n in ("X1_deg", "Y2_deg", "Z3_deg")])
    rpy = _floats(raw, [5, 6, 7])
    # 5 decimals in the file: matrix cells are rounded to 5e-6 -> angles to a few 1e-4 degrees
    assert np.abs(got - rpy).max() < 2e-3
    assert rpy[:, 2].min() < 0 and rpy[:, 2].max() > 30  # yaw turns (to 40 deg here), so the check is not trivial


def test_xsens_quaternion_sign_is_continuous_and_counter_text_stays():
    case = CASES["xsens"]
    path = _path(case, "copy")
    head, out = _parse_csv(_convert(case, path).out)
    q = _floats(out, [head.index(n) for n in Q])
    assert (np.sum(q[1:] * q[:-1], axis=1) > 0).all()  # matrix input: --sign continuous by default
    assert out[0][0] == "00472" and out[0][1] == ""


def test_opensense_sign_flips_pass_through_with_keep_and_vanish_with_continuous():
    case = CASES["opensense"]
    path = _path(case, "real")
    raw = case.raw(path)
    tib = _floats(raw, [9, 10, 11, 12])  # tibia_r_imu
    flips = int((np.sum(tib[1:] * tib[:-1], axis=1) < 0).sum())
    assert flips == 17  # README: w >= 0 enforced -> 17 flips
    for sign, want in (("keep", 17), ("continuous", 0)):
        r = run(["convert", path, "--to", "quat", "--sign", sign])
        assert r.code == 0, r.err
        head, out = _parse_csv(r.out)
        q = _floats(out, [head.index(f"tibia_r_imu_{c}") for c in Q])
        assert int((np.sum(q[1:] * q[:-1], axis=1) < 0).sum()) == want


def test_euroc_to_parquet_keeps_nanoseconds_as_exact_int64(tmp_path):
    import pyarrow.parquet as pq

    case = CASES["euroc"]
    path = _path(case, "real")
    raw = case.raw(path)
    out = tmp_path / "e.parquet"
    r = run(["convert", path, "-o", out, "--to", "quat"])
    assert r.code == 0, r.err
    t = pq.read_table(out)
    assert str(t.schema.field("timestamp").type) == "int64"
    ts = t.column("timestamp").to_pylist()
    assert ts == [int(row[0]) for row in raw]
    assert ts[0] == 1403715524907143168  # 19 digits: a float64 would round this
    assert t.column("p_RS_R_x [m]").to_pylist() == [float(row[1]) for row in raw]
    # --to quat is the input's own spec: the input's names are kept (issue 33)
    q = np.column_stack([t.column(f"q_RS_{c} []").to_numpy() for c in "wxyz"])
    want = _floats(raw, [4, 5, 6, 7])
    want /= np.linalg.norm(want, axis=1, keepdims=True)
    assert np.abs(q - want).max() < TOL  # --sign keep for quaternion input: signs as in the file
    flips = int((np.sum(q[1:] * q[:-1], axis=1) < 0).sum())
    assert flips == 2  # README: two hemisphere flips in the excerpt, kept


def test_stdin_to_stdout_pipeline_on_tum():
    case = CASES["tum"]
    path = _path(case, "real")
    r = run(["convert", "-", "--input-format", "txt", "--to", "matrix"], stdin=path.read_bytes())
    assert r.code == 0, r.err
    ref = _convert(case, path)
    assert r.out == ref.out


def test_opensim_space_padded_numbers_become_float_columns_in_parquet(tmp_path):
    import pyarrow.parquet as pq

    case = CASES["opensim"]
    path = _path(case, "copy")
    raw = case.raw(path)
    out = tmp_path / "m.parquet"
    r = run(["convert", path, "-o", out, "--to", "quat", *case.args])
    assert r.code == 0, r.err
    t = pq.read_table(out)
    assert raw[0][0] == "      0.50000000"  # the cells are space-padded
    for name in ("time", "pelvis_tx", "knee_angle_r", "mtp_angle_r"):
        assert str(t.schema.field(name).type) == "double", name
    assert t.column("time").to_pylist() == [float(r0[0]) for r0 in raw]
    assert t.column("knee_angle_r").to_pylist() == [float(r0[10]) for r0 in raw]
