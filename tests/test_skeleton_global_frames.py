"""--global with the frame options: the world rotations AND the world positions follow the frame,
in convert and in resample alike (docs/skeleton.md, "Frames").

The oracle is the same command without the frame option, transformed here with scipy:
--axes P: R' = P R Pᵀ, t' = P t; --pre A: R' = A R, t' = A t; --post B: R' = R B, t unchanged;
--invert: R' = Rᵀ, t' = -Rᵀ t (an End Site with its parent joint's world rotation, which it
shares); --relative-to Hips: R' = R_H⁻¹ R, t' = R_H⁻¹ (t - t_H), Hips itself unchanged.

Planted bugs these tests caught: positions written as they were under a frame (the old
"only the rotations were transformed" note: 398 units off under --axes), and resample --global
applying --pre/--post to each joint's LOCAL rotation before forward kinematics (world rotations
wrong by up to 180 degrees at exit 0).
"""

from __future__ import annotations

import io

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from clirun import ROOT, run

BVH = f"{ROOT}/tests/data/bvh_mocapbank_20tab_test.bvh"
QPRE = "quat=0.9238795325112867,0.3826834323650898,0,0"
QPOST = "quat=0.9238795325112867,0,0.3826834323650898,0"
P = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # --axes x,-z,y


def _quat(spec):
    w, x, y, z = (float(v) for v in spec.split("=")[1].split(","))
    return Rotation.from_quat([x, y, z, w])


def _table(tmp_path, verb, *opts):
    extra = ["--rate", "60"] if verb == "resample" else []
    out = tmp_path / f"{verb}{len(opts)}{abs(hash(opts))}.csv"
    r = run([verb, BVH, "--global", "--positions", "--end-sites", "--to", "quat", *extra, *opts,
             "-o", str(out), "-q"])
    assert r.code == 0, r.err
    return pd.read_csv(io.BytesIO(out.read_bytes()))


def _rot(df, j):
    return Rotation.from_quat(df[[f"{j}_qx", f"{j}_qy", f"{j}_qz", f"{j}_qw"]].to_numpy())


def _pos(df, n):
    return df[[f"{n}_px", f"{n}_py", f"{n}_pz"]].to_numpy()


CASES = {
    "axes": (["--axes", "x,-z,y"],
             lambda df, j: Rotation.from_matrix(P) * _rot(df, j) * Rotation.from_matrix(P.T),
             lambda df, n, owner: _pos(df, n) @ P.T),
    "pre": (["--pre", QPRE], lambda df, j: _quat(QPRE) * _rot(df, j),
            lambda df, n, owner: _quat(QPRE).apply(_pos(df, n))),
    "post": (["--post", QPOST], lambda df, j: _rot(df, j) * _quat(QPOST), lambda df, n, owner: _pos(df, n)),
    "invert": (["--invert"], lambda df, j: _rot(df, j).inv(),
               lambda df, n, owner: -_rot(df, owner).inv().apply(_pos(df, n))),
    "relative": (["--relative-to", "Hips"],
                 lambda df, j: _rot(df, j) if j == "Hips" else _rot(df, "Hips").inv() * _rot(df, j),
                 lambda df, n, owner: _pos(df, n) if n == "Hips"
                 else _rot(df, "Hips").inv().apply(_pos(df, n) - _pos(df, "Hips"))),
}


@pytest.fixture(scope="module")
def bases(tmp_path_factory):
    d = tmp_path_factory.mktemp("global_frames")
    return {verb: _table(d, verb) for verb in ("convert", "resample")}


# every frame option in convert; in resample (the same convert stage after its BVH resample) the
# two whose planted bug differed most: --pre (local before world) and --relative-to
@pytest.mark.parametrize("verb,case", [("convert", c) for c in sorted(CASES)] + [("resample", "pre"),
                                                                                  ("resample", "relative")])
def test_world_rotations_and_positions_follow_the_frame(tmp_path, bases, verb, case):
    opts, rot_of, pos_of = CASES[case]
    base = bases[verb]
    out = _table(tmp_path, verb, *opts)
    assert len(out) == len(base) and len(base) > 400
    joints = [c[:-3] for c in base.columns if c.endswith("_qw")]
    nodes = [c[:-3] for c in base.columns if c.endswith("_px")]
    assert len(nodes) > len(joints) > 10  # End Sites included
    for j in joints:
        want = rot_of(base, j).as_quat()
        got = _rot(out, j).as_quat()
        assert np.abs(np.abs(np.sum(want * got, axis=1)) - 1.0).max() < 1e-12, j
    scale = np.abs(_pos(base, "Hips")).max()
    for n in nodes:
        owner = n if n in joints else n[: n.rindex("_End")]
        np.testing.assert_allclose(_pos(out, n), pos_of(base, n, owner), rtol=0, atol=1e-12 * scale * 10, err_msg=n)
    if case != "post":  # the positions really moved
        assert np.abs(_pos(out, "Head_End") - _pos(base, "Head_End")).max() > 1.0


