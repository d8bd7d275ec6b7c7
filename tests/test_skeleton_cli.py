"""The skeleton options of convert, resample, info and plot (issue 28), through the CLI in-process.

Oracles: tests/test_skeleton.py's plain 4x4 matrix chains (oracle_world: its own HIERARCHY
parser, parent @ T(t) @ R_1 @ R_2 @ R_3), scipy for rotations; exact products for scales.
Each test's docstring names the bug planted in rotcli/skeleton/ that it was run against.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest

import rotcli
from clirun import run
from test_io_bvh import MIXAMO, MOCAPBANK
from test_skeleton import DEG_TOL, POS_TOL, REAL, ROT_TOL, oracle_world, rot_err, synthetic_bvh, unwrapped

REAL_BVH = [str(p) for p in sorted(REAL.glob("*.bvh"))] if REAL.is_dir() else []


@pytest.fixture(scope="module")
def synth(tmp_path_factory):
    """2,500 frames (above the 1,024-row chunk floor) with hinges, a non-root position joint, End Sites."""
    return synthetic_bvh(tmp_path_factory.mktemp("skelcli") / "hinges.bvh")


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """The same skeleton with 400 frames (under the chunk floor), for the cases that need no chunks."""
    return synthetic_bvh(tmp_path_factory.mktemp("skelcli") / "small.bvh", frames=400)


def _read(path):
    t = pq.read_table(path) if str(path).endswith(".parquet") else pacsv.read_csv(path)
    return {c: t.column(c).to_numpy() for c in t.column_names}


def _ok(args):
    r = run(args)
    assert r.code == 0, r.err
    return r


def _usage(args, *words):
    r = run(args)
    assert r.code == 2, (r.code, r.err)
    lines = r.error_lines
    assert len(lines) == 1 and "Traceback" not in r.err, r.err
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


def _world_check(path, out, chunk=None):
    o, mats = oracle_world(path)
    names = [n.name for n in rotcli.read_bvh(path).skeleton.nodes]
    d = _read(out)
    joints = [i for i, n in enumerate(rotcli.read_bvh(path).skeleton.nodes) if not n.end]
    q = np.stack([np.stack([d[f"{names[i]}_q{a}"] for a in "wxyz"], axis=1) for i in joints], axis=1)
    assert rot_err(q, mats[:, joints]) <= ROT_TOL
    p = np.stack([np.stack([d[f"{n}_p{a}"] for a in "xyz"], axis=1) for n in names], axis=1)
    assert np.abs(p - mats[..., :3, 3]).max() <= POS_TOL * max(1.0, np.abs(mats[..., :3, 3]).max())


@pytest.mark.parametrize("which", ["mocapbank", "mixamo", "synth-chunked"] + [f"real:{i}" for i in range(len(REAL_BVH))])
def test_global_positions_against_matrix_chains(which, synth, tmp_path):
    """--global --positions --end-sites --to quat, every node against the matrix chains (chunks of
    1,024 frames on the synthetic file).  Planted: WorldSource wrote the root's world rotation for
    every joint (w.rotations[:, 0]) -> caught; every node's position columns from node 0 -> caught."""
    path = {"mocapbank": MOCAPBANK, "mixamo": MIXAMO, "synth-chunked": synth}.get(which) or REAL_BVH[int(which[5:])]
    out = tmp_path / "w.parquet"
    extra = ["--chunk-rows", "1024"] if which == "synth-chunked" else []
    _ok(["convert", path, "--global", "--positions", "--end-sites", "--to", "quat", "-o", out, *extra])
    _world_check(path, out)


