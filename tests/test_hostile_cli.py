"""Hostile input through the whole CLI (issue 6, SPEC sections 1-4).

Every bad input must end as exactly one ``Error: ...`` line on stderr that names the
file, row, column or option, exit 1 (data) or 2 (usage), no traceback, no output file
left behind, and an existing output left as it was.  Inputs that SPEC 1 says to accept
(empty cells, NaN, zero quaternions, non-orthogonal matrices, ...) must convert with the
rows counted and reported, and the numbers right.

The CLI runs in-process through ``rotcli.cli.main.main`` (see :func:`run_cli`).
"""

from __future__ import annotations

import gzip
import os

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from scipy.spatial.transform import Rotation

import oracle
from clirun import Result, run

from rotcli.cli.main import main

PRECIOUS = b"precious,existing\n1,2\n"


def run_cli(*args, stdin: bytes = b"") -> Result:
    """Run ``rotcli ARGS`` in this process; returns exit code, stdout bytes, stderr text
    (Python warnings included)."""
    return run(args, stdin=stdin)


def leftovers(folder) -> list[str]:
    """Temporary output files (atomic writer: '.NAME.XXXX.tmp') left in ``folder``."""
    return sorted(n for n in os.listdir(folder) if n.endswith(".tmp"))


def assert_clean_error(res: Result, code: int, *mentions: str):
    assert res.code == code, (res.code, res.err)
    assert "Traceback" not in res.err and "internal error" not in res.err, res.err
    assert "Warning:" not in res.err, res.err  # no Python warnings (RuntimeWarning: ...)
    errs = res.error_lines
    assert len(errs) == 1, res.err
    assert res.err.rstrip("\n").splitlines()[-1] == errs[0], "the error is the last line on stderr"
    for m in mentions:
        assert m in errs[0], (m, errs[0])


def check_failure(tmp_path, args, code, *mentions, ext=".csv"):
    """The run fails cleanly, writes no new output and leaves an existing one untouched."""
    new = tmp_path / f"new_out{ext}"
    res = run_cli(*args, "-o", new)
    assert_clean_error(res, code, *mentions)
    assert not new.exists()
    old = tmp_path / f"old_out{ext}"
    old.write_bytes(PRECIOUS)
    res2 = run_cli(*args, "-o", old, "--overwrite")
    assert_clean_error(res2, code, *mentions)
    assert old.read_bytes() == PRECIOUS
    assert leftovers(tmp_path) == []
    return res


def write(tmp_path, name, data) -> str:
    p = tmp_path / name
    p.write_bytes(data if isinstance(data, bytes) else data.encode())
    return str(p)


def read_csv(data: bytes):
    lines = data.decode().splitlines()
    return lines[0].split(","), np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])


QHDR = "t,qw,qx,qy,qz\n"
GOOD = QHDR + "0,1,0,0,0\n0.01,0.9,0.1,0.2,0.3\n"
QARGS = ["--from", "quat", "-c", "qw,qx,qy,qz"]


# ----------------------------------------------------------------- cells and values
def test_non_numeric_cell_names_row_and_column(tmp_path):
    f = write(tmp_path, "in.csv", QHDR + "0,1,0,0,0\n0.01,1,abc,0,0\n")
    check_failure(tmp_path, ["convert", f, *QARGS, "--to", "matrix"], 1, f, "row 2", "'qx'", "'abc'")


def test_non_numeric_cell_in_a_later_chunk_names_the_row_in_the_file(tmp_path, monkeypatch):
    monkeypatch.setattr("rotcli.cli.io_options.MIN_CHUNK_ROWS", 1)  # chunks of 7 rows, as asked
    rows = "".join(f"{i},1,0,0,0\n" for i in range(50)) + "50,1,0,zz,0\n"
    f = write(tmp_path, "in.csv", QHDR + rows)
    check_failure(tmp_path, ["convert", f, *QARGS, "--to", "matrix", "--chunk-rows", "7"], 1,
                  "row 51", "'qy'", "'zz'")


