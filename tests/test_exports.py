"""Real exports as they come (issue 13): time columns, preambles, names, resampling semantics.

The fixtures in tests/data/exports are small files written in the layouts of the tools named
in their file names (see tests/data/ATTRIBUTION.txt).  Outputs are read back with the csv
module and checked against numbers computed here, independently of rotcli.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from clirun import run

EX = Path(__file__).parent / "data" / "exports"
NP = ["--device", "numpy"]


def rows_of(data: bytes):
    r = list(csv.reader(io.StringIO(data.decode("utf-8"))))
    return r[0], r[1:]


def col(head, rows, name, conv=float):
    i = head.index(name)
    return np.array([conv(r[i]) for r in rows])


def info_json(path, *extra):
    r = run(["info", str(path), "--json", *extra])
    assert r.code == 0, r.err
    return json.loads(r.out), r.err


def resample(path, *args):
    r = run(["resample", str(path), *NP, *args])
    assert r.code == 0, r.err
    return r


# ---------------------------------------------------------------------------------------- time

def test_two_part_ros_stamps_are_combined_exactly_and_written_back():
    p = EX / "ros1_bag2csv_pose.csv"
    rep, _ = info_json(p)
    assert rep["time"]["column"] == ".header.stamp.secs+.header.stamp.nsecs"
    assert rep["time"]["unit"] == "ns" and rep["time"]["kind"] == "split"
    r = resample(p, "--rate", "30")  # no --time: found, and said
    assert "time column .header.stamp.secs+.header.stamp.nsecs (ns" in r.err
    head, rows = rows_of(r.out)
    secs = col(head, rows, ".header.stamp.secs", int)
    nsecs = col(head, rows, ".header.stamp.nsecs", int)
    assert all(0 <= v < 10**9 for v in nsecs)
    t = [int(a) * 10**9 + int(b) for a, b in zip(secs, nsecs)]
    t0 = 1630342505 * 10**9 + 7
    # exact: sample k is t0 + round(k * 1e9 / 30), in integer arithmetic (no float64 seconds)
    assert t == [t0 + (2 * k * 10**9 + 30) // 60 for k in range(len(t))]
    # ROS 2 names: sec + nanosec, with the seconds rolling over mid-file
    rep2, _ = info_json(EX / "ros2_imu_sec_nanosec.csv")
    assert rep2["time"]["column"] == "header.stamp.sec+header.stamp.nanosec"
    r2 = resample(EX / "ros2_imu_sec_nanosec.csv", "--time", "header.stamp.sec+header.stamp.nanosec",
                  "--step", "0.1", "-q")
    h2, rw2 = rows_of(r2.out)
    assert [(int(a), int(b)) for a, b in zip(col(h2, rw2, "header.stamp.sec", int),
                                              col(h2, rw2, "header.stamp.nanosec", int))][:3] == \
        [(1700000000, 999000000), (1700000001, 99000000), (1700000001, 199000000)]


def _iso_ns(text):
    s = text.strip()
    assert s.endswith("Z")
    return int(np.datetime64(s[:-1].replace(" ", "T"), "ns").astype(np.int64))


def test_iso_text_times_are_times_with_or_without_a_zone():
    p = EX / "vr_headset_pose_iso.csv"
    rep, _ = info_json(p)
    assert rep["time"]["column"] == "timestamp" and rep["time"]["kind"] == "text"
    assert rep["time"]["median_rate_hz"] == pytest.approx(90.0009, rel=1e-4)
    head, rows = rows_of(resample(p, "--rate", "50", "-q").out)
    t = [_iso_ns(r[0]) for r in rows]
    t0 = _iso_ns("2023-05-01T10:00:00.000000Z")
    assert t == [t0 + 20_000_000 * k for k in range(len(t))]
    assert rows[1][0] == "2023-05-01T10:00:00.020000Z"  # the input's style: T, 6 digits, Z
    # SensorLog (iOS): '2019-02-13 15:43:13.497 +0100' is 14:43:13.497 UTC
    head, rows = rows_of(resample(EX / "sensorlog_ios_coremotion.csv", "--rate", "25", "-q").out)
    assert rows[0][0] == "2019-02-13 14:43:13.497Z" and rows[1][0] == "2019-02-13 14:43:13.537Z"


def test_time_units_come_from_names_before_magnitude():
    from rotcli.io.timecols import unit_from_name, unit_from_values

    assert [unit_from_name(n) for n in ("#timestamp [ns]", "stamp_ns", "t_us", "timestamp_us", "time_boot_ms",
                                        "Time (Seconds)", "%time", "timestamp", "SampleTimeFine")] == \
        ["ns", "ns", "us", "us", "ms", "s", "ns", None, None]
    assert unit_from_values(np.array([1630342505123456789, 1630342505133456789]))[0] == "ns"  # 19 digits
    # ROS ns since boot (13 digits) look like epoch ms by magnitude; their step says ns
    assert unit_from_values(np.array([1_500_000_000_000, 1_500_010_000_000]))[0] == "ns"
    expect = {"tumvi_mocap0_gap.csv": ("timestamp [ns]", "ns"), "px4_vehicle_attitude_0.csv": ("timestamp", "us"),
              "xsens_dot_fw2.0.csv": ("SampleTimeFine", "us"), "ros1_rostopic_imu.csv": ("field.header.stamp", "ns"),
              "excel_sep_semicolon.csv": ("t", "s")}
    for name, (column, unit) in expect.items():
        rep, _ = info_json(EX / name)
        assert (rep["time"]["column"], rep["time"]["unit"]) == (column, unit), name


def test_px4_microsecond_counter_is_not_seconds_and_time_is_optional():
    r = resample(EX / "px4_vehicle_attitude_0.csv", "--rate", "100")
    assert "time column timestamp (us: integer steps of" in r.err
    head, rows = rows_of(r.out)
    t = col(head, rows, "timestamp", int)
    assert np.all(np.diff(t) == 10_000) and t[0] == 23_456_790  # 100 Hz in microseconds
    # --time-unit still overrides the unit found
    r2 = run(["resample", str(EX / "px4_vehicle_attitude_0.csv"), *NP, "--rate", "100", "--time-unit", "s", "-q"])
    assert r2.code == 2 and "finer than the resolution" in r2.err


def test_whole_seconds_beside_a_finer_column_are_not_the_time():
    import pyarrow as pa
    from rotcli.io.timecols import choose

    secs = np.repeat(np.arange(100, 104), 10)  # whole seconds at 10 Hz
    fine = 1_000_000 * 100 + 100_000 * np.arange(40)
    t = pa.table({"time": secs, "timestamp_us": fine, "qw": np.ones(40)})
    tv = choose(t.column_names, t.column)
    assert tv.col.label == "timestamp_us" and tv.unit == "us"


def test_integer_counters_and_second_timestamps_are_interpolated_and_rounded():
    src_head, src_rows = rows_of((EX / "px4_vehicle_attitude_0.csv").read_bytes())
    ts = col(src_head, src_rows, "timestamp", int)
    sample = col(src_head, src_rows, "timestamp_sample", int)
    head, rows = rows_of(resample(EX / "px4_vehicle_attitude_0.csv", "--rate", "300", "-q").out)
    tn = col(head, rows, "timestamp", int)
    got = col(head, rows, "timestamp_sample", int)
    linear = np.interp(tn, ts, sample)
    assert np.abs(got - linear).max() <= 0.5 + 1e-6  # rounded, not held
    held = sample[np.searchsorted(ts, tn, side="right") - 1]
    assert np.abs(held - linear).max() > 2000  # what holding would have given (up to a step stale)
    assert set(col(head, rows, "quat_reset_counter", int)) == {0}


# ---------------------------------------------------------------------------- preambles, ends

def test_sep_line_for_excel_is_skipped():
    r = run(["convert", str(EX / "excel_sep_semicolon.csv"), *NP, "--to", "quat:xyzw", "-q"])
    assert r.code == 0, r.err
    head, rows = rows_of(r.out)
    assert head == ["t", "qx", "qy", "qz", "qw"] and len(rows) == 8
    rep, _ = info_json(EX / "excel_sep_semicolon.csv")
    assert rep["delimiter"] == "semicolon" and any("sep=;" in n for n in rep["notes"])


def test_xsens_dot_metadata_blocks_of_any_length_are_skipped():
    outs = []
    for name, line in (("xsens_dot_fw1.6.csv", 8), ("xsens_dot_fw2.0.csv", 11)):
        rep, _ = info_json(EX / name)
        assert rep["data_line"] == line
        assert [c["name"] for c in rep["columns"]][:3] == ["PacketCounter", "SampleTimeFine", "Quat_W"]
        assert rep["groups"][0]["spec"] == "quat:wxyz"
        r = run(["convert", str(EX / name), *NP, "--to", "rotvec", "-q"])
        assert r.code == 0, r.err
        head, rows = rows_of(r.out)
        outs.append(head)
        raw = [ln.split(",") for ln in (EX / name).read_text(encoding="utf-8").splitlines()[line - 1:]]
        q = np.array([[float(x) for x in ln[2:6]] for ln in raw])
        want = Rotation.from_quat(q, scalar_first=True).as_rotvec()
        got = np.column_stack([col(head, rows, c) for c in ("rvx", "rvy", "rvz")])
        assert np.abs(got - want).max() < 1e-12
    assert outs[0] == outs[1]


def test_cut_off_last_line_is_skipped_with_a_warning_and_ragged_lines_are_errors(tmp_path):
    p = EX / "sensorlogger_android_cutoff.csv"
    r = run(["convert", str(p), *NP, "--to", "matrix", "-q"])
    assert r.code == 0, r.err
    assert "warning:" in r.err and "the last line (line 42: '1698765434936860927,2.8') has 2 fields where " \
        "the header has 9" in r.err
    assert len(rows_of(r.out)[1]) == 40
    lines = p.read_text().splitlines()
    ragged = tmp_path / "ragged.csv"
    ragged.write_text("\n".join(lines[:10] + [lines[10][:30]] + lines[11:-1]) + "\n")
    r = run(["convert", str(ragged), *NP, "--to", "matrix", "-o", str(tmp_path / "out.csv")])
    assert r.code == 1 and r.error_lines == [r.err.strip().splitlines()[-1]]
    assert "ragged.csv: data row 10 (line 11) has 3 fields where the header has 9" in r.err and "--bad-lines skip" in r.err
    assert not (tmp_path / "out.csv").exists()
    r = run(["convert", str(ragged), *NP, "--to", "matrix", "--bad-lines", "skip", "-q"])
    assert r.code == 0 and "skipped 1 line(s) with the wrong number of fields" in r.err and "line 11" in r.err
    assert len(rows_of(r.out)[1]) == 39  # 40 rows, one of them ragged


def test_times_file_takes_the_read_options_of_the_input(tmp_path):
    body = (EX / "tumvi_mocap0_gap.csv").read_text().splitlines()
    main = tmp_path / "main.csv"
    main.write_text("exported by mocap v3\nsession 12\n" + "\n".join(body[:25]) + "\n")
    times = tmp_path / "times.csv"
    grid = [int(body[1].split(",")[0]) + 5_000_000 * k for k in range(30)]
    times.write_text("exported by mocap v3\nsession 12\ntimestamp\n" + "\n".join(map(str, grid)) + "\n")
    r = run(["resample", str(main), *NP, "--skip-rows", "2", "--times", str(times), "-q"])
    assert r.code == 0, r.err
    head, rows = rows_of(r.out)
    assert [int(x[0]) for x in rows] == grid


# --------------------------------------------------------------------------------------- names

@pytest.mark.parametrize("cols, spec, group", [
    (["timestamp", "q[0]", "q[1]", "q[2]", "q[3]", "delta_q_reset[0]", "delta_q_reset[1]", "delta_q_reset[2]",
      "delta_q_reset[3]"], "quat:wxyz", ["q[0]", "q[1]", "q[2]", "q[3]"]),
    (["loggingTime(txt)", "motionQuaternionX(R)", "motionQuaternionY(R)", "motionQuaternionZ(R)",
      "motionQuaternionW(R)"], "quat:xyzw", ["motionQuaternionX(R)", "motionQuaternionY(R)",
                                             "motionQuaternionZ(R)", "motionQuaternionW(R)"]),
    (["t", "attitude.quaternion.w", "attitude.quaternion.x", "attitude.quaternion.y", "attitude.quaternion.z"],
     "quat:wxyz", ["attitude.quaternion.w", "attitude.quaternion.x", "attitude.quaternion.y", "attitude.quaternion.z"]),
    (["%time", "field.orientation.x", "field.orientation.y", "field.orientation.z", "field.orientation.w"],
     "quat:xyzw", ["field.orientation.x", "field.orientation.y", "field.orientation.z", "field.orientation.w"]),
    (["time", ".pose.pose.position.x", ".pose.pose.orientation.x", ".pose.pose.orientation.y",
      ".pose.pose.orientation.z", ".pose.pose.orientation.w"], "quat:xyzw",
     [".pose.pose.orientation.x", ".pose.pose.orientation.y", ".pose.pose.orientation.z", ".pose.pose.orientation.w"]),
    (["PacketCounter", "Quat_W", "Quat_X", "Quat_Y", "Quat_Z"], "quat:wxyz", ["Quat_W", "Quat_X", "Quat_Y", "Quat_Z"]),
    (["PacketCounter", "Quat_q0", "Quat_q1", "Quat_q2", "Quat_q3"], "quat:wxyz",
     ["Quat_q0", "Quat_q1", "Quat_q2", "Quat_q3"]),
    (["time", "x", "y", "z", "x.1", "y.1", "z.1", "w", "x.2", "y.2", "z.2"], "quat:xyzw", ["x.1", "y.1", "z.1", "w"]),
])
def test_naming_patterns(cols, spec, group):
    from rotcli.io import discover_groups

    (g,) = discover_groups(cols)
    assert g.spec.text == spec and list(g.columns) == group


def test_no_half_quaternions():
    from rotcli.errors import RotcliError
    from rotcli.io import discover_groups

    for cols in (["time", "x", "y", "z", "qw"], ["time", "x", "y", "z", "vx", "w"], ["t", "x", "y", "z", "speed", "w"]):
        with pytest.raises(RotcliError, match="no rotation columns"):
            discover_groups(cols)


def test_px4_quaternion_is_w_first_and_bag2csv_duplicates_are_named_as_announced():
    p = EX / "px4_vehicle_attitude_0.csv"
    r = run(["convert", str(p), *NP, "--to", "euler:ZYX", "-q"])
    assert r.code == 0, r.err
    head, rows = rows_of(r.out)
    src_head, src_rows = rows_of(p.read_bytes())
    q = np.column_stack([col(src_head, src_rows, f"q[{k}]") for k in range(4)])
    want = Rotation.from_quat(q, scalar_first=True).as_euler("ZYX")
    assert np.abs(np.column_stack([col(head, rows, c) for c in ("Z1", "Y2", "X3")]) - want).max() < 1e-12
    b = EX / "ros1_bag2csv_pose.csv"
    r = run(["convert", str(b), *NP, "--from", "quat:xyzw", "-c", "x.1,y.1,z.1,w", "--to", "rotvec"])
    assert r.code == 0, r.err
    assert "column name 'x' appears more than once; a later one is written as 'x.1'" in r.err
    head, rows = rows_of(r.out)
    assert head[:8] == ["time", ".header.seq", ".header.stamp.secs", ".header.stamp.nsecs", ".header.frame_id",
                        "x", "y", "z"]
    assert head[8:11] == ["rvx", "rvy", "rvz"] and len(head) == 11
    assert "were written as NaN (rows 12)" in r.err  # the all-zero pose


def test_names_that_contradict_the_spec_warn():
    r = run(["convert", str(EX / "ros1_rostopic_imu.csv"), *NP, "--from", "quat", "-c",
             "field.orientation.x,field.orientation.y,field.orientation.z,field.orientation.w", "--to", "matrix",
             "-q"])
    assert r.code == 0
    assert "warning: -c field.orientation.x,field.orientation.y,field.orientation.z,field.orientation.w with " \
        "--from quat:wxyz (w,x,y,z) takes 'field.orientation.x' as w, but its name says x; the names fit " \
        "--from quat:xyzw" in r.err


def test_roll_pitch_yaw_are_never_mapped_to_axes():
    p = EX / "sensorlogger_android_cutoff.csv"
    for spec in ("euler:ZXY", "euler:XYZ"):
        r = run(["convert", str(p), *NP, "--from", spec, "--to", "quat", "-q"])
        assert r.code == 1 and "do not say which axis" in r.err and f"-c/--columns" not in r.err
        assert "give them with -c in the order of " + spec in r.err
    r = run(["convert", str(p), *NP, "--from", "euler:ZXY", "-c", "yaw,roll,pitch", "--to", "rotvec", "-q"])
    assert r.code == 0, r.err
    head, rows = rows_of(r.out)
    src_head, src_rows = rows_of(p.read_bytes().rsplit(b"\n", 1)[0] + b"\n")
    ang = np.column_stack([col(src_head, src_rows, c) for c in ("yaw", "roll", "pitch")])
    want = Rotation.from_euler("ZXY", ang)
    got = Rotation.from_rotvec(np.column_stack([col(head, rows, c) for c in ("rvx", "rvy", "rvz")]))
    assert (got.inv() * want).magnitude().max() < 1e-12


def test_info_flags_all_zero_quaternions_as_invalid():
    rep, _ = info_json(EX / "ros1_bag2csv_pose.csv")
    (g,) = rep["groups"]
    assert g["columns"] == ["x.1", "y.1", "z.1", "w"]
    assert g["invalid_rows"] == 1 and g["first_invalid_row"] == 12
    assert any("all zeros" in h for h in rep["hints"])
    text = run(["info", str(EX / "ros1_bag2csv_pose.csv")]).text
    assert "invalid (all-zero) rows 1" in text


# ---------------------------------------------------------------------------------- resampling

def _wraps(a, period):
    return int((np.abs(np.diff(a)) > period / 2).sum())


def test_angle_columns_are_interpolated_on_the_circle_and_columns_keep_their_order():
    p = EX / "sensorlogger_android_cutoff.csv"
    src_head, src_rows = rows_of(p.read_bytes().rsplit(b"\n", 1)[0] + b"\n")
    r = resample(p, "--rate", "50", "-q")
    head, rows = rows_of(r.out)
    assert head == src_head  # qz,qy,qx,qw stay where they were
    yaw_in, yaw = col(src_head, src_rows, "yaw"), col(head, rows, "yaw")
    assert _wraps(yaw_in, 2 * np.pi) >= 3
    assert _wraps(yaw, 2 * np.pi) == _wraps(yaw_in, 2 * np.pi)  # no invented sweeps
    assert np.abs(yaw).max() <= np.pi
    t_in, t = col(src_head, src_rows, "time", int), col(head, rows, "time", int)
    # each output angle lies on the shorter arc between its two keys
    k = np.clip(np.searchsorted(t_in, t, side="right") - 1, 0, len(t_in) - 2)
    arc = np.angle(np.exp(1j * (yaw_in[k + 1] - yaw_in[k])))
    off = np.angle(np.exp(1j * (yaw - yaw_in[k])))
    frac = (t - t_in[k]) / (t_in[k + 1] - t_in[k])
    assert np.abs(off - frac * arc).max() < 1e-9


def test_long_gaps_are_filled_only_with_a_warning():
    p = EX / "tumvi_mocap0_gap.csv"
    r = resample(p, "--rate", "100")
    assert "warning: " in r.err and "a gap of 1.00833 s between keys (rows 30 and 31)" in r.err
    assert "--max-gap 0.0833" in r.err
    r = resample(p, "--rate", "100", "--max-gap", "0.05")
    assert "warning" not in r.err
    head, rows = rows_of(r.out)
    t = col(head, rows, "#timestamp [ns]", int)
    src = [int(ln.split(",")[0]) for ln in p.read_text().splitlines()[1:]]
    inside = (t > src[29]) & (t < src[30])
    assert inside.sum() > 90
    w = col(head, rows, "q_RS_w []", lambda s: float(s) if s.strip() else np.nan)
    assert np.array_equal(np.isnan(w), inside)


def test_header_text_round_trips():
    p = EX / "tumvi_mocap0_gap.csv"
    first = p.read_text().splitlines()[0]
    r = resample(p, "--rate", "50", "-q")
    assert r.out.decode().splitlines()[0] == first
    r = run(["convert", str(p), *NP, "--to", "matrix", "-q"])
    assert r.code == 0 and r.out.decode().splitlines()[0].split(",")[:4] == first.split(",")[:4]


# ---------------------------------------------------------------------------------- Python API

def test_python_api_spec_strings_writable_frames_and_dir():
    import pandas as pd

    import rotcli

    assert {"convert", "resample", "convert_table", "resample_table"} <= set(dir(rotcli))
    conv = rotcli.Converter("numpy")
    q = Rotation.from_rotvec([[0.1, 0.2, 0.3], [1.0, -0.5, 2.0]]).as_quat()
    res = conv.convert_array(q, "quat:xyzw", "matrix")
    assert np.abs(res.values.reshape(-1, 3, 3) - Rotation.from_quat(q).as_matrix()).max() < 1e-12
    df = pd.DataFrame({"t": [0.0, 1.0], "qx": q[:, 0], "qy": q[:, 1], "qz": q[:, 2], "qw": q[:, 3]})
    out = rotcli.convert_table(df, to="rotvec", device="numpy")
    out.loc[0, "rvx"] = 5.0
    out["t"] += 1
    assert out["rvx"].tolist()[0] == 5.0 and out["t"].tolist() == [1.0, 2.0]
    if int(pd.__version__.split(".")[0]) < 3:  # pandas 3 copies on write: its arrays are read-only by design
        assert all(out[c].values.flags.writeable for c in out.columns)


def test_which_float_columns_are_angles_and_how_they_wrap():
    from rotcli.resampling.columns import angle_unit, circular

    two_pi = 2 * np.pi
    assert angle_unit("yaw", np.array([3.1, -3.1])) == two_pi  # radians near the wrap
    assert angle_unit("motionYaw(rad)", np.array([0.1])) == two_pi and angle_unit("Roll [deg]", np.array([1.0])) == 360
    assert angle_unit("heading", np.array([10.0, 350.0])) == 360  # beyond 2*pi: degrees
    # rates and errors are not angles; small values that never reach the wrap stay linear
    assert angle_unit("yaw_rate", np.array([3.1, -3.1])) is None
    assert angle_unit("gyro_yaw (deg/s)", np.array([100.0])) is None
    assert angle_unit("pelvis_tilt", np.array([1.0, 5.0, -4.0])) is None
    assert angle_unit("head_pos_x", np.array([3.1, -3.1])) is None
    v = np.array([170.0, -170.0])  # a -180..180 column: the short way across the wrap, keys exact
    assert circular(v, np.array([0, 0, 0]), np.array([0.0, 0.5, 0.75]), 360.0).tolist() == [170.0, -180.0, -175.0]
    h = np.array([350.0, 10.0])  # a 0..360 heading stays in 0..360
    assert circular(h, np.array([0, 0]), np.array([0.25, 0.75]), 360.0).tolist() == [355.0, 5.0]
    w = np.array([350.0, 370.0, 390.0])  # an unwrapped yaw keeps its own numbers
    assert circular(w, np.array([0, 1]), np.array([0.5, 0.5]), 360.0).tolist() == [360.0, 380.0]


def test_resample_table_takes_a_two_part_time_and_numeric_text():
    import pyarrow as pa

    import rotcli

    rot = {"qw": [1.0, 1.0, 1.0], "qx": [0.0] * 3, "qy": [0.0] * 3, "qz": [0.0] * 3}
    t2 = pa.table({"header.stamp.sec": pa.array([10, 10, 11], pa.int32()),
                   "header.stamp.nanosec": pa.array([0, 500_000_000, 0], pa.uint32()), **rot})
    out = rotcli.resample_table(t2, "header.stamp.sec+header.stamp.nanosec", rate=4, device="numpy")
    assert out.column_names == t2.column_names
    assert out.schema.field("header.stamp.sec").type == pa.int32()
    assert out.column("header.stamp.sec").to_pylist() == [10, 10, 10, 10, 11]
    assert out.column("header.stamp.nanosec").to_pylist() == [0, 250_000_000, 500_000_000, 750_000_000, 0]
    t = pa.table({"t": pa.array(["0", "1", "2"]), **rot})  # numbers as text: seconds, not ns
    assert rotcli.resample_table(t, "t", rate=1, device="numpy").column("t").to_pylist() == [0, 1, 2]


def test_ios_coremotion_angles_are_zxy_yaw_pitch_roll_checked_against_the_files_quaternion():
    """The hint the roll/pitch/yaw refusal gives, verified on a real iOS Sensor Logger export
    that carries both the CoreMotion quaternion and its angles (skips without ../shared)."""
    import os

    real = Path(os.environ.get("ROTCLI_REALDATA", Path(__file__).parents[2] / "shared" / "realdata"))
    p = real / "sensorlogger_ios_fall_Orientation_first3000.csv"
    if not p.exists():
        pytest.skip(f"{p} is absent")
    src_head, src_rows = rows_of(p.read_bytes())

    def rotvecs(r):
        assert r.code == 0, r.err
        head, rows = rows_of(r.out)
        return Rotation.from_rotvec(np.column_stack([col(head, rows, c) for c in ("rvx", "rvy", "rvz")]))

    # the columns in the order given, as asked (the wrong order for this file: the check below)
    got = rotvecs(run(["convert", str(p), *NP, "--from", "euler:ZXY", "-c", "roll,pitch,yaw", "--to", "rotvec",
                       "-q"]))
    asked = np.column_stack([col(src_head, src_rows, c) for c in ("roll", "pitch", "yaw")])
    assert (got.inv() * Rotation.from_euler("ZXY", asked)).magnitude().max() < 1e-12
    r = run(["convert", str(p), *NP, "--from", "euler:XYZ", "--to", "quat"])
    assert r.code == 1 and "--from euler:ZXY -c yaw,pitch,roll" in r.err
    got = rotvecs(run(["convert", str(p), *NP, "--from", "euler:ZXY", "-c", "yaw,pitch,roll", "--to", "rotvec",
                       "-q"]))
    q = np.column_stack([col(src_head, src_rows, c) for c in ("qx", "qy", "qz", "qw")])
    err = (got.inv() * Rotation.from_quat(q)).magnitude()
    # the file's own rounding (median 1.5e-7 rad); the largest, 1.3e-5 rad, is at pitch -88.4 deg,
    # near gimbal lock, where the angles' rounding is amplified
    assert np.median(err) < 1e-6 and err.max() < 5e-5
    wrong = Rotation.from_euler("ZYX", np.column_stack([col(src_head, src_rows, c) for c in ("yaw", "pitch", "roll")]))
    assert (wrong.inv() * Rotation.from_quat(q)).magnitude().max() > 1.0