def test_global_quat_csv_one_command_and_joint_subset(tmp_path):
    """The issue's one command (CSV out) and --joints A,B in that order, matrix output.  Planted:
    WorldSource picked all joints (select(None, ...)) -> caught by the column list."""
    out = tmp_path / "walk_world.csv"
    _ok(["convert", MOCAPBANK, "--global", "--positions", "--to", "quat", "-o", out])
    o, mats = oracle_world(MOCAPBANK)
    skel = rotcli.read_bvh(MOCAPBANK).skeleton
    d = _read(out)
    k = skel.index("LeftKnee")
    q = np.stack([d[f"LeftKnee_q{a}"] for a in "wxyz"], axis=1)[:, None]
    assert rot_err(q, mats[:, [k]]) <= ROT_TOL
    assert np.abs(np.stack([d[f"LeftKnee_p{a}"] for a in "xyz"], axis=1) - mats[:, k, :3, 3]).max() <= POS_TOL * 100
    sub = tmp_path / "sub.csv"
    _ok(["convert", MOCAPBANK, "--global", "--joints", "RightKnee,Hips", "--to", "matrix", "-o", sub])
    cols = pacsv.read_csv(sub).column_names
    assert cols == ["time", "frame"] + [f"{j}_r{r}{c}" for j in ("RightKnee", "Hips") for r in "123" for c in "123"]
    d = _read(sub)
    m = np.stack([d[f"RightKnee_r{r}{c}"] for r in "123" for c in "123"], axis=1).reshape(-1, 3, 3)
    assert np.abs(m - mats[:, skel.index("RightKnee"), :3, :3]).max() <= 1e-12


@pytest.mark.parametrize("to,space", [("quat", "local"), ("quat", "global"), ("euler:XYZ:deg", "global")])
def test_bvh_table_bvh_round_trip(to, space, small, tmp_path):
    """BVH -> table (local: plain convert; global: --global) -> BVH under the template: HIERARCHY
    token for token, angles to 1e-9 deg after unwrapping.  Planted: the world table read as
    local rotations (space = "local" in skeleton/files.py) -> both global cases caught."""
    table = tmp_path / "t.parquet"
    flags = ["--global", "--positions"] if space == "global" else []
    _ok(["convert", small, *flags, "--to", to, "-o", table])
    back = tmp_path / "back.bvh"
    flags = ["--local"] if space == "global" else []
    _ok(["convert", table, *flags, "--skeleton", small, "--from", to, "-o", back])
    a, b = rotcli.read_bvh(small), rotcli.read_bvh(str(back))
    assert a.skeleton.hierarchy_text.split() == b.skeleton.hierarchy_text.split()
    assert b.frame_time_text == a.frame_time_text
    assert np.abs(unwrapped(a) - unwrapped(b)).max() <= DEG_TOL


def test_local_table_from_world_table(tmp_path):
    """--local --skeleton on a world table gives a table of local rotations: against the file's own
    channels (scipy from_euler).  Planted: W_parent^-1 W_j as W_j W_parent^-1 (skeleton/tables.py) -> caught."""
    from scipy.spatial.transform import Rotation

    world = tmp_path / "w.csv"
    _ok(["convert", MIXAMO, "--global", "--to", "quat", "-o", world])
    loc = tmp_path / "l.csv"
    _ok(["convert", world, "--local", "--skeleton", MIXAMO, "--to", "quat", "-o", loc])
    b = rotcli.read_bvh(MIXAMO)
    d = _read(loc)
    for name in ("mixamorig:Hips", "mixamorig:LeftLeg", "mixamorig:RightHand"):
        node = b.skeleton.nodes[b.skeleton.index(name)]
        want = Rotation.from_euler(node.rotation_axes, b.values[:, node.channels_of_rotation()], degrees=True)
        got = Rotation.from_quat(np.stack([d[f"{name}_q{a}"] for a in "xyzw"], axis=1))
        assert (want.inv() * got).magnitude().max() <= ROT_TOL


