"""Positions follow the frame (issue 32, docs/frames.md "Positions"): every output that carries
positions (TUM, KITTI, EuRoC, a table's --position columns, BVH root positions and OFFSETs)
gets the transform its rotation gets.  Oracle, written here in numpy/scipy on 4x4 poses:
--axes t' = P t, --pre t' = PRE t, --post t kept, --invert [R^T | -R^T t], --relative-to
t' = R_ref^-1 (t - t_ref).  Inputs of 2,500 rows in chunks of 1,024 (three chunks).

Planted bugs these caught (each run, seen failing, restored): the positions passed through
untouched (``positions=[]`` in the CLI, as before the fix); --invert without the minus
(t' = R^T t); --relative-to without the reference's position (t' = R_ref^-1 t); det(P) P
instead of P for a left-handed --axes; BVH OFFSETs not moved.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from clirun import run

N = 2500
CHUNK = ["--chunk-rows", "1024"]
TOL = 1e-12
P_UNITY_TO_ROS = np.array([[0, 0, 1], [-1, 0, 0], [0, 1, 0]], dtype=float)  # det -1
PRE = "euler:XYZ:deg=30,-20,75"
POST = "rotvec=0.3,-0.1,0.2"
RULES = {
    "axes": ["--axes", "unity-to-ros"],
    "pre": ["--pre", PRE],
    "post": ["--post", POST],
    "invert": ["--invert"],
    "all": ["--axes", "unity-to-ros", "--pre", PRE, "--post", POST, "--invert"],
}


def oracle(rot: Rotation, t: np.ndarray, args) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3, 3) rotations and (n, 3) positions after the options in ``args``, as 4x4 poses."""
    n = len(rot)
    pose = np.zeros((n, 4, 4))
    pose[:, :3, :3] = rot.as_matrix()
    pose[:, :3, 3] = t
    pose[:, 3, 3] = 1
    left, right = np.eye(4), np.eye(4)
    if "--axes" in args:  # relabel world and body axes alike: P X P^-1 on the pose
        pm = np.eye(4)
        pm[:3, :3] = P_UNITY_TO_ROS
        pose = pm @ pose @ np.linalg.inv(pm)
    if "--pre" in args:
        left[:3, :3] = Rotation.from_euler("XYZ", [30, -20, 75], degrees=True).as_matrix()
    if "--post" in args:
        right[:3, :3] = Rotation.from_rotvec([0.3, -0.1, 0.2]).as_matrix()
    pose = left @ pose @ right
    if "--invert" in args:
        pose = np.linalg.inv(pose)
    return pose[:, :3, :3], pose[:, :3, 3]


def _table(path, n=N, seed=5):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.01
    rot = Rotation.from_rotvec(np.cumsum(rng.normal(scale=0.05, size=(n, 3)), axis=0))
    pos = np.cumsum(rng.normal(scale=0.02, size=(n, 3)), axis=0) + [1.0, -2.0, 0.5]
    q = rot.as_quat()
    with open(path, "w") as f:
        f.write("t,x,y,z,qx,qy,qz,qw,speed\n")
        for i in range(n):
            f.write(",".join(repr(float(v)) for v in [t[i], *pos[i], *q[i]]) + ",7\n")
    return t, Rotation.from_quat(q), pos


def _read(text, layout):
    """(rotations, positions) of an output."""
    lines = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    if layout == "csv":
        lines = lines[1:]
        a = np.array([[float(v) for v in ln.split(",")] for ln in lines])
        return Rotation.from_quat(a[:, 4:8]), a[:, 1:4]
    sep = "," if layout == "euroc" else None
    a = np.array([[float(v) for v in ln.split(sep)] for ln in lines])
    if layout == "tum":
        return Rotation.from_quat(a[:, 4:8]), a[:, 1:4]
    if layout == "euroc":
        return Rotation.from_quat(a[:, 4:8], scalar_first=True), a[:, 1:4]
    m = a.reshape(-1, 3, 4)
    return Rotation.from_matrix(m[:, :, :3]), m[:, :, 3]


def _layout_args(layout):
    if layout == "csv":
        return ["--to", "quat:xyzw", "--position", "x,y,z"]
    return ["--output-format", layout]


def _check(text, layout, want_r, want_t):
    got_r, got_t = _read(text, layout)
    assert got_t.shape == want_t.shape
    np.testing.assert_allclose(got_t, want_t, rtol=0, atol=1e-13)  # |t| < 3; measured 3.8e-15
    ang = (got_r * Rotation.from_matrix(want_r).inv()).magnitude()
    assert ang.max() < TOL  # measured 1.3e-15 rad