@pytest.mark.parametrize("cells,bad_rows", [
    ("0,1,,0,0\n1,1,0,0,0\n", [1]),                     # empty cell
    ("0,nan,0,0,0\n1,inf,0,0,0\n2,1,0,0,-inf\n3,1,0,0,0\n", [1, 2, 3]),  # NaN / Inf
    ("0,0,0,0,0\n1,1,0,0,0\n", [1]),                     # zero quaternion
    ("0,NA,0,0,0\n1,1,0,0,0\n", [1]),                    # NA token
])
def test_rows_that_are_not_rotations_become_nan_counted_and_reported(tmp_path, cells, bad_rows):
    f = write(tmp_path, "in.csv", QHDR + cells)
    res = run_cli("convert", f, *QARGS, "--to", "euler:ZYX")
    assert res.code == 0, res.err
    names, vals = read_csv(res.out)
    assert names == ["t", "Z1", "Y2", "X3"]
    for r in range(len(vals)):
        assert np.isnan(vals[r, 1:]).all() == (r + 1 in bad_rows), (r, vals)
    warn = [ln for ln in res.err.splitlines() if ln.startswith("warning:")]
    assert len(warn) == 1 and f"{len(bad_rows)} row(s)" in warn[0] and f in warn[0], warn
    assert f"rows {', '.join(str(r) for r in bad_rows)}" in warn[0]
    # --strict: an error naming the first bad row, nothing written
    check_failure(tmp_path, ["convert", f, *QARGS, "--to", "euler:ZYX", "--strict"], 1,
                  f"row {bad_rows[0]} is not a rotation")


@pytest.mark.parametrize("precision", ["double", "single"])
@pytest.mark.parametrize("device", ["numpy", None])
def test_huge_and_tiny_quaternions_are_normalised_not_lost(tmp_path, precision, device):
    q = np.array([[1e300, 1e300, 0, 0], [0, 0, 1e-300, 1e-300], [1e308, -1e308, 1e308, 1e308],
                  [3e-320, 0, 0, 0]])
    f = write(tmp_path, "in.csv", "qw,qx,qy,qz\n" + "".join(",".join(repr(float(v)) for v in r) + "\n" for r in q))
    args = ["convert", f, *QARGS, "--to", "rotvec", "--precision", precision]
    if device:
        args += ["--device", device]
    res = run_cli(*args)
    assert res.code == 0, res.err
    assert "RuntimeWarning" not in res.err, res.err
    _, got = read_csv(res.out)
    unit = np.array([[1, 1, 0, 0], [0, 0, 1, 1], [1, -1, 1, 1], [1, 0, 0, 0]], float)
    want = Rotation.from_quat(unit, scalar_first=True)
    tol = 1e-12 if precision == "double" else 1e-5
    # a subnormal like 3e-320 may be flagged as not a rotation (counted and reported), but the
    # others must come out right, and nothing may come out wrong
    ok = ~np.isnan(got).any(axis=1)
    assert ok[:3].all(), got
    if not ok[3]:
        assert "1 row(s)" in res.err and "rows 4" in res.err
    err = oracle.angular_error("rotvec", got[ok], want[np.flatnonzero(ok)])
    assert err.max() <= tol, (got, err)


def test_non_orthogonal_matrix_becomes_the_nearest_rotation(tmp_path):
    rng = np.random.default_rng(6)
    r = Rotation.from_rotvec([0.3, -0.4, 1.1]).as_matrix()
    skewed = r @ (np.eye(3) + 0.05 * rng.standard_normal((3, 3)))
    rows = [skewed.ravel(), 2.5 * r.ravel()]
    f = write(tmp_path, "in.csv", "r11,r12,r13,r21,r22,r23,r31,r32,r33\n"
              + "".join(",".join(repr(float(v)) for v in m) + "\n" for m in rows))
    res = run_cli("convert", f, "--from", "matrix", "--to", "quat")
    assert res.code == 0, res.err
    _, got = read_csv(res.out)
    u, _, vt = np.linalg.svd(skewed)
    nearest = Rotation.from_matrix(u @ vt)
    for g, want in zip(got, [nearest, Rotation.from_matrix(r)]):
        ang = (Rotation.from_quat(g, scalar_first=True) * want.inv()).magnitude()
        assert ang <= 1e-12, (g, ang)


