"""rotcli/skeleton (issue 28): forward kinematics against plain 4x4 matrix chains, the inverse,
BVH <-> tables, channel-order rewrites, position scaling, and their errors.

The oracle reads each file by hand (tests/test_io_bvh.py's Oracle: its own HIERARCHY token
parser) and builds every node's world matrix as parent @ T(t) @ R_1 @ R_2 @ R_3 with
numpy 4x4 matrices, R_k the rotation about the k-th rotation channel's axis, t the position
channels per axis else the OFFSET.  Rotations are compared by the angle of R_oracle^T R
(scipy, through quaternions: accurate near zero), positions by their difference.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import rotcli
from rotcli.errors import RotcliError, RotcliUsageError
from rotcli.reference.unwrap import Unwrapper
from rotcli.skeleton import kinematics
from rotcli.specs import parse_spec
from test_io_bvh import MIXAMO, MOCAPBANK, Oracle

REAL = Path(os.environ.get("ROTCLI_REALDATA", Path(__file__).resolve().parents[2] / "shared" / "realdata"))
REAL_BVH = sorted(REAL.glob("*.bvh")) if REAL.is_dir() else []  # bvhtoolbox's comparison
POS_TOL = 1e-9
ROT_TOL = 1e-12  # rad
DEG_TOL = 1e-9


def synthetic_bvh(path, frames=2500, seed=28):
    """A skeleton with hinges (one and two rotation channels), position channels on a non-root
    joint (X and Z only), two End Sites on one joint and a CRLF-free layout; random angles
    walking from +-200 degrees (whole turns in the file)."""
    rng = np.random.default_rng(seed)
    text = """HIERARCHY
ROOT Pelvis
{
\tOFFSET 1.5 -2.0 0.25
\tCHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation
\tJOINT Thigh
\t{
\t\tOFFSET 10.0 -3.5 1.0
\t\tCHANNELS 3 Xrotation Yrotation Zrotation
\t\tJOINT Knee
\t\t{
\t\t\tOFFSET 0.0 -42.0 0.5
\t\t\tCHANNELS 1 Xrotation
\t\t\tJOINT Ankle
\t\t\t{
\t\t\t\tOFFSET 0.0 -40.0 -1.0
\t\t\t\tCHANNELS 2 Zrotation Xrotation
\t\t\t\tEnd Site
\t\t\t\t{
\t\t\t\t\tOFFSET 0.0 -5.0 12.0
\t\t\t\t}
\t\t\t}
\t\t}
\t}
\tJOINT Spine
\t{
\t\tOFFSET 0.0 12.0 -0.5
\t\tCHANNELS 5 Xposition Zposition Zrotation Yrotation Xrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0.0 20.0 0.0
\t\t}
\t\tEnd Site
\t\t{
\t\t\tOFFSET 3.0 18.0 1.0
\t\t}
\t}
}
MOTION
"""
    nch = 6 + 3 + 1 + 2 + 5
    # smooth random walks from anywhere in +-200 degrees (so whole turns and the other side of
    # 90 degrees occur), steps of a few degrees a frame as in motion capture
    vals = (rng.uniform(-200, 200, size=(1, nch)) + np.cumsum(rng.normal(0, 2.0, size=(frames, nch)), axis=0))
    vals = vals.round(4)
    vals[:, :3] = rng.normal(0, 50, size=(frames, 3)).round(4)
    vals[:, 12:14] = rng.normal(0, 3, size=(frames, 2)).round(4)
    body = "\n".join(" ".join(repr(float(v)) for v in row) for row in vals)
    Path(path).write_text(text + f"Frames: {frames}\nFrame Time: 0.008333\n" + body + "\n")
    return str(path)


@pytest.fixture(scope="module")
def synth(tmp_path_factory):
    return synthetic_bvh(tmp_path_factory.mktemp("skel") / "hinges.bvh")


def _axis_matrix(axis: str, deg: np.ndarray) -> np.ndarray:
    a = np.deg2rad(deg)
    c, s = np.cos(a), np.sin(a)
    m = np.zeros(a.shape + (4, 4))
    m[..., 3, 3] = 1
    i, j = {"X": (1, 2), "Y": (2, 0), "Z": (0, 1)}[axis]
    k = 3 - i - j
    m[..., k, k] = 1
    m[..., i, i], m[..., i, j], m[..., j, i], m[..., j, j] = c, -s, s, c
    return m


def oracle_world(path):
    """Every node's (joints and End Sites, file order) world 4x4 matrix per frame."""
    o = Oracle(path)
    n = o.values.shape[0]
    mats, col = [], 0
    for jt in o.joints:
        t = np.broadcast_to(jt["offset"], (n, 3)).copy()
        local = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
        for ch in jt["channels"]:
            v = o.values[:, col]
            col += 1
            if ch.endswith("position"):
                t[:, "XYZ".index(ch[0])] = v
            else:
                local = local @ _axis_matrix(ch[0], v)
        tr = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
        tr[:, :3, 3] = t
        local = tr @ local
        mats.append(local if jt["parent"] is None else mats[jt["parent"]] @ local)
    return o, np.stack(mats, axis=1)


