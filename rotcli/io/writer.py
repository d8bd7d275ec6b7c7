"""open_output: CSV / TSV / text / Parquet to a file (atomically), a .gz, or stdout."""

from __future__ import annotations

import csv
import functools
import io
import os
import re
import stat
import sys
from typing import Sequence

from ..errors import RotcliError, RotcliUsageError
from .atomic import AtomicFile, classify, error_for
from .numeric import _PLAIN_INT, infer_column
from .options import WriteOptions, resolve_format, split_gz
from .textrows import _format_floats, _format_rows, _needs_quoting  # noqa: F401 (tests)

from .reader import NATIVE_STRING_KEY  # noqa: E402
from .textscan import WHITESPACE, parse_delimiter

# text output cut into this many row ranges, formatted at once (None: the usable cores;
# rotcli.io.textpieces).  Tests set it to compare 1, 2 and 3 pieces.
TEXT_PIECES = None


def check_float_format(fmt: str | None):
    """'%.6f', '%g', or a format spec such as '.6f' -> a callable float -> str (None: shortest)."""
    if fmt is None:
        return None
    f = str(fmt)
    try:
        if "%" in f:
            s = f % 1.25
            pct = True
        else:
            s = format(1.25, f)
            pct = False
    except (TypeError, ValueError, KeyError):
        s = None
    if s is not None:
        # a float conversion (not %d/%x, which would truncate), and text that reads back as a number
        kind = re.findall(r"%[-+ #0-9.]*([a-zA-Z%])", f) if pct else [f[-1:] if f[-1:].isalpha() else "g"]
        if len(kind) != 1 or kind[0] not in "eEfFgGn":
            s = None
        else:
            try:
                big = f % -12345678.5 if pct else format(-12345678.5, f)
                float(s), float(big)
                if "_" in s + big or any(c in big for c in ",\t\n\r\""):
                    s = None
            except ValueError:
                s = None
    if not s or any(c in s for c in ",\t\n\r\""):
        raise RotcliUsageError(
            f"--float-format {fmt!r}: give one printf-style float format such as %.6f, %.9g or %.3e",
            option="--float-format",
        )
    return f, pct


def _header_line(names, delim: str) -> bytes:
    buf = io.StringIO()
    csv.writer(buf, delimiter=delim, quotechar='"', quoting=csv.QUOTE_MINIMAL,
               lineterminator="\n").writerow(list(names))
    return buf.getvalue().encode("utf-8")


