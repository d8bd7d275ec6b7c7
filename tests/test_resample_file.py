"""rotcli.resample_file (rotcli/resampling/files.py): a file to a file from Python, byte-identical
to ``rotcli resample`` for every output format (CSV, Parquet, BVH, TUM, KITTI, EuRoC), and
the output grid against a closed form (a 3,000-row input, 5 ms steps, resampled to 100 Hz)."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest

import rotcli
from clirun import run
from rotcli.errors import RotcliUsageError
from rotcli.io import WriteOptions

BVH = Path(__file__).parent / "data" / "bvh_mocapbank_20tab_test.bvh"
HEAD = "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []"
T0 = 1403715524907143168


@pytest.fixture(scope="module")
def euroc(tmp_path_factory) -> Path:
    """3,000 EuRoC-like rows every 5 ms exactly (19-digit ns), a slow smooth rotation."""
    n = 3000
    t = T0 + np.arange(n, dtype=np.int64) * 5_000_000
    ang = np.linspace(0, 2.0, n)
    q = np.stack([np.cos(ang / 2), np.sin(ang / 2) * 0.6, np.sin(ang / 2) * 0.8, 0 * ang], axis=1)
    p = np.stack([ang, -ang, 0.5 * ang], axis=1)
    lines = [HEAD] + [f"{t[i]},{p[i, 0]:.6f},{p[i, 1]:.6f},{p[i, 2]:.6f},"
                      f"{q[i, 0]:.9f},{q[i, 1]:.9f},{q[i, 2]:.9f},{q[i, 3]:.9f}" for i in range(n)]
    path = tmp_path_factory.mktemp("euroc") / "track.csv"
    path.write_text("\n".join(lines) + "\n")
    return path


CASES = {
    # name: (output file name, CLI options, ResampleJob fields)
    "csv": ("out.csv", ["--to", "euler:ZYX:deg"], dict(to_spec="euler:ZYX:deg")),
    "parquet": ("out.parquet", ["--method", "slerp"], dict(method="slerp")),
    "tum": ("out.tum", ["--output-format", "tum"], dict(write=WriteOptions(format="tum"))),
    "kitti": ("out.txt", ["--output-format", "kitti"], dict(write=WriteOptions(format="kitti"))),
    "euroc": ("out.euroc.csv", ["--output-format", "euroc", "--axes", "enu-to-ned"],
              dict(write=WriteOptions(format="euroc"), axes="enu-to-ned")),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_resample_file_writes_what_the_cli_writes(name, euroc, tmp_path):
    """Planted bug caught: resample_file passing ``step`` for ``rate`` (the grid is counted)."""
    out_name, options, fields = CASES[name]
    cli_out, api_out = tmp_path / ("cli-" + out_name), tmp_path / ("api-" + out_name)
    res = run(["resample", euroc, "-o", cli_out, "--rate", "100", "-q", *options])
    assert res.code == 0, res.err
    rotcli.resample_file(str(euroc), str(api_out), rotcli.ResampleJob(rate="100", quiet=True, **fields))
    assert api_out.read_bytes() == cli_out.read_bytes()
    # 14.995 s of keys at 100 Hz: 1,500 samples (closed form: floor(14.995 * 100) + 1)
    if name == "parquet":
        import pyarrow.parquet as pq

        t = pq.read_table(api_out).column("timestamp [ns]").to_numpy()
        assert t.tolist() == (T0 + np.arange(1500, dtype=np.int64) * 10_000_000).tolist()
    else:
        lines = api_out.read_text().splitlines()
        assert len(lines) - (name != "kitti") == 1500


def test_resample_file_writes_bvh_as_the_cli(tmp_path):
    cli_out, api_out = tmp_path / "cli.bvh", tmp_path / "api.bvh"
    res = run(["resample", BVH, "-o", cli_out, "--rate", "30"])
    assert res.code == 0, res.err
    result = rotcli.resample_file(str(BVH), str(api_out), rotcli.ResampleJob(rate=30))
    assert api_out.read_bytes() == cli_out.read_bytes()
    assert b"Frame Time:\t0.0333333" in api_out.read_bytes() or b"Frame Time: 0.0333333" in api_out.read_bytes()
    assert list(result.notes) == [ln for ln in res.err.splitlines() if ln.strip()]


def test_resample_job_checks_the_time_base_once():
    with pytest.raises(RotcliUsageError, match=r"exactly one of --rate HZ, --step DT .*\(got --rate and --step\)"):
        rotcli.ResampleJob(rate=10, step=0.1)
    with pytest.raises(RotcliUsageError, match="exactly one of"):
        rotcli.ResampleJob()
    with pytest.raises(RotcliUsageError, match="--angle-unit 'x=deg2'"):
        rotcli.ResampleJob(rate=10, angle_units=["x=deg2"])
    job = rotcli.ResampleJob(rate="50", by="robot, run", angle_units=["yaw=deg"])
    assert job.by == ("robot", "run") and job.angle_units == (("yaw", "deg"),)
    assert pickle.loads(pickle.dumps(job)).by == job.by
