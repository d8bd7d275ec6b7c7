"""Issue 12 (part B): text edge cases and error messages.

Quoted cells holding newlines (also across the reader's 1 MB blocks and in the header),
quoted blanks in whitespace-separated text, comment prefixes inside quoted cells, invalid
UTF-8 (an error naming the row and column, never U+FFFD), nested Parquet columns to text,
and error lines that are short, name the data row, the line and the column, and hold no
Python reprs.  Outputs are read back with Python's csv module, not with rotcli.
"""

from __future__ import annotations

import csv
import gzip
import io

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from clirun import run
from test_hostile_cli import assert_clean_error, check_failure, leftovers, write

CONVERT = ["--from", "quat", "-c", "qw,qx,qy,qz", "--to", "quat", "-q"]


def read_back(data: bytes):
    return list(csv.reader(io.StringIO(data.decode("utf-8"), newline="")))


def _quoted_newline_file(n=150_000):
    """n rows; every third 'note' cell is quoted and holds newlines, a comma, quotes and '#'."""
    notes = []
    lines = ['t,qw,qx,qy,qz,"note\nsecond line"\n']
    for i in range(n):
        if i % 3 == 0:
            note = f'row {i}\n# not a comment, "quoted"\nend'
            cell = '"' + note.replace('"', '""') + '"'
        else:
            note = cell = f"plain {i}"
        notes.append(note)
        lines.append(f"{i * 0.01!r},1,0,0,0,{cell}\n")
    return "".join(lines).encode(), notes


@pytest.fixture(scope="module")
def quoted_file(tmp_path_factory):
    data, notes = _quoted_newline_file()
    p = tmp_path_factory.mktemp("q") / "quoted.csv"
    p.write_bytes(data)
    assert len(data) > 3 * (1 << 20)  # several of the reader's blocks
    return p, notes


@pytest.mark.parametrize("extra", [[], ["--comment", "#"]])
def test_quoted_newlines_across_read_blocks(quoted_file, extra):
    p, notes = quoted_file
    r = run(["convert", p, *CONVERT, *extra])
    assert r.code == 0, r.err
    rows = read_back(r.out)
    assert rows[0] == ["t", "qw", "qx", "qy", "qz", "note\nsecond line"]  # the quoted header name
    assert len(rows) == 1 + len(notes)
    assert [row[5] for row in rows[1:]] == notes


def test_quoted_newlines_through_gzip_and_stdin(tmp_path):
    data, notes = _quoted_newline_file(3000)
    gz = tmp_path / "q.csv.gz"
    gz.write_bytes(gzip.compress(data))
    for args, stdin in (([gz], b""), (["-"], data)):
        r = run(["convert", *args, *CONVERT, "--comment", "#"], stdin=stdin)
        assert r.code == 0, r.err
        assert [row[5] for row in read_back(r.out)[1:]] == notes


def test_comment_prefix_inside_a_quoted_cell_is_data(tmp_path):
    f = write(tmp_path, "c.csv", 't,qw,qx,qy,qz,note\n# a real comment\n0,1,0,0,0,"first\n# inside\nlast"\n'
                                 '  # another comment\n1,1,0,0,0,"#also data"\n')
    r = run(["convert", f, *CONVERT, "--comment", "#"])
    assert r.code == 0, r.err
    rows = read_back(r.out)
    assert [row[5] for row in rows[1:]] == ["first\n# inside\nlast", "#also data"]


def test_whitespace_text_keeps_quoted_cells_exactly(tmp_path):
    f = write(tmp_path, "w.txt", 't   qw qx qy qz\tlabel\n0  1 0 0 0   "a  b\tc"\n'
                                 '1\t1 0 0 0 plain\n2 1 0 0 0 "x\ny  z"\n')
    r = run(["convert", f, *CONVERT])
    assert r.code == 0, r.err
    rows = read_back(r.out)
    assert rows[0][-1] == "label"
    assert [row[-1] for row in rows[1:]] == ["a  b\tc", "plain", "x\ny  z"]


def test_whitespace_text_with_quoted_cells_across_blocks(tmp_path):
    body = "".join(f'{i} 1 0 0 0 "cell  {i}\t end"\n' if i % 2 else f"{i}   1 0 0 0   p{i}\n"
                   for i in range(60_000))
    f = write(tmp_path, "big.txt", "t qw qx qy qz label\n" + body)
    r = run(["convert", f, *CONVERT])
    assert r.code == 0, r.err
    labels = [row[-1] for row in read_back(r.out)[1:]]
    assert labels == [f"cell  {i}\t end" if i % 2 else f"p{i}" for i in range(60_000)]


