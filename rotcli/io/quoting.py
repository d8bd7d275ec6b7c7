"""Quote-aware byte operations on text tables: line ends, comment lines, blank runs.

A quoted cell (``"..."`` with ``""`` for a quote inside) may hold newlines, delimiters,
blanks and comment prefixes; none of them counts as structure there.  As in pyarrow's
parser, a quote opens a cell only at the start of a field (the start of a line, or after a
delimiter: comma, tab, semicolon, pipe or blank); elsewhere (``5"``) it is a character.

Blocks without a quote take the fast paths (plain ``rfind``/regex), so files without
quotes pay nothing.
"""

from __future__ import annotations

import re

_FIELD_START = rb'(?<![^\n\r,\t;| ])'
# a quoted cell, closed or running to the end of the data (group 1: the closing quote)
_QUOTED = _FIELD_START + rb'"(?:[^"]|"")*(")?'
_LINE_TOKENS = re.compile(_QUOTED + rb'|\n')


def line_ends(data: bytes) -> list[int]:
    """Offsets just after each line end (``\\n``) that is not inside a quoted cell.

    A quoted cell still open at the end of ``data`` (or whose closing quote is the last
    byte, which may be the first of a ``""`` pair) ends the scan: no line end after its
    start is reported.
    """
    if b'"' not in data:
        out, pos = [], data.find(b"\n")
        while pos >= 0:
            out.append(pos + 1)
            pos = data.find(b"\n", pos + 1)
        return out
    out = []
    n = len(data)
    for m in _LINE_TOKENS.finditer(data):
        if m.group(0) == b"\n":
            out.append(m.end())
        elif m.group(1) is None or m.end() == n:
            break  # open at the end of the data: the line goes on in the next block
    return out


def last_line_end(data: bytes) -> int:
    """Offset after the last line end outside quotes (0: none), for cutting a block."""
    if b'"' not in data:
        return data.rfind(b"\n") + 1
    ends = line_ends(data)
    return ends[-1] if ends else 0


def comment_dropper(comment: str):
    """block -> block without the lines whose first non-blank text is ``comment``."""
    key = comment.encode()
    plain = re.compile(rb"(?m)^[ \t]*" + re.escape(key) + rb"[^\n]*(\n|\Z)")
    quoted = re.compile(_FIELD_START + rb'"(?:[^"]|"")*"?|(?m:^[ \t]*' + re.escape(key) + rb"[^\n]*(?:\n|\Z))")

    def keep_quoted(m):
        return m.group(0) if m.group(0)[:1] == b'"' else b""

    def drop(block: bytes) -> bytes:
        if key not in block:
            return block
        if b'"' not in block:
            return plain.sub(b"", block)
        return quoted.sub(keep_quoted, block)

    return drop


_RUNS = re.compile(rb"[ \t]+")
_EDGES = re.compile(rb"(?m)^ | (?=\r?$)")
_Q_RUNS = re.compile(_FIELD_START + rb'"(?:[^"]|"")*"?|[ \t]+')
_Q_EDGES = re.compile(_FIELD_START + rb'"(?:[^"]|"")*"?|(?m:^ )|(?m: (?=\r?$))')


def _quoted_or(repl: bytes):
    def sub(m):
        g = m.group(0)
        return g if g[:1] == b'"' else repl

    return sub


def collapse_blanks(block: bytes) -> bytes:
    """Runs of blanks and tabs -> one space, none at line starts and ends; quoted cells kept."""
    if b'"' not in block:
        return _collapse_plain(block)
    return _Q_EDGES.sub(_quoted_or(b""), _Q_RUNS.sub(_quoted_or(b" "), block))


def _collapse_plain(block: bytes) -> bytes:
    """collapse_blanks of a block without quotes, as ``_EDGES.sub(b"", _RUNS.sub(b" ", block))``
    does it, with bytes.replace: a regex substitution per blank took 10 s for a 160 MB TUM
    file whose blanks are all single spaces already (then nothing here copies the block)."""
    if b"\t" in block:
        block = block.replace(b"\t", b" ")
    while b"  " in block:
        block = block.replace(b"  ", b" ")
    if b"\n " in block:  # a line's leading blank (the regex's ^ follows a \n only)
        block = block.replace(b"\n ", b"\n")
    if b" \r\n" in block:  # a trailing one, before \r\n or \n (in this order: the regex does not
        block = block.replace(b" \r\n", b"\r\n")  # strip the blank that " \r \n" -> " \r\n" leaves)
    if b" \n" in block:
        block = block.replace(b" \n", b"\n")
    if block.startswith(b" "):
        block = block[1:]
    if block.endswith(b" "):
        block = block[:-1]
    elif block.endswith(b" \r"):
        block = block[:-2] + b"\r"
    return block