def rot_err(q, m) -> float:
    """Largest angle (rad) between quaternions q (n, k, 4) wxyz and matrices m (n, k, 4, 4)."""
    r = Rotation.from_quat(q.reshape(-1, 4)[:, [1, 2, 3, 0]])
    d = Rotation.from_matrix(m[..., :3, :3].reshape(-1, 3, 3)).inv() * r
    return float(d.magnitude().max())


def quat_err(a, b) -> float:
    ra = Rotation.from_quat(a.reshape(-1, 4)[:, [1, 2, 3, 0]])
    rb = Rotation.from_quat(b.reshape(-1, 4)[:, [1, 2, 3, 0]])
    return float((ra.inv() * rb).magnitude().max())


def unwrapped(bvh):
    """Every joint's rotation channels unwrapped (absent axes 0), as --unwrap writes them."""
    out = bvh.values.copy()
    for i in bvh.skeleton.joints:
        node = bvh.skeleton.nodes[i]
        cs = node.channels_of_rotation()
        if len(cs) == 3:
            out[:, cs] = Unwrapper(kinematics.euler_spec_of(node)[0])(out[:, cs])
        elif cs:  # a hinge: whole turns only
            out[:, cs] = np.unwrap(out[:, cs], period=360.0, axis=0)
    return out


REAL_NAMES = ["bvh_mocapbank_20tab_test.bvh", "bvh_mixamo_20tab_test_freebvh.bvh"]


@pytest.mark.parametrize("which", ["mocapbank", "mixamo", "synth"] + [f"real:{n}" for n in REAL_NAMES])
def test_fk_against_matrix_chains_numpy(which, synth):
    """The sample files, the synthetic hinge skeleton and ../shared/realdata's BVH files
    (skipped when absent).  Planted (both caught): R_3 R_2 R_1 (extrinsic) in
    kinematics.local_rotations; and p_parent + t (no parent rotation) in forward_numpy."""
    if which.startswith("real:"):
        if not (REAL / which[5:]).is_file():
            pytest.skip("../shared/realdata is absent")
        paths = [str(REAL / which[5:])]
    else:
        paths = [{"mocapbank": MOCAPBANK, "mixamo": MIXAMO, "synth": synth}[which]]
    for path in paths:
        o, m = oracle_world(path)
        b = rotcli.read_bvh(path)
        w = rotcli.forward_kinematics(b, end_sites=True)
        order = [b.skeleton.index(nm) for nm in w.names]
        assert sorted(order) == list(range(len(o.joints)))
        mo = m[:, order]
        assert rot_err(w.rotations, mo) <= ROT_TOL, path
        assert np.abs(w.positions - mo[..., :3, 3]).max() <= POS_TOL, path


def test_fk_kernel_double_against_oracle_and_chunks(synth, cl64):
    """The kernel (kernels/fk.cl) on 2,500 frames in chunks of 1,000 (above the 1,024 floor too).
    Planted (both caught): the kernel's x position with -2 w (u x v); engine/fk.py reading
    values[0:m] for every chunk (each chunk the first frames again)."""
    from rotcli.engine.fk import forward_cl

    for path in (synth, MOCAPBANK):
        o, m = oracle_world(path)
        b = rotcli.read_bvh(path)
        itab, offs = kinematics.node_table(b.skeleton)
        for chunk in (1000, 65536):
            wq, wp = forward_cl(cl64._ctx, b.values, itab, offs, chunk_frames=chunk)
            assert rot_err(wq, m) <= ROT_TOL, (path, chunk)
            assert np.abs(wp - m[..., :3, 3]).max() <= POS_TOL, (path, chunk)
    w = rotcli.forward_kinematics(rotcli.read_bvh(synth), device=cl64.choice.info.index, chunk_frames=700)
    ref = rotcli.forward_kinematics(rotcli.read_bvh(synth))
    assert quat_err(w.rotations, ref.rotations) <= ROT_TOL
    assert np.abs(w.positions - ref.positions).max() <= POS_TOL