def test_reflected_matrix_is_not_a_rotation(tmp_path):
    f = write(tmp_path, "in.csv", "r11,r12,r13,r21,r22,r23,r31,r32,r33\n1,0,0,0,1,0,0,0,-1\n1,0,0,0,1,0,0,0,1\n")
    res = run_cli("convert", f, "--from", "matrix", "--to", "quat")
    assert res.code == 0
    _, got = read_csv(res.out)
    assert np.isnan(got[0]).all() and np.allclose(got[1], [1, 0, 0, 0], rtol=0, atol=1e-15)
    assert "1 row(s)" in res.err and "rows 1" in res.err
    check_failure(tmp_path, ["convert", f, "--from", "matrix", "--to", "quat", "--strict"], 1,
                  "row 1 is not a rotation", "determinant")


def test_degrees_given_as_radians_info_hints(tmp_path):
    f = write(tmp_path, "in.csv", "t,roll,pitch,yaw\n0,10,20,30\n1,45,60,90\n")
    res = run_cli("info", f)
    assert res.code == 0, res.err
    hints = [ln for ln in res.out.decode().splitlines() if ln.startswith("hint:")]
    assert any("2*pi" in h and "degrees" in h and ":deg" in h for h in hints), res.out
    # radians in range: no such hint
    g = write(tmp_path, "ok.csv", "t,roll,pitch,yaw\n0,0.1,0.2,3.0\n")
    assert "2*pi" not in run_cli("info", g).out.decode()


def test_degrees_given_as_radians_convert_warns(tmp_path):
    f = write(tmp_path, "in.csv", "t,roll,pitch,yaw\n0,10,20,30\n1,45,60,90\n")
    res = run_cli("convert", f, "--from", "euler:xyz", "-c", "roll,pitch,yaw", "--to", "quat")
    assert res.code == 0
    warn = [ln for ln in res.err.splitlines() if ln.startswith("warning:")]
    assert len(warn) == 1 and "2*pi" in warn[0] and "euler:xyz:deg" in warn[0], res.err
    res = run_cli("convert", f, "--from", "euler:xyz:deg", "-c", "roll,pitch,yaw", "--to", "quat")
    assert res.code == 0 and "warning" not in res.err


# ----------------------------------------------------------------- columns
def test_group_with_the_wrong_number_of_columns(tmp_path):
    f = write(tmp_path, "in.csv", GOOD)
    check_failure(tmp_path, ["convert", f, "--from", "quat", "-c", "qw,qx,qy", "--to", "matrix"], 2,
                  "-c/--columns", "4 columns", "3 were given")
    check_failure(tmp_path, ["convert", f, "--from", "euler:xyz", "-c", "qw,qx,qy,qz", "--to", "matrix"], 2,
                  "3 columns", "4 were given")


def test_missing_column_lists_near_matches(tmp_path):
    f = write(tmp_path, "in.csv", GOOD)
    check_failure(tmp_path, ["convert", f, "--from", "quat", "-c", "qW,qx,qy,qz", "--to", "matrix"], 2,
                  f, "no column 'qW'", "'qw'")
    check_failure(tmp_path, ["convert", f, "--from", "quat", "-c", "q_w,q_x,q_y,q_z", "--to", "matrix"], 2,
                  "no column 'q_w'", "qw")


def test_no_rotation_columns_found(tmp_path):
    f = write(tmp_path, "in.csv", "a,b,c\n1,2,3\n")
    check_failure(tmp_path, ["convert", f, "--to", "matrix"], 1, f, "no rotation columns", "-c/--columns")


def test_duplicate_rotation_column_name_is_an_error(tmp_path):
    f = write(tmp_path, "in.csv", "t,qw,qx,qy,qz,qw\n0,1,0,0,0,0.5\n")
    check_failure(tmp_path, ["convert", f, "--to", "matrix"], 1, f, "'qw' appears 2 times", "columns 2, 6")
    # -c with the repeated name itself is ambiguous (issue 30); 'qw.0' names the first, 'qw.1' the second
    check_failure(tmp_path, ["convert", f, *QARGS, "--to", "quat:xyzw"], 2, "-c/--columns 'qw'", "qw.0", "qw.1")
    res = run_cli("convert", f, "--from", "quat", "-c", "qw.0,qx,qy,qz", "--to", "quat:xyzw")
    assert res.code == 0, res.err
    assert res.out.decode().splitlines() == ["t,qx,qy,qz,qw,qw.1", "0,0,0,0,1,0.5"]


