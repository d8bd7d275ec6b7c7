"""Issue 29: text output formatted in row ranges on every core (rotcli.io.textpieces) is
byte-identical to one pyarrow call on the whole batch, writes the pieces in order with the
header once, and still leaves no partial file on an error or Ctrl-C."""

from __future__ import annotations

import csv
import gzip
import io
import math
import threading

import numpy as np
import pyarrow as pa
import pyarrow.csv as pcsv
import pytest

from clirun import run
from test_hostile_cli import leftovers

from rotcli.errors import RotcliError
from rotcli.io import WriteOptions, open_output
from rotcli.io import textpieces, writer
from rotcli.io.textpieces import MAX_PIECE_ROWS, MIN_PIECE_ROWS, PieceWriter, piece_bounds

N = 3 * MIN_PIECE_ROWS + 7  # above the split threshold for 1, 2 and 3 pieces
HOSTILE = ['plain', 'a,b', 'say "hi"', 'two\nlines', 'cr\rhere', 'tab\there', '', None, 'ünïcødé ✓',
           '""', ',', '"', 'x' * 300, '\r\n', ' lead', 'semi;colon']


def hostile_table(n=N, seed=0, text=True):
    rng = np.random.default_rng(seed)
    f = rng.standard_normal(n) * 10.0 ** rng.integers(-300, 300, n)
    special = [np.nan, np.inf, -np.inf, -0.0, 0.0, 5e-324, 1.7976931348623157e308, 1e16, 4.615548364395039e-6,
               0.1, 1.0, 123456789012345678.0]
    f[: len(special)] = special
    f[rng.integers(0, n, 500)] = np.nan
    g = rng.uniform(-1, 1, n)
    ints = rng.integers(-(2 ** 63), 2 ** 63 - 1, n, dtype=np.int64)
    ints[:3] = [2 ** 63 - 1, -(2 ** 63), 0]
    imask = np.zeros(n, bool)
    imask[rng.integers(0, n, 300)] = True
    cols = {"f": pa.array(f), "g": pa.array(g, mask=rng.random(n) < 0.01),
            "i": pa.array(ints, mask=imask), "f32": pa.array(g.astype(np.float32))}
    if text:
        cols["s"] = pa.array([HOSTILE[k] for k in rng.integers(0, len(HOSTILE), n)], type=pa.string())
    return pa.table(cols)


def sink_bytes(tmp_path, batches, pieces, monkeypatch, name="o.csv", **wopts):
    """The sink's bytes on ``pieces`` threads; pieces=1: one call on each whole batch."""
    monkeypatch.setattr(writer, "TEXT_PIECES", pieces)
    monkeypatch.setattr(textpieces, "MAX_PIECE_ROWS", 10 ** 9 if pieces == 1 else MAX_PIECE_ROWS)
    p = tmp_path / f"{pieces}_{name}"
    with open_output(str(p), WriteOptions(overwrite=True, **wopts)) as sink:
        for b in batches:
            sink.write(b)
    data = p.read_bytes()
    return gzip.decompress(data) if name.endswith(".gz") else data