@pytest.mark.parametrize("layout", ["tum", "kitti", "euroc", "csv"])
@pytest.mark.parametrize("rule", list(RULES))
def test_convert_moves_positions_with_the_frame(tmp_path, layout, rule):
    _, rot, pos = _table(tmp_path / "u.csv")
    r = run(["convert", str(tmp_path / "u.csv"), "--from", "quat:xyzw", "-c", "qx,qy,qz,qw", *CHUNK,
             *_layout_args(layout), *RULES[rule], "-q"])
    assert r.code == 0, r.err
    want_r, want_t = oracle(rot, pos, RULES[rule])
    _check(r.text, layout, want_r, want_t)
    if rule == "post":  # t unchanged, exactly
        np.testing.assert_array_equal(_read(r.text, layout)[1], pos)


@pytest.mark.parametrize("layout", ["tum", "euroc", "csv"])
@pytest.mark.parametrize("rule", ["axes", "invert", "all"])
def test_resample_moves_the_resampled_positions(tmp_path, layout, rule):
    t, rot, pos = _table(tmp_path / "u.csv")
    r = run(["resample", str(tmp_path / "u.csv"), "--time", "t", "--rate", "33", "--method", "slerp",
             "--from", "quat:xyzw", "-c", "qx,qy,qz,qw", *_layout_args(layout), *RULES[rule], "-q"])
    assert r.code == 0, r.err
    nt = np.arange(0, int(t[-1] * 33) + 1) / 33
    r_i = Slerp(t, rot)(nt)
    t_i = np.column_stack([np.interp(nt, t, pos[:, j]) for j in range(3)])
    want_r, want_t = oracle(r_i, t_i, RULES[rule])
    _check(r.text, layout, want_r, want_t)


def _two_groups(path, n=N, seed=9):
    rng = np.random.default_rng(seed)
    rots = [Rotation.from_rotvec(np.cumsum(rng.normal(scale=0.05, size=(n, 3)), axis=0)) for _ in range(2)]
    ps = [np.cumsum(rng.normal(scale=0.02, size=(n, 3)), axis=0) + c for c in ([0, 0, 1.0], [0.3, 0.1, 0.4])]
    head = "time,pelvis_qw,pelvis_qx,pelvis_qy,pelvis_qz,pelvis_x,pelvis_y,pelvis_z," \
           "femur_qw,femur_qx,femur_qy,femur_qz,femur_x,femur_y,femur_z"
    with open(path, "w") as f:
        f.write(head + "\n")
        for i in range(n):
            cells = [i * 0.01]
            for rr, p in zip(rots, ps):
                cells += list(rr[i].as_quat(scalar_first=True)) + list(p[i])
            f.write(",".join(repr(float(v)) for v in cells) + "\n")
    return rots, ps


REL = ["--from", "quat", "-c", "pelvis_qw,pelvis_qx,pelvis_qy,pelvis_qz", "-c", "femur_qw,femur_qx,femur_qy,femur_qz",
       "--to", "quat", "--position", "pelvis_x,pelvis_y,pelvis_z", "--position", "femur_x,femur_y,femur_z",
       "--relative-to", "pelvis_"]


@pytest.mark.parametrize("extra", [[], ["--axes", "unity-to-ros", "--pre", PRE, "--invert"]])
def test_relative_to_puts_the_position_in_the_reference_frame(tmp_path, extra):
    (r_ref, r_g), (t_ref, t_g) = _two_groups(tmp_path / "two.csv")
    r = run(["convert", str(tmp_path / "two.csv"), *REL, *extra, *CHUNK, "-q"])
    assert r.code == 0, r.err
    a = np.loadtxt(r.text.splitlines()[1:], delimiter=",")
    rr, tr = oracle(r_ref, t_ref, [o for o in extra if o != "--invert"])  # the frame, before the inverse
    rg, tg = oracle(r_g, t_g, [o for o in extra if o != "--invert"])
    rel_r = np.transpose(rr, (0, 2, 1)) @ rg
    rel_t = np.einsum("nji,nj->ni", rr, tg - tr)  # R_ref^T (t - t_ref)
    ref_r, ref_t = rr, tr
    if "--invert" in extra:
        rel_r, rel_t = np.transpose(rel_r, (0, 2, 1)), -np.einsum("nji,nj->ni", rel_r, rel_t)
        ref_r, ref_t = np.transpose(rr, (0, 2, 1)), -np.einsum("nji,nj->ni", rr, tr)
    np.testing.assert_allclose(a[:, 12:15], rel_t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a[:, 5:8], ref_t, rtol=0, atol=1e-12)
    got = Rotation.from_quat(a[:, 8:12], scalar_first=True)
    assert (got * Rotation.from_matrix(rel_r).inv()).magnitude().max() < TOL
    got = Rotation.from_quat(a[:, 1:5], scalar_first=True)
    assert (got * Rotation.from_matrix(ref_r).inv()).magnitude().max() < TOL