def test_duplicate_passthrough_column_is_renamed_with_a_note(tmp_path):
    f = write(tmp_path, "in.csv", "t,t,qw,qx,qy,qz\n1,2,1,0,0,0\n")
    res = run_cli("convert", f, *QARGS, "--to", "quat:xyzw")
    assert res.code == 0, res.err
    assert res.out.decode().splitlines() == ["t,t.1,qx,qy,qz,qw", "1,2,0,0,0,1"]
    assert "'t' appears more than once" in res.err and "'t.1'" in res.err


def test_duplicate_names_in_parquet(tmp_path):
    p = tmp_path / "dup.parquet"
    pq.write_table(pa.table([pa.array([1.0]), pa.array([1.0]), pa.array([0.0]), pa.array([0.0]),
                             pa.array([0.0]), pa.array(["a"]), pa.array(["b"])],
                            names=["qw", "qw", "qx", "qy", "qz", "s", "s"]), p)
    # -c takes the renamed duplicate exactly as the note announced it
    res = run_cli("convert", p, "--from", "quat", "-c", "qw.1,qx,qy,qz", "--to", "matrix")
    assert res.code == 0, res.err
    assert "'qw' appears more than once; a later one is written as 'qw.1'" in res.err
    assert res.out.decode().splitlines() == ["qw,r11,r12,r13,r21,r22,r23,r31,r32,r33,s,s.1",
                                             "1,1,0,0,0,1,0,0,0,1,a,b"]
    q = tmp_path / "dup2.parquet"
    pq.write_table(pa.table([pa.array([1.0]), pa.array([0.0]), pa.array([0.0]), pa.array([0.0]),
                             pa.array(["a"]), pa.array(["b"])], names=["qw", "qx", "qy", "qz", "s", "s"]), q)
    res = run_cli("convert", q, "--to", "quat:xyzw")
    assert res.code == 0, res.err
    assert res.out.decode().splitlines() == ["qx,qy,qz,qw,s,s.1", "0,0,0,1,a,b"]


# ----------------------------------------------------------------- files
def test_empty_file(tmp_path):
    f = write(tmp_path, "in.csv", b"")
    check_failure(tmp_path, ["convert", f, "--to", "matrix"], 1, f, "empty")
    assert_clean_error(run_cli("info", f), 1, "empty")
    assert_clean_error(run_cli("convert", "-", "--to", "matrix", stdin=b""), 1, "<stdin>", "empty")


@pytest.mark.parametrize("ext", [".csv", ".parquet", ".tsv.gz"])
def test_header_without_rows_gives_an_empty_table(tmp_path, ext):
    f = write(tmp_path, "in.csv", "t,qw,qx,qy,qz\n")
    out = tmp_path / f"out{ext}"
    res = run_cli("convert", f, "--to", "matrix", "-o", out)
    assert res.code == 0, res.err
    if ext == ".parquet":
        t = pq.read_table(out)
        assert t.num_rows == 0 and t.column_names[:2] == ["t", "r11"]
    else:
        text = gzip.decompress(out.read_bytes()).decode() if ext.endswith(".gz") else out.read_text()
        sep = "\t" if ".tsv" in ext else ","
        assert text.splitlines() == [sep.join(["t", "r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33"])]
    info = run_cli("info", f)
    assert info.code == 0 and "rows: 0" in info.out.decode()