def test_piece_bounds_cover_the_rows_in_order():
    for rows in [0, 1, MIN_PIECE_ROWS - 1, 2 * MIN_PIECE_ROWS, N, 262144, 262147]:
        for k in [1, 2, 3, 16]:
            b = piece_bounds(rows, k)
            assert sum(n for _, n in b) == rows and [s for s, _ in b] == list(np.cumsum([0] + [n for _, n in b])[:-1])
            assert len(b) == max(1, min(k, rows // MIN_PIECE_ROWS), -(-rows // MAX_PIECE_ROWS))
            assert max(n for _, n in b) <= MAX_PIECE_ROWS
    assert piece_bounds(N, 3) != piece_bounds(N, 2)


def test_numbers_only_pieces_match_one_pyarrow_call(tmp_path, monkeypatch):
    """The oracle is one write_csv on the whole table (planted: the header on every piece, or
    piece 2 before piece 1 -- both caught by the comparison, see the planted-bug test)."""
    t = hostile_table(text=False)
    buf = pa.BufferOutputStream()
    pcsv.write_csv(t, buf, pcsv.WriteOptions(include_header=False, quoting_style="none"))
    want = b"f,g,i,f32\n" + buf.getvalue().to_pybytes()
    for pieces in (1, 2, 3):
        assert sink_bytes(tmp_path, [t], pieces, monkeypatch) == want, pieces
    # read back independently: every value exact
    rows = list(csv.reader(io.StringIO(want.decode())))[1:]
    f = t.column("f").to_numpy(zero_copy_only=False)
    got = np.array([float(r[0]) for r in rows])
    assert np.array_equal(got, f, equal_nan=True) and np.array_equal(np.signbit(got), np.signbit(f))
    assert [int(r[2]) if r[2] else None for r in rows] == t.column("i").to_pylist()


@pytest.mark.parametrize("fmt", ["csv", "tsv"])
def test_hostile_text_pieces_match_the_single_call_writer(tmp_path, monkeypatch, fmt):
    t = hostile_table()
    name = f"o.{fmt}"
    one = sink_bytes(tmp_path, [t], 1, monkeypatch, name)
    for pieces in (2, 3):
        assert sink_bytes(tmp_path, [t], pieces, monkeypatch, name) == one, pieces
    # several batches in flight one after the other (the overlap path): the same bytes
    parts = [t.slice(0, 40000), t.slice(40000, 5), t.slice(40005)]
    assert sink_bytes(tmp_path, parts, 3, monkeypatch, name) == one
    # the single-call text is right, by Python's csv reader
    d = "," if fmt == "csv" else "\t"
    rows = list(csv.reader(io.StringIO(one.decode("utf-8"), newline=""), delimiter=d))
    assert rows[0] == ["f", "g", "i", "f32", "s"] and len(rows) == N + 1
    assert [r[4] for r in rows[1:]] == [s if s is not None else "" for s in t.column("s").to_pylist()]
    f = t.column("f").to_numpy(zero_copy_only=False)
    assert all((math.isnan(float(r[0])) and math.isnan(v)) or float(r[0]) == v for r, v in zip(rows[1:], f))
    assert not list(tmp_path.glob("*.tmp")) and not leftovers(tmp_path)


def test_float_format_and_gz_pieces(tmp_path, monkeypatch):
    t = hostile_table(seed=2)
    for name, kw in [("o.csv.gz", {}), ("o.csv", {"float_format": "%.6e"}), ("o.tsv.gz", {"float_format": ".9g"})]:
        one = sink_bytes(tmp_path, [t], 1, monkeypatch, name, **kw)
        for pieces in (2, 3):
            assert sink_bytes(tmp_path, [t], pieces, monkeypatch, name, **kw) == one, (name, pieces)
    assert b"nan" in one and b"e+" in sink_bytes(tmp_path, [t], 2, monkeypatch, "x.csv", float_format="%.6e")


@pytest.mark.parametrize("planted", ["header_every_piece", "reversed"])
def test_a_planted_piece_bug_is_caught(tmp_path, monkeypatch, planted):
    """The comparison above catches a writer that puts the header before every piece, or
    writes the pieces last first (both planted here on the real PieceWriter)."""
    t = hostile_table(seed=3)
    one = sink_bytes(tmp_path, [t], 1, monkeypatch)
    if planted == "reversed":
        real_bounds = textpieces.piece_bounds
        monkeypatch.setattr(textpieces, "piece_bounds", lambda *a, **k: real_bounds(*a, **k)[::-1])
    else:
        real_batch = PieceWriter._write_batch
        monkeypatch.setattr(PieceWriter, "_write_batch", lambda self, fmt, table: real_batch(
            self, lambda piece: b"f,g,i,f32,s\n" + bytes(fmt(piece)), table))
    assert sink_bytes(tmp_path, [t], 2, monkeypatch) != one
    assert sink_bytes(tmp_path, [t], 1, monkeypatch) == one  # one piece: no thread, no bug


def _cli_input(tmp_path, n=N):
    rng = np.random.default_rng(5)
    q = rng.standard_normal((n, 4))
    q[7] = np.nan
    q[11] = 0.0
    notes = [HOSTILE[k] or "" for k in rng.integers(0, len(HOSTILE) - 1, n)]
    t = pa.table({"t_ns": pa.array(1702540800000000000 + np.arange(n) * 8333333), "qw": q[:, 0], "qx": q[:, 1],
                  "qy": q[:, 2], "qz": q[:, 3], "note": notes})
    p = tmp_path / "in.csv"
    pcsv.write_csv(t, str(p))
    data = p.read_bytes().replace(b'"t_ns","qw"', b"T_ns (ns),qw", 1)  # header text kept as written
    p.write_bytes(data)
    return p


# csv.gz costs 6 s here (gzip of six outputs); test_float_format_and_gz_pieces keeps .gz pieces in the fast tier
@pytest.mark.parametrize("ext", ["csv", "tsv", pytest.param("csv.gz", marks=pytest.mark.slow)])
def test_cli_output_is_the_same_on_1_2_3_pieces(tmp_path, monkeypatch, ext):
    src = _cli_input(tmp_path)
    base = ["convert", str(src), "--from", "quat", "-c", "qw,qx,qy,qz", "--to", "matrix", "-q", "--device", "numpy"]
    outs = {}
    for pieces, extra in [(1, []), (2, []), (3, []), (3, ["--chunk-rows", "7000"]), (2, ["--float-format", "%.5f"]),
                          (1, ["--float-format", "%.5f"])]:
        monkeypatch.setattr(writer, "TEXT_PIECES", pieces)
        if "--chunk-rows" in extra:
            monkeypatch.setattr(textpieces, "MIN_PIECE_ROWS", 1024)
        out = tmp_path / f"o{len(outs)}.{ext}"
        res = run([*base, "-o", str(out), *extra])
        monkeypatch.setattr(textpieces, "MIN_PIECE_ROWS", MIN_PIECE_ROWS)
        assert res.code == 0, res.err
        data = out.read_bytes()
        outs[(pieces, tuple(extra))] = gzip.decompress(data) if ext.endswith(".gz") else data
    plain = outs[(1, ())]
    assert all(v == plain for k, v in outs.items() if "--float-format" not in k[1])
    assert outs[(2, ("--float-format", "%.5f"))] == outs[(1, ("--float-format", "%.5f"))] != plain
    lines = plain.decode().split("\n", 1)
    assert lines[0].startswith("T_ns (ns)") and plain.count(b"T_ns (ns)") == 1
    assert not leftovers(tmp_path)


def test_a_failing_piece_leaves_no_file_and_no_thread(tmp_path, monkeypatch):
    """An error inside a formatting thread is raised by the sink, and the output (new, or an
    existing one) is left as it was; Ctrl-C with a batch in flight likewise."""
    monkeypatch.setattr(writer, "TEXT_PIECES", 2)
    t = hostile_table(seed=4)
    calls = []
    real = writer._format_rows

    def fails_on_the_third(piece, quote, delim):
        calls.append(1)
        if len(calls) == 3:
            raise OSError(28, "No space left on device")
        return real(piece, quote, delim)

    monkeypatch.setattr(writer, "_format_rows", fails_on_the_third)
    before = threading.active_count()
    out = tmp_path / "o.csv"
    with pytest.raises(RotcliError, match="no space left"):
        with open_output(str(out), WriteOptions()) as sink:
            for _ in range(4):
                sink.write(t)
    assert not out.exists() and leftovers(tmp_path) == []
    out.write_bytes(b"precious\n")
    monkeypatch.setattr(writer, "_format_rows", real)
    with pytest.raises(KeyboardInterrupt):
        with open_output(str(out), WriteOptions(overwrite=True)) as sink:
            sink.write(t)
            raise KeyboardInterrupt
    assert out.read_bytes() == b"precious\n" and leftovers(tmp_path) == []
    assert threading.active_count() <= before + 3 + 3  # stopped threads exit at their next task
    for th in threading.enumerate():
        if th.name.startswith("rotcli-text"):
            th.join(timeout=5)
    assert not [th for th in threading.enumerate() if th.name.startswith("rotcli-text")]


def test_a_small_job_starts_no_thread(tmp_path, monkeypatch):
    monkeypatch.setattr(writer, "TEXT_PIECES", None)
    t = hostile_table(n=100)
    with open_output(str(tmp_path / "s.csv"), WriteOptions()) as sink:
        sink.write(t)
        assert sink._pieces._threads == []
