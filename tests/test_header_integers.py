"""A comment header above a first data row of plain integers (leftover of issue 33).

EuRoC writes its header as a comment (``#timestamp [ns],w_RS_S_x,...``).  When the first data
row held only integers (a nanosecond time and an identity quaternion ``1,0,0,0``), that row was
taken as the header: the comment was dropped, the first sample was lost and the columns were
called ``1403636579758555392, 1, 0, 0.1, 0.2`` (exit 1, or a wrong group with ``-c``).
Planted bug: ``_comment_names_integer_row`` returning False fails the first two tests.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from clirun import run

N = 1500
T0 = 1403636579758555392


def _file(tmp_path, header="#timestamp [ns],qw,qx,qy,qz", identity_rows=3):
    rng = np.random.default_rng(33)
    q = rng.normal(size=(N, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[:identity_rows] = [1, 0, 0, 0]
    t = T0 + np.arange(N, dtype=np.int64) * 5_000_000
    lines = [header]
    for i in range(N):
        cells = ("1,0,0,0" if i < identity_rows else ",".join(repr(float(v)) for v in q[i]))
        lines.append(f"{t[i]},{cells}")
    f = tmp_path / "euroc_like.csv"
    f.write_text("\n".join(lines) + "\n")
    return f, t, q


def test_integer_first_row_under_a_comment_header_is_data(tmp_path):
    f, t, q = _file(tmp_path)
    out = tmp_path / "out.csv"
    r = run(["convert", str(f), "--to", "rotvec", "-o", str(out), "--chunk-rows", "1024"])
    assert r.code == 0, r.err
    lines = out.read_text().splitlines()
    assert lines[0] == "#timestamp [ns],rvx,rvy,rvz"  # the comment header, as written
    rows = [ln.split(",") for ln in lines[1:]]
    assert len(rows) == N  # the first sample is not lost
    assert [int(c[0]) for c in rows] == t.tolist()
    got = np.array([[float(v) for v in c[1:]] for c in rows])
    want = Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_rotvec()
    assert np.abs(got - want).max() < 1e-12


def test_info_names_the_comment_columns(tmp_path):
    f, _, _ = _file(tmp_path, identity_rows=N)  # every row integers
    r = run(["info", str(f)])
    assert r.code == 0, r.err
    assert "header taken from the comment line above the data" in (r.err + r.out.decode())
    out = r.out.decode()
    assert "rows: 1500" in out and "column 'timestamp [ns]'" in out


def test_an_integer_header_without_such_a_comment_stays_a_header(tmp_path):
    """`0,1,2,3` is a header when no comment of as many named fields stands above it."""
    for pre in ("", "# exported by a logger\n", "#1,2,3,4\n"):
        f = tmp_path / "ints.csv"
        f.write_text(pre + "0,1,2,3\n0.5,0.5,0.5,0.5\n1.0,0.0,0.0,0.0\n")
        r = run(["convert", str(f), "-c", "0,1,2,3", "--from", "quat", "--to", "rotvec", "-o", "-"])
        assert r.code == 0, (pre, r.err)
        assert r.out.splitlines()[0] == b"rvx,rvy,rvz" and len(r.out.splitlines()) == 3, (pre, r.out)