def test_fk_kernel_single(synth, cl32):
    """Single precision: angles through float32 (about 1e-5 deg of a 200 deg value), chains of four.
    Planted (caught): the sign of y*lz in the x term of the kernel's quaternion product."""
    from rotcli.engine.fk import forward_cl

    o, m = oracle_world(synth)
    b = rotcli.read_bvh(synth)
    itab, offs = kinematics.node_table(b.skeleton)
    wq, wp = forward_cl(cl32._ctx, b.values, itab, offs, chunk_frames=1000)
    assert rot_err(wq, m) <= 5e-6  # measured 1.0e-6
    assert np.abs(wp - m[..., :3, 3]).max() <= 1e-6 * np.abs(m[..., :3, 3]).max()  # measured 5.5e-5 of ~200


def test_numpy_chunks_are_the_whole(synth):
    """Planted (caught): the NumPy chunk loop stepping by chunk - 1 (frames twice)."""
    b = rotcli.read_bvh(synth)
    whole = rotcli.forward_kinematics(b, end_sites=True)
    parts = kinematics._forward_any(b.skeleton, b.values, "numpy", "double", 999)
    assert np.array_equal(parts[0][:, [b.skeleton.index(n) for n in whole.names]], whole.rotations)


def test_joint_subset_and_representations(synth):
    """--joints keeps the named nodes in their order; the rotations go to any spec through
    rotcli.convert (here matrices and ZYX Euler, checked against scipy)."""
    b = rotcli.read_bvh(synth)
    full = rotcli.forward_kinematics(b, end_sites=True)
    sub = rotcli.forward_kinematics(b, joints=["Ankle_End", "Thigh"])
    assert sub.names == ["Ankle_End", "Thigh"]
    k = full.names.index("Ankle_End")
    assert np.array_equal(sub.positions[:, 0], full.positions[:, k])
    mats = sub.rotations_as("matrix")
    r = Rotation.from_quat(sub.rotations[:, 1][:, [1, 2, 3, 0]])
    assert np.abs(mats[:, 1].reshape(-1, 3, 3) - r.as_matrix()).max() <= 1e-14
    e = sub.rotations_as("euler:ZYX:deg")[:, 1]
    assert (Rotation.from_euler("ZYX", e, degrees=True).inv() * r).magnitude().max() <= ROT_TOL


@pytest.mark.parametrize("which", ["mixamo", "mocapbank", "synth"])
def test_local_global_local(which, synth):
    """Planted (caught): the inverse using W_j W_parent^-1 (the wrong side)."""
    path = {"mixamo": MIXAMO, "mocapbank": MOCAPBANK, "synth": synth}[which]
    b = rotcli.read_bvh(path)
    w = rotcli.forward_kinematics(b)
    v = rotcli.inverse_kinematics(b, w.rotations, w.positions)
    back = rotcli.Bvh(b.skeleton, v, b.frame_time, b.frame_time_text)
    lq0 = kinematics.local_rotations(b.skeleton, b.values)
    lq1 = kinematics.local_rotations(b.skeleton, v)
    assert quat_err(lq0, lq1) <= ROT_TOL
    assert np.abs(unwrapped(back) - unwrapped(b)).max() <= DEG_TOL
    pos = [c for n in b.skeleton.nodes for c in range(n.first, n.first + len(n.channels))
           if n.channels[c - n.first].endswith("position")]
    assert np.abs(v[:, pos] - b.values[:, pos]).max() <= POS_TOL


@pytest.mark.parametrize("to,space", [("bvh", "local"), ("quat", "local"), ("quat", "global"),
                                      ("matrix", "global"), ("euler:XYZ:rad", "global"), ("bvh", "global")])
