"""rotcli.integrate_file (rotcli/rates/integrate_file.py): a gyro file integrated from Python,
byte-identical to ``rotcli integrate`` with the same options, and the orientations against the
closed form: 3,000 rows with jittered steps, a body rate about one fixed axis growing linearly
in time (in deg/s, plus a bias the job removes), from an initial yaw of 30 degrees.  About a
fixed axis the rotation is R0 exp(axis * integral of the rate), and the midpoint rule is exact
for a rate linear in time, so the output must match to rounding.

Planted bug caught: integrate_file dropping the initial rotation (``initial=None``) fails the
angles against the closed form (by 30 degrees)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

import rotcli
from clirun import run
from rotcli.io import ReadOptions

N = 3000
AXIS = np.array([1.0, 2.0, 2.0]) / 3.0
BIAS = np.array([0.5, -0.25, 1.0])  # deg/s


@pytest.fixture(scope="module")
def gyro_file(tmp_path_factory):
    rng = np.random.default_rng(7)
    t = np.arange(N) * 0.01 + rng.uniform(-0.002, 0.002, N)
    w = np.degrees(np.outer(0.5 + 0.2 * t, AXIS)) + BIAS
    path = tmp_path_factory.mktemp("integrate") / "gyro.csv"
    pd.DataFrame({"t": t, "gx": w[:, 0], "gy": w[:, 1], "gz": w[:, 2]}).to_csv(path, index=False, float_format="%.17g")
    return path, pd.read_csv(path)  # the values as the file holds them


def test_integrate_file_writes_what_the_cli_writes(gyro_file, tmp_path):
    path, src = gyro_file
    cli_out, api_out = tmp_path / "cli.csv", tmp_path / "api.csv"
    options = ["-c", "gx,gy,gz", "--to", "quat", "--unit", "deg", "--bias", "0.5,-0.25,1",
               "--initial", "euler:ZYX:deg=30,0,0", "--chunk-rows", "1024"]
    res = run(["integrate", path, "-o", cli_out, *options])
    assert res.code == 0, res.err
    job = rotcli.IntegrateJob(columns="gx,gy,gz", to_spec="quat", unit="deg", bias="0.5,-0.25,1",
                              initial="euler:ZYX:deg=30,0,0", read=ReadOptions(chunk_rows=1024))
    result = rotcli.integrate_file(str(path), str(api_out), job)
    assert api_out.read_bytes() == cli_out.read_bytes()
    assert list(result.notes) == res.err.splitlines()
    got = pd.read_csv(api_out)
    assert got.columns.tolist() == ["t", "gx", "gy", "gz", "qw", "qx", "qy", "qz"] and len(got) == N
    assert got[["t", "gx", "gy", "gz"]].equals(src)  # the input columns kept as they are
    t = src["t"].to_numpy()
    angle = 0.5 * (t - t[0]) + 0.1 * (t ** 2 - t[0] ** 2)
    want = Rotation.from_euler("ZYX", [30.0, 0, 0], degrees=True) * Rotation.from_rotvec(np.outer(angle, AXIS))
    have = Rotation.from_quat(got[["qw", "qx", "qy", "qz"]].to_numpy(), scalar_first=True)
    off = np.degrees((want.inv() * have).magnitude())
    assert off.max() < 1e-9, off.max()
