"""Byte-level input: open a path ('-' = stdin, .gz), read with one-line errors, the
line-block stream that drops comments or collapses whitespace, and binary-file refusal."""

from __future__ import annotations

import io
import os
import sys

import numpy as np

from ..errors import RotcliError
from .options import split_gz
from .quoting import collapse_blanks, comment_dropper, last_line_end

BLOCK = 1 << 20


def read_raw(read, size: int, name: str) -> bytes:
    """``read(size)`` on an input stream, with its failures as one-line errors naming the file."""
    try:
        return read(size)
    except EOFError:
        raise RotcliError(f"{name}: the compressed file ends early (truncated .gz)") from None
    except OSError as exc:
        raise RotcliError(f"{name}: {exc}") from None


class _CrAsLf:
    """A stream whose CR bytes read as LF: a file of CR-only line ends (old Mac exporters)."""

    def __init__(self, raw):
        self._raw = raw

    def read(self, size: int = -1) -> bytes:
        return self._raw.read(size).replace(b"\r", b"\n")


def cr_only_lines(sample: bytes, raw, name: str):
    """(sample, raw, notes): where the first read holds CR line ends and no LF, both read
    with CR as LF (issue 30: the whole file was one header line), with a note saying so."""
    if b"\n" in sample or b"\r" not in sample:
        return sample, raw, []
    return sample.replace(b"\r", b"\n"), _CrAsLf(raw), [f"{name}: the line ends are CR only (old Mac); read as line ends"]


def _bad_row_not_utf8(unraisable, _previous=sys.unraisablehook) -> None:
    """pyarrow decodes a bad row's text before it calls reader._BadLines, and prints the
    UnicodeDecodeError as 'Exception ignored in ...' (a traceback on stderr) when it fails:
    keep the one-line error instead, naming the file (the row then fails to parse)."""
    obj = unraisable.object
    if type(obj).__name__ == "_BadLines" and isinstance(unraisable.exc_value, UnicodeDecodeError):
        obj.src._bad_message = (f"{obj.src.name}: a line has the wrong number of fields and is not UTF-8 "
                                "text; check the file's encoding and --delimiter")
        return
    _previous(unraisable)


sys.unraisablehook = _bad_row_not_utf8


def open_binary(path: str):
    """A binary stream for path ('-' = stdin), gunzipped for .gz."""
    if path == "-":
        if sys.stdin is None:  # started with stdin closed (<&-)
            raise RotcliError("<stdin>: standard input is closed; give the input file's name")
        return sys.stdin.buffer, False
    try:
        if os.path.isdir(path):
            raise RotcliError(f"{path}: is a directory, not a table file")
        f = open(path, "rb")
    except FileNotFoundError:
        raise RotcliError(f"{path}: no such file") from None
    except PermissionError:
        raise RotcliError(f"{path}: permission denied") from None
    except OSError as exc:
        raise RotcliError(f"{path}: {exc.strerror or exc}") from None
    if split_gz(path)[1]:
        import gzip

        g = gzip.GzipFile(fileobj=f, mode="rb")
        g.myfileobj = f  # closing the GzipFile closes the file too
        return g, True
    return f, True