def test_missing_joints_keep_the_template_and_a_note(tmp_path):
    """A local table with some joints: the others keep the template's first frame, a note names them.
    Planted: the note dropped (Bvh.notes not said in skeleton/files.py) -> caught."""
    t = tmp_path / "t.csv"
    _ok(["convert", MOCAPBANK, "--to", "quat", "-o", t])
    tab = pacsv.read_csv(t)
    keep = [c for c in tab.column_names if not c.startswith(("LeftKnee_", "Neck_"))]
    pacsv.write_csv(tab.select(keep), tmp_path / "part.csv")
    out = tmp_path / "o.bvh"
    r = _ok(["convert", tmp_path / "part.csv", "--skeleton", MOCAPBANK, "-o", out])
    assert "keep the template's first frame" in r.err and "LeftKnee" in r.err and "Neck" in r.err
    a, b = rotcli.read_bvh(MOCAPBANK), rotcli.read_bvh(str(out))
    k = a.skeleton.nodes[a.skeleton.index("LeftKnee")].channels_of_rotation()
    assert np.array_equal(b.values[:, k], np.broadcast_to(a.values[0, k], (a.frames, 3)))


def test_bvh_order_rewrite_and_back(synth, tmp_path):
    """--bvh-order XYZ and Knee=YZX: CHANNELS words in the HIERARCHY, world rotations unchanged to
    1e-12 rad (matrix chains of both files); back to the original orders gives the angles to 1e-9.
    Planted: only the first --bvh-order applied (Knee=YZX dropped) -> caught."""
    out = tmp_path / "xyz.bvh"
    _ok(["convert", synth, "--bvh-order", "XYZ", "--bvh-order", "Knee=YZX", "--chunk-rows", "1024", "-o", out])
    b = rotcli.read_bvh(str(out))
    assert b.skeleton.nodes[b.skeleton.index("Thigh")].rotation_axes == "XYZ"
    assert b.skeleton.nodes[b.skeleton.index("Pelvis")].rotation_axes == "XYZ"
    assert b.skeleton.nodes[b.skeleton.index("Knee")].rotation_axes == "YZX"
    _, m0 = oracle_world(synth)
    _, m1 = oracle_world(str(out))
    a = np.einsum("nkji,nkjl->nkil", m0[..., :3, :3], m1[..., :3, :3])  # R0^T R1
    ang = np.arccos(np.clip((np.trace(a, axis1=-2, axis2=-1) - 1) / 2, -1, 1))
    assert ang.max() <= 1e-6 and np.abs(a - np.eye(3)).max() <= ROT_TOL
    assert np.abs(m0[..., :3, 3] - m1[..., :3, 3]).max() <= POS_TOL * 100
    back = tmp_path / "back.bvh"
    _ok(["convert", out, "--bvh-order", "YXZ", "--bvh-order", "Thigh=XYZ", "--bvh-order", "Spine=ZYX",
         "--bvh-order", "Knee=XYZ", "-o", back])  # the original orders (Knee had X only: now XYZ)
    c = rotcli.read_bvh(str(back))
    assert c.skeleton.nodes[0].rotation_axes == "YXZ"
    _, m2 = oracle_world(str(back))
    assert np.abs(np.einsum("nkji,nkjl->nkil", m0[..., :3, :3], m2[..., :3, :3]) - np.eye(3)).max() <= ROT_TOL


@pytest.mark.parametrize("how,f", [(["--position-scale", "2.5"], 2.5), (["--position-unit", "m"], 0.01),
                                   (["--position-unit", "in:mm"], 25.4)])
def test_position_scale_bvh(how, f, small, tmp_path):
    """BVH -> BVH: OFFSETs and position channels times f, rotations untouched; --global --positions
    scaled the same (matrix chains x f).  Planted: OFFSETs of End Sites left unscaled (channels.scale_positions) -> caught."""
    out = tmp_path / "s.bvh"
    _ok(["convert", small, *how, "-o", out])
    a, b = rotcli.read_bvh(small), rotcli.read_bvh(str(out))
    pos = [k for k, c in enumerate(a.skeleton.channel_columns) if c.endswith("position")]
    assert np.abs(b.values[:, pos] - a.values[:, pos] * f).max() <= 1e-12 * np.abs(a.values[:, pos]).max() * f
    rot = [k for k in range(a.values.shape[1]) if k not in pos]
    assert np.abs(unwrapped(a)[:, rot] - unwrapped(b)[:, rot]).max() <= DEG_TOL
    for na, nb in zip(a.skeleton.nodes, b.skeleton.nodes):
        assert np.allclose(np.array(nb.offset), np.array(na.offset) * f, rtol=1e-15, atol=0)
    w = tmp_path / "w.parquet"
    _ok(["convert", small, "--global", "--positions", "--end-sites", "--to", "quat", *how, "-o", w])
    _, mats = oracle_world(small)
    d = _read(w)
    names = [n.name for n in a.skeleton.nodes]
    p = np.stack([np.stack([d[f"{n}_p{x}"] for x in "xyz"], axis=1) for n in names], axis=1)
    assert np.abs(p - mats[..., :3, 3] * f).max() <= POS_TOL * f * np.abs(mats[..., :3, 3]).max()