class TableSink:
    """Writes tables to the output; ``write`` appends, the first call fixes the columns."""

    def __init__(self, path: str | None, opts: WriteOptions, inputs: Sequence[str] = ()):
        self.to_stdout = path in (None, "-")
        self.path = "-" if self.to_stdout else path
        self.name = "<stdout>" if self.to_stdout else path
        self.opts = opts
        self.format = resolve_format(None if self.to_stdout else path, opts.format, "--output-format")
        self.binary = self.format == "parquet"
        self._float = check_float_format(opts.float_format)
        d = opts.delimiter
        if d is not None:
            d = parse_delimiter(d)
            if d == WHITESPACE:
                d = " "
        self.delimiter = d or {"csv": ",", "tsv": "\t", "txt": " ", "parquet": ","}[self.format]
        self._quote_bytes = (self.delimiter + '"\r\n').encode("utf-8")
        infer = opts.infer_text
        if infer is None:
            infer = _any_text_input(inputs)
        self.infer_text = infer
        self._check(inputs)
        self._atomic = None
        self._gzip = None
        self._out = None
        self._names = None
        self._pq = None
        self._schema = None
        self._pieces = None  # the PieceWriter of text output, made at the first rows
        self.rows = 0

    def _check(self, inputs):
        if self.to_stdout:
            if sys.stdout is None:  # started with stdout closed (>&-)
                raise RotcliError("<stdout>: standard output is closed; give -o FILE")
            if self.binary and _isatty(sys.stdout):
                raise RotcliUsageError(
                    "refusing to write Parquet (binary) to a terminal; give -o FILE.parquet or pipe it",
                    option="--output",
                )
            return
        p = self.path
        target = classify(p)
        if target.kind == "directory":
            raise RotcliUsageError(f"output {p} is a directory; give a file name", option="--output")
        if target.kind == "dangling":
            raise RotcliUsageError(
                f"output {p} is a symbolic link to {target.path}, which does not exist; "
                "remove the link or give another name", option="--output")
        if target.kind in ("regular", "special"):
            for src in inputs or ():
                if src in (None, "-"):
                    continue
                try:
                    same = os.path.samefile(src, p)
                except OSError:
                    same = False
                if same:
                    raise RotcliUsageError(
                        f"output {p} is the input file; write to another file (rotcli never "
                        "replaces its input)", option="--output")
            if target.kind == "regular" and not self.opts.overwrite:
                # a device, FIFO or /dev/stdout is written into, not replaced: no --overwrite
                raise RotcliUsageError(f"output {p} exists; pass --overwrite to replace it",
                                       option="--overwrite")

    # -- lifecycle -----------------------------------------------------------------------
    def __enter__(self):
        if self.to_stdout:
            self._out = sys.stdout.buffer
            if self.binary:
                self._out = _Positioned(self._out)
        else:
            self._atomic = AtomicFile(self.path)
            f = self._atomic.open()
            if split_gz(self.path)[1]:
                import gzip

                try:  # writes the gzip header at once: the disk may already be full
                    self._gzip = gzip.GzipFile(fileobj=f, mode="wb", compresslevel=6,
                                               filename=os.path.basename(split_gz(self.path)[0]))
                except OSError as exc:
                    self._atomic.abort()
                    raise error_for(self.name, exc) from None
                self._out = self._gzip
            else:
                self._out = f
            if self._atomic.direct and self.binary:
                if _isatty(f):
                    self._atomic.abort()
                    raise RotcliUsageError(f"refusing to write Parquet (binary) to a terminal ({self.path})",
                                           option="--output")
                self._out = _Positioned(self._out)  # a FIFO cannot tell() its position
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            try:
                self._finish()
            except BaseException:
                self._abort()
                raise
            if self._atomic is not None:
                self._atomic.commit()
        else:
            self._abort()
        return False

    def _finish(self):
        if self._names is None and not self.binary:
            pass  # nothing was written: an empty output (no header known)
        try:
            if self._pieces is not None:
                self._pieces.finish()  # the last batch written; a write's error raised here
            if self._pq is not None:
                self._pq.close()
            if self._gzip is not None:
                self._gzip.close()
            if self.to_stdout:
                sys.stdout.buffer.flush()
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise error_for(self.name, exc) from None

    def _abort(self):
        if self._pieces is not None:
            self._pieces.cancel()  # no thread writes once the file is closed and removed
        if self._pq is not None:
            try:
                self._pq.close()
            except Exception:  # noqa: BLE001 - the temp file is removed anyway
                pass
        if self._atomic is not None:
            self._atomic.abort()

    # -- writing -------------------------------------------------------------------------
    def write(self, table) -> None:
        if self._out is None:
            raise RuntimeError("TableSink.write outside its with-block")
        try:
            if self.binary:
                self._write_parquet(table)
            else:
                self._write_text(table)
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise error_for(self.name, exc) from None
        self.rows += table.num_rows

    def _header(self, names) -> bytes:
        """What comes before the first row of text output (subclasses: a layout's own header):
        the input's header text for the columns that kept their names (WriteOptions.header_text)."""
        raw = self.opts.header_text if self.opts is not None else None
        d = self.delimiter
        same = self.opts is not None and self.opts.header_delimiter in (d, "whitespace" if d == " " else d)
        if raw and same:
            cells = [raw.get(n, n) for n in names]
            plain = _header_line(names, d).decode("utf-8").rstrip("\n").split(d)
            check = [re.sub(r"^(#|//)\s*", "", cells[0])] + cells[1:] if cells else []
            if not any(ch in c for c in check for ch in (d, '"', "\n", "\r")) and len(plain) == len(cells):
                return (d.join(cells) + "\n").encode("utf-8")
        return _header_line(names, d)

    def _write_text(self, table):
        import pyarrow as pa

        names = table.column_names
        if self._names is None:
            _refuse_nested(table, self.name)  # before the header: nothing half-written
            self._names = list(names)
            self._out.write(self._header(names))
        elif list(names) != self._names:
            raise RotcliError(f"{self.name}: internal error: a later chunk has other columns")
        if table.num_rows == 0:
            return
        cols = []
        quote = []
        for name, col in zip(names, table.columns):
            t = col.type
            if pa.types.is_dictionary(t):
                col = col.cast(t.value_type)
                t = col.type
            if self._float is not None and pa.types.is_floating(t):
                col = _format_floats(col, self._float)
            elif pa.types.is_large_string(t):
                col = col.cast(pa.string())
            elif pa.types.is_binary(t) or pa.types.is_large_binary(t):
                try:
                    col = col.cast(pa.string())
                except pa.ArrowInvalid:
                    raise RotcliError(f"{self.name}: column {name!r} holds binary data that is not text; "
                                      "write Parquet instead") from None
            need = False
            if pa.types.is_string(col.type):
                need = _needs_quoting(col, self._quote_bytes)
            cols.append(col)
            quote.append(need)
        t2 = pa.table(cols, names=[f"c{i}" for i in range(len(cols))])
        self._text_writer().submit(functools.partial(_format_rows, quote=quote, delim=self.delimiter), t2)

    def _text_writer(self):
        if self._pieces is None:
            from .textpieces import PieceWriter

            self._pieces = PieceWriter(self._out.write, pieces=TEXT_PIECES)
        return self._pieces

    def _write_parquet(self, table):
        import pyarrow as pa
        import pyarrow.parquet as pq

        if self._schema is None:
            fields, cols = [], []
            for i, f in enumerate(table.schema):
                col = table.column(i)
                if self.infer_text and _is_raw_text(f):
                    col = infer_column(col)
                meta = {k: v for k, v in (f.metadata or {}).items() if k != NATIVE_STRING_KEY} or None
                fields.append(pa.field(f.name, col.type, nullable=True, metadata=meta))
                cols.append(col)
            self._schema = pa.schema(fields)
            table = pa.table(cols, schema=self._schema)
            try:
                # dictionary encoding only where values repeat (text): on float columns
                # pyarrow tries it and gives up, which made writing 5x slower
                text = [f.name for f in self._schema
                        if pa.types.is_string(f.type) or pa.types.is_large_string(f.type)
                        or pa.types.is_binary(f.type) or pa.types.is_dictionary(f.type)]
                self._pq = pq.ParquetWriter(self._out, self._schema, compression="snappy",
                                            use_dictionary=text)
            except (pa.ArrowInvalid, pa.ArrowNotImplementedError) as exc:
                raise RotcliError(f"{self.name}: cannot write Parquet ({exc})") from None
        else:
            if table.column_names != self._schema.names:
                raise RotcliError(f"{self.name}: internal error: a later chunk has other columns")
            cols = [self._conform(table.column(i), f, table.schema.field(i))
                    for i, f in enumerate(self._schema)]
            table = pa.table(cols, schema=self._schema)
        self._pq.write_table(table)

    def _conform(self, col, target, field):
        import pyarrow as pa

        if col.type == target.type:
            return col
        if _is_raw_text(field) and self.infer_text and pa.types.is_string(col.type):
            import pyarrow.compute as pc  # 30 ms to import: only when needed

            col = pc.utf8_trim_whitespace(col)  # as infer_column: padded numbers are numbers
            empty = pc.equal(col, "")
            vals = pc.if_else(empty, pa.scalar(None, pa.string()), col)
            ok = True
            if pa.types.is_integer(target.type):
                ok = bool(pc.all(pc.match_substring_regex(vals, _PLAIN_INT), skip_nulls=True).as_py())
            if ok:
                try:
                    return pc.cast(vals, target.type)
                except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
                    pass
            raise RotcliError(
                f"{self.name}: column {target.name!r} looked like {target.type} in the first chunk but "
                f"a later row does not fit; use a larger --chunk-rows or write CSV"
            )
        try:
            return col.cast(target.type)
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
            raise RotcliError(f"{self.name}: column {target.name!r} changed type from {target.type} "
                              f"to {col.type} between chunks") from None


