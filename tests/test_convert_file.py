"""rotcli.convert_file (rotcli/conversion/files.py): a file to a file from Python, byte-identical
to ``rotcli convert`` for every output format (CSV, Parquet, BVH, TUM, KITTI, EuRoC).

The input is 3,000 rows read in chunks of 1,024, so the streaming loop runs over several
batches; the CLI's bytes are the oracle (the CLI's own tests check its numbers)."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest

import rotcli
from clirun import run
from rotcli.errors import RotcliUsageError
from rotcli.io import ReadOptions, WriteOptions

BVH = Path(__file__).parent / "data" / "bvh_mocapbank_20tab_test.bvh"
HEAD = "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []"


@pytest.fixture(scope="module")
def euroc(tmp_path_factory) -> Path:
    """3,000 EuRoC-like rows: 19-digit ns times, positions, unit quaternions."""
    rng = np.random.default_rng(23)
    n = 3000
    t = 1403715524907143168 + np.arange(n, dtype=np.int64) * 5_000_000 + rng.integers(-40, 40, n)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    p = np.cumsum(rng.normal(scale=0.01, size=(n, 3)), axis=0)
    lines = [HEAD] + [f"{t[i]},{p[i, 0]:.6f},{p[i, 1]:.6f},{p[i, 2]:.6f},"
                      f"{q[i, 0]:.6f},{q[i, 1]:.6f},{q[i, 2]:.6f},{q[i, 3]:.6f}" for i in range(n)]
    path = tmp_path_factory.mktemp("euroc") / "track.csv"
    path.write_text("\n".join(lines) + "\n")
    return path


CASES = {
    # name: (output file name, CLI options, ConvertJob fields)
    "csv": ("out.csv", ["--to", "euler:ZYX:deg"], dict(to_spec="euler:ZYX:deg")),
    "parquet": ("out.parquet", ["--to", "matrix"], dict(to_spec="matrix")),
    "tum": ("out.tum", ["--output-format", "tum"], dict(write=WriteOptions(format="tum"))),
    "kitti": ("out.txt", ["--output-format", "kitti"], dict(write=WriteOptions(format="kitti"))),
    "euroc": ("out.euroc.csv", ["--output-format", "euroc", "--axes", "enu-to-ned"],
              dict(write=WriteOptions(format="euroc"), axes="enu-to-ned")),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_convert_file_writes_what_the_cli_writes(name, euroc, tmp_path):
    """Planted bug caught: the streaming loop stopping after the first batch (rows counted)."""
    out_name, options, fields = CASES[name]
    cli_out, api_out = tmp_path / ("cli-" + out_name), tmp_path / ("api-" + out_name)
    res = run(["convert", euroc, "-o", cli_out, "--chunk-rows", "1024", "-q", *options])
    assert res.code == 0, res.err
    job = rotcli.ConvertJob(read=ReadOptions(chunk_rows=1024), quiet=True, **fields)
    rotcli.convert_file(str(euroc), str(api_out), job)
    assert api_out.read_bytes() == cli_out.read_bytes()
    if name == "parquet":
        import pyarrow.parquet as pq

        assert pq.read_table(api_out).num_rows == 3000
    else:  # every input row, once (a header line or none)
        lines = api_out.read_text().splitlines()
        assert len(lines) - (lines[0].startswith(("#", "t", "q")) if name != "kitti" else 0) == 3000


def test_convert_file_numbers_against_scipy(euroc, tmp_path):
    """Every row of a several-batch conversion against scipy (rtol=0, atol on degrees)."""
    from scipy.spatial.transform import Rotation

    out = tmp_path / "e.csv"
    rotcli.convert_file(str(euroc), str(out), rotcli.ConvertJob(to_spec="euler:ZYX:deg",
                                                                read=ReadOptions(chunk_rows=1024)))
    got = np.loadtxt(out, delimiter=",", skiprows=1)
    q = np.loadtxt(euroc, delimiter=",", skiprows=1)[:, 4:8]
    want = Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_euler("ZYX", degrees=True)
    assert got.shape == (3000, 7)
    np.testing.assert_allclose(got[:, 4:7], want, rtol=0, atol=1e-9)


def test_convert_file_writes_bvh_as_the_cli(tmp_path):
    cli_out, api_out = tmp_path / "cli.bvh", tmp_path / "api.bvh"
    res = run(["convert", BVH, "-o", cli_out, "--axes", "x,z,y"])
    assert res.code == 0, res.err
    result = rotcli.convert_file(str(BVH), str(api_out), rotcli.ConvertJob(axes="x,z,y"))
    assert api_out.read_bytes() == cli_out.read_bytes()
    # the notes come back as values, the same lines the CLI writes on stderr
    assert list(result.notes) == [ln for ln in res.err.splitlines() if ln.strip()]


def test_convert_job_is_checked_once_and_pickles():
    job = rotcli.ConvertJob(to_spec="quat:xyzw", columns=["a,b,c,d"], from_spec="quat")
    assert job.columns == (("a", "b", "c", "d"),)
    again = pickle.loads(pickle.dumps(job))
    assert again.to_spec == job.to_spec and again.columns == job.columns
    with pytest.raises(RotcliUsageError, match="-c/--columns needs --from") as err:
        rotcli.ConvertJob(to_spec="quat", columns=["a,b,c,d"])
    assert err.value.option == "--from"
    with pytest.raises(RotcliUsageError, match="--drop-reference needs --relative-to"):
        rotcli.ConvertJob(to_spec="quat", drop_reference=True)


def test_convert_file_without_to_is_the_cli_usage_error(euroc, tmp_path):
    with pytest.raises(RotcliUsageError, match="--to SPEC is required") as err:
        rotcli.convert_file(str(euroc), str(tmp_path / "x.csv"), rotcli.ConvertJob())
    assert err.value.option == "--to"
    assert not (tmp_path / "x.csv").exists()