def test_relative_to_resampled_positions(tmp_path):
    (r_ref, r_g), (t_ref, t_g) = _two_groups(tmp_path / "two.csv")
    r = run(["resample", str(tmp_path / "two.csv"), "--time", "time", "--rate", "30", "--method", "slerp",
             *REL, "--invert", "-q"])
    assert r.code == 0, r.err
    a = np.loadtxt(r.text.splitlines()[1:], delimiter=",")
    t = np.arange(N) * 0.01
    nt = a[:, 0]
    lerp = [np.column_stack([np.interp(nt, t, p[:, j]) for j in range(3)]) for p in (t_ref, t_g)]
    rr, rg = Slerp(t, r_ref)(nt).as_matrix(), Slerp(t, r_g)(nt).as_matrix()
    rel_r = np.transpose(rr, (0, 2, 1)) @ rg
    rel_t = np.einsum("nji,nj->ni", rr, lerp[1] - lerp[0])
    want = -np.einsum("nji,nj->ni", rel_r, rel_t)  # then inverted
    np.testing.assert_allclose(a[:, 12:15], want, rtol=0, atol=1e-12)


def test_relative_to_a_reference_without_position_is_a_usage_error(tmp_path):
    _two_groups(tmp_path / "two.csv")
    args = [a if a != "pelvis_x,pelvis_y,pelvis_z" else "-" for a in REL]
    r = run(["convert", str(tmp_path / "two.csv"), *args])
    assert r.code == 2 and len(r.error_lines) == 1, r.err
    assert "--relative-to pelvis" in r.err and "no position of its own" in r.err


def test_a_table_without_position_says_only_rotations_moved(tmp_path):
    _table(tmp_path / "u.csv", n=50)
    r = run(["convert", str(tmp_path / "u.csv"), "--from", "quat:xyzw", "-c", "qx,qy,qz,qw", "--to", "quat",
             "--axes", "unity-to-ros"])
    assert r.code == 0, r.err
    notes = [ln for ln in r.err.splitlines() if "only the rotations were transformed" in ln]
    assert len(notes) == 1 and "x,y,z look like positions" in notes[0] and "--position" in notes[0]
    r = run(["convert", str(tmp_path / "u.csv"), "--from", "quat:xyzw", "-c", "qx,qy,qz,qw", "--to", "quat",
             "--post", POST])  # --post keeps t: nothing to say
    assert r.code == 0 and "only the rotations" not in r.err
    r = run(["convert", str(tmp_path / "u.csv"), "--from", "quat:xyzw", "-c", "qx,qy,qz,qw", "--to", "quat",
             "--position", "x,y,z", "--position", "y,z,t"])
    assert r.code == 2 and "--position was given 2 time(s) but there are 1" in r.err


# ---------------------------------------------------------------- BVH
BVH = Path(__file__).parent / "data" / "bvh_mocapbank_20tab_test.bvh"


def _long_bvh(path, frames=2100):
    text = BVH.read_text()
    head, motion = text.split("MOTION", 1)
    lines = [ln for ln in motion.splitlines()[3:] if ln.strip()]
    body = [lines[i % len(lines)] for i in range(frames)]
    path.write_text(head + f"MOTION\nFrames: {frames}\nFrame Time: 0.0083333\n" + "\n".join(body) + "\n")
    return head, np.array([[float(v) for v in ln.split()] for ln in body])


def _offsets(text):
    return np.array([[float(v) for v in ln.split()[1:4]] for ln in text.split("MOTION")[0].splitlines()
                     if ln.strip().startswith("OFFSET")])


@pytest.mark.parametrize("rule", ["axes", "pre"])
def test_bvh_root_positions_and_offsets_follow_the_frame(tmp_path, rule):
    head, frames = _long_bvh(tmp_path / "walk.bvh")
    out = tmp_path / "out.bvh"
    r = run(["convert", str(tmp_path / "walk.bvh"), "-o", str(out), *CHUNK, *RULES[rule], "-q"])
    assert r.code == 0, r.err
    text = out.read_text()
    m = P_UNITY_TO_ROS if rule == "axes" else Rotation.from_euler("XYZ", [30, -20, 75], degrees=True).as_matrix()
    np.testing.assert_allclose(_offsets(text), _offsets(head) @ m.T, rtol=0, atol=1e-12)
    got = np.array([[float(v) for v in ln.split()] for ln in text.split("Frame Time:")[1].splitlines()[1:] if ln])
    np.testing.assert_allclose(got[:, :3], frames[:, :3] @ m.T, rtol=0, atol=1e-12)  # Hips X/Y/Zposition
    # the root's rotation (ZXY intrinsic, degrees) got its frame too
    r_in = Rotation.from_euler("ZXY", frames[:, 3:6], degrees=True).as_matrix()
    want = m @ r_in @ m.T if rule == "axes" else m @ r_in
    ang = (Rotation.from_euler("ZXY", got[:, 3:6], degrees=True) * Rotation.from_matrix(want).inv()).magnitude()
    assert ang.max() < 1e-10
    if rule == "axes":  # a signed permutation moves the OFFSET text itself
        assert "OFFSET -10.2870 0.1254 0.1728" in text or "OFFSET 0.1254 0.1728 10.2870" in text


