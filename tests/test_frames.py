"""Frames (docs/frames.md): --axes, --pre/--post, --invert and --relative-to through the
Python API, on both engines, against scipy compositions of the same operations."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest
from conftest import tol
from oracle import angle_between, from_values, random_rotations, to_values
from scipy.spatial.transform import Rotation

import rotcli
from rotcli.errors import RotcliUsageError
from rotcli.frames import Frame, axes_matrix, parse_rotation
from rotcli.specs import parse_spec

N = 300
PAIRS = [("quat", "quat"), ("quat:xyzw", "matrix"), ("matrix:col", "euler:ZYX:deg"), ("euler:xzx", "rotvec"),
         ("rotvec:deg", "quat:xyzw"), ("6d", "mrp"), ("mrp", "axisangle"), ("gibbs", "6d")]
PRE = ["euler:XYZ:deg=90,0,30", "rotvec=0.1,-0.2,0.3"]
POST = ["quat=0.5,0.5,-0.5,0.5", "euler:zyz=0.3,2.9,-1.2"]


def _rot(text):
    spec, vals = text.split("=")
    return from_values(spec, [float(v) for v in vals.split(",")])


def _compose(rots):
    out = Rotation.identity()
    for r in rots:
        out = out * r
    return out


# The --axes maps the tests use, written out (docs/frames.md: new axis i is the old axis at
# position i, so row i of P holds that axis' sign; v_new = P v_old); presets' inverses derived.
P_AXES = {
    "-y,x,z": np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]], float),
    "x,z,y": np.array([[1, 0, 0], [0, 0, 1], [0, 1, 0]], float),
    "unity-to-ros": np.array([[0, 0, 1], [-1, 0, 0], [0, 1, 0]], float),  # z,-x,y
    "enu-to-ned": np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1]], float),  # y,x,-z
}
P_AXES["ros-to-unity"] = P_AXES["unity-to-ros"].T
P_AXES["ned-to-enu"] = P_AXES["enu-to-ned"].T


def expected(r: Rotation, axes=None, pre=(), post=(), invert=False) -> Rotation:
    """scipy: (PRE . (P R P^T) . POST)^(-1 if invert), P as a plain matrix (det -1 too)."""
    if axes is not None:
        p = P_AXES[axes]
        r = Rotation.from_matrix(p @ r.as_matrix() @ p.T)
    r = _compose([_rot(t) for t in pre]) * r * _compose([_rot(t) for t in post])
    return r.inv() if invert else r


CASES = {
    "axes-proper": dict(axes="-y,x,z"),
    "axes-handedness": dict(axes="x,z,y"),
    "unity-to-ros": dict(axes="unity-to-ros"),
    "pre": dict(pre=PRE[:1]),
    "post-chain": dict(post=POST),
    "invert": dict(invert=True),
    "everything": dict(axes="ros-to-unity", pre=PRE, post=POST, invert=True),
}


@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
@pytest.mark.parametrize("src,dst", PAIRS, ids=[f"{a}->{b}" for a, b in PAIRS])
def test_frame_matches_scipy(conv, case, src, dst):
    kw = CASES[case]
    r = random_rotations(N, 7)
    a = to_values(src, r)
    out = rotcli.convert(a, src, dst, converter=conv, frame=Frame.build(**kw))
    err = angle_between(from_values(dst, out), expected(r, **kw))
    assert err.max() <= tol(conv), (case, src, dst, err.max())


def test_frame_is_one_program_per_pair(cl64):
    """A frame changes kernel arguments only: no new program per value, none for framed calls."""
    from rotcli.engine import program

    a = to_values("quat", random_rotations(50, 1))
    rotcli.convert(a, "quat", "euler:ZYX", converter=cl64)
    before = len(program._programs)
    for axes in ("x,z,y", "unity-to-ros", "-y,x,z"):
        rotcli.convert(a, "quat", "euler:ZYX", converter=cl64, frame=Frame.build(axes=axes, pre=PRE, invert=True))
    assert len(program._programs) == before


def test_handedness_change_twice_is_identity(conv64):
    r = random_rotations(N, 3)
    a = to_values("quat", r)
    for axes in ("x,z,y", "-x,y,z", "z,y,x", "enu-to-ned"):
        f = Frame.build(axes=axes)
        assert np.linalg.det(axes_matrix(axes)) in (-1.0, 1.0)
        back = rotcli.convert(rotcli.convert(a, "quat", "quat", converter=conv64, frame=f), "quat", "quat",
                              converter=conv64, frame=f)
        assert angle_between(from_values("quat", back), r).max() <= 1e-12
        assert np.allclose(f.matrix @ f.matrix, np.eye(4), rtol=0, atol=1e-15)
    # a preset and its inverse
    there = rotcli.convert(a, "quat", "matrix", converter=conv64, frame=Frame.build(axes="unity-to-ros"))
    back = rotcli.convert(there, "matrix", "quat", converter=conv64, frame=Frame.build(axes="ros-to-unity"))
    assert angle_between(from_values("quat", back), r).max() <= 1e-12


def test_handedness_mirrors_quaternion_components(conv64):
    """x,z,y (det -1) on (w, x, y, z) gives (w, -x, -z, -y): reordered *and* negated
    (the vector part is an axial vector: it maps by det(P) P)."""
    q = to_values("quat", random_rotations(20, 4))
    out = rotcli.convert(q, "quat", "quat", converter=conv64, frame=Frame.build(axes="x,z,y"))
    want = np.stack([q[:, 0], -q[:, 1], -q[:, 3], -q[:, 2]], axis=1)
    assert np.max(np.abs(out - want)) <= 1e-15
    # a proper permutation only reorders: -y,x,z -> (w, -y, x, z)
    out = rotcli.convert(q, "quat", "quat", converter=conv64, frame=Frame.build(axes="-y,x,z"))
    want = np.stack([q[:, 0], -q[:, 2], q[:, 1], q[:, 3]], axis=1)
    assert np.max(np.abs(out - want)) <= 1e-15


def test_invert_of_quaternion_is_its_conjugate(conv64):
    q = to_values("quat", random_rotations(20, 5))
    out = rotcli.convert(q, "quat", "quat", converter=conv64, frame=Frame.build(invert=True))
    assert np.max(np.abs(out - q * [1, -1, -1, -1])) <= 1e-15


def test_invalid_rows_stay_invalid(conv64):
    a = to_values("quat", random_rotations(6, 6))
    a[2] = 0.0
    a[4, 1] = np.nan
    res = conv64.convert_array(a, parse_spec("quat"), parse_spec("euler:XYZ"), frame=Frame.build(axes="x,z,y"))
    assert res.n_invalid == 2 and np.isnan(res.values[[2, 4]]).all() and np.isfinite(res.values[[0, 1, 3, 5]]).all()


# ------------------------------------------------------------------ parsing and bad input
@pytest.mark.parametrize("bad,why", [
    ("x,x,z", "appears twice and y is missing"),
    ("x,y", "three axes"),
    ("x,y,z,x", "three axes"),
    ("x,w,z", "'w' is not an axis"),
    ("x,,z", "empty"),
    ("unity", "three axes"),
])
def test_bad_axes_map(bad, why):
    with pytest.raises(RotcliUsageError, match=why) as exc:
        Frame.build(axes=bad)
    assert exc.value.option == "--axes" and "--axes" in str(exc.value)


@pytest.mark.parametrize("bad,why", [
    ("euler:XYZ:deg=90,0", "takes 3 values"),
    ("quat=1,0,0", "takes 4 values"),
    ("rotvec=", "takes 3 values"),
    ("euler:XYZ", "SPEC=VALUES"),
    ("quat=1,0,zero,0", "'zero' is not a number"),
    ("quat=0,0,0,0", "not a rotation"),
    ("quat=1,nan,0,0", "not a rotation"),
    ("euler:XYY=1,2,3", "invalid rotation spec"),
])
@pytest.mark.parametrize("option", ["--pre", "--post"])
def test_bad_constant_rotation(bad, why, option):
    with pytest.raises(RotcliUsageError, match=why) as exc:
        parse_rotation(bad, option)
    assert exc.value.option == option and option in str(exc.value)


def test_constant_rotation_any_spec():
    q = parse_rotation("euler:XYZ:deg=90,0,30", "--pre")
    want = Rotation.from_euler("XYZ", [90, 0, 30], degrees=True)
    assert angle_between(Rotation.from_quat(q, scalar_first=True), want) <= 1e-15
    assert np.allclose(parse_rotation("quat=2,0,0,0", "--pre"), [1, 0, 0, 0], rtol=0, atol=1e-15)
    assert Frame.build() is None


def test_presets_are_documented_matrices():
    assert axes_matrix("unity-to-ros").tolist() == [[0, 0, 1], [-1, 0, 0], [0, 1, 0]]
    assert np.array_equal(axes_matrix("ros-to-unity"), axes_matrix("unity-to-ros").T)
    assert np.array_equal(axes_matrix("enu-to-ned") @ axes_matrix("ned-to-enu"), np.eye(3))
    for name, p in P_AXES.items():  # rotcli's matrices are the ones written out above
        assert np.array_equal(axes_matrix(name), p), name


# ------------------------------------------------------------------ tables and --relative-to
def _table(rots, names):
    cols, data = [], []
    for r, pre in zip(rots, names):
        q = r.as_quat(scalar_first=True)
        for j, s in enumerate("wxyz"):
            cols.append(f"{pre}_q{s}")
            data.append(pa.array(q[:, j]))
    cols.insert(0, "frame")
    data.insert(0, pa.array(np.arange(len(rots[0])), pa.int64()))
    return pa.table(data, names=cols)


def _group(table, pre, spec="quat"):
    cols = [c for c in table.column_names if c.startswith(pre + "_")]
    return from_values(spec, np.stack([table.column(c).to_numpy() for c in cols], axis=1))


@pytest.mark.parametrize("name", ["pelvis", "pelvis_", "pelvis_qw"])
def test_relative_order_of_operations(conv, name):
    """axes, then pre/post, then relative, then invert, against scipy, for every group."""
    rots = [random_rotations(N, s) for s in (11, 12, 13)]
    t = _table(rots, ["torso", "pelvis", "thigh"])
    kw = dict(axes="unity-to-ros", pre=PRE, post=POST, invert=True)
    out = rotcli.convert_table(t, to="euler:ZXY:deg", converter=conv, frame=Frame.build(**kw),
                               relative_to=name)
    assert out.column_names[0] == "frame" and out.column("frame").equals(t.column("frame"))
    noinv = dict(kw, invert=False)
    ref = expected(rots[1], **noinv)
    for r, pre in zip(rots, ["torso", "pelvis", "thigh"]):
        want = ref.inv() * expected(r, **noinv) if pre != "pelvis" else ref
        err = angle_between(_group(out, pre, "euler:ZXY:deg"), want.inv())
        assert err.max() <= tol(conv), (pre, err.max())


def test_drop_reference_layout(np64):
    rots = [random_rotations(20, s) for s in (1, 2)]
    t = _table(rots, ["a", "b"])
    out = rotcli.convert_table(t, to="quat", converter=np64, relative_to="a", drop_reference=True)
    assert out.column_names == ["frame", "b_qw", "b_qx", "b_qy", "b_qz"]
    err = angle_between(_group(out, "b"), rots[0].inv() * rots[1])
    assert err.max() <= 1e-12
    kept = rotcli.convert_table(t, to="matrix", converter=np64, relative_to="a", keep_input=True, drop_reference=True)
    assert kept.column_names[:5] == ["frame", "a_qw", "a_qx", "a_qy", "a_qz"]


def test_relative_nan_reference_row_makes_other_groups_nan(conv64):
    rots = [random_rotations(10, s) for s in (1, 2)]
    t = _table(rots, ["a", "b"]).to_pandas()
    t.loc[3, "a_qx"] = np.nan
    out = rotcli.convert_table(t, to="rotvec", converter=conv64, relative_to="a")
    vals = out.drop(columns="frame").to_numpy(float)
    assert np.isnan(vals[3]).all() and np.isfinite(np.delete(vals, 3, axis=0)).all()
    from rotcli.errors import InvalidRowsError

    with pytest.raises(InvalidRowsError, match=r"group a_qw,a_qx,a_qy,a_qz: row 4 is not a rotation \(a zero, NaN"):
        rotcli.convert_table(t, to="rotvec", converter=conv64, relative_to="a", strict=True)


@pytest.mark.parametrize("kw,why", [
    (dict(relative_to="nope"), "no rotation group is called that"),
    (dict(relative_to="a", drop_reference=False, columns=[["a_qw", "a_qx", "a_qy", "a_qz"]]), "at least two"),
    (dict(drop_reference=True), "needs --relative-to"),
])
def test_relative_bad_input(np64, kw, why):
    t = _table([random_rotations(5, 1), random_rotations(5, 2)], ["a", "b"])
    extra = {"from_": "quat"} if "columns" in kw else {}
    with pytest.raises(RotcliUsageError, match=why):
        rotcli.convert_table(t, to="quat", converter=np64, **extra, **kw)


def test_relative_ambiguous_name(np64):
    t = _table([random_rotations(5, 1), random_rotations(5, 2)], ["a", "b"])
    cols = [["a_qw", "a_qx", "a_qy", "a_qz"], ["b_qw", "b_qx", "b_qy", "b_qz"]]
    from rotcli.conversion.relative import reference_index

    assert reference_index([(c, "") for c in cols], "b_qw") == 1
    with pytest.raises(RotcliUsageError, match="2 groups match"):
        reference_index([(cols[0], "x_"), (cols[1], "x_")], "x")
    out = rotcli.convert_table(t, "quat", "quat", columns=cols, converter=np64, relative_to="b_qw")
    assert angle_between(_group(out, "a"), Rotation.from_quat(
        t.select(cols[1][:]).to_pandas().to_numpy(), scalar_first=True).inv()
        * Rotation.from_quat(t.select(cols[0]).to_pandas().to_numpy(), scalar_first=True)).max() <= 1e-12


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_conj_times_is_the_quaternion_product(dtype):
    from rotcli.reference.convert import conj_times

    r, g = random_rotations(200, 1), random_rotations(200, 2)
    q = conj_times(r.as_quat(scalar_first=True).astype(dtype), g.as_quat(scalar_first=True).astype(dtype))
    assert q.dtype == dtype and q.shape == (200, 4)
    want = (r.inv() * g).as_quat(scalar_first=True)
    s = np.sign(np.sum(q * want, axis=1))[:, None]
    assert np.max(np.abs(q - s * want)) <= (1e-15 if dtype == np.float64 else 1e-6) * 4
    gq = g.as_quat(scalar_first=True).astype(dtype)
    inp = conj_times(r.as_quat(scalar_first=True).astype(dtype), gq, inplace=True)
    assert inp is not None and np.array_equal(inp, q) and np.array_equal(gq, q)  # written into g
    bad = r.as_quat(scalar_first=True)
    bad[3] = np.nan
    assert np.isnan(conj_times(bad, g.as_quat(scalar_first=True))[3]).all()


@pytest.mark.parametrize("dst", ["euler:ZYX:deg", "rotvec"])
def test_frame_with_unwrap_uses_the_rotated_angles(np64, dst):
    """--unwrap after a frame: the output is the framed rotation (the shortcut that keeps an
    Euler input's own angles must not bring back the unrotated ones)."""
    import pandas as pd

    r = random_rotations(50, 21)
    src = "euler:ZYX:deg" if dst.startswith("euler") else "rotvec"
    df = pd.DataFrame(to_values(src, r), columns=["a", "b", "c"])
    kw = dict(axes="x,z,y", pre=PRE[:1])
    out = rotcli.convert_table(df, src, dst, columns=[["a", "b", "c"]], converter=np64, unwrap=True,
                               frame=Frame.build(**kw))
    err = angle_between(from_values(dst, out.to_numpy(float)), expected(r, **kw))
    assert err.max() <= 1e-12
