"""The output is a function of the input and the options, never of ``--chunk-rows`` (issue 30).

The small-job rule (NumPy below ROTCLI_SMALL_JOB_ROWS rows, else the OpenCL device) used to
be decided from the first chunk: a 3,000-row file read in chunks of 1,024 looked like a big
job, so OpenCL ran, while the default chunk size gave NumPy, and the last digits differed.
conftest sets the threshold to 0 for the suite; these tests set it explicitly.
"""

from __future__ import annotations

import os

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from scipy.spatial.transform import Rotation

from clirun import run

N = 3000  # above the 1,024-row chunk floor: chunks of 1,024 and 2,048 are really several chunks
CHUNKS = (["--chunk-rows", "1024"], ["--chunk-rows", "2048"], [])
SMALL = {"ROTCLI_SMALL_JOB_ROWS": "20000"}  # the shipped threshold, above N


def _dot_csv(path, n=N, seed=1):
    """An Xsens DOT-like export: PacketCounter, SampleTimeFine (us), Euler_X/Y/Z in degrees."""
    rng = np.random.default_rng(seed)
    e = np.column_stack([rng.uniform(-180, 180, n), rng.uniform(-89, 89, n), rng.uniform(-180, 180, n)])
    lines = ["PacketCounter,SampleTimeFine,Euler_X,Euler_Y,Euler_Z"]
    lines += [f"{i},{1000000 + 16667 * i},{x!r},{y!r},{z!r}" for i, (x, y, z) in enumerate(e.tolist())]
    path.write_text("\n".join(lines) + "\n")
    return e


def _quat_csv(path, n=N, seed=2):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    lines = ["t,qw,qx,qy,qz"] + [f"{i * 0.01!r},{a!r},{b!r},{c!r},{d!r}" for i, (a, b, c, d) in enumerate(q.tolist())]
    path.write_text("\n".join(lines) + "\n")
    return q


def _outputs(args, env):
    outs = []
    for extra in CHUNKS:
        r = run([*args, *extra], env=env)
        assert r.code == 0, r.err
        outs.append(r.out)
    return outs


DOT = ["--from", "euler:ZYX:deg", "-c", "Euler_Z,Euler_Y,Euler_X", "--to", "quat", "-q"]


@pytest.mark.parametrize("threshold", ["20000", "0", "2500"])
def test_convert_is_byte_identical_whatever_the_chunk_size(tmp_path, threshold):
    """Planted bug: the engine chosen from the first two chunks (the old rule) fails here
    at threshold 20000 (chunks of 1024 -> OpenCL, default -> NumPy) where OpenCL exists."""
    f = tmp_path / "dot.csv"
    e = _dot_csv(f)
    env = {"ROTCLI_SMALL_JOB_ROWS": threshold}
    a, b, c = _outputs(["convert", f, *DOT], env)
    assert a == b == c
    got = np.loadtxt(a.decode().splitlines()[1:], delimiter=",")
    want = Rotation.from_euler("ZYX", e[:, [2, 1, 0]], degrees=True).as_quat(scalar_first=True)
    q = got[:, 2:6]
    np.testing.assert_allclose(np.abs(np.sum(q * want, axis=1)), 1.0, rtol=0, atol=1e-12)
    # quat -> euler:ZYX, the second case
    g = tmp_path / "q.csv"
    qin = _quat_csv(g)
    a, b, c = _outputs(["convert", g, "--to", "euler:ZYX", "-q"], env)
    assert a == b == c
    ang = np.loadtxt(a.decode().splitlines()[1:], delimiter=",")[:, 1:4]
    back = Rotation.from_euler("ZYX", ang)
    err = (back.inv() * Rotation.from_quat(qin, scalar_first=True)).magnitude()
    assert err.max() <= 1e-12


def test_below_the_threshold_the_output_is_the_numpy_references_whatever_the_chunking(tmp_path):
    """Planted bug: the old first-chunk rule ran OpenCL for chunks of 1024 (not bytes of --device numpy)."""
    f = tmp_path / "dot.csv"
    _dot_csv(f)
    want = run(["convert", f, *DOT, "--device", "numpy"])
    assert want.code == 0, want.err
    for out in _outputs(["convert", f, *DOT], SMALL):
        assert out == want.out


def test_parquet_uses_its_metadata_row_count(tmp_path):
    """Planted bug: ignoring the Parquet row count and reading a 1-row-group-per-1024 file
    with the old rule ran OpenCL; the metadata says 3,000 rows, below the threshold."""
    q = np.random.default_rng(5).normal(size=(N, 4))
    f = tmp_path / "q.parquet"
    pq.write_table(pa.table({"t": np.arange(N) * 0.01, "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2],
                             "qz": q[:, 3]}), f, row_group_size=1024)
    args = ["convert", f, "--to", "euler:ZYX", "-q", "--output-format", "csv"]
    outs = _outputs(args, SMALL)
    want = run([*args, "--device", "numpy"])
    assert want.code == 0 and all(o == want.out for o in outs)


def test_resample_and_info_do_not_depend_on_the_chunk_size(tmp_path):
    """resample and info read the file in chunks too: same bytes for every chunk size."""
    g = tmp_path / "q.csv"
    _quat_csv(g)
    for env in (SMALL, {"ROTCLI_SMALL_JOB_ROWS": "0"}):
        a, b, c = _outputs(["resample", g, "--time", "t", "--rate", "33", "--to", "euler:ZYX", "-q"], env)
        assert a == b == c and len(a.splitlines()) > 900
        a, b, c = _outputs(["info", g, "--json"], env)
        assert a == b == c
    f = tmp_path / "dot.csv"
    _dot_csv(f)
    a, b, c = _outputs(["resample", f, "--time", "SampleTimeFine", "--time-unit", "us", "--rate", "20",
                        "--from", "euler:ZYX:deg", "-c", "Euler_Z,Euler_Y,Euler_X", "--to", "quat", "-q"], SMALL)
    assert a == b == c


def test_datasets_folder_mode_does_not_depend_on_the_chunk_size(tmp_path):
    """A folder of files converted to a folder: each file's bytes the same for every chunk
    size, and the same as the single-file command (planted bug: the old rule in convert)."""
    src = tmp_path / "in"
    src.mkdir()
    _dot_csv(src / "a.csv", seed=7)
    _dot_csv(src / "b.csv", n=1500, seed=8)
    seen = []
    for i, extra in enumerate(CHUNKS):
        out = tmp_path / f"out{i}"
        r = run(["convert", src, "-o", out, *DOT, *extra], env=SMALL)
        assert r.code == 0, r.err
        seen.append({n: (out / n).read_bytes() for n in sorted(os.listdir(out))})
    assert seen[0] == seen[1] == seen[2] and sorted(seen[0]) == ["a.csv", "b.csv"]
    single = run(["convert", src / "a.csv", *DOT, "--device", "numpy"])
    assert seen[0]["a.csv"] == single.out
