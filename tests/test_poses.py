"""TUM / KITTI / EuRoC trajectories written and read (rotcli/io/poses.py, rotcli/io/timetext.py).

Outputs are read back here with str.split and scipy: the layout (header, fields a line),
times as exact text (integer ns <-> decimal seconds, compared as integers/strings), positions
as the very text of the input, rotations to 1e-12 rad.  The synthetic files mimic the real
exports (EuRoC: 19-digit ns with jitter, w >= 0, 6-decimal quaternions that are not unit);
the real ones in ../shared/realdata run when it is present.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from clirun import run
from rotcli.io.poses import find_positions

HERE = Path(__file__).parent
REAL = Path(os.environ.get("ROTCLI_REALDATA", HERE.parents[1] / "shared" / "realdata"))
TOL = 1e-12
EUROC_HEAD = "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []"


def write_euroc(path, n=300, seed=4):
    rng = np.random.default_rng(seed)
    t0 = 1403715524907143168
    ns = t0 + np.cumsum(np.r_[0, 5_000_000 + rng.integers(-64, 65, n - 1)])
    rot = Rotation.from_rotvec(np.cumsum(rng.normal(scale=0.05, size=(n, 3)), axis=0) + [0, 0, 3.0])
    q = rot.as_quat(scalar_first=True)
    q[q[:, 0] < 0] *= -1  # the exporter's w >= 0
    pos = np.cumsum(rng.normal(scale=0.01, size=(n, 3)), axis=0)
    lines = [EUROC_HEAD + ",v_RS_R_x [m s^-1]"]
    for i in range(n):
        cells = [str(int(ns[i]))] + [f"{v:.6f}" for v in pos[i]] + [f"{v:.6f}" for v in q[i]] + ["0.001"]
        lines.append(",".join(cells))
    Path(path).write_text("\n".join(lines) + "\n")
    return [ln.split(",") for ln in lines[1:]]


def quats(rows, idx, scalar_first):
    return Rotation.from_quat(np.array([[float(r[i]) for i in idx] for r in rows]), scalar_first=scalar_first)


def angle(a: Rotation, b: Rotation):
    return (a.inv() * b).magnitude()


def seconds(ns: str) -> str:
    v = int(ns)
    return f"{v // 10**9}.{v % 10**9:09d}"


def _ok(r):
    assert r.code == 0, r.err
    assert "Traceback" not in r.err
    return r


def test_euroc_to_tum_to_kitti_and_back(tmp_path):
    src = tmp_path / "gt.csv"
    raw = write_euroc(src)
    want = quats(raw, [4, 5, 6, 7], True)

    tum = tmp_path / "gt.tum"
    _ok(run(["convert", str(src), "--input-format", "euroc", "--output-format", "tum", "-o", str(tum), "-q"]))
    lines = tum.read_text().split("\n")
    assert lines[0] == "# timestamp tx ty tz qx qy qz qw" and lines[-1] == ""
    t_rows = [ln.split(" ") for ln in lines[1:-1]]
    assert len(t_rows) == len(raw) and {len(r) for r in t_rows} == {8}
    assert t_rows[0][0] == "1403715524.907143168"
    assert [r[0] for r in t_rows] == [seconds(r[0]) for r in raw]  # exact decimal seconds
    assert [r[1:4] for r in t_rows] == [r[1:4] for r in raw]  # the positions' own text
    assert angle(quats(t_rows, [1 + 3, 5, 6, 7], False), want).max() < TOL

    kitti, times = tmp_path / "gt.kitti", tmp_path / "times.txt"
    _ok(run(["convert", str(tum), "--input-format", "tum", "--output-format", "kitti", "-o", str(kitti),
             "--times-output", str(times), "-q"]))
    k_rows = [ln.split(" ") for ln in kitti.read_text().splitlines()]
    assert len(k_rows) == len(raw) and {len(r) for r in k_rows} == {12}
    m = np.array([[float(v) for v in r] for r in k_rows]).reshape(-1, 3, 4)
    assert np.abs(m[:, :, :3] @ m[:, :, :3].transpose(0, 2, 1) - np.eye(3)).max() < 1e-14
    assert angle(Rotation.from_matrix(m[:, :, :3]), want).max() < TOL
    assert [[r[3], r[7], r[11]] for r in k_rows] == [r[1:4] for r in raw]
    assert times.read_text().splitlines() == [r[0] for r in t_rows]

    back = tmp_path / "back.csv"
    _ok(run(["convert", str(kitti), "--input-format", "kitti", "--times-input", str(times),
             "--output-format", "euroc", "-o", str(back), "-q"]))
    lines = back.read_text().splitlines()
    assert lines[0] == EUROC_HEAD
    e_rows = [ln.split(",") for ln in lines[1:]]
    assert [r[0] for r in e_rows] == [r[0] for r in raw]  # the same integer nanoseconds
    assert [r[1:4] for r in e_rows] == [r[1:4] for r in raw]
    assert angle(quats(e_rows, [4, 5, 6, 7], True), want).max() < TOL


def test_plain_csv_input_finds_time_positions_and_the_ns_unit(tmp_path):
    src = tmp_path / "gt.csv"
    raw = write_euroc(src, n=20)
    r = _ok(run(["convert", str(src), "--output-format", "tum"]))  # no --input-format: found by name
    rows = [ln.split(" ") for ln in r.text.splitlines()[1:]]
    assert [x[0] for x in rows] == [seconds(x[0]) for x in raw]
    assert "read as ns" in r.err
    r = _ok(run(["convert", str(src), "--output-format", "tum", "--time-unit", "us", "-q"]))
    first = r.text.splitlines()[1].split(" ")[0]
    assert first == "1403715524907.143168"


def test_reading_the_layouts_needs_no_other_option(tmp_path):
    rot = Rotation.random(5, random_state=1)
    q = rot.as_quat()  # x y z w
    tum = tmp_path / "evo.txt"  # evo writes TUM without any header line
    tum.write_text("".join(f"{i}.5 1 2 {i} " + " ".join(repr(float(v)) for v in q[i]) + "\n" for i in range(5)))
    r = _ok(run(["convert", str(tum), "--input-format", "tum", "--to", "rotvec"]))
    lines = r.text.splitlines()
    assert lines[0] == "timestamp,tx,ty,tz,rvx,rvy,rvz"
    rv = np.array([[float(v) for v in ln.split(",")[4:]] for ln in lines[1:]])
    assert angle(Rotation.from_rotvec(rv), rot).max() < TOL
    assert [ln.split(",")[0] for ln in lines[1:]] == [f"{i}.5" for i in range(5)]

    m = rot.as_matrix()
    kitti = tmp_path / "00.txt"
    kitti.write_text("".join(" ".join(f"{v:.9e}" for v in np.c_[m[i], [7, 8, i]].ravel()) + "\n" for i in range(5)))
    r = _ok(run(["convert", str(kitti), "--input-format", "kitti", "--to", "quat"]))
    lines = r.text.splitlines()
    assert lines[0] == "qw,qx,qy,qz,tx,ty,tz"
    assert [ln.split(",")[4:] for ln in lines[1:]] == [["7.000000000e+00", "8.000000000e+00", f"{i:.9e}"]
                                                       for i in range(5)]


def test_resample_euroc_to_tum_on_an_exact_grid(tmp_path):
    src = tmp_path / "gt.csv"
    raw = write_euroc(src)
    r = _ok(run(["resample", str(src), "--input-format", "euroc", "--rate", "20", "--method", "slerp",
                 "--output-format", "tum", "-q"]))
    rows = [ln.split(" ") for ln in r.text.splitlines()[1:]]
    ns = np.array([int(x[0]) for x in raw])
    t0 = int(ns[0])
    n = (int(ns[-1]) - t0) // 50_000_000 + 1
    assert [x[0] for x in rows] == [seconds(str(t0 + k * 50_000_000)) for k in range(n)]
    keys = quats(raw, [4, 5, 6, 7], True)
    tk = (ns - t0) / 1e9
    tt = np.arange(n) * 0.05
    assert angle(quats(rows, [4, 5, 6, 7], False), Slerp(tk, keys)(tt)).max() < TOL
    px = np.array([float(x[1]) for x in raw])
    assert np.abs(np.array([float(x[1]) for x in rows]) - np.interp(tt, tk, px)).max() < 1e-12


def test_position_columns_by_name():
    assert find_positions(["t", "x", "y", "z", "qw", "qx", "qy", "qz"]) == [("x", "y", "z")]
    assert find_positions(["timestamp", "tx", "ty", "tz", "qx"]) == [("tx", "ty", "tz")]
    assert find_positions(["#timestamp", "p_RS_R_x [m]", "p_RS_R_y [m]", "p_RS_R_z [m]", "q_RS_w []"]) == \
        [("p_RS_R_x [m]", "p_RS_R_y [m]", "p_RS_R_z [m]")]
    assert find_positions(["pos_x", "pos_y", "pos_z"]) == [("pos_x", "pos_y", "pos_z")]
    assert find_positions(["Position X", "Position Y", "Position Z", "Rotation X"]) == \
        [("Position X", "Position Y", "Position Z")]
    assert find_positions(["qx", "qy", "qz", "gx", "gy", "gz", "Rotation X", "Rotation Y", "Rotation Z"]) == []
    assert len(find_positions(["x", "y", "z", "tx", "ty", "tz"])) == 2


def test_positions_not_found_or_ambiguous_and_given(tmp_path):
    q = Rotation.random(3, random_state=2).as_quat(scalar_first=True)
    body = "".join(f"{i},{i},{i + 1},{i + 2},{i + 3},{i + 4},{i + 5}," + ",".join(repr(float(v)) for v in q[i]) + "\n"
                   for i in range(3))
    src = tmp_path / "t.csv"
    src.write_text("time,x,y,z,tx,ty,tz,qw,qx,qy,qz\n" + body)
    r = run(["convert", str(src), "--output-format", "tum"])
    assert r.code == 2 and "several found" in r.err and "--position" in r.err and r.out == b""
    r = _ok(run(["convert", str(src), "--output-format", "tum", "--position", "tx,ty,tz", "-q"]))
    assert r.text.splitlines()[1].split(" ")[:4] == ["0", "3", "4", "5"]
    src.write_text("time,a,b,c,qw,qx,qy,qz\n0,1,2,3,1,0,0,0\n")
    r = run(["convert", str(src), "--output-format", "euroc"])
    assert r.code == 2 and "none found" in r.err


def test_kitti_input_without_times_and_other_misuse(tmp_path):
    kitti = tmp_path / "00.txt"
    kitti.write_text("1 0 0 1 0 1 0 2 0 0 1 3\n1 0 0 4 0 1 0 5 0 0 1 6\n")
    r = run(["convert", str(kitti), "--input-format", "kitti", "--output-format", "tum"])
    assert r.code == 2 and "--times-input" in r.err and r.out == b""
    times = tmp_path / "times.txt"
    times.write_text("0.0\n")
    out, tout = tmp_path / "o.txt", tmp_path / "t.txt"
    r = run(["convert", str(kitti), "--input-format", "kitti", "--times-input", str(times),
             "--output-format", "kitti", "-o", str(out), "--times-output", str(tout)])
    assert r.code == 1 and "do not belong together" in r.err and not out.exists() and not tout.exists()
    r = run(["convert", str(kitti), "--input-format", "kitti", "--output-format", "tum", "--times-output", "x"])
    assert r.code == 2 and "--times-output is for KITTI output" in r.err
    r = run(["convert", str(kitti), "--input-format", "tum", "--to", "quat"])
    assert r.code == 1 and "a TUM file has 8 numbers a line" in r.err
    r = run(["convert", str(kitti), "--input-format", "kitti", "--comment", "#", "--to", "quat"])
    assert r.code == 2 and "--comment does not apply" in r.err
    two = tmp_path / "two.csv"
    two.write_text("t,x,y,z,a_qw,a_qx,a_qy,a_qz,b_qw,b_qx,b_qy,b_qz\n0,0,0,0,1,0,0,0,1,0,0,0\n")
    r = run(["convert", str(two), "--output-format", "tum"])
    assert r.code == 2 and "2 rotation groups" in r.err


# ------------------------------------------------------------------ the real exports
def _real(name):
    p = REAL / name
    if not p.exists():
        pytest.skip(f"{p} is absent")
    return p


def test_real_euroc_round_trip_through_tum_and_kitti(tmp_path):
    src = _real("euroc_V102_groundtruth_first2000.csv")
    raw = [ln.split(",") for ln in src.read_text().splitlines()[1:]]
    want = quats(raw, [4, 5, 6, 7], True)
    tum, kitti, times, back = (tmp_path / n for n in ("a.tum", "a.kitti", "t.txt", "b.csv"))
    _ok(run(["convert", str(src), "--input-format", "euroc", "--output-format", "tum", "-o", str(tum), "-q"]))
    _ok(run(["convert", str(tum), "--input-format", "tum", "--output-format", "kitti", "-o", str(kitti),
             "--times-output", str(times), "-q"]))
    _ok(run(["convert", str(kitti), "--input-format", "kitti", "--times-input", str(times),
             "--output-format", "euroc", "-o", str(back), "-q"]))
    rows = [ln.split(",") for ln in back.read_text().splitlines()[1:]]
    assert [r[0] for r in rows] == [r[0] for r in raw] and rows[0][0] == "1403715524907143168"
    assert [r[1:4] for r in rows] == [r[1:4] for r in raw]
    assert angle(quats(rows, [4, 5, 6, 7], True), want).max() < TOL


def test_real_tum_and_kitti_files(tmp_path):
    tum = _real("tum_freiburg1_xyz-groundtruth.txt")
    raw = [ln.split() for ln in tum.read_text().splitlines() if ln and not ln.startswith("#")]
    r = _ok(run(["convert", str(tum), "--input-format", "tum", "--output-format", "euroc", "-q"]))
    rows = [ln.split(",") for ln in r.text.splitlines()[1:]]
    assert [int(x[0]) for x in rows] == [int(x[0].replace(".", "")) * 10**5 for x in raw]  # 4 decimals -> ns
    assert angle(quats(rows, [4, 5, 6, 7], True), quats(raw, [4, 5, 6, 7], False)).max() < TOL
    poses, ktimes = _real("kitti_00_gt_poses.txt"), _real("kitti_00_gt_times.txt")
    r = _ok(run(["convert", str(poses), "--input-format", "kitti", "--times-input", str(ktimes),
                 "--output-format", "tum", "-q"]))
    rows = [ln.split(" ") for ln in r.text.splitlines()[1:]]
    kraw = [ln.split() for ln in poses.read_text().splitlines()]
    assert [x[0] for x in rows] == ktimes.read_text().split()
    assert [x[1:4] for x in rows] == [[k[3], k[7], k[11]] for k in kraw]
    m = np.array([[float(v) for v in k] for k in kraw]).reshape(-1, 3, 4)[:, :, :3]
    u, _, vt = np.linalg.svd(m)
    assert angle(quats(rows, [4, 5, 6, 7], False), Rotation.from_matrix(u @ vt)).max() < TOL
    # the headerless reading (no --input-format) finds KITTI's translation columns 3, 7, 11
    r = _ok(run(["convert", str(poses), "--output-format", "kitti", "-q"]))
    assert [[x.split(" ")[i] for i in (3, 7, 11)] for x in r.text.splitlines()] == \
        [[k[3], k[7], k[11]] for k in kraw]


def _ros_pose_csv(path, n=40, with_receipt=True):
    """rostopic echo -p of a PoseStamped: '%time' (when it arrived, 5 us late) and the stamp
    split over secs + nsecs, 10 Hz."""
    rng = np.random.default_rng(7)
    q = Rotation.from_rotvec(np.cumsum(rng.normal(scale=0.05, size=(n, 3)), axis=0)).as_quat()
    stamp = 1600000000 * 10**9 + 1234 + np.arange(n, dtype=np.int64) * 100_000_000
    head = ["field.header.seq", "field.header.stamp.secs", "field.header.stamp.nsecs",
            "field.pose.position.x", "field.pose.position.y", "field.pose.position.z",
            "field.pose.orientation.x", "field.pose.orientation.y", "field.pose.orientation.z",
            "field.pose.orientation.w"]
    lines = [",".join((["%time"] if with_receipt else []) + head)]
    for i in range(n):
        s = int(stamp[i])
        cells = ([str(s + 5000)] if with_receipt else []) + [str(i), str(s // 10**9), str(s % 10**9),
                                                             f"{i * 0.1:.1f}", "0.5", "1.5"]
        lines.append(",".join(cells + [repr(float(v)) for v in q[i]]))
    Path(path).write_text("\n".join(lines) + "\n")
    return stamp


def test_pose_output_takes_the_two_part_ros_stamp(tmp_path):
    """The time of a TUM/EuRoC line is the stamp resample chose (secs+nsecs), exact, not
    another time-like column interpolated beside it; --time SECS+NSECS works for poses too."""
    src = tmp_path / "pose.csv"
    stamp = _ros_pose_csv(src)
    out = tmp_path / "p.tum.txt"
    _ok(run(["resample", src, "--rate", "20", "--output-format", "tum", "-o", out]))
    rows = [ln.split() for ln in out.read_text().splitlines()[1:]]
    grid = stamp[0] + np.arange(len(rows), dtype=np.int64) * 50_000_000
    assert len(rows) == 79 and [r[0] for r in rows] == [seconds(str(v)) for v in grid]
    assert rows[1][1] == "0.05"
    eu = tmp_path / "p.csv"
    _ok(run(["convert", src, "--time", "field.header.stamp.secs+field.header.stamp.nsecs",
             "--output-format", "euroc", "-o", eu]))
    assert [ln.split(",")[0] for ln in eu.read_text().splitlines()[1:]] == [str(v) for v in stamp]
    # without '%time' the stamp is the only time: found, not "no time column"
    src2 = tmp_path / "pose2.csv"
    _ros_pose_csv(src2, with_receipt=False)
    out2 = tmp_path / "p2.tum.txt"
    _ok(run(["convert", src2, "--output-format", "tum", "-o", out2]))
    assert [ln.split()[0] for ln in out2.read_text().splitlines()[1:]] == [seconds(str(v)) for v in stamp]


def test_kitti_times_output_and_poses_never_share_a_file(tmp_path):
    """--times-output naming the -o file would leave only the times (exit 0, poses lost):
    a usage error before anything is written.  Two outputs into /dev/null are fine."""
    src = tmp_path / "gt.csv"
    write_euroc(src, n=20)
    out = tmp_path / "same.txt"
    for args in (["-o", out, "--times-output", out], ["-o", out, "--times-output", tmp_path / "." / "same.txt"]):
        r = run(["convert", src, "--input-format", "euroc", "--output-format", "kitti", *args])
        assert r.code == 2 and len(r.error_lines) == 1 and "--times-output" in r.err, r.err
        assert "Traceback" not in r.err and not out.exists()
    _ok(run(["convert", src, "--input-format", "euroc", "--output-format", "kitti", "-o", os.devnull,
             "--times-output", os.devnull, "-q"]))


def test_a_tum_file_read_as_euroc_is_refused(tmp_path):
    """A TUM file (space-separated, '# timestamp tx ...', seconds) given --input-format euroc
    was read with its seconds taken as ns (1305031098.6659 -> 1.305 s), exit 0."""
    tum = tmp_path / "gt.txt"
    tum.write_text("# timestamp tx ty tz qx qy qz qw\n1305031098.6659 1.3563 0.6305 1.6380 0.6132 0.5962 -0.3311 "
                   "-0.3986\n1305031098.6758 1.3543 0.6306 1.6360 0.6129 0.5966 -0.3316 -0.3980\n")
    out = tmp_path / "o.txt"
    r = run(["convert", tum, "--input-format", "euroc", "--output-format", "tum", "-o", out])
    assert r.code == 1 and len(r.error_lines) == 1 and "gt.txt" in r.err and "EuRoC" in r.err, r.err
    assert "comma" in r.err and not out.exists()


@pytest.mark.parametrize("layout", ["tum", "kitti"])
def test_a_line_without_its_time_is_an_error_not_a_short_line(tmp_path, layout):
    """An empty time cell gave a TUM line of 7 fields (and an empty line in KITTI's times
    file), exit 0; EuRoC already refused it.  Now the row is named and nothing is left."""
    src = tmp_path / "t.csv"
    lines = ["t,x,y,z,qw,qx,qy,qz"] + [f"{i * 0.01:.2f},{i},0.5,0.25,1,0,0,0" for i in range(1500)]
    lines[1400] = ",1399,0.5,0.25,1,0,0,0"
    src.write_text("\n".join(lines) + "\n")
    out, times = tmp_path / "o.txt", tmp_path / "times.txt"
    extra = ["--times-output", times] if layout == "kitti" else []
    r = run(["convert", src, "--chunk-rows", "1024", "--output-format", layout, "-o", out, *extra])
    assert r.code == 1 and len(r.error_lines) == 1, r.err
    assert "row 1400" in r.err and "'t'" in r.err and "Traceback" not in r.err
    assert not out.exists() and not times.exists()


def test_position_or_time_among_the_rotation_columns_is_a_usage_error(tmp_path):
    """--position/--time naming a rotation column ended in 'internal error (KeyError ...)'."""
    src = tmp_path / "q.csv"
    src.write_text("t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n0.1,1,0,0,1,0,0,0\n")
    for extra, option in ((["--position", "qx,qy,qz"], "--position"), (["--time", "qx"], "--time")):
        r = run(["convert", src, "--output-format", "tum", "-o", tmp_path / "o.txt", *extra])
        assert r.code == 2 and len(r.error_lines) == 1, r.err
        assert "internal error" not in r.err and option in r.err and "qx" in r.err and "rotation" in r.err
        assert "__rotcli" not in r.err and not (tmp_path / "o.txt").exists()


@pytest.mark.parametrize("verb", [["convert"], ["resample", "--rate", "50"]])
def test_quiet_pose_output_prints_no_notes(tmp_path, verb):
    """-q ('no notes on stderr') still printed the pose writer's note about the time unit."""
    src = tmp_path / "t.csv"  # a time column whose unit the writer works out (epoch ns)
    src.write_text("stamp,x,y,z,qw,qx,qy,qz\n" + "".join(
        f"{1403715524907143168 + i * 5_000_000},0,0,0,1,0,0,0\n" for i in range(10)))
    r = _ok(run([verb[0], src, *verb[1:], "--output-format", "tum", "-o", tmp_path / "o.txt", "-q"]))
    assert r.err == ""
    r = _ok(run([verb[0], src, *verb[1:], "--output-format", "tum", "-o", tmp_path / "o2.txt"]))
    assert "stamp" in r.err  # without -q the notes say which time column and unit


