"""rotcli.mean_file (rotcli/clean/meanfile.py): one mean rotation per track from Python,
byte-identical to ``rotcli mean`` with the same options (Parquet output, read back with
pyarrow), and each mean against scipy's weighted ``Rotation.mean`` (the chordal L2 mean):
3,000 rows of three interleaved tracks (``--by robot``) scattered about 20 degrees around
centres of their own, weighted by a column (``--weights w``), in quat:xyzw.

Planted bug caught: mean_file dropping the weights (``None`` for ``w[rows]``) fails the means
against scipy."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from scipy.spatial.transform import Rotation

import rotcli
from clirun import run
from rotcli.io import ReadOptions

N = 3000
ROBOTS = ["r2", "r1", "r3"]  # first rows in this order: the output's order


@pytest.fixture(scope="module")
def tracks(tmp_path_factory):
    rng = np.random.default_rng(11)
    robot = np.array(ROBOTS)[np.arange(N) % 3]
    centre = {r: Rotation.from_euler("ZYX", rng.uniform(-120, 120, 3), degrees=True) for r in ROBOTS}
    scatter = Rotation.from_rotvec(rng.normal(scale=np.radians(20.0), size=(N, 3)))
    r = Rotation.concatenate([centre[robot[i]] * scatter[i] for i in range(N)])
    q = r.as_quat()  # x, y, z, w
    q[rng.random(N) < 0.5] *= -1  # either sign: the same rotation
    w = rng.uniform(0.5, 2.0, N)
    path = tmp_path_factory.mktemp("mean") / "tracks.csv"
    pd.DataFrame({"robot": robot, "w": w, "qx": q[:, 0], "qy": q[:, 1], "qz": q[:, 2], "qw": q[:, 3]}).to_csv(
        path, index=False, float_format="%.17g")
    return path, robot, q, w


def test_mean_file_writes_what_the_cli_writes(tracks, tmp_path):
    path, robot, q, w = tracks
    cli_out, api_out = tmp_path / "cli.parquet", tmp_path / "api.parquet"
    res = run(["mean", path, "-o", cli_out, "--to", "quat", "--by", "robot", "--weights", "w", "--chunk-rows", "1024"])
    assert res.code == 0, res.err
    job = rotcli.MeanJob(to_spec="quat", by="robot", weights="w", read=ReadOptions(chunk_rows=1024))
    result = rotcli.mean_file(str(path), str(api_out), job)
    assert api_out.read_bytes() == cli_out.read_bytes()
    assert list(result.notes) == res.err.splitlines()
    got = pq.read_table(api_out).to_pandas()
    assert got.columns.tolist() == ["robot", "qw", "qx", "qy", "qz"] and got["robot"].tolist() == ROBOTS
    for i, name in enumerate(ROBOTS):
        rows = robot == name
        want = Rotation.from_quat(q[rows]).mean(weights=w[rows])
        have = Rotation.from_quat(got.loc[i, ["qw", "qx", "qy", "qz"]].to_numpy(float), scalar_first=True)
        assert np.degrees((want.inv() * have).magnitude()) < 1e-9, name
        assert f"robot={name}: group qx,qy,qz,qw: mean of {rows.sum()} row(s)" in result.notes[i + 1]