def test_quoted_header_name_with_a_quoted_header_on_whitespace_text(tmp_path):
    f = write(tmp_path, "h.txt", 't qw qx qy qz "my  label"\n0 1 0 0 0 a\n1 1 0 0 0 b\n')
    r = run(["convert", f, *CONVERT])
    assert r.code == 0, r.err
    assert read_back(r.out)[0][-1] == "my  label"


def test_invalid_utf8_in_a_cell_names_the_row_and_column(tmp_path):
    f = write(tmp_path, "u.csv", b"t,qw,qx,qy,qz,name\n0,1,0,0,0,ok\n1,1,0,0,0,caf\xe9\n")
    res = check_failure(tmp_path, ["convert", f, *CONVERT], 1, "data row 2 (line 3)", "column 'name'",
                        "not UTF-8", "0xe9")
    assert "\ufffd" not in res.err


def test_invalid_utf8_in_a_later_chunk_names_the_row_in_the_file(tmp_path):
    body = b"".join(b"%d,1,0,0,0,ok\n" % i for i in range(5000)) + b"5000,1,0,0,0,\xff\xfe\n"
    f = write(tmp_path, "u.csv", b"t,qw,qx,qy,qz,name\n" + body)
    check_failure(tmp_path, ["convert", f, *CONVERT, "--chunk-rows", "1024"], 1,
                  "data row 5001 (line 5002)", "column 'name'")


def test_invalid_utf8_in_the_header_names_the_line_and_column(tmp_path):
    f = write(tmp_path, "h.csv", b"t,qw,qx,qy,qz,n\xe9me\n0,1,0,0,0,a\n1,1,0,0,0,b\n")
    res = check_failure(tmp_path, ["convert", f, *CONVERT], 1, "line 1 (the header), column 6", "not UTF-8")
    assert "\ufffd" not in res.err
    # also when the header is taken from the file without -c
    res = run(["info", f])
    assert_clean_error(res, 1, "column 6")


def test_valid_utf8_passes_through_byte_for_byte(tmp_path):
    raw = "t,qw,qx,qy,qz,nâme\n0,1,0,0,0,café ☃\n1,1,0,0,0,日本\n".encode()
    f = write(tmp_path, "ok.csv", raw)
    r = run(["convert", f, *CONVERT])
    assert r.code == 0, r.err
    rows = read_back(r.out)
    assert rows[0][-1] == "nâme" and [x[-1] for x in rows[1:]] == ["café ☃", "日本"]


@pytest.fixture
def nested_parquet(tmp_path):
    t = pa.table({"t": [0.0, 1.0], "qw": [1.0, 1.0], "qx": [0.0, 0.0], "qy": [0.0, 0.0], "qz": [0.0, 0.0],
                  "tags": [[1, 2], [3]], "meta": [{"a": 1, "b": "x"}, {"a": 2, "b": "y"}]})
    p = tmp_path / "nested.parquet"
    pq.write_table(t, p)
    return p


@pytest.mark.parametrize("verb", [["convert", "--to", "matrix"], ["resample", "--time", "t", "--rate", "2"]])
def test_nested_parquet_columns_to_text_are_refused_before_writing(tmp_path, nested_parquet, verb):
    res = run([verb[0], nested_parquet, *verb[1:], "-q"])  # to stdout: not even a header
    assert_clean_error(res, 1, "column 'tags'", "list", "Parquet")
    assert res.out == b""
    check_failure(tmp_path, [verb[0], nested_parquet, *verb[1:], "-q"], 1, "column 'tags'")
    ok = run([verb[0], nested_parquet, *verb[1:], "-q", "-o", tmp_path / "out.parquet"])
    assert ok.code == 0, ok.err
    back = pq.read_table(tmp_path / "out.parquet")
    assert back.column("meta").to_pylist()[0] == {"a": 1, "b": "x"}
    assert leftovers(tmp_path) == []


def test_ragged_row_300001_names_the_data_row_and_line(tmp_path):
    n = 300_005
    lines = [f"{i},1,0,0,0\n" for i in range(n)]
    lines[300_000] = "300000,1,0,0\n"
    f = write(tmp_path, "rag.csv", "t,qw,qx,qy,qz\n" + "".join(lines))
    res = check_failure(tmp_path, ["convert", f, *CONVERT], 1, "data row 300001 (line 300002)",
                        "has 4 fields where the header has 5", "'300000,1,0,0'")
    assert "Row #" not in res.err


def test_ragged_row_after_a_blank_line_names_the_data_row_and_its_own_line(tmp_path):
    f = write(tmp_path, "rag.csv", "t,qw,qx,qy,qz\n0,1,0,0,0\n\n1,1,0,0,0\n2,1,0\n")
    check_failure(tmp_path, ["convert", f, *CONVERT], 1, "data row 3 (line 5) has 3 fields")