def _seconds_csv(path, n, step):
    """A CSV with float seconds t = i*step (read as doubles), x = 10 t, y = 20 t, a yaw of 90 deg/s."""
    t = np.arange(n) * step
    q = Rotation.from_euler("z", 90 * t[:, None], degrees=True).as_quat(scalar_first=True)
    lines = ["t,x,y,z,qw,qx,qy,qz"] + [
        ",".join(repr(float(v)) for v in (t[i], 10 * t[i], 20 * t[i], 0.5, *q[i])) for i in range(n)]
    Path(path).write_text("\n".join(lines) + "\n")
    return t


def _shortest(v: float) -> str:
    """A double's shortest text, whole numbers without '.0' (as rotcli writes them)."""
    s = repr(float(v))
    return s[:-2] if s.endswith(".0") else s


@pytest.mark.parametrize("layout", ["tum", "kitti"])
def test_float_seconds_resampled_at_30_hz_keep_every_digit(tmp_path, monkeypatch, layout):
    """A 30 Hz resample of float seconds to TUM and to KITTI's times file: each time is the
    double nearest i/30 in its shortest text (0.03333333333333333, not 0.0333), in chunks too.
    Planted bug caught: float seconds rounded to 4 decimals in rotcli/io/timetext.seconds_text."""
    monkeypatch.setattr("rotcli.cli.io_options.MIN_CHUNK_ROWS", 1)  # chunks of 64 rows, as asked
    src = tmp_path / "s.csv"
    _seconds_csv(src, 1501, 0.01)  # 15 s: 451 output times
    out, times = tmp_path / "o.txt", tmp_path / "times.txt"
    extra = ["--times-output", times] if layout == "kitti" else []
    _ok(run(["resample", src, "--time", "t", "--rate", "30", "--method", "slerp", "--output-format", layout,
             "-o", out, "--chunk-rows", "64", "-q", *extra]))
    lines = out.read_text().splitlines()
    if layout == "tum":
        assert lines[0] == "# timestamp tx ty tz qx qy qz qw"
        rows = [ln.split(" ") for ln in lines[1:]]
        got = [r[0] for r in rows]
        assert rows[1][:4] == ["0.03333333333333333", "0.3333333333333333", "0.6666666666666666", "0.5"]
        quat = quats(rows, [4, 5, 6, 7], False)
    else:
        rows = [ln.split(" ") for ln in lines]
        got = times.read_text().splitlines()
        quat = Rotation.from_matrix(np.array([[float(r[k]) for k in (0, 1, 2, 4, 5, 6, 8, 9, 10)] for r in rows])
                                    .reshape(-1, 3, 3))
    n = 451
    assert got[:5] == ["0", "0.03333333333333333", "0.06666666666666667", "0.1", "0.13333333333333333"]
    assert got[-2:] == ["14.966666666666667", "15"]
    assert got == [_shortest(i / 30) for i in range(n)]
    tt = np.arange(n) / 30
    assert angle(quat, Rotation.from_euler("z", 90 * tt[:, None], degrees=True)).max() < TOL