def test_an_end_site_without_its_joint_under_invert_is_a_usage_error(tmp_path):
    r = run(["convert", BVH, "--global", "--positions", "--end-sites", "--joints", "Hips,Head_End", "--to", "quat",
             "--invert", "-o", str(tmp_path / "x.csv")])
    assert r.code == 2 and not (tmp_path / "x.csv").exists()
    assert r.error_lines == ["Error: --invert with --positions: Head_End turns with joint Head, which is not "
                             "written; add it to --joints"]
    # --axes needs no rotation: the same joints are fine, and Head_End moves by P
    ok = run(["convert", BVH, "--global", "--positions", "--joints", "Hips,Head_End", "--to", "quat",
              "--axes", "x,-z,y", "-o", str(tmp_path / "y.csv"), "-q"])
    assert ok.code == 0, ok.err


def test_resample_global_rates_are_of_the_world_rotations(tmp_path, bases):
    """resample --global --angvel body: the body rates of the resampled world rotations (convert's
    central differences on the 60 Hz frames), not an error about BVH output."""
    out = tmp_path / "w.csv"
    r = run(["resample", BVH, "--global", "--rate", "60", "--to", "quat", "--angvel", "body", "-o", str(out), "-q"])
    assert r.code == 0, r.err
    got = pd.read_csv(out)
    base = bases["resample"]
    t = base["time"].to_numpy()
    h = np.diff(t)
    assert np.allclose(h, 1 / 60, rtol=0, atol=1e-9)
    rot = _rot(base, "LeftElbow")
    # uniform central difference on the group: (log(R_i^T R_i+1) - log(R_i^T R_i-1)) / 2h
    fwd = (rot[1:-1].inv() * rot[2:]).as_rotvec()
    back = (rot[1:-1].inv() * rot[:-2]).as_rotvec()
    want = (fwd - back) / (2 / 60)
    w = got[["LeftElbow_wx", "LeftElbow_wy", "LeftElbow_wz"]].to_numpy()[1:-1]
    assert np.abs(want).max() > 1.0
    np.testing.assert_allclose(w, want, rtol=0, atol=1e-9 * np.abs(want).max())


def test_resample_global_cleans_the_world_rotations(tmp_path, bases):
    """resample --global --smooth mean:5 --despike: the same as convert's clean stage run on the
    resampled world rotations (planted: the clean options left on the local channels, before
    forward kinematics: off by 1e-3 and more)."""
    staged = tmp_path / "world.csv"
    assert run(["resample", BVH, "--global", "--rate", "60", "--to", "quat", "-o", str(staged), "-q"]).code == 0
    one = tmp_path / "one.csv"
    r = run(["resample", BVH, "--global", "--rate", "60", "--to", "quat", "--smooth", "mean:5", "--despike", "2000",
             "-o", str(one), "-q"])
    assert r.code == 0, r.err
    two = tmp_path / "two.csv"
    r = run(["convert", str(staged), "--to", "quat", "--smooth", "mean:5", "--despike", "2000", "-o", str(two), "-q"])
    assert r.code == 0, r.err
    a, b = pd.read_csv(one), pd.read_csv(two)
    q = [c for c in a.columns if c[-3:-1] == "_q"]
    assert list(a.columns) == list(b.columns) and len(a) == len(b) > 400
    assert np.abs(a[q].to_numpy() - pd.read_csv(staged)[q].to_numpy()).max() > 1e-3  # it smoothed
    np.testing.assert_allclose(a[q].to_numpy(), b[q].to_numpy(), rtol=0, atol=1e-14)


def test_an_error_in_the_staged_bvh_names_the_users_file(tmp_path):
    """resample --global runs in two steps through a temporary BVH; an error raised in the first
    names the input, never the temporary file (planted: the staging without the rename gave
    'Error: /tmp/rotcli-skel-.../stage.bvh: frame 1: ...')."""
    r = run(["resample", BVH, "--global", "--rate", "60", "--max-gap", "0.02", "-o", str(tmp_path / "x.csv")])
    assert r.code == 1 and not (tmp_path / "x.csv").exists()
    assert len(r.error_lines) == 1 and r.error_lines[0].startswith(f"Error: {BVH}: frame 1: ")
    assert "rotcli-skel-" not in r.err and "--max-gap gap" in r.error_lines[0]
