"""The --skeleton table path chooses its engine by the Backend's small-job rule, as every verb
(issue 23): a named device always, else NumPy below ROTCLI_SMALL_JOB_ROWS frames."""

from __future__ import annotations

import os

import numpy as np
import pytest

import rotcli.skeleton.files as skeleton_files
from clirun import run
from conftest import _opencl_device_wanted

BVH = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "bvh_mocapbank_20tab_test.bvh")


def _local_args(world, out):
    return ["convert", str(world), "--local", "--skeleton", BVH, "--to", "euler:ZYX:deg", "-o", str(out)]


@pytest.fixture(scope="module")
def world_table(tmp_path_factory):
    """The BVH's world rotations as a table, and the NumPy reference's local Euler angles of it."""
    d = tmp_path_factory.mktemp("skel")
    out, ref = d / "world.csv", d / "ref.csv"
    r = run(["convert", BVH, "--global", "--to", "quat", "-o", str(out), "--device", "numpy"])
    assert r.code == 0, r.err
    r = run(_local_args(out, ref) + ["--device", "numpy"])
    assert r.code == 0, r.err
    return out, np.genfromtxt(ref, delimiter=",", skip_header=1)


@pytest.mark.parametrize("env_rows, device, want_device", [
    ("100000", None, "numpy"),   # small, no device named: NumPy (as before)
    ("0", None, None),           # every job on the device: the default device (was NumPy)
    ("100000", "named", "named"),  # a named device is used at any size (was NumPy below the floor)
    ("0", "numpy", "numpy"),
])
def test_the_table_path_follows_the_small_job_rule(world_table, tmp_path, monkeypatch, env_rows, device,
                                                   want_device):
    """Which device `to_table` is given, and the table it writes against the NumPy reference's
    (within 1e-9 deg).
    Planted bug: the old rule (`job.device if job.device is not None and frames >= floor
    else 'numpy'`) gives 'numpy' in the second and third cases and fails this."""
    if device == "named":
        device = want_device = _opencl_device_wanted()  # the suite's OpenCL device
        if device is None:
            pytest.skip("no OpenCL device")
    monkeypatch.delenv("ROTCLI_DEVICE", raising=False)
    monkeypatch.setenv("ROTCLI_SMALL_JOB_ROWS", env_rows)
    seen = []
    real = skeleton_files.to_table

    def spy(*args, **kw):
        seen.append(kw["device"])
        return real(*args, **kw)

    monkeypatch.setattr(skeleton_files, "to_table", spy)
    world, want = world_table
    out = tmp_path / "local.csv"
    r = run(_local_args(world, out) + (["--device", device] if device else []))
    assert r.code == 0, r.err
    assert seen == [want_device]
    got = np.genfromtxt(out, delimiter=",", skip_header=1)
    assert got.shape == want.shape and got.shape[0] > 0
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