def _is_raw_text(field) -> bool:
    import pyarrow as pa

    if not (pa.types.is_string(field.type) or pa.types.is_large_string(field.type)):
        return False
    return not (field.metadata and NATIVE_STRING_KEY in field.metadata)


class _Positioned:
    """A write-only stream that knows its position (Parquet to a pipe)."""

    def __init__(self, raw):
        self.raw = raw
        self.pos = 0
        self.closed = False

    def write(self, b):
        n = self.raw.write(b)
        self.pos += len(b) if n is None else n
        return n

    def tell(self):
        return self.pos

    def flush(self):
        self.raw.flush()

    def writable(self):
        return True

    def seekable(self):
        return False

    def close(self):
        self.flush()
        self.closed = True


def _isatty(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


def _any_text_input(inputs) -> bool:
    """True when an input is text (or unknown/stdin): its string columns are raw text."""
    inputs = [p for p in (inputs or ()) if p is not None]
    if not inputs:
        return True
    for p in inputs:
        if p == "-" or not _regular_file(p):
            # a pipe, FIFO or /dev/stdin: opening it again would eat rows the reader needs
            # (Parquet string columns carry NATIVE_STRING_KEY anyway)
            return True
        try:
            with open(p, "rb") as f:
                if f.read(4) != b"PAR1":
                    return True
        except OSError:
            return True
    return False


def _regular_file(path) -> bool:
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except (OSError, ValueError, TypeError):
        return False


def open_output(path: str | None, opts: WriteOptions | None = None, inputs: Sequence[str] = ()) -> TableSink:
    """A :class:`TableSink` for ``path`` (None or '-' = stdout); use it as a context manager."""
    return TableSink(path, opts or WriteOptions(), inputs)


def _refuse_nested(table, name: str) -> None:
    """Lists, structs and maps (from Parquet) have no CSV form: refuse before writing anything."""
    import pyarrow as pa

    for f in table.schema:
        t = f.type.value_type if pa.types.is_dictionary(f.type) else f.type
        if pa.types.is_nested(t):
            shown = str(t) if len(str(t)) <= 60 else str(t)[:57] + "..."
            raise RotcliError(
                f"{name}: column {f.name!r} holds nested values ({shown}), which a text table cannot "
                "hold; write Parquet (-o OUT.parquet) or drop the column from the input first"
            )