def test_a_bad_cell_after_a_blank_line_names_the_data_row_only(tmp_path):
    f = write(tmp_path, "bad.csv", "t,qw,qx,qy,qz\n0,1,0,0,0\n\n1,1,zz,0,0\n")
    res = check_failure(tmp_path, ["convert", f, *CONVERT], 1, "data row 2, column 'qx'")
    assert "line" not in res.error_lines[0].split("column")[0]  # its line is not known exactly


def test_error_lines_are_short_and_name_row_line_and_column(tmp_path):
    long_cell = "z" * 5000
    f = write(tmp_path, "long.csv", f"t,qw,qx,qy,qz\n0,1,0,0,0\n1,1,{long_cell},0,0\n")
    res = check_failure(tmp_path, ["convert", f, *CONVERT], 1, "data row 2 (line 3)", "column 'qx'", "...")
    assert len(res.error_lines[0]) <= 320
    long_name = "q" * 3000
    f = write(tmp_path, "longname.csv", f"t,{long_name}\n0,1\n")
    res = run(["convert", f, "--from", "quat", "-c", f"{long_name},a,b,c", "--to", "matrix"])
    assert res.code in (1, 2) and len(res.error_lines) == 1 and len(res.error_lines[0]) <= 320


def test_no_python_reprs_in_messages(tmp_path):
    f = write(tmp_path, "in.csv", "t,qw,qx,qy,qz\n0.0,1,0,0,0\n1.0,1,0,0,0\n")
    for args in (["--rate", "10", "--start", "-1"], ["--rate", "10", "--start", "nan"],
                 ["--rate", "10", "--end", "0.5", "--start", "0.7"]):
        res = run(["resample", f, "--time", "t", "-q", *args])
        assert res.code in (1, 2) and len(res.error_lines) == 1, res.err
        for bad in ("np.float64", "np.int64", "=)", "(extrapolate", "(sort=", "(dedupe="):
            assert bad not in res.err, res.err
    unsorted = write(tmp_path, "u.csv", "t,qw,qx,qy,qz\n1.0,1,0,0,0\n0.0,1,0,0,0\n")
    res = run(["resample", unsorted, "--time", "t", "--rate", "10", "-q"])
    assert res.code == 1 and "use --sort to sort them" in res.err and "sort=" not in res.err


def test_arrow_column_numbers_are_never_shown():
    from rotcli.io.reader import TableSource

    class _H:
        names = ["t", "qw", "label"]
        delimiter = ","
        trailing_empty = False

    src = TableSource.__new__(TableSource)
    src.name, src.header, src._bad_row = "x.csv", _H(), None
    err = src._parse_error(pa.ArrowInvalid("In CSV column #2: CSV conversion error to string: invalid UTF8 data"))
    assert "#2" not in str(err) and "column 'label'" in str(err)


def test_no_u_fffd_is_ever_written(tmp_path):
    rng = np.random.default_rng(0)
    for k in range(20):
        cell = bytes(rng.integers(0x80, 0x100, size=3).tolist())
        f = write(tmp_path, f"r{k}.csv", b"t,qw,qx,qy,qz,x\n0,1,0,0,0," + cell + b"\n")
        r = run(["convert", f, *CONVERT])
        if r.code == 0:
            assert r.out.endswith(cell + b"\n")  # kept byte for byte (valid UTF-8 by chance)
        else:
            assert_clean_error(r, 1, "data row 1 (line 2)", "column 'x'")
        assert "\ufffd".encode() not in r.out


def test_line_stream_never_cuts_inside_a_quoted_cell(monkeypatch):
    """Blocks of 16 bytes: quoted cells longer than a block, '""' pairs and '#' lines inside."""
    from rotcli.io import streams
    from rotcli.io.quoting import last_line_end, line_ends

    monkeypatch.setattr(streams, "BLOCK", 16)
    cells = ['"a\n# b\n""c""\n' + "x" * 40 + '"', "plain", '"#"', '"""\n"""', '5"']
    body = "".join(f"{i},{c}\n# drop me\n" for i, c in enumerate(cells)).encode()
    seen = []

    def transform(block):
        seen.append(block)
        return streams.make_transform("#", False)(block)

    out = streams.LineStream(b"", __import__("io").BytesIO(body), transform).read()
    assert out == "".join(f"{i},{c}\n" for i, c in enumerate(cells)).encode()
    assert all(b.replace(b'5"', b'').count(b'"') % 2 == 0 for b in seen), seen  # blocks end outside quotes
    # the helpers on their own
    assert line_ends(b'a,"x\ny"\nb\n') == [8, 10]
    assert line_ends(b'a,"x\ny') == [] and last_line_end(b'a\nb,"x\ny') == 2
    assert line_ends(b'a,"x""') == []  # the closing quote may be half of a '""' pair
    assert line_ends(b'5"\n6"\n') == [3, 6]  # a quote inside a field is a character