def test_bvh_table_bvh(to, space, synth, tmp_path):
    """BVH -> table -> BVH file: the same HIERARCHY text token for token, the angles to 1e-9 deg
    after unwrapping, the positions to 1e-9.  Planted (caught): from_table reading the world
    position of a child as p - p_parent without the parent's inverse rotation."""
    for path in (synth, MIXAMO, MOCAPBANK):
        b = rotcli.read_bvh(path)
        t = rotcli.bvh_to_table(b, to=to, space=space, positions=True, end_sites=True)
        assert t.num_rows > 1024 or path != synth
        back = rotcli.table_to_bvh(t, b, from_="bvh" if to == "bvh" else to, space=space)
        assert back.notes == []
        out = tmp_path / "back.bvh"
        back.write(str(out), overwrite=True)
        again = rotcli.read_bvh(str(out))
        src = open(path, encoding="utf-8").read().replace("\r\n", "\n")
        assert again.skeleton.hierarchy_text.split() == b.skeleton.hierarchy_text.split()
        assert src.split("MOTION")[0].split() == out.read_text().split("MOTION")[0].split()
        assert again.frame_time_text == b.frame_time_text and again.frames == b.frames
        assert np.abs(unwrapped(again) - unwrapped(b)).max() <= DEG_TOL, (path, to, space)
        lq = kinematics.local_rotations
        assert quat_err(lq(b.skeleton, b.values), lq(b.skeleton, again.values)) <= ROT_TOL
        if to == "bvh" and space == "local":  # the table's own angles, as written
            rot = [c for i in b.skeleton.joints for c in b.skeleton.nodes[i].channels_of_rotation()]
            assert np.array_equal(again.values[:, rot], b.values[:, rot])


def test_table_missing_joints_keep_the_first_frame(synth):
    """Joints absent from the table keep the template's first frame, and a note names them.
    Planted (caught): the frames filled with zeros instead of the template's first frame."""
    b = rotcli.read_bvh(synth)
    t = rotcli.bvh_to_table(b, to="quat", space="global", positions=True)
    keep = [c for c in t.column_names if not c.startswith(("Knee_", "Ankle_"))]
    back = rotcli.table_to_bvh(t.select(keep), b, from_="quat", space="global")
    assert len(back.notes) == 1 and "Knee, Ankle" in back.notes[0]
    knee = b.skeleton.nodes[b.skeleton.index("Knee")]
    assert np.all(back.values[:, knee.first] == b.values[0, knee.first])
    thigh = b.skeleton.index("Thigh")
    w0 = rotcli.forward_kinematics(b).rotations
    w1 = rotcli.forward_kinematics(back).rotations
    k = b.skeleton.joints.index(thigh)
    assert quat_err(w0[:, k], w1[:, k]) <= ROT_TOL


def test_bvh2csv_style_columns(synth):
    """bvh2csv's 'Joint.z, Joint.x, ...' columns (in any axis order) come back in the
    template's channel order, the rotation the same."""
    b = rotcli.read_bvh(synth)
    t = rotcli.bvh_to_table(b, to="bvh", space="local")
    cols = {"time": t.column("time").to_numpy()}
    for name in t.column_names[2:]:
        j, ch = name.rsplit("_", 1)
        cols[f"{j}.{ch[0].lower()}"] = t.column(name).to_numpy()
    for node in b.skeleton.nodes:  # position channels by their BVH names: channel values
        for k, ch in enumerate(node.channels):
            if ch.endswith("position"):
                cols[f"{node.name}_{ch}"] = b.values[:, node.first + k]
    back = rotcli.table_to_bvh(cols, b)
    assert np.array_equal(back.values, b.values)


def test_order_rewrite_and_back(synth):
    """Every joint to XYZ, then back: rotations unchanged to 1e-12 rad, the hierarchy text back
    token for token and the angles to 1e-9 deg after unwrapping (near=: the first frame follows the
    original's, so a file that starts at 183 deg or on the other Euler branch comes back so).
    Planted (caught): rewrite_orders computing the angles in the old order's spec."""
    for path in (synth, MOCAPBANK, MIXAMO):
        b = rotcli.read_bvh(path)
        z = rotcli.rewrite_bvh_orders(b, "XYZ")
        assert all(n.rotation_axes in ("XYZ", "X", "ZX") for n in z.skeleton.nodes if not n.end)
        lq = kinematics.local_rotations
        assert quat_err(lq(b.skeleton, b.values), lq(z.skeleton, z.values)) <= ROT_TOL
        w0, w1 = rotcli.forward_kinematics(b), rotcli.forward_kinematics(z)
        assert np.abs(w0.positions - w1.positions).max() <= POS_TOL
        orig = {n.name: n.rotation_axes for n in b.skeleton.nodes if len(n.rotation_axes) == 3}
        back = rotcli.rewrite_bvh_orders(z, [f"{k}={v}" for k, v in orig.items()], near=b.values[0])
        assert back.skeleton.hierarchy_text == b.skeleton.hierarchy_text
        assert np.abs(unwrapped(back) - unwrapped(b)).max() <= DEG_TOL
        free = rotcli.rewrite_bvh_orders(z, [f"{k}={v}" for k, v in orig.items()])  # no frame to stay near
        lq = kinematics.local_rotations
        assert quat_err(lq(b.skeleton, free.values), lq(b.skeleton, b.values)) <= ROT_TOL


