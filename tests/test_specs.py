"""Spec strings (SPEC section 1): every valid form, the aliases, and clear usage errors."""

from __future__ import annotations

import pytest

from rotcli.errors import RotcliUsageError
from rotcli.specs import EULER_SEQUENCES, KIND_CODES, VALID_FORMS, all_specs, parse_spec


@pytest.mark.parametrize(
    "text,kind,layout,degrees,ncols",
    [
        ("quat", "quat", "wxyz", False, 4),
        ("quat:wxyz", "quat", "wxyz", False, 4),
        ("quat:xyzw", "quat", "xyzw", False, 4),
        ("QUAT:XYZW", "quat", "xyzw", False, 4),
        (" quaternion:xyzw ", "quat", "xyzw", False, 4),
        ("matrix", "matrix", "row", False, 9),
        ("matrix:row", "matrix", "row", False, 9),
        ("matrix:col", "matrix", "col", False, 9),
        ("dcm:col", "matrix", "col", False, 9),
        ("euler:ZYX", "euler", "ZYX", False, 3),
        ("euler:zyx:deg", "euler", "zyx", True, 3),
        ("euler:XYZ:rad", "euler", "XYZ", False, 3),
        ("euler:xzx:degrees", "euler", "xzx", True, 3),
        ("axisangle", "axisangle", None, False, 4),
        ("axisangle:deg", "axisangle", None, True, 4),
        ("axis-angle:deg", "axisangle", None, True, 4),
        ("rotvec", "rotvec", None, False, 3),
        ("rotvec:deg", "rotvec", None, True, 3),
        ("mrp", "mrp", None, False, 3),
        ("gibbs", "gibbs", None, False, 3),
        ("rodrigues", "gibbs", None, False, 3),
        ("6d", "6d", None, False, 6),
    ],
)
def test_valid_specs(text, kind, layout, degrees, ncols):
    s = parse_spec(text)
    assert (s.kind, s.layout, s.degrees, s.ncols) == (kind, layout, degrees, ncols)
    assert parse_spec(s.text) == s  # the canonical text reads back the same
    assert parse_spec(s) is s
    assert len(s.default_suffixes()) == ncols == len(set(s.default_suffixes()))


@pytest.mark.parametrize(
    "text,why",
    [
        ("", "unknown representation"),
        ("quaternions", "unknown representation"),
        ("quat:wxzy", "no layout"),
        ("quat:deg", "no angles"),
        ("matrix:rad", "no angles"),
        ("mrp:deg", "no angles"),
        ("matrix:row:col", "too many"),
        ("euler", "needs a sequence"),
        ("euler:ZY", "three letters"),
        ("euler:ZYXZ", "three letters"),
        ("euler:ZyX", "all upper or all lower"),
        ("euler:ZWX", "three letters"),
        ("euler:ZZX", "neighbouring axes"),
        ("euler:xyy:deg", "neighbouring axes"),
        ("euler:ZYX:XYZ", "needs a sequence"),
        ("rotvec:row", "no layout"),
    ],
)
def test_bad_specs_are_usage_errors_listing_the_valid_forms(text, why):
    with pytest.raises(RotcliUsageError) as info:
        parse_spec(text, "--from")
    msg = str(info.value)
    assert why in msg
    assert msg.startswith("--from: invalid rotation spec")
    assert VALID_FORMS in msg and "\n" not in msg
    assert info.value.option == "--from" and info.value.exit_code == 2


def test_all_specs_cover_every_form():
    specs = all_specs()
    assert len(specs) == 59 == len(set(specs))
    assert len(EULER_SEQUENCES) == 12
    eulers = {(s.layout, s.degrees) for s in specs if s.kind == "euler"}
    assert len(eulers) == 48
    for seq in EULER_SEQUENCES:
        for layout in (seq, seq.upper()):
            assert (layout, False) in eulers and (layout, True) in eulers
    assert {s.kind for s in specs} == set(KIND_CODES)
    assert {s.text for s in specs} >= {"quat:wxyz", "quat:xyzw", "matrix:row", "matrix:col", "6d", "gibbs"}


def test_euler_axes_and_direction():
    s = parse_spec("euler:ZYX")
    assert s.euler_axes == (2, 1, 0) and not s.extrinsic
    s = parse_spec("euler:xzx:deg")
    assert s.euler_axes == (0, 2, 0) and s.extrinsic
    assert s.angle_scale == pytest.approx(0.017453292519943295, rel=1e-16)
    assert parse_spec("euler:xzx").angle_scale == 1.0
    assert not parse_spec("quat").extrinsic


def test_default_suffixes():
    assert parse_spec("quat:xyzw").default_suffixes() == ("qx", "qy", "qz", "qw")
    assert parse_spec("matrix").default_suffixes()[:4] == ("r11", "r12", "r13", "r21")
    assert parse_spec("matrix:col").default_suffixes()[:4] == ("r11", "r21", "r31", "r12")
    assert parse_spec("6d").default_suffixes() == ("r11", "r21", "r31", "r12", "r22", "r32")
    assert parse_spec("euler:ZYX:deg").default_suffixes() == ("Z1_deg", "Y2_deg", "X3_deg")
    assert parse_spec("axisangle:deg").default_suffixes()[-1] == "angle_deg"
    assert parse_spec("rotvec:deg").default_suffixes() == ("rvx_deg", "rvy_deg", "rvz_deg")


def test_spec_codes_match_the_kernel():
    """Kind codes are shared with kernels/convert.cl (KIND_* defines)."""
    import re

    from rotcli.engine.program import kernel_source

    src = kernel_source("convert.cl")
    defines = dict(re.findall(r"#define KIND_(\w+) (\d+)", src))
    assert {k.lower(): int(v) for k, v in defines.items()} == KIND_CODES