class LineStream(io.RawIOBase):
    """Prefix bytes + the rest of a stream, transformed in blocks of whole lines.

    A block is cut only at a line end outside quoted cells, so a transform never sees half
    of a quoted cell.  ``regular`` stays True while every line passed on is one data row
    (no blank line, no quote that may hide a newline, no dropped comment line): then data
    row k is line k of the stream, which error messages use to name the line.
    """

    def __init__(self, head: bytes, raw, transform=None, source: str = "input", first_line: int = 1):
        self._pending = head
        self._raw = raw
        self._transform = transform
        self._carry = b""
        self._eof = False
        self._out = b""
        self._source = source
        self.tail = None  # the last line when it has no line end (a logger that stopped mid-line)
        self._line = first_line  # physical line number of the next block's first line
        self.recent: list = []  # (first line, block before, block after the transform), the last few
        self.regular = True
        self._last = b"\n"  # the byte before the block being looked at

    def line_of(self, text: str) -> int | None:
        """Physical line number of a recent line whose text is ``text`` (for error messages)."""
        want = text.encode("utf-8", errors="replace")
        for first, raw, out in reversed(self.recent):
            for block in (raw, out):
                at = block.find(want)
                while at >= 0:
                    end = at + len(want)
                    if (at == 0 or block[at - 1:at] == b"\n") and block[end:end + 1] in (b"", b"\n", b"\r"):
                        if block is raw or raw.count(b"\n") == out.count(b"\n"):
                            return first + block.count(b"\n", 0, at)
                        break
                    at = block.find(want, at + 1)
        return None

    def readable(self):
        return True

    def _fill(self):
        while not self._out and not (self._eof and not self._pending and not self._carry):
            if self._pending:
                block, self._pending = self._pending, b""
            elif not self._eof:
                block = read_raw(self._raw.read, BLOCK, self._source)
                if not block:
                    self._eof = True
            else:
                block = b""
            data = self._carry + block
            if self._eof and not self._pending:
                self._carry, whole = b"", data
            else:
                cut = last_line_end(data) if self._transform is not None else data.rfind(b"\n") + 1
                self._carry, whole = data[cut:], data[:cut]
            raw_whole = whole
            if self._eof and not self._pending and whole and not whole.endswith(b"\n"):
                self.tail = whole[whole.rfind(b"\n") + 1:].decode("utf-8", errors="replace").rstrip("\r")
            lines = None  # line ends of raw_whole, counted once
            if whole and self.regular:
                self._check_regular(whole)
                lines = self._lines
            if whole and self._transform is not None:
                n = len(whole)
                whole = self._transform(whole)
                if self.regular and len(whole) < n and whole.count(b"\n") != self._lines:
                    self.regular = False  # a comment line was dropped
            if raw_whole:
                self.recent = (self.recent + [(self._line, raw_whole, whole)])[-4:]
                self._line += raw_whole.count(b"\n") if lines is None else lines
            self._out = whole
            if self._eof and not self._carry and not self._pending and not self._out:
                return

    def _check_regular(self, block: bytes) -> None:
        """Line ends counted, and regular = False at a quote or a blank line (issue 29: with
        NumPy, not bytes.count and two-byte searches, which took 0.2 s of CPU a 1e6-row CSV
        on the reader's thread, holding the GIL)."""
        nl = np.frombuffer(block, dtype=np.uint8) == 10
        self._lines = int(np.count_nonzero(nl))
        if b'"' in block or (self._last == b"\n" and block[:1] in b"\r\n") or \
                bool(np.logical_and(nl[1:], nl[:-1]).any()) or (b"\r" in block and b"\n\r\n" in block):
            self.regular = False  # a quote may hide a line end; "\n\n", "\n\r\n": blank lines
        self._last = block[-1:]

    def readinto(self, b):
        if not self._out:
            self._fill()
        n = min(len(b), len(self._out))
        b[:n] = self._out[:n]
        self._out = self._out[n:]
        return n

    def read(self, size=-1):
        if size is None or size < 0:
            chunks = []
            while True:
                c = self.read(BLOCK)
                if not c:
                    return b"".join(chunks)
                chunks.append(c)
        if not self._out:
            self._fill()
        out, self._out = self._out[:size], self._out[size:]
        return out


def make_transform(comment: str | None, whitespace: bool):
    """block -> block: comment lines dropped, blank runs collapsed (quoted cells kept as they are)."""
    steps = []
    if comment:
        steps.append(comment_dropper(comment))
    if whitespace:
        steps.append(collapse_blanks)
    if not steps:
        return None

    def run(block):
        for s in steps:
            block = s(block)
        return block

    return run


_MAGIC = (
    (b"PAR1", "a Parquet file; use --input-format parquet or name it .parquet"),
    (b"\x1f\x8b", "gzip-compressed; name it .gz (e.g. data.csv.gz)"),
    (b"\x89PNG", "a PNG image"),
    (b"\xff\xd8\xff", "a JPEG image"),
    (b"PK\x03\x04", "a zip archive (an .xlsx workbook?); export it as CSV"),
    (b"%PDF", "a PDF document"),
    (b"\xd0\xcf\x11\xe0", "an old Office document (.xls?); export it as CSV"),
    (b"\xff\xfe", "UTF-16 text; convert it to UTF-8 (iconv -f UTF-16 -t UTF-8)"),
    (b"\xfe\xff", "UTF-16 text; convert it to UTF-8 (iconv -f UTF-16 -t UTF-8)"),
)


def refuse_binary(sample: bytes, source: str) -> None:
    """A text table holds no NUL bytes: name what the file is instead of parsing noise."""
    for magic, what in _MAGIC:
        if sample.startswith(magic):
            if magic == b"\x1f\x8b" and source == "<stdin>":  # a pipe has no name to give .gz
                what = "gzip-compressed; decompress it into the pipe (zcat FILE.gz | rotcli ...) or give FILE.gz"
            raise RotcliError(f"{source}: this is not a text table: it is {what}")
    head = sample[: 1 << 16]
    if b"\x00" in head:
        at = head.index(b"\x00")
        raise RotcliError(
            f"{source}: this is not a text table (binary data: a NUL byte at offset {at}); "
            "check the file, or give --input-format"
        )


def short(exc) -> str:
    s = " ".join(str(exc).split())
    return s if len(s) < 300 else s[:297] + "..."