def test_order_rewrite_per_joint_and_hinge(synth):
    """JOINT=SEQ: only that joint; a hinge named gets three channels (a note), same rotation."""
    b = rotcli.read_bvh(synth)
    z = rotcli.rewrite_bvh_orders(b, ["Knee=ZYX", "Pelvis=ZXY"])
    names = {n.name: n.channels for n in z.skeleton.nodes}
    assert names["Knee"] == ("Zrotation", "Yrotation", "Xrotation")
    assert names["Pelvis"][3:] == ("Zrotation", "Xrotation", "Yrotation")
    assert names["Thigh"] == ("Xrotation", "Yrotation", "Zrotation")
    assert "CHANNELS 3 Zrotation Yrotation Xrotation" in z.skeleton.hierarchy_text
    assert z.notes and "Knee" in z.notes[0]
    lq = kinematics.local_rotations
    assert quat_err(lq(b.skeleton, b.values), lq(z.skeleton, z.values)) <= ROT_TOL


@pytest.mark.parametrize("kw,f", [({"factor": 2.5}, 2.5), ({"unit": "m", "from_unit": "cm"}, 0.01),
                                  ({"unit": "in", "from_unit": "mm"}, 0.001 / 0.0254)])
def test_position_scaling(kw, f, synth):
    """OFFSETs and position channels scale, so every world position scales by f and no rotation
    changes.  Planted (caught): End Site OFFSETs left unscaled."""
    b = rotcli.read_bvh(synth)
    s = rotcli.scale_bvh_positions(b, **kw)
    w0 = rotcli.forward_kinematics(b, end_sites=True)
    w1 = rotcli.forward_kinematics(s, end_sites=True)
    assert np.abs(w1.positions - f * w0.positions).max() <= POS_TOL * max(1.0, f)
    assert np.array_equal(w1.rotations, w0.rotations)
    assert "OFFSET 0.0 -5.0 12.0" not in s.skeleton.hierarchy_text or f == 1
    again = rotcli.Skeleton.from_text(s.skeleton.hierarchy_text)
    assert [n.offset for n in again.nodes] == [tuple(float(x) for x in n.offset) for n in s.skeleton.nodes]


def test_scale_text_is_the_decimal_product():
    b = rotcli.read_bvh(MOCAPBANK)
    s = rotcli.scale_bvh_positions(b, unit="m", from_unit="cm")
    assert "OFFSET -0.001728 0.10287 0.001254" in s.skeleton.hierarchy_text
    assert "OFFSET 0.0000 0.0000 0.0000" in s.skeleton.hierarchy_text  # zeros keep their text


@pytest.mark.parametrize("factor", [0, -1, float("nan"), float("inf"), "abc"])
def test_bad_scale(factor):
    b = rotcli.read_bvh(MIXAMO)
    with pytest.raises(RotcliUsageError, match="position-scale"):
        rotcli.scale_bvh_positions(b, factor)
    with pytest.raises(RotcliUsageError, match="position-unit"):
        rotcli.scale_bvh_positions(b, unit="furlong", from_unit="cm")


