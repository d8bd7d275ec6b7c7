"""TableSource: CSV / TSV / whitespace text / Parquet, from a file, a .gz or stdin, in chunks."""

from __future__ import annotations

import re
from typing import Iterator, Sequence

from ..errors import RotcliError, RotcliUsageError
from .numeric import parse_float_column
from .options import ReadOptions, format_from_path, normalise_format
from .streams import LineStream, cr_only_lines, make_transform, open_binary, refuse_binary, short
from .packed import INNER, Packed, Splitter, detect, header_datatype
from .textscan import (
    WHITESPACE, Header, delimiter_name, parse_delimiter, scan_header, split_line, duplicate_renames, unique_names,
)
from .utf8cells import check_utf8, text_column


_SAMPLE = 1 << 18  # first read; grown while the header region does not fit
_SAMPLE_MAX = 1 << 24

NATIVE_STRING_KEY = b"rotcli.native"  # field metadata on string columns read from Parquet


class _Rebatcher:
    """Arrow record batches -> Tables of exactly ``rows`` rows (the last may be shorter)."""

    def __init__(self, rows: int):
        self.rows = max(1, int(rows))
        self.buf = []
        self.n = 0

    def push(self, batch):
        import pyarrow as pa

        if batch.num_rows:
            self.buf.append(batch)
            self.n += batch.num_rows
        while self.n >= self.rows:
            t = pa.Table.from_batches(self.buf)
            head, rest = t.slice(0, self.rows), t.slice(self.rows)
            self.buf = rest.to_batches() if rest.num_rows else []
            self.n = rest.num_rows
            yield head

    def flush(self, schema):
        import pyarrow as pa

        if self.n:
            t = pa.Table.from_batches(self.buf, schema=schema)
            self.buf, self.n = [], 0
            yield t


