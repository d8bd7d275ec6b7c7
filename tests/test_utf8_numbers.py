"""Cells that are not UTF-8 (issue 29: the columns read as numbers are checked only where
their parse fails, rotcli/io/utf8cells.py): still one error naming the row, the column and
the byte, the message the reader gave when it checked every column first; text columns
are still checked as they are read."""

from __future__ import annotations

import pytest

from clirun import run

N = 2000  # rows: a bad cell in the second chunk of --chunk-rows 1500, above the 1,024 floor


def _csv(tmp_path, bad_col: str, cell: bytes, row: int):
    lines = [b"t,qw,qx,qy,qz,label"]
    for i in range(N):
        cells = [b"%d" % i, b"1", b"0", b"0", b"0", b"ok"]
        if i + 1 == row:
            cells[["t", "qw", "qx", "qy", "qz", "label"].index(bad_col)] = cell
        lines.append(b",".join(cells))
    path = tmp_path / "in.csv"
    path.write_bytes(b"\n".join(lines) + b"\n")
    return path


@pytest.mark.parametrize("col,cell", [("qx", b"\xff"), ("qx", b"1.5\xff"), ("qy", b"\xa00.5"),
                                      ("qz", b" \xe9 "), ("label", b"caf\xe9")])
def test_bad_utf8_named(tmp_path, col, cell):
    """The oracle is the message written out here (row 1,700 is line 1,701: one header line).
    Planted bug: _numeric re-raising the parse error without check_utf8 fails the number
    columns' cases ('is not a number' instead of 'not UTF-8 text')."""
    path = _csv(tmp_path, col, cell, 1700)
    r = run(["convert", str(path), "-o", str(tmp_path / "o.csv"), "--from", "quat", "-c", "qw,qx,qy,qz",
             "--to", "matrix", "--chunk-rows", "1500", "-q"])
    assert r.code == 1
    bad = next(b for b in cell if b >= 0x80)
    assert r.error_lines == [
        f"Error: {path}: data row 1700 (line 1701), column {col!r}: not UTF-8 text (byte 0x{bad:02x} at "
        f"{repr(cell)}); save the file as UTF-8 (iconv -f LATIN1 -t UTF-8)"], r.err
    assert not (tmp_path / "o.csv").exists()


def test_valid_numbers_unchanged(tmp_path):
    """A clean file converts, and its number columns are numbers (a UTF-8 'é' in a text
    column passes through).  Planted bug: text columns left unchecked too (the lazy check
    applied to every column) fails test_bad_utf8_named's label case."""
    path = _csv(tmp_path, "label", "é".encode(), 10)
    r = run(["convert", str(path), "-o", "-", "--from", "quat", "-c", "qw,qx,qy,qz", "--to", "matrix",
             "--chunk-rows", "1500", "-q"])
    assert r.code == 0, r.err
    lines = r.out.splitlines()
    assert len(lines) == N + 1 and lines[10].endswith(",é".encode()) and lines[1] == b"0,1,0,0,0,1,0,0,0,1,ok"
