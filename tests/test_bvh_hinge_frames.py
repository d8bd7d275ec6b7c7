"""A BVH's hinge joints under a frame (leftover of issue 32): refused, not written unchanged.

A joint with one or two rotation channels (a knee's ``Xrotation``) cannot hold a rotation
turned by ``--axes``/``--pre``/``--post``/``--invert`` or taken ``--relative-to`` a joint:
the new rotation turns about axes it has no channel for.  Its angles used to pass through
unchanged at exit 0 (to BVH and to tables alike).  Planted bug: `refuse_hinges_under_a_frame`
returning at once fails every case of test_a_hinge_under_a_frame_is_one_usage_error.
"""

from __future__ import annotations

import pytest

from clirun import run

HINGE_BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Knee
  {
    OFFSET 0 -10 0
    CHANNELS 1 Xrotation
    End Site
    {
      OFFSET 0 -10 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.01
0 0 0 10 20 30 45
0 0 0 11 21 31 46
0 0 0 12 22 32 47
"""


@pytest.mark.parametrize("out,extra", [
    ("o.bvh", ["--axes", "unity-to-ros"]),
    ("o.csv", ["--axes", "unity-to-ros", "--to", "quat"]),
    ("o.csv", ["--pre", "euler:ZYX:deg=90,0,0", "--to", "quat"]),
    ("o.csv", ["--invert", "--to", "quat"]),
    ("o.csv", ["--relative-to", "Hips_", "--to", "quat"]),
])
@pytest.mark.parametrize("verb", ["convert", "resample"])
def test_a_hinge_under_a_frame_is_one_usage_error(tmp_path, verb, out, extra):
    src = tmp_path / "hinge.bvh"
    src.write_text(HINGE_BVH)
    args = [verb, str(src), "-o", str(tmp_path / out), *extra] + (["--rate", "200"] if verb == "resample" else [])
    r = run(args)
    err = r.err.strip().splitlines()
    assert r.code == 2, r.err
    assert "joint 'Knee' has 1 rotation channel(s) (Xrotation)" in err[-1] and "Traceback" not in r.err
    assert not (tmp_path / out).exists()


def test_without_a_frame_the_hinge_is_kept(tmp_path):
    src = tmp_path / "hinge.bvh"
    src.write_text(HINGE_BVH)
    r = run(["convert", str(src), "-o", str(tmp_path / "o.bvh")])
    assert r.code == 0, r.err
    assert (tmp_path / "o.bvh").read_text().split("MOTION")[0] == HINGE_BVH.split("MOTION")[0]


def test_the_suggested_two_steps_turn_the_hinge_correctly(tmp_path):
    """The error's command gives the hinge three channels; --axes on that file then turns the
    knee's local rotation R into P R P^T (scipy, with the preset's matrix)."""
    import re
    import shlex

    import numpy as np
    from scipy.spatial.transform import Rotation

    from rotcli.frames.constant import axes_matrix

    src = tmp_path / "hinge.bvh"
    src.write_text(HINGE_BVH)
    err = run(["convert", str(src), "--axes", "unity-to-ros", "-o", str(tmp_path / "o.bvh")]).err
    cmd = shlex.split(re.search(r"\(rotcli (convert .*?)\)", err).group(1))
    cmd[cmd.index("three.bvh")] = str(tmp_path / "three.bvh")
    assert run(cmd).code == 0
    r = run(["convert", str(tmp_path / "three.bvh"), "--axes", "unity-to-ros", "--to", "matrix",
             "-o", str(tmp_path / "ros.csv")])
    assert r.code == 0, r.err
    lines = (tmp_path / "ros.csv").read_text().splitlines()
    head = lines[0].split(",")
    knee = [head.index(f"Knee_r{i}{j}") for i in (1, 2, 3) for j in (1, 2, 3)]
    p = axes_matrix("unity-to-ros")
    for row, angle in zip(lines[1:], (45, 46, 47)):
        got = np.array([float(row.split(",")[k]) for k in knee]).reshape(3, 3)
        want = p @ Rotation.from_euler("x", angle, degrees=True).as_matrix() @ p.T
        assert np.abs(got - want).max() < 1e-12
