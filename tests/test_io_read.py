"""Text input details: BOM, CRLF, quotes, trailing delimiters, comments, blank lines, .gz, stdin."""

from __future__ import annotations

import gzip
import io
import sys

import numpy as np
import pytest

from rotcli.errors import RotcliError, RotcliUsageError
from rotcli.io import ReadOptions, open_table


def _read(tmp_path, text, name="t.csv", numeric=(), mode="w", **kw):
    p = tmp_path / name
    if isinstance(text, bytes):
        p.write_bytes(text)
    else:
        p.write_text(text)
    with open_table(str(p), ReadOptions(**kw)) as src:
        return src.columns, src.read_all(numeric=numeric), src


def test_bom_crlf_quotes_blank_lines(tmp_path):
    data = b'\xef\xbb\xbf"t","label",qw\r\n1,"a,b",1.5\r\n2,"say ""hi""",\r\n\r\n\r\n'
    cols, t, _ = _read(tmp_path, data, numeric=["qw"])
    assert cols == ["t", "label", "qw"]
    assert t.column("label").to_pylist() == ["a,b", 'say "hi"']
    q = t.column("qw").to_numpy()
    assert q[0] == 1.5 and np.isnan(q[1])


def test_trailing_delimiter_on_every_line(tmp_path):
    cols, t, src = _read(tmp_path, "a\tb\t\r\n1\t2\t\r\n3\t4\t\r\n", name="t.tsv")
    assert cols == ["a", "b"] and src.header.trailing_empty
    assert t.column("b").to_pylist() == ["2", "4"]
    cols, t, _ = _read(tmp_path, "a,b\n1,2,\n3,4,\n")  # only the data lines have it
    assert cols == ["a", "b"] and t.num_rows == 2


@pytest.mark.parametrize("delim,sep", [(",", ","), ("\t", "\t"), (";", ";"), ("whitespace", "  ")])
def test_delimiter_sniffed(tmp_path, delim, sep):
    text = sep.join(["t", "qw", "qx"]) + "\n" + sep.join(["0.5", "1", "0"]) + "\n" + sep.join(["1.5", "0", "1"]) + "\n"
    cols, t, src = _read(tmp_path, text, name="t.dat")
    assert cols == ["t", "qw", "qx"]
    assert src.header.delimiter == delim
    assert t.column("t").to_pylist() == ["0.5", "1.5"]


def test_whitespace_aligned_columns(tmp_path):
    text = "  t     x\n   0.5   1.25 \n  10.0  -2\n"
    cols, t, _ = _read(tmp_path, text, name="t.txt", numeric=["t", "x"])
    assert cols == ["t", "x"]
    assert t.column("x").to_pylist() == [1.25, -2.0]


def test_comment_prefix_anywhere_and_multichar(tmp_path):
    text = "// header\n// more\na,b\n1,2\n// in the middle\n3,4\n"
    cols, t, _ = _read(tmp_path, text, comment="//")
    assert cols == ["a", "b"] and t.column("a").to_pylist() == ["1", "3"]
    cols, t, _ = _read(tmp_path, "x;y\n#c\n1;2\n", comment="#")
    assert t.num_rows == 1


def test_skip_rows_and_no_header(tmp_path):
    text = "junk line\nmore junk, with, commas, here\na,b\n1,2\n"
    cols, t, _ = _read(tmp_path, text, skip_rows=2)
    assert cols == ["a", "b"] and t.num_rows == 1
    cols, t, _ = _read(tmp_path, "1,2\n3,4\n", no_header=True)
    assert cols == ["0", "1"] and t.column("0").to_pylist() == ["1", "3"]
    cols, t, src = _read(tmp_path, "1.5 2.5\n3 4\n", name="k.txt")  # numbers first: no header
    assert cols == ["0", "1"] and t.num_rows == 2 and src.header.no_header
    cols, t, _ = _read(tmp_path, "0,1\n3,4\n")  # integer names are a header (rotcli's own output)
    assert cols == ["0", "1"] and t.num_rows == 1


def test_gz_and_chunks_and_row_numbers_in_errors(tmp_path):
    lines = ["t,qw"] + [f"{i},{i * 0.5}" for i in range(1000)]
    lines[701] = "700,abc"
    p = tmp_path / "big.csv.gz"
    with gzip.open(p, "wt") as f:
        f.write("\n".join(lines) + "\n")
    with open_table(str(p), ReadOptions(chunk_rows=300)) as src:
        assert src.format == "csv"
        sizes = []
        with pytest.raises(RotcliError, match=r"big.csv.gz: data row 701 \(line 702\), column 'qw': 'abc' is not a number"):
            for b in src.batches(numeric=["qw"]):
                sizes.append(b.num_rows)
    assert sizes == [300, 300]


def test_na_tokens_and_spaces_become_nan(tmp_path):
    cols, t, _ = _read(tmp_path, "a\n 1.5\nNA\nnan\n\"\"\n-inf\n", numeric=["a"])
    a = t.column("a").to_numpy()
    assert a[0] == 1.5 and np.isnan(a[1:4]).all() and a[4] == -np.inf


def test_stdin_is_csv_and_parquet_on_stdin(tmp_path, monkeypatch):
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(b"a b\n1 2\n")))
    with open_table("-", ReadOptions()) as src:
        assert src.name == "<stdin>" and src.format == "csv" and src.columns == ["a", "b"]
        assert src.read_all().num_rows == 1
    import pyarrow as pa
    import pyarrow.parquet as pq

    buf = io.BytesIO()
    pq.write_table(pa.table({"x": [1.0, 2.0]}), buf)
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(buf.getvalue())))
    with open_table("-", ReadOptions(format="parquet")) as src:
        assert src.read_all(numeric=["x"]).column("x").to_pylist() == [1.0, 2.0]


def test_parquet_chunks_and_native_types(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    p = tmp_path / "t.parquet"
    pq.write_table(pa.table({"t": pa.array(range(10), pa.int64()), "s": [str(i) for i in range(10)],
                             "q": pa.array(np.arange(10.0), pa.float32())}), p, row_group_size=3)
    with open_table(str(p), ReadOptions(chunk_rows=4)) as src:
        parts = list(src.batches(numeric=["q"]))
    assert [b.num_rows for b in parts] == [4, 4, 2]
    assert parts[0].column("t").type == pa.int64() and parts[0].column("q").type == pa.float64()
    # an unknown extension holding Parquet is read as Parquet
    (tmp_path / "t.bin").write_bytes(p.read_bytes())
    with open_table(str(tmp_path / "t.bin"), ReadOptions()) as src:
        assert src.format == "parquet"


def test_errors_are_one_line_for_people(tmp_path):
    with pytest.raises(RotcliError, match="no such file"):
        open_table(str(tmp_path / "missing.csv"), ReadOptions())
    (tmp_path / "e.csv").write_text("")
    with pytest.raises(RotcliError, match="empty"):
        open_table(str(tmp_path / "e.csv"), ReadOptions())
    (tmp_path / "r.csv").write_text("a,b\n1,2\n1,2,3,4\n")
    with open_table(str(tmp_path / "r.csv"), ReadOptions()) as src, \
            pytest.raises(RotcliError, match=r"r.csv: data row 2 \(line 3\) has 4 fields where the header has 2"):
        src.read_all()
    with pytest.raises(RotcliUsageError, match="--delimiter"):
        open_table(str(tmp_path / "r.csv"), ReadOptions(delimiter="ab"))
    with pytest.raises(RotcliUsageError, match="--input-format"):
        open_table(str(tmp_path / "r.csv"), ReadOptions(format="xlsx"))