def test_bad_inputs(synth):
    b = rotcli.read_bvh(synth)
    t = rotcli.bvh_to_table(b, to="quat", space="global")
    other = rotcli.read_bvh(MIXAMO)
    with pytest.raises(RotcliUsageError, match=r"column 'Pelvis_qw' matches no joint of the template"):
        rotcli.table_to_bvh(t, other, from_="quat", space="global")
    w = rotcli.forward_kinematics(b)
    with pytest.raises(RotcliUsageError, match=r"the skeleton has 55 joints"):
        rotcli.inverse_kinematics(other, w.rotations)
    with pytest.raises(RotcliUsageError, match=r"--end-sites needs --positions"):
        rotcli.forward_kinematics(b, end_sites=True, positions=False)
    with pytest.raises(RotcliUsageError, match=r"no joint 'Nope'"):
        rotcli.forward_kinematics(b, joints=["Nope"])
    with pytest.raises(RotcliUsageError, match=r"an order is X, Y and Z once each"):
        rotcli.rewrite_bvh_orders(b, "XXY")


def test_hinge_that_cannot_hold_the_rotation(synth):
    """A world table whose Knee turns about Y too cannot be written in Knee's one channel."""
    b = rotcli.read_bvh(synth)
    t = rotcli.bvh_to_table(b, to="quat", space="local")
    import pyarrow as pa

    q = Rotation.from_euler("Y", np.full((t.num_rows, 1), 10.0), degrees=True).as_quat()
    i = t.column_names.index("Knee_qw")
    for k, name in enumerate(("Knee_qw", "Knee_qx", "Knee_qy", "Knee_qz")):
        t = t.set_column(i + k, name, pa.array(q[:, [3, 0, 1, 2][k]]))
    with pytest.raises(RotcliUsageError, match=r"joint Knee has only the rotation channel\(s\) X"):
        rotcli.table_to_bvh(t, b, from_="quat")


def test_uneven_times_and_frame_time(synth):
    b = rotcli.read_bvh(synth)
    t = rotcli.bvh_to_table(b, to="quat")
    cols = {n: t.column(n).to_numpy() for n in t.column_names}
    cols["time"] = cols["time"] * 2
    assert rotcli.table_to_bvh(cols, b, from_="quat").frame_time_text == "0.016666"
    cols["time"][5] += 0.003
    with pytest.raises(RotcliError, match="does not step evenly"):
        rotcli.table_to_bvh(cols, b, from_="quat")


def test_import_rotcli_stays_cheap():
    import subprocess
    import sys

    code = "import sys, rotcli; print(any(m.startswith(('numpy', 'rotcli.skeleton')) for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=Path(__file__).resolve().parents[1])
    assert out.stdout.strip() == "False"


@pytest.mark.parametrize("path", [MOCAPBANK, MIXAMO] + [str(p) for p in REAL_BVH], ids=os.path.basename)
def test_world_positions_against_bvhtoolbox(path, tmp_path):
    """bvhtoolbox's bvh2csv (OlafHaag/bvh-toolbox, MIT; optional: skipped unless installed)
    writes world positions with '%10.5f', so it agrees to half a unit of the fifth decimal.  It
    places non-root joints at their OFFSETs (their position channels unused): both files have
    position channels on the root only, where the two rules agree.  Run with
    PYTHONPATH=<pip install --target DIR bvhtoolbox> (about 20 s a file, its own pace)."""
    pytest.importorskip("bvhtoolbox")
    import csv

    from bvhtoolbox.convert.bvh2csv import bvh2csv

    assert bvh2csv(path, dst_dirpath=str(tmp_path), export_rotation=False, export_hierarchy=False, end_sites=True)
    out = tmp_path / (os.path.basename(path)[:-4] + "_pos.csv")
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    head, data = [h.strip() for h in rows[0]], np.array(rows[1:], dtype=float)
    b = rotcli.read_bvh(path)
    w = rotcli.forward_kinematics(b, end_sites=True)
    names = [h[:-2] for h in head[1::3]]
    assert sorted(names) == sorted(w.names)  # End Sites are '<joint>_End' there too
    worst = 0.0
    for name in names:
        got = data[:, [head.index(f"{name}.{a}") for a in "xyz"]]
        worst = max(worst, float(np.abs(got - w.positions[:, w.names.index(name)]).max()))
    assert worst <= 0.5e-5 + 1e-9


@pytest.mark.parametrize("module", ["hierarchy", "kinematics", "channels", "tables"])
def test_docstring_examples_run(module, monkeypatch):
    """The Examples sections of rotcli/skeleton (numpydoc) run as written from the repository root."""
    import doctest
    import importlib

    monkeypatch.chdir(Path(__file__).resolve().parents[1])
    mod = importlib.import_module(f"rotcli.skeleton.{module}")
    res = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert res.attempted > 0 and res.failed == 0