def test_png_named_csv(tmp_path):
    f = write(tmp_path, "picture.csv", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" + bytes(range(256)) * 4)
    check_failure(tmp_path, ["convert", f, "--to", "matrix"], 1, f, "not a text table", "PNG")
    assert_clean_error(run_cli("info", f), 1, "PNG")


def test_binary_noise_named_csv(tmp_path):
    f = write(tmp_path, "noise.csv", b"qw,qx,qy,qz\n1,0,\x00\x00,0\n")
    check_failure(tmp_path, ["convert", f, "--to", "matrix"], 1, f, "NUL byte")


def test_parquet_named_csv_and_csv_named_parquet(tmp_path):
    p = tmp_path / "real.parquet"
    pq.write_table(pa.table({"qw": [1.0], "qx": [0.0], "qy": [0.0], "qz": [0.0]}), p)
    f = write(tmp_path, "fake.csv", p.read_bytes())
    check_failure(tmp_path, ["convert", f, "--to", "matrix"], 1, f, "Parquet", "--input-format parquet")
    res = run_cli("convert", f, "--to", "matrix", "--input-format", "parquet")
    assert res.code == 0 and res.out.decode().splitlines()[1] == "1,0,0,0,1,0,0,0,1"
    g = write(tmp_path, "fake.parquet", GOOD)
    check_failure(tmp_path, ["convert", g, "--to", "matrix"], 1, g, "not a readable Parquet file")


def test_gzip_named_csv(tmp_path):
    f = write(tmp_path, "packed.csv", gzip.compress(GOOD.encode()))
    check_failure(tmp_path, ["convert", f, "--to", "matrix"], 1, f, "gzip", ".gz")


@pytest.mark.parametrize("cut", [0.5, 0.9, -1, -8])
def test_truncated_parquet(tmp_path, cut):
    n = 3000
    p = tmp_path / "whole.parquet"
    pq.write_table(pa.table({"t": np.arange(n) * 0.01, "qw": np.ones(n), "qx": np.zeros(n), "qy": np.zeros(n),
                             "qz": np.zeros(n)}), p, row_group_size=500)
    data = p.read_bytes()
    k = int(len(data) * cut) if cut > 0 else len(data) + cut
    f = write(tmp_path, "cut.parquet", data[:k])
    check_failure(tmp_path, ["convert", f, "--to", "matrix"], 1, f, "Parquet", ext=".parquet")
    assert_clean_error(run_cli("info", f), 1, "Parquet")


@pytest.mark.parametrize("damage", ["column chunks", "created_by"])
def test_corrupted_parquet_data_page(tmp_path, damage):
    n = 3000
    p = tmp_path / "whole.parquet"
    pq.write_table(pa.table({"qw": np.ones(n), "qx": np.zeros(n), "qy": np.zeros(n), "qz": np.zeros(n)}),
                   p, compression="snappy")
    data = bytearray(p.read_bytes())
    if damage == "column chunks":  # scribble over the data pages, keep the footer
        for i in range(20, len(data) // 2, 37):
            data[i] ^= 0x5A
    else:  # a harmless one: a letter of the writer's name in the footer
        i = data.rindex(b"parquet-cpp")
        data[i] = ord("P")
    f = write(tmp_path, "bad.parquet", bytes(data))
    res = run_cli("convert", f, "--to", "matrix", "-o", tmp_path / "o.parquet")
    assert "Traceback" not in res.err and "internal error" not in res.err, res.err
    if res.code == 0:
        # read, so the damage must have been harmless: every row the identity, as written
        got = pq.read_table(tmp_path / "o.parquet")
        assert got.num_rows == n
        m = np.column_stack([got.column(c).to_numpy() for c in got.column_names]).reshape(n, 3, 3)
        assert np.array_equal(m, np.broadcast_to(np.eye(3), (n, 3, 3))), m[np.any(m != np.eye(3), axis=(1, 2))][:3]
    else:
        assert_clean_error(res, 1, f, "Parquet")
        assert not (tmp_path / "o.parquet").exists()
    if damage == "created_by":
        assert res.code == 0, res.err  # harmless damage is read


def test_truncated_gzip(tmp_path):
    body = QHDR + "".join(f"{i},1,0,0,0\n" for i in range(30000))
    data = gzip.compress(body.encode())
    f = write(tmp_path, "cut.csv.gz", data[: len(data) // 2])
    check_failure(tmp_path, ["convert", f, "--to", "matrix"], 1, f, "truncated")
    g = write(tmp_path, "cut2.csv.gz", data[:-4])  # the trailer's length field missing
    check_failure(tmp_path, ["convert", g, "--to", "matrix"], 1, g)
    h = write(tmp_path, "notgz.csv.gz", GOOD)
    check_failure(tmp_path, ["convert", h, "--to", "matrix"], 1, h)


def test_mixed_line_ends(tmp_path):
    f = write(tmp_path, "in.csv", "\ufefft,qw,qx,qy,qz\r\n0,1,0,0,0\n1,0,1,0,0\r\n2,0,0,1,0\n\n3,0,0,0,1\r\n")
    res = run_cli("convert", f, "--to", "quat:xyzw")
    assert res.code == 0, res.err
    assert res.out.decode().splitlines() == ["t,qx,qy,qz,qw", "0,0,0,0,1", "1,1,0,0,0", "2,0,1,0,0", "3,0,0,1,0"]


def test_old_mac_line_ends_are_read(tmp_path):
    """CR-only line ends (old Mac exporters) are read as line ends, above the chunk floor too.

    Planted bug: without streams.cr_only_lines the file was one header line (exit 1), and this
    test's exit-0 branch (the only one now) never ran."""
    rng = np.random.default_rng(365)
    q = rng.normal(size=(3000, 4))
    body = "t,qw,qx,qy,qz\n" + "".join(f"{i},{a!r},{b!r},{c!r},{d!r}\n" for i, (a, b, c, d) in enumerate(q.tolist()))
    f = write(tmp_path, "in.csv", body.replace("\n", "\r"))
    for extra in ([], ["--chunk-rows", "1024"]):
        out = tmp_path / f"o{len(extra)}.csv"
        res = run_cli("convert", f, "--to", "matrix", "-o", out, "-q", *extra)
        assert res.code == 0 and res.err == "", res.err
        lines = out.read_text().splitlines()
        assert lines[0] == "t,r11,r12,r13,r21,r22,r23,r31,r32,r33", lines[0]
        got = np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])
        want = Rotation.from_quat(q, scalar_first=True).as_matrix().reshape(-1, 9)
        assert np.array_equal(got[:, 0], np.arange(3000))
        np.testing.assert_allclose(got[:, 1:], want, rtol=0, atol=1e-15)
    res = run_cli("info", f)
    assert res.code == 0 and "rows: 3000" in res.out.decode() and "CR only" in res.out.decode()


def test_ten_megabyte_single_line(tmp_path):
    big = "x" * (10 << 20)
    f = write(tmp_path, "in.csv", f"t,note,qw,qx,qy,qz\n0,{big},1,0,0,0\n1,short,0,1,0,0\n")
    out = tmp_path / "o.csv"
    res = run_cli("convert", f, "--to", "quat:xyzw", "-o", out)
    assert res.code == 0, res.err[:500]
    lines = out.read_text().splitlines()
    assert lines[0] == "t,note,qx,qy,qz,qw" and lines[1] == f"0,{big},0,0,0,1" and lines[2] == "1,short,1,0,0,0"


def test_ten_megabyte_file_without_a_line_end(tmp_path):
    f = write(tmp_path, "in.csv", b"1" * (10 << 20))
    res = check_failure(tmp_path, ["convert", f, "--to", "matrix"], 1, f)
    assert len(res.err) < 2000  # the error names the file, not 10 MB of it


def test_twenty_megabyte_header_line(tmp_path):
    f = write(tmp_path, "in.csv", "a" * (20 << 20) + "\n1\n")
    check_failure(tmp_path, ["convert", f, "--to", "matrix"], 1, f, "no line end")


def test_missing_input_and_bad_output_places(tmp_path):
    check_failure(tmp_path, ["convert", tmp_path / "nope.csv", "--to", "matrix"], 1, "nope.csv", "no such file")
    f = write(tmp_path, "in.csv", GOOD)
    res = run_cli("convert", f, "--to", "matrix", "-o", tmp_path / "no" / "dir" / "o.csv")
    assert_clean_error(res, 1, "does not exist")
    res = run_cli("convert", f, "--to", "matrix", "-o", f, "--overwrite")
    assert_clean_error(res, 2, "is the input file")
    assert open(f).read() == GOOD
    old = tmp_path / "exists.csv"
    old.write_bytes(PRECIOUS)
    assert_clean_error(run_cli("convert", f, "--to", "matrix", "-o", old), 2, "exists", "--overwrite")
    assert old.read_bytes() == PRECIOUS
    # -o naming a folder writes FOLDER/in.csv (rotcli.datasets): here that is the input itself
    res = run_cli("convert", f, "--to", "matrix", "-o", tmp_path)
    assert_clean_error(res, 2, "is the input file")
    assert open(f).read() == GOOD


def test_parquet_to_terminal_is_refused(tmp_path, monkeypatch):
    f = write(tmp_path, "in.csv", GOOD)
    import rotcli.io.writer as writer

    monkeypatch.setattr(writer, "_isatty", lambda s: True)
    assert_clean_error(run_cli("convert", f, "--to", "matrix", "--output-format", "parquet"), 2, "terminal")


# ----------------------------------------------------------------- specs and options
@pytest.mark.parametrize("spec,fragment", [
    ("eulr:xyz", "eulr"), ("euler:xxz", "neighbouring axes"), ("quat:wzyx", "wzyx"), ("euler:XYz", "XYz"),
    ("euler:xyz:grad", "grad"), ("", "spec"), ("matrix:diag", "diag"), ("6d:deg", "6d"),
])
def test_unknown_spec_strings(tmp_path, spec, fragment):
    f = write(tmp_path, "in.csv", GOOD)
    check_failure(tmp_path, ["convert", f, "--to", spec], 2, "--to", fragment)
    check_failure(tmp_path, ["convert", f, "--from", spec, "-c", "qw,qx,qy,qz", "--to", "quat"], 2, "--from")


@pytest.mark.parametrize("opts,mentions", [
    (["--precision", "quad"], ["--precision", "quad"]),
    (["--sign", "up"], ["--sign"]),
    (["--chunk-rows", "0"], ["--chunk-rows"]),
    (["--chunk-rows", "x"], ["--chunk-rows"]),
    (["--skip-rows", "-1"], ["--skip-rows"]),
    (["--float-format", "%d"], ["--float-format", "%d"]),
    (["--float-format", "%.3f%%"], ["--float-format"]),
    (["--float-format", "x%.3f"], ["--float-format"]),
    (["--float-format", ",.2f"], ["--float-format"]),
    (["--float-format", "%s"], ["--float-format"]),
    (["--delimiter", "ab"], ["--delimiter", "ab"]),
    (["--input-format", "xls"], ["--input-format"]),
    (["--output-format", "xls"], ["--output-format"]),
    (["--comment", ""], ["--comment"]),
    (["--device", "9:9"], ["--device", "9:9"]),
    (["--device", "no-such-device-name"], ["--device"]),
    (["--out-columns", "a,b"], ["--out-columns", "9 columns"]),
    (["--out-columns", "a,,c"], ["--out-columns", "empty"]),
    (["-c", "qw,qx,qy,qz"], ["--from"]),
    (["--no-such-option"], ["--no-such-option"]),
])
def test_invalid_option_values(tmp_path, opts, mentions):
    f = write(tmp_path, "in.csv", GOOD)
    check_failure(tmp_path, ["convert", f, "--to", "matrix", *opts], 2, *mentions)


def test_missing_required_option_and_argument(tmp_path):
    f = write(tmp_path, "in.csv", GOOD)
    check_failure(tmp_path, ["convert", f], 2, "--to")
    assert_clean_error(run_cli("convert", "--to", "matrix"), 2, "INPUT")
    assert_clean_error(run_cli("nosuchcommand"), 2, "nosuchcommand")


def test_skip_rows_beyond_the_file(tmp_path):
    f = write(tmp_path, "in.csv", GOOD)
    check_failure(tmp_path, ["convert", f, "--to", "matrix", "--skip-rows", "100"], 1, "--skip-rows")


def test_ragged_rows_name_the_delimiter(tmp_path):
    f = write(tmp_path, "in.csv", QHDR + "0,1,0,0,0\n1,1,0,0\n")
    check_failure(tmp_path, ["convert", f, "--to", "matrix"], 1, f, "fields")


def test_debug_shows_the_traceback(tmp_path):
    f = write(tmp_path, "in.csv", b"")
    with pytest.raises(Exception, match="empty"):
        main(["--debug", "convert", f, "--to", "matrix"])
