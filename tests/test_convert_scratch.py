"""A group's rows and outputs reused from chunk to chunk (rotcli/conversion/scratch.py,
issue 29): every chunk's output must still be its own rows' (a view kept into the reused
buffer would show a later chunk's values), and the bytes those of a run without reuse."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from clirun import run
import rotcli.conversion.scratch as scratch

N = 3500  # chunks of 1,100 rows: three whole ones and a smaller last one, above the 1,024 floor


@pytest.fixture(scope="module")
def quat_csv(tmp_path_factory):
    d = tmp_path_factory.mktemp("scratch")
    q = Rotation.random(N, random_state=29).as_quat(scalar_first=True)
    t = np.arange(N) / 100.0
    path = d / "q.csv"
    with open(path, "w") as f:
        f.write("t,qw,qx,qy,qz\n")
        for ti, row in zip(t, q):
            f.write(f"{float(ti)!r}," + ",".join(repr(float(v)) for v in row) + "\n")
    return path, q


def _convert(path, out, chunk, monkeypatch, min_rows, to="matrix", extra=()):
    import rotcli.io.textpieces as textpieces

    monkeypatch.setattr(scratch, "MIN_ROWS", min_rows)
    # pieces of 256-512 rows: a 1,100-row chunk's text is formatted on the writer's threads
    # while the next chunk is converted (with 16,384 it would be written at once)
    monkeypatch.setattr(textpieces, "MIN_PIECE_ROWS", 256)
    monkeypatch.setattr(textpieces, "MAX_PIECE_ROWS", 512)
    r = run(["convert", str(path), "-o", str(out), "--from", "quat", "-c", "qw,qx,qy,qz", "--to", to,
             "--chunk-rows", str(chunk), "-q", "--overwrite", *extra], env={"ROTCLI_SMALL_JOB_ROWS": "0"})
    assert r.code == 0, r.err
    return out.read_bytes()


@pytest.mark.parametrize("to", ["matrix", "quat"])
def test_reused_buffers_against_scipy_and_no_reuse(quat_csv, tmp_path, monkeypatch, to):
    """quat -> matrix (9 columns) and quat -> quat (same width: the output placed clear of
    the input) in 1,100-row chunks with the buffers reused: scipy's matrices to 1e-12 and
    the same bytes as without reuse; the text of each chunk is formatted on the writer's
    threads while the next chunk overwrites the buffers.  Planted bug: Scratch.rows
    handing back the whole buffer for the smaller last chunk (no [:n]) fails this."""
    path, q = quat_csv
    got = _convert(path, tmp_path / "a.csv", 1100, monkeypatch, 1, to)
    want = _convert(path, tmp_path / "b.csv", 1100, monkeypatch, 10**9, to)
    assert got == want
    vals = np.loadtxt(tmp_path / "a.csv", delimiter=",", skiprows=1)
    assert vals.shape[0] == N
    np.testing.assert_array_equal(vals[:, 0], np.arange(N) / 100.0)
    if to == "matrix":
        np.testing.assert_allclose(vals[:, 1:].reshape(N, 3, 3), Rotation.from_quat(q, scalar_first=True).as_matrix(),
                                   rtol=0, atol=1e-12)
    else:
        np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", vals[:, 1:], q)), 1.0, rtol=0, atol=1e-12)