@pytest.mark.parametrize("layout", ["tum", "kitti"])
def test_float_seconds_of_a_parquet_file_converted_keep_every_digit(tmp_path, monkeypatch, layout):
    """convert of float64 seconds (a Parquet column; a CSV's time text stays its text) to TUM /
    KITTI's times file: the same doubles, in their shortest text, in chunks too.
    Planted bug caught: float seconds rounded to 4 decimals in rotcli/io/timetext.seconds_text."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    monkeypatch.setattr("rotcli.cli.io_options.MIN_CHUNK_ROWS", 1)
    n = 300
    t = np.arange(n) / 7
    t[1::3] += 1305031098  # large values too: 17 significant digits
    q = Rotation.from_euler("z", 90 * np.arange(n)[:, None] / 7, degrees=True).as_quat(scalar_first=True)
    src = tmp_path / "s.parquet"
    pq.write_table(pa.table({"t": t, "x": np.arange(n) / 3, "y": np.zeros(n), "z": np.ones(n),
                             **{c: q[:, k] for k, c in enumerate(("qw", "qx", "qy", "qz"))}}), src)
    out, times = tmp_path / "o.txt", tmp_path / "times.txt"
    extra = ["--times-output", times] if layout == "kitti" else []
    _ok(run(["convert", src, "--time", "t", "--output-format", layout, "-o", out, "--chunk-rows", "64", "-q",
             *extra]))
    got = ([ln.split(" ")[0] for ln in out.read_text().splitlines()[1:]] if layout == "tum"
           else times.read_text().splitlines())
    assert got[:4] == ["0", "1305031098.142857", "0.2857142857142857", "0.42857142857142855"]
    assert got == [_shortest(v) for v in t]