def test_position_scale_poses_and_position_columns(tmp_path):
    """TUM positions and a table's --position columns times the factor, exactly as the double
    product; rotations untouched.  Planted: ScaledSource skipped a pose input's position_columns -> caught."""
    tum = tmp_path / "p.tum.txt"
    rng = np.random.default_rng(5)
    q = rng.normal(size=(1500, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    xyz = rng.normal(0, 3, size=(1500, 3))
    xyz, q = xyz.tolist(), q.tolist()
    lines = [f"{1000 + 0.01 * i:.2f} {xyz[i][0]!r} {xyz[i][1]!r} {xyz[i][2]!r} {q[i][1]!r} {q[i][2]!r} {q[i][3]!r} "
             f"{q[i][0]!r}" for i in range(1500)]
    xyz, q = np.array(xyz), np.array(q)
    tum.write_text("\n".join(lines) + "\n")
    out = tmp_path / "mm.csv"
    _ok(["convert", tum, "--input-format", "tum", "--to", "quat", "--position-unit", "mm", "--chunk-rows", "1024", "-o", out])
    d = _read(out)
    assert np.array_equal(np.stack([d["tx"], d["ty"], d["tz"]], axis=1), xyz * 1000.0)
    assert np.abs(np.stack([d["qw"], d["qx"], d["qy"], d["qz"]], axis=1) - q).max() <= 1e-15
    table = tmp_path / "t.csv"
    _ok(["convert", tum, "--input-format", "tum", "--to", "quat", "-o", table])
    out2 = tmp_path / "s.csv"
    _ok(["convert", table, "--to", "quat", "--position", "tx,ty,tz", "--position-scale", "0.5", "-o", out2])
    d2 = _read(out2)
    assert np.array_equal(d2["ty"], xyz[:, 1] * 0.5)
    _usage(["convert", table, "--to", "quat", "--position", "tx,ty,tz", "--position-unit", "m", "-o",
            tmp_path / "x.csv"], "--position-unit", "FROM:TO")


def test_resample_global_is_the_resampled_bvh_forward(tmp_path):
    """resample --global: the BVH resampled as a BVH, then world rotations and positions (matrix
    chains of the resampled BVH).  Planted: the stage BVH ignored (the input converted) -> caught."""
    bvh = tmp_path / "r.bvh"
    _ok(["resample", MOCAPBANK, "--rate", "50", "-o", bvh])
    out = tmp_path / "r.parquet"
    _ok(["resample", MOCAPBANK, "--rate", "50", "--global", "--positions", "--end-sites", "-o", out])
    _world_check(str(bvh), out)


def test_info_lists_joints_and_plot_global(tmp_path):
    """info names every joint and End Site; plot --global draws a joint's world rotation."""
    r = _ok(["info", MOCAPBANK])
    assert "skeleton: 19 joints, 5 End Sites" in r.err + r.text and "LeftAnkle_End" in r.text
    pytest.importorskip("matplotlib")
    png = tmp_path / "k.png"
    r = _ok(["plot", MOCAPBANK, "--global", "--joints", "LeftKnee", "-o", png])
    assert png.stat().st_size > 1000 and "rotcli-plot-" not in r.err


def test_bad_inputs(synth, tmp_path):
    """Each bad input is one usage line naming the option or column (exit 2, no output file).
    Planted: the joint-count check of a world table removed (skeleton/files.py) -> caught."""
    world = tmp_path / "w.csv"
    _ok(["convert", MOCAPBANK, "--global", "--to", "quat", "-o", world])
    out = tmp_path / "o.bvh"
    _usage(["convert", world, "--local", "--skeleton", MIXAMO, "-o", out], "'Hips_qw'", "matches no joint")
    tab = pacsv.read_csv(world)
    pacsv.write_csv(tab.select([c for c in tab.column_names if not c.startswith("Neck_")]), tmp_path / "p.csv")
    _usage(["convert", tmp_path / "p.csv", "--local", "--skeleton", MOCAPBANK, "-o", out], "18 joint(s)", "19 joints",
           "Neck")
    _usage(["convert", MOCAPBANK, "--global", "--end-sites", "--to", "quat", "-o", out], "--end-sites needs --positions")
    for f in ("0", "-2"):
        _usage(["convert", MOCAPBANK, "--position-scale", f, "-o", out], "--position-scale", "positive")
    _usage(["convert", world, "--global", "--to", "quat", "-o", tmp_path / "g.csv"], "--global", "--skeleton")
    _usage(["convert", MOCAPBANK, "--bvh-order", "ZXY", "--to", "quat", "-o", tmp_path / "x.csv"], "--bvh-order")
    _usage(["convert", MOCAPBANK, "--bvh-order", "ZXX", "-o", out], "--bvh-order")
    _usage(["convert", MOCAPBANK, "--local", "--to", "quat", "-o", tmp_path / "x.csv"], "--local", "--skeleton")
    _usage(["convert", MOCAPBANK, "--global", "--joints", "Nope", "--to", "quat", "-o", tmp_path / "x.csv"], "'Nope'")
    _usage(["convert", MOCAPBANK, "--positions", "--to", "quat", "-o", tmp_path / "x.csv"], "--global")
    _usage(["resample", MOCAPBANK, "--global", "--times", world, "-o", tmp_path / "x.csv"], "--times")
    _usage(["convert", world, "--local", "--skeleton", MOCAPBANK, "--axes", "x,z,y", "-o", out], "--axes", "--skeleton")
    assert not out.exists()


def test_root_position_from_position_option_and_time_step(tmp_path):
    """--position X,Y,Z gives the root's positions; Frame Time from the time column's step.
    Planted: the --position columns not renamed to the root's (skeleton/files.py) -> caught."""
    t = tmp_path / "t.csv"
    _ok(["convert", MOCAPBANK, "--to", "quat", "-o", t])
    tab = pacsv.read_csv(t)
    names = {"Hips_Xposition": "rx", "Hips_Yposition": "ry", "Hips_Zposition": "rz"}
    tab = tab.rename_columns([names.get(c, c) for c in tab.column_names])
    tab = tab.set_column(0, "time", pa.array(tab.column("time").to_numpy() * 2))  # half the rate
    pacsv.write_csv(tab, tmp_path / "r.csv")
    out = tmp_path / "o.bvh"
    _ok(["convert", tmp_path / "r.csv", "--skeleton", MOCAPBANK, "--position", "rx,ry,rz", "-o", out])
    a, b = rotcli.read_bvh(MOCAPBANK), rotcli.read_bvh(str(out))
    assert np.array_equal(b.values[:, :3], a.values[:, :3])
    assert abs(float(b.frame_time) - 2 * float(a.frame_time)) <= 1e-12


def test_global_positions_on_the_kernel_in_chunks(synth, cl64, tmp_path):
    """The same through kernels/fk.cl (an OpenCL device named, double precision), chunks of 1,024
    frames.  Planted: fk.cl's OFFSET z read as offs[3 * i + 1] -> caught (the kernel ran)."""
    from conftest import _opencl_device_wanted

    out = tmp_path / "w.parquet"
    r = _ok(["convert", synth, "--global", "--positions", "--end-sites", "--to", "quat", "--device",
             _opencl_device_wanted(), "--precision", "double", "--chunk-rows", "1024", "-o", out])
    assert "NumPy" not in r.err, r.err
    _world_check(synth, out)
