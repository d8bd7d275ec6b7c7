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