class TableSource:
    """An open input table.  Use as a context manager; ``columns`` is known at once."""

    name: str
    format: str
    columns: list[str]
    warnings: Sequence[str] = ()  # found while reading; a list per source (BVH has none)

    def __init__(self, path: str, opts: ReadOptions):
        self.path = path
        self.name = "<stdin>" if path == "-" else path
        self.opts = opts
        self.header: Header | None = None
        self.packed: list[Packed] = []
        self._splitter = None
        self.notes: list[str] = []
        self.warnings: list[str] = []  # found while reading (a cut-off last line, skipped lines)
        self.renamed: dict = {}  # de-duplicated column name -> its name in the file
        self._stream = None
        self._numbers = set()  # columns read as numbers: their UTF-8 checked only where a parse fails
        self._closable = []
        self._started = False
        if opts.chunk_rows is None or int(opts.chunk_rows) < 1:
            raise RotcliUsageError("--chunk-rows must be 1 or more", option="--chunk-rows")
        fmt = normalise_format(opts.format, "--input-format")
        explicit = fmt is not None
        if fmt is None:
            fmt = format_from_path(path) or "csv"
        raw, closable = open_binary(path)
        if closable:
            self._closable.append(raw)
        try:
            if fmt != "parquet" and not explicit and path != "-":
                fmt = self._maybe_parquet(raw, fmt)
            self.format = fmt
            if fmt == "parquet":
                self._open_parquet(raw)
            else:
                self._open_text(raw)
        except BaseException:
            self.close()
            raise

    # -- opening ---------------------------------------------------------------------------
    def _maybe_parquet(self, raw, fmt):
        """An unknown extension holding Parquet (magic 'PAR1') is read as Parquet."""
        if format_from_path(self.path) is not None or not hasattr(raw, "peek"):
            return fmt
        try:
            head = raw.peek(4)[:4]
        except (OSError, EOFError):
            return fmt
        return "parquet" if head == b"PAR1" else fmt

    def _open_parquet(self, raw):
        import pyarrow as pa
        import pyarrow.parquet as pq

        try:
            if self.path == "-" or not _seekable(raw):
                # a pipe, FIFO or /dev/stdin: Parquet's footer is at the end, so read it whole
                data = raw.read()
                self._pf = pq.ParquetFile(pa.BufferReader(data))
            else:
                # pre_buffer (pyarrow's default) reads the whole file ahead: 1.1 GB peak
                # for a 0.9 GB file; without it memory stays at about one row group
                self._pf = pq.ParquetFile(raw, pre_buffer=False)
        except (pa.ArrowInvalid, OSError) as exc:
            raise RotcliError(f"{self.name}: not a readable Parquet file ({short(exc)})") from None
        self.schema = self._pf.schema_arrow
        self.columns = list(self.schema.names)
        if len(set(self.columns)) != len(self.columns):
            names = unique_names(self.columns)
            self.renamed = duplicate_renames(self.columns, names)
            self.columns = names
            self.schema = pa.schema([f.with_name(n) for f, n in zip(self.schema, names)],
                                    metadata=self.schema.metadata)
        self.num_rows = self._pf.metadata.num_rows

    def _open_text(self, raw):
        opts = self.opts
        delim = parse_delimiter(opts.delimiter)
        sample = b""
        at_eof = False
        want = _SAMPLE
        while True:
            try:
                more = raw.read(want - len(sample))
            except EOFError:
                raise RotcliError(f"{self.name}: the compressed file ends early (truncated .gz)") from None
            except OSError as exc:
                raise RotcliError(f"{self.name}: {exc}") from None
            if not more:
                at_eof = True
            sample += more
            if at_eof or (sample.count(b"\n") or sample.count(b"\r")) > 80 + int(opts.skip_rows or 0):
                break
            if want >= _SAMPLE_MAX:
                try:  # one more byte tells a file that ends here from a longer one
                    more = raw.read(1)
                except (EOFError, OSError):
                    more = b"?"
                at_eof = not more
                sample += more
                break
            want *= 4
        if sample.startswith(b"\xef\xbb\xbf"):
            sample = sample[3:]
        sample, raw, cr_notes = cr_only_lines(sample, raw, self.name)
        refuse_binary(sample, self.name)
        if opts.comment is not None and opts.comment == "":
            raise RotcliUsageError("--comment needs at least one character", option="--comment")
        h = scan_header(sample, at_eof, self.format, delimiter=delim, skip_rows=int(opts.skip_rows or 0),
                        comment=opts.comment, no_header=opts.no_header, source=self.name)
        self.header = h
        self.columns = list(h.names)
        self.renamed = dict(h.renamed)
        self.delimiter = h.delimiter
        self.notes = cr_notes + list(h.notes)
        self.packed = _find_packed(sample, at_eof, h)
        if self.packed:
            self._splitter = Splitter(h.names, self.packed, self.name)
            self.columns = list(self._splitter.out_names)
            shown = ", ".join(f"{p.name} -> {p.parts[0]}..{p.parts[-1]}" for p in self.packed[:3])
            more = ", ..." if len(self.packed) > 3 else ""
            self.notes.append(f"{len(self.packed)} packed column(s) of comma-joined values split into "
                              f"one column per value ({shown}{more})")
        whitespace = h.delimiter == WHITESPACE
        self._stream = LineStream(sample[h.data_offset:], raw, make_transform(opts.comment, whitespace),
                                   self.name, first_line=h.data_line)
        if opts.bad_lines not in ("error", "skip"):
            raise RotcliUsageError(f"--bad-lines {opts.bad_lines!r}: use error or skip", option="--bad-lines")
        avg = max(8, len(sample) // max(1, sample.count(b"\n")))
        self._block_size = int(min(max(avg * min(opts.chunk_rows, 1 << 16), 1 << 16), 1 << 26))

    # -- reading ---------------------------------------------------------------------------
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def close(self):
        for f in self._closable:
            try:
                f.close()
            except Exception:  # noqa: BLE001 - closing an input must not mask the real error
                pass
        self._closable = []

    def keep_header_text(self, wopts) -> None:
        """Let output columns of the input's names be headed as the input wrote them."""
        h = self.header
        if h is not None and getattr(h, "raw_text", None):
            wopts.header_text, wopts.header_delimiter = dict(h.raw_text), h.delimiter

    def describe(self) -> str:
        """One line on how the file was read (for `rotcli info`)."""
        if self.format == "parquet":
            return f"{self.name}: Parquet"
        h = self.header
        bits = [f"{self.format.upper()}", f"{delimiter_name(h.delimiter)}-separated"]
        if h.vendor:
            bits.append({"motive": "OptiTrack Motive header", "qualisys": "Qualisys header",
                         "opensim": "OpenSim header"}[h.vendor])
        if h.data_line > 1:
            bits.append(f"data from line {h.data_line}")
        if h.trailing_empty:
            bits.append("trailing delimiter")
        if self.packed:
            bits.append(f"{len(self.packed)} packed column(s) split at ','")
        return f"{self.name}: " + ", ".join(bits)

    def batches(self, numeric: Sequence[str] = ()) -> Iterator:
        """Tables of ``chunk_rows`` rows in file order; ``numeric`` columns as float64."""
        if self._started:
            raise RuntimeError("TableSource.batches() can be iterated once")
        self._started = True
        numeric = list(dict.fromkeys(numeric))
        missing = [c for c in numeric if c not in self.columns]
        if missing:
            raise RotcliError(f"{self.name}: no column {missing[0]!r}")
        if self.format != "parquet" and self._splitter is None:
            self._numbers = set(numeric) & set(self.header.names)  # UTF-8 checked only if the parse fails
        reb = _Rebatcher(self.opts.chunk_rows)
        done = 0
        schema = None
        for batch in self._raw_batches():
            schema = batch.schema
            for t in reb.push(batch):
                yield self._numeric(t, numeric, done)
                done += t.num_rows
        if schema is not None:
            for t in reb.flush(schema):
                yield self._numeric(t, numeric, done)
                done += t.num_rows
        self.rows_read = done

    def check_unique(self, columns: Sequence[str]) -> None:
        """Refuse to compute from a column whose name the file holds more than once, for
        groups found by name (``-c x.1,...`` names the column itself, and a bare x,y,z,w
        block is found by its place, so both are clear)."""
        originals = set(self.renamed.values())
        for c in columns:
            name = self.renamed.get(c, c)
            if name in originals:
                where = [str(i + 1) for i, n in enumerate(self.columns) if self.renamed.get(n, n) == name]
                raise RotcliError(
                    f"{self.name}: column name {name!r} appears {len(where)} times in the header "
                    f"(columns {', '.join(where)}), so it is not clear which one holds the rotation; "
                    "rename the columns in the file so that each is unique"
                )

    def read_all(self, numeric: Sequence[str] = (), on_rows=None):
        """The whole table; ``on_rows(n)`` is called after each chunk of ``n`` rows."""
        import pyarrow as pa

        parts = []
        for batch in self.batches(numeric):
            parts.append(batch)
            if getattr(self, "guard", None) is not None:  # rotcli.io.budget.WholeFile
                self.guard(batch)
            if on_rows is not None:
                on_rows(batch.num_rows)
        if not parts:
            return self.empty_table(numeric)
        return pa.concat_tables(parts)

    def empty_table(self, numeric: Sequence[str] = ()):
        import pyarrow as pa

        numeric = set(numeric)
        if self.format == "parquet":
            t = self.schema.empty_table()
            for c in numeric:
                i = t.schema.get_field_index(c)
                t = t.set_column(i, c, pa.array([], pa.float64()))
            return t
        return pa.table([pa.array([], pa.float64() if c in numeric else pa.string()) for c in self.columns],
                        names=self.columns)

    def _numeric(self, table, numeric, row_offset):
        for c in numeric:
            i = table.schema.get_field_index(c)
            try:
                arr = parse_float_column(table.column(i), c, self.name, row_offset, where=self.where)
            except Exception:  # a cell not UTF-8 is named as such first (its check was left for now)
                if c in self._numbers:
                    check_utf8(table.column(i), c, self.name, self.where, row_offset)
                raise
            table = table.set_column(i, c, arr)
        return table

    def _raw_batches(self):
        if self.format == "parquet":
            yield from self._parquet_batches()
        else:
            yield from self._text_batches()

    def _parquet_batches(self):
        import pyarrow as pa

        fields = []
        for f in self.schema:
            if pa.types.is_string(f.type) or pa.types.is_large_string(f.type):
                f = f.with_metadata({**(f.metadata or {}), NATIVE_STRING_KEY: b"1"})
            fields.append(f)
        schema = pa.schema(fields, metadata=self.schema.metadata)
        try:
            for b in self._pf.iter_batches(batch_size=self.opts.chunk_rows):
                yield pa.RecordBatch.from_arrays(b.columns, schema=schema)
        except (pa.ArrowInvalid, OSError) as exc:
            raise RotcliError(f"{self.name}: cannot read Parquet ({short(exc)})") from None

    def _text_batches(self):
        import pyarrow as pa
        import pyarrow.csv as pcsv

        h = self.header
        names = list(h.names) + (["__rotcli_trailing__"] if h.trailing_empty else [])
        delim = " " if h.delimiter == WHITESPACE else h.delimiter
        bad = _BadLines(self)
        try:
            # newlines_in_values: quoted cells may hold line ends (no measurable cost);
            # single-threaded, pyarrow knows the number of a bad row (no measurable cost
            # either).  Cells are read as bytes and checked as UTF-8 here, to name the row.
            reader = pcsv.open_csv(
                self._stream,
                read_options=pcsv.ReadOptions(column_names=names, block_size=self._block_size,
                                              use_threads=False),
                parse_options=pcsv.ParseOptions(delimiter=delim, quote_char='"', double_quote=True,
                                                newlines_in_values=True, ignore_empty_lines=True,
                                                invalid_row_handler=bad),
                convert_options=pcsv.ConvertOptions(
                    column_types={n: pa.binary() for n in names},
                    include_columns=list(h.names),
                    strings_can_be_null=False,
                    quoted_strings_can_be_null=False,
                    null_values=[],
                ),
            )
        except pa.ArrowInvalid as exc:
            if "Empty CSV file" in str(exc):
                return  # a header and no rows: an empty table
            raise self._parse_error(exc) from None
        except StopIteration:
            return
        rows = 0
        while True:
            try:
                b = reader.read_next_batch()
            except StopIteration:
                bad.finish()
                return
            except pa.ArrowInvalid as exc:
                raise self._parse_error(exc) from None
            b = self._utf8(b, rows)
            rows += b.num_rows
            self._rows_done = rows
            yield b if self._splitter is None else self._splitter(b)

    def where(self, row: int, line: int | None = None) -> str:
        """'data row R (line L)' for the 1-based data row R: the line when it is known exactly
        (every line so far one data row) or given (found by its text), else the row alone."""
        stream, header = getattr(self, "_stream", None), getattr(self, "header", None)
        if isinstance(stream, LineStream) and stream.regular and header is not None:
            line = header.data_line + row - 1
        return f"data row {row}" + (f" (line {line})" if line is not None else "")

    def _utf8(self, batch, rows_before: int):
        """Binary cells -> UTF-8 strings; invalid UTF-8 is an error naming the row and column.
        Columns read as numbers are checked only where their parse fails (io/utf8cells.py)."""
        import pyarrow as pa

        cols = []
        for name, col in zip(batch.schema.names, batch.columns):
            try:  # the same buffers typed as text, validated (no pyarrow.compute import)
                cols.append(text_column(col, check=name not in self._numbers))
            except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
                check_utf8(col, name, self.name, self.where, rows_before)
                raise
        return pa.RecordBatch.from_arrays(cols, names=batch.schema.names)

    def _parse_error(self, exc):
        if getattr(self, "_bad_message", None):
            return RotcliError(self._bad_message)
        msg = short(exc)
        if "straddl" in msg:  # pyarrow's hint (a block size) is not the user's to change
            return RotcliError(
                f"{self.name}: a row from {self.where(getattr(self, '_rows_done', 0) + 1)} on is longer than "
                f"rotcli's read block of {self._block_size:,} bytes (a quoted cell holding line breaks?); "
                "split that cell, or keep such rows shorter than the block")
        m = re.search(r"Expected (\d+) columns, got (\d+)", msg)
        if m:
            return RotcliError(
                f"{self.name}: a line has {m.group(2)} fields where the header has {m.group(1)} "
                f"(delimiter {delimiter_name(self.header.delimiter)}); check --delimiter, --skip-rows "
                f"and --comment ({msg})"
            )
        m = re.search(r"CSV column #(\d+)", msg)
        if m and int(m.group(1)) < len(self.header.names):  # name the column, not its index
            msg = msg.replace(m.group(0), f"column {_clip(self.header.names[int(m.group(1))])!r}")
        if "invalid UTF8" in msg or "UTF8" in msg:
            return RotcliError(f"{self.name}: the file is not UTF-8 text ({msg})")
        return RotcliError(f"{self.name}: cannot parse the table ({msg})")


def _clip(text: str, width: int = 40) -> str:
    text = str(text)
    return text if len(text) <= width else text[: width - 3] + "..."


class _BadLines:
    """Arrow's handler for lines with the wrong number of fields.

    The last line of the file, cut off before its line end (a logger that stopped), is
    skipped with a warning that names it; any other such line is an error naming it, or
    with ``--bad-lines skip`` skipped and counted.
    """

    def __init__(self, src):
        self.src = src
        self.skipped = 0
        self.first = None

    def __call__(self, row):
        src, stream = self.src, self.src._stream
        text = row.text.rstrip("\r")
        line = stream.line_of(text)
        at = f"line {line}" if line is not None else "a line"
        if row.number is not None:  # pyarrow's count of rows (single-threaded): the data row
            at = src.where(row.number, line)
        shown = text if len(text) <= 60 else text[:57] + "..."
        expected = row.expected_columns - (1 if src.header.trailing_empty else 0)
        fields = f"{row.actual_columns} fields where the header has {expected}"
        if stream.tail is not None and text == stream.tail and row.actual_columns < row.expected_columns:
            at = f"line {line}" if line is not None else at
            src.warnings.append(f"warning: {src.name}: the last line ({at}: {shown!r}) has {fields}: the file "
                                "seems cut off there (a logger that stopped?); it was skipped")
            return "skip"
        if src.opts.bad_lines == "skip":
            self.skipped += 1
            if self.first is None:
                self.first = at
            return "skip"
        src._bad_message = (
            f"{src.name}: {at} has {fields} (delimiter {delimiter_name(src.header.delimiter)}): "
            f"{shown!r}; check --delimiter, --skip-rows and --comment, or pass --bad-lines skip to skip such lines")
        return "error"

    def finish(self):
        if self.skipped:
            self.src.warnings.append(f"warning: {self.src.name}: skipped {self.skipped} line(s) with the wrong "
                                     f"number of fields (--bad-lines skip; the first: {self.first})")


def _seekable(raw) -> bool:
    try:
        return bool(raw.seekable())
    except (AttributeError, OSError, ValueError):
        return False


def _find_packed(sample: bytes, at_eof: bool, h: Header) -> list[Packed]:
    """Packed columns ("w,x,y,z" in one cell) among the first data rows of the sample."""
    body = sample[h.data_offset:]
    if INNER.encode() not in body:
        return []
    if not at_eof:
        body = body[: body.rfind(b"\n") + 1]
    rows = []
    for line in body.decode("utf-8", errors="replace").split("\n"):
        line = line.rstrip("\r")
        if not line.strip():
            continue
        rows.append(split_line(line, h.delimiter))
        if len(rows) >= 200:
            break
    # OpenSim's 'DataType=Quaternion' names the parts (also when --skip-rows skipped the header)
    datatype = header_datatype(sample[: h.data_offset].decode("utf-8", errors="replace"))
    return detect(h.names, rows, datatype=datatype, declared=datatype is not None)


# Magic numbers of files people name .csv/.txt by mistake (or that a tool gave the wrong name).
