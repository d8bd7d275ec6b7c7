"""Column discovery from names (SPEC 2) and explicit -c groups."""

from __future__ import annotations

import pytest

from rotcli.errors import RotcliError, RotcliUsageError
from rotcli.io import describe_groups, discover_groups, group_from_columns
from rotcli.specs import parse_spec


def _one(cols, spec=None):
    gs = discover_groups(cols, parse_spec(spec) if spec else None)
    return [(g.spec.text, g.columns, g.prefix) for g in gs]


def test_quaternion_name_patterns():
    assert _one(["t", "qw", "qx", "qy", "qz"]) == [("quat:wxyz", ("qw", "qx", "qy", "qz"), "")]
    assert _one(["t", "q_x", "q_y", "q_z", "q_w"]) == [("quat:xyzw", ("q_x", "q_y", "q_z", "q_w"), "")]
    assert _one(["quat_w", "quat_x", "quat_y", "quat_z"])[0][0] == "quat:wxyz"
    assert _one(["q0", "q1", "q2", "q3"])[0][1] == ("q0", "q1", "q2", "q3")
    assert _one(["pose.orientation.x", "pose.orientation.y", "pose.orientation.z", "pose.orientation.w"]) == [
        ("quat:xyzw", tuple(f"pose.orientation.{c}" for c in "xyzw"), "pose.")]
    assert _one(["X", "Y", "Z", "W"])[0][0] == "quat:xyzw"


def test_several_bodies_by_prefix_and_shuffled_order():
    cols = ["time"] + [f"{b}_q{c}" for b in ("Hips", "Head") for c in "zxwy"] + ["Hips_px"]
    got = _one(cols)
    assert got == [("quat:wxyz", ("Hips_qw", "Hips_qx", "Hips_qy", "Hips_qz"), "Hips_"),
                   ("quat:wxyz", ("Head_qw", "Head_qx", "Head_qy", "Head_qz"), "Head_")]
    assert _one(cols, "quat:xyzw")[1][1] == ("Head_qx", "Head_qy", "Head_qz", "Head_qw")
    line = describe_groups(discover_groups(cols), "f.csv")
    assert line.startswith("f.csv: found 2 rotation groups: quat:wxyz [Hips_qw")
    assert "\n" not in line


def test_matrix_patterns():
    rows = [f"r{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3)]
    assert _one(rows) == [("matrix:row", tuple(rows), "")]
    m0 = [f"m{i}{j}" for j in range(3) for i in range(3)]  # written column by column
    assert _one(m0)[0][1][:3] == ("m00", "m01", "m02")
    assert _one(m0, "matrix:col")[0][1][:3] == ("m00", "m10", "m20")
    flat = [f"Rot[{k}]" for k in range(9)]
    assert _one(flat) == [("matrix:col", tuple(flat), "")]
    six = ["r11", "r21", "r31", "r12", "r22", "r32"]
    assert _one(six) == [("6d", tuple(six), "")]
    assert _one([str(k) for k in range(12)])[0][1] == ("0", "1", "2", "4", "5", "6", "8", "9", "10")


def test_rotcli_output_names_are_found_again():
    for spec in ("euler:ZYX:deg", "euler:xyz", "rotvec", "rotvec:deg", "axisangle", "axisangle:deg",
                 "mrp", "gibbs", "6d", "matrix", "quat", "quat:xyzw"):
        s = parse_spec(spec)
        cols = ["t"] + ["Hips_" + n for n in s.default_suffixes()] + ["label"]
        (g,) = discover_groups(cols)
        assert g.spec == s, spec
        assert g.prefix == "Hips_"
        assert list(g.columns) == cols[1:-1]


def test_euler_needs_from_and_maps_by_axis():
    with pytest.raises(RotcliError, match="pass --from euler:SEQ"):
        discover_groups(["t", "roll", "pitch", "yaw"])
    # roll/pitch/yaw name no axis (iOS CoreMotion: pitch about X, roll about Y): never guessed
    with pytest.raises(RotcliError, match=r"do not say which axis.*give them with -c in the order of euler:ZYX"):
        discover_groups(["t", "roll", "pitch", "yaw"], parse_spec("euler:ZYX"))
    assert _one(["euler_x", "euler_y", "euler_z"], "euler:xyz:deg")[0][1] == ("euler_x", "euler_y", "euler_z")
    # with a quaternion as well, the quaternion wins (Sensor Logger)
    assert _one(["qx", "qz", "roll", "qw", "qy", "pitch", "yaw"])[0][0] == "quat:wxyz"


def test_nothing_or_ambiguous_lists_candidates():
    with pytest.raises(RotcliError, match=r"no rotation columns recognised among a, b; pass -c/--columns"):
        discover_groups(["a", "b"])
    with pytest.raises(RotcliError, match="several representations"):
        discover_groups(["rvx", "rvy", "rvz", "mrpx", "mrpy", "mrpz"])
    with pytest.raises(RotcliError, match="no matrix columns found for --from matrix.*quat:wxyz"):
        discover_groups(["qw", "qx", "qy", "qz"], parse_spec("matrix"))


def test_group_from_columns_checks_count_and_names():
    g = group_from_columns(["Hips_qw", "Hips_qx", "Hips_qy", "Hips_qz"], parse_spec("quat"),
                           ["t", "Hips_qw", "Hips_qx", "Hips_qy", "Hips_qz"], "f.csv")
    assert g.prefix == "Hips_" and g.spec.text == "quat:wxyz"
    with pytest.raises(RotcliUsageError, match="quat:wxyz has 4 columns but 3"):
        group_from_columns(["a", "b", "c"], parse_spec("quat"), ["a", "b", "c"], "f.csv")
    with pytest.raises(RotcliUsageError, match=r"f.csv: no column 'Hips_qW'; did you mean 'Hips_qw'"):
        group_from_columns(["Hips_qW", "Hips_qx", "Hips_qy", "Hips_qz"], parse_spec("quat"),
                           ["Hips_qw", "Hips_qx", "Hips_qy", "Hips_qz"], "f.csv")