def test_bvh_output_refuses_invert_and_relative_to(tmp_path):
    for extra in (["--invert"], ["--relative-to", "Hips"]):
        r = run(["convert", str(BVH), "-o", str(tmp_path / "o.bvh"), *extra])
        assert r.code == 2 and len(r.error_lines) == 1 and "does not apply to BVH output" in r.err, r.err
        assert not (tmp_path / "o.bvh").exists()


def test_bvh_to_a_table_moves_its_own_position_channels(tmp_path):
    """A BVH input knows its positions: a table of its channels gets them moved, --invert too."""
    _, frames = _long_bvh(tmp_path / "walk.bvh")
    r = run(["convert", str(tmp_path / "walk.bvh"), "--to", "quat", "-o", str(tmp_path / "o.csv"), *CHUNK,
             "--axes", "unity-to-ros", "--invert"])
    assert r.code == 0 and "only the rotations" not in r.err, r.err
    lines = (tmp_path / "o.csv").read_text().splitlines()
    head = lines[0].split(",")
    a = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    got_t = a[:, [head.index(f"Hips_{c}position") for c in "XYZ"]]
    rot = Rotation.from_euler("ZXY", frames[:, 3:6], degrees=True)
    _, want_t = oracle(rot, frames[:, :3], ["--axes", "--invert"])
    np.testing.assert_allclose(got_t, want_t, rtol=0, atol=1e-10)  # |t| ~ 100 cm: 1e-12 relative


def test_bvh_resample_moves_interpolated_root_positions_and_offsets(tmp_path):
    head, frames = _long_bvh(tmp_path / "walk.bvh")
    out = tmp_path / "out60.bvh"
    r = run(["resample", str(tmp_path / "walk.bvh"), "--rate", "60", "-o", str(out), "--axes", "unity-to-ros", "-q"])
    assert r.code == 0, r.err
    text = out.read_text()
    m = P_UNITY_TO_ROS
    np.testing.assert_array_equal(_offsets(text), _offsets(head) @ m.T)  # a permutation: exact
    got = np.array([[float(v) for v in ln.split()] for ln in text.split("Frame Time:")[1].splitlines()[1:] if ln])
    t_in = np.arange(len(frames)) * 0.0083333
    nt = np.arange(len(got)) / 60
    lin = np.column_stack([np.interp(nt, t_in, frames[:, j]) for j in range(3)])
    np.testing.assert_allclose(got[:, :3], lin @ m.T, rtol=0, atol=1e-9)


def test_real_euroc_to_kitti_under_a_frame(tmp_path):
    """The real EuRoC export (2,000 poses, w >= 0, 6-decimal quaternions) to KITTI under
    --axes enu-to-ned --invert: every [R | t] against the oracle on the file's own numbers."""
    import os

    real = Path(os.environ.get("ROTCLI_REALDATA", Path(__file__).parents[2] / "shared" / "realdata"))
    src = real / "euroc_V102_groundtruth_first2000.csv"
    if not src.exists():
        pytest.skip(f"{src} is absent")
    r = run(["convert", str(src), "--input-format", "euroc", "--output-format", "kitti", *CHUNK,
             "--axes", "enu-to-ned", "--invert", "-q"])
    assert r.code == 0, r.err
    a = np.loadtxt(src, delimiter=",", comments="#")
    rot = Rotation.from_quat(a[:, 4:8], scalar_first=True)
    m = np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1]], dtype=float)
    rr = m @ rot.as_matrix() @ m.T
    want_t = -np.einsum("nji,nj->ni", rr, a[:, 1:4] @ m.T)
    got_r, got_t = _read(r.text, "kitti")
    np.testing.assert_allclose(got_t, want_t, rtol=0, atol=1e-13)
    assert (got_r * Rotation.from_matrix(np.transpose(rr, (0, 2, 1))).inv()).magnitude().max() < TOL
