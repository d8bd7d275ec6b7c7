"""Reading the top of a text table: preamble, comment lines, header, delimiter.

Pure functions on the first bytes of a file, so they are easy to test.  The result says
where the data starts (a byte offset into the sample), which delimiter splits it and what
the columns are called.  Known exporter preambles are recognised when ``skip_rows`` is 0:
OptiTrack Motive (multi-row header, names composed as '<body> <Rotation|Position> <axis>'),
Qualisys QTM ('NO_OF_FRAMES ...' key lines), OpenSim .sto/.mot ('endheader').
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass, field

from ..errors import RotcliError, RotcliUsageError
from .quoting import collapse_blanks, line_ends

WHITESPACE = "whitespace"
DEFAULT_COMMENTS = ("#", "//")
_NUM_RE = re.compile(r"^[+-]?(\d+\.?\d*([eE][+-]?\d+)?|\.\d+([eE][+-]?\d+)?|nan|inf|infinity)$", re.I)
_INT_RE = re.compile(r"^[+-]?\d+$")
_QTM_KEY = re.compile(r"^[A-Z][A-Z0-9_]*(\t|,|$)")


@dataclass
class Header:
    names: list[str]  # unique column names (after de-duplication), trailing dummy excluded
    delimiter: str  # one character, or WHITESPACE
    data_offset: int  # byte offset of the first data line in the sample
    data_line: int  # 1-based physical line number of the first data line
    trailing_empty: bool = False  # every line ends with a delimiter: one empty extra field
    vendor: str | None = None  # 'motive', 'qualisys', 'opensim' when recognised
    angle_unit: str | None = None  # 'deg'/'rad' the header declares (OpenSim inDegrees=yes, Qualisys 6D)
    position_unit: str | None = None  # 'mm'/'cm'/'m'/'in' the exporter declares (Qualisys: mm; Motive's Length Units)
    notes: list[str] = field(default_factory=list)
    header_from_comment: bool = False
    no_header: bool = False
    renamed: dict = field(default_factory=dict)  # de-duplicated name -> the name in the file
    raw_text: dict = field(default_factory=dict)  # name -> its header cell as written ('#timestamp', ' qx')


def _declared_unit(lines) -> str | None:
    """An OpenSim header's angle unit: ``inDegrees=yes|no``, or 'Angles are in degrees.'"""
    for text in lines:
        m = re.match(r"\s*indegrees\s*=\s*(yes|no|true|false)\b", text, re.I)
        if m:
            return "deg" if m.group(1).lower() in ("yes", "true") else "rad"
        m = re.search(r"angles are in (degrees|radians)", text, re.I)
        if m:
            return "deg" if m.group(1).lower() == "degrees" else "rad"
    return None


_MOTIVE_UNITS = {"meters": "m", "millimeters": "mm", "centimeters": "cm", "inches": "in"}


def _motive_length_unit(first_line: str) -> str | None:
    """Motive's first line holds ``...,Length Units,Meters,...`` (Meters, Millimeters,
    Centimeters or Inches; older exports say nothing)."""
    cells = [c.strip() for c in first_line.split(",")]
    for k, c in enumerate(cells[:-1]):
        if c.lower() == "length units":
            return _MOTIVE_UNITS.get(cells[k + 1].lower())
    return None


def delimiter_name(d: str) -> str:
    return {",": "comma", "\t": "tab", ";": "semicolon", " ": "space", WHITESPACE: "whitespace"}.get(d, repr(d))


def parse_delimiter(text: str | None) -> str | None:
    """--delimiter value -> one character or WHITESPACE (None: sniff)."""
    if text is None:
        return None
    t = str(text)
    named = {
        "tab": "\t", "\\t": "\t", "comma": ",", "semicolon": ";", "space": " ", "pipe": "|",
        "whitespace": WHITESPACE, "ws": WHITESPACE, "\\s+": WHITESPACE,
    }
    if t.lower() in named:
        return named[t.lower()]
    if len(t) == 1 and t not in "\r\n\"":
        return t
    raise RotcliUsageError(
        f"--delimiter {text!r}: give one character, or tab, comma, semicolon, space, whitespace",
        option="--delimiter",
    )


def split_line(line: str, delim: str) -> list[str]:
    if delim == WHITESPACE:
        if '"' in line:  # quoted cells keep their blanks: "a  b"
            try:
                return next(csv.reader([collapse_blanks(line.encode()).decode()], delimiter=" ", quotechar='"'))
            except (csv.Error, StopIteration):
                pass
        return line.split()
    try:
        return next(csv.reader([line], delimiter=delim, quotechar='"'))
    except (csv.Error, StopIteration):
        return line.split(delim)


def is_number(cell: str) -> bool:
    return bool(_NUM_RE.match(cell.strip()))


def _looks_like_data(fields: list[str]) -> bool:
    """All cells numeric or empty, at least one is a number that is not a plain integer."""
    cells = [f.strip() for f in fields]
    nonempty = [c for c in cells if c]
    if not nonempty or not all(is_number(c) for c in nonempty):
        return False
    return any(not _INT_RE.match(c) for c in nonempty)


def _comment_names_integer_row(fields: list[str], comment: str | None, delim: str) -> bool:
    """A line of plain integers under a comment line of as many fields that are not all
    numbers (EuRoC's `#timestamp [ns],w_RS_S_x,...` above `1403636579758555392,1,0,0,0`):
    the comment is the header and the line is data.  Without such a comment a line of
    integers stays a header (`0,1,2,3`)."""
    cells = [f.strip() for f in fields]
    if comment is None or not cells or not all(c and is_number(c) and _INT_RE.match(c) for c in cells):
        return False
    names = [c.strip() for c in split_line(comment.strip(), delim)]
    names = [c for c in names if c or delim != WHITESPACE]
    return len(names) == _count(delim.join(fields), delim) and not all(c and is_number(c) for c in names)


def _count(line: str, delim: str) -> int:
    n = len(split_line(line, delim))
    if delim != WHITESPACE and line.rstrip("\r").endswith(delim) and n > 1:
        n -= 1  # a trailing delimiter adds no column
    return n


def sniff_delimiter(lines: list[str], fmt: str) -> str:
    """Pick the delimiter that splits every line into the same number (>1) of fields."""
    order = [",", "\t", ";", "|", WHITESPACE]
    if fmt == "tsv":
        order = ["\t"] + [d for d in order if d != "\t"]
    elif fmt == "txt":
        order = ["\t", WHITESPACE, ",", ";", "|"]
    lines = [ln for ln in lines if ln.strip()][:64]
    if not lines:
        return "\t" if fmt == "tsv" else (WHITESPACE if fmt == "txt" else ",")
    best, best_score = None, None
    for d in order:
        counts = [_count(ln, d) for ln in lines]
        if min(counts) < 2:
            continue
        # The header and every data line agree: a clean hit.  Otherwise score by agreement.
        agree = sum(1 for c in counts if c == counts[-1]) / len(counts)
        if agree == 1.0:
            return d
        score = (agree, counts[-1])
        if best_score is None or score > best_score:
            best, best_score = d, score
    if best is not None and best_score[0] >= 0.8:
        return best
    return "\t" if fmt == "tsv" else (WHITESPACE if fmt == "txt" else ",")


def unique_names(raw: list[str]) -> list[str]:
    """Strip names; empty -> 'Unnamed: i', duplicates -> 'name.1', 'name.2' (as pandas)."""
    out: list[str] = []
    used: set[str] = set()
    counts: dict[str, int] = {}
    for i, n in enumerate(raw):
        n = n.strip() or f"Unnamed: {i}"
        if n in used:
            base = n
            k = counts.get(base, 0)
            while f"{base}.{k + 1}" in used:
                k += 1
            n = f"{base}.{k + 1}"
            counts[base] = k + 1
        used.add(n)
        out.append(n)
    return out


def duplicate_renames(raw: list[str], names: list[str]) -> dict:
    """{name given by unique_names: the name in the file} for the duplicates it renamed."""
    return {n: r.strip() for n, r in zip(names, raw) if r.strip() and n != r.strip()}


def _lines_with_offsets(sample: bytes, at_eof: bool):
    """[(text_without_eol, start_offset, end_offset_after_eol)] of the complete lines."""
    out = []
    pos = 0
    n = len(sample)
    # line ends outside quoted cells: a quoted header name or cell may hold a newline
    ends = line_ends(sample)
    if at_eof and (ends[-1] if ends else 0) < n:
        ends.append(n)
    for j_end in ends:
        raw = sample[pos:j_end]
        text = raw.decode("utf-8", errors="replace").rstrip("\n").rstrip("\r")
        out.append((text, pos, j_end))
        pos = j_end
    return out


def _starts_with_comment(text: str, prefixes) -> str | None:
    s = text.lstrip()
    for p in prefixes:
        if s.startswith(p):
            return p
    return None


def _motive(lines, start: int):
    """OptiTrack Motive CSV: compose one name per column from the Name, category and axis rows."""
    hdr = None
    for k in range(start + 1, min(len(lines), start + 30)):
        f = split_line(lines[k][0], ",")
        if f and f[0].strip() == "Frame":
            hdr = k
            break
    if hdr is None:
        return None
    axis = split_line(lines[hdr][0], ",")
    name_row = cat_row = None
    for k in range(start + 1, hdr):
        f = split_line(lines[k][0], ",")
        if len(f) >= 2 and f[0] == "" and f[1].strip() == "Name":
            name_row = f
        elif len(f) >= 3 and f[0] == "" and f[1] == "":
            cat_row = f
    names = []
    for j, a in enumerate(axis):
        parts = []
        if j >= 2:
            for row in (name_row, cat_row):
                if row is not None and j < len(row) and row[j].strip():
                    parts.append(row[j].strip())
        if a.strip():
            parts.append(a.strip())
        names.append(" ".join(parts))
    return hdr, names


def _data_lines(lines, i, prefixes, limit=200):
    return [(k, lines[k][0]) for k in range(i, min(len(lines), i + limit))
            if lines[k][0].strip() and _starts_with_comment(lines[k][0], prefixes) is None]


def _sniff_past_preamble(lines, i, prefixes, fmt, delimiter):
    """The delimiter of the data rows, when a metadata block above them confused the sniff."""
    cand = _data_lines(lines, i, prefixes)
    if len(cand) < 8:
        return delimiter
    if len({_count(t, delimiter) for _, t in cand[-16:]}) == 1 and _count(cand[-1][1], delimiter) > 1:
        return delimiter
    tail = [t for _, t in cand[len(cand) // 2:]][-32:]
    d = sniff_delimiter(tail, fmt)
    return d if len({_count(t, d) for t in tail}) == 1 and _count(tail[-1], d) > 1 else delimiter


def _table_start(lines, i, prefixes, delimiter) -> int:
    """The header line: the first line from ``i`` whose field count matches the data after it.

    A metadata block before the header (Xsens DOT: 'DeviceTag:,..' lines whose number changes
    between firmware versions) has fewer fields than the table.  Files whose first line already
    fits are left alone.
    """
    cand = _data_lines(lines, i, prefixes)
    if len(cand) < 4:
        return i
    counts = [_count(t, delimiter) for _, t in cand]
    tail = counts[len(counts) // 2:]
    want = max(set(tail), key=tail.count)
    if counts[0] == want or want < 2:
        return i
    for j in range(1, len(cand) - 1):
        follow = counts[j + 1: j + 4]
        if counts[j] == want and all(c == want for c in follow):
            if _looks_like_data(split_line(cand[j][1], delimiter)):
                return i  # no header line fits: leave it to the usual rules
            return cand[j][0]
    return i


def _check_utf8_header(raw: bytes, line: int, delimiter: str, source: str) -> None:
    """A header name that is not UTF-8 is an error naming its line and column, never U+FFFD."""
    try:
        raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = raw[: exc.start].decode("utf-8", errors="replace")
        col = len(split_line(before + "x", delimiter))
        name = split_line(raw.decode("utf-8", errors="backslashreplace").rstrip("\r\n"), delimiter)[col - 1:col]
        shown = repr(name[0][:40]) if name else "?"
        raise RotcliError(
            f"{source}: line {line} (the header), column {col} ({shown}): not UTF-8 text "
            f"(byte 0x{raw[exc.start]:02x}); save the file as UTF-8 (iconv -f LATIN1 -t UTF-8)"
        ) from None


def scan_header(sample: bytes, at_eof: bool, fmt: str, *, delimiter: str | None = None,
                skip_rows: int = 0, comment: str | None = None, no_header: bool = False,
                source: str = "input") -> Header:
    """Find the header and the start of the data in the first bytes of a text table."""
    lines = _lines_with_offsets(sample, at_eof)
    if skip_rows < 0:
        raise RotcliUsageError("--skip-rows must be 0 or more", option="--skip-rows")
    i = skip_rows
    vendor = None
    angle_unit = None
    position_unit = None
    notes: list[str] = []
    motive_names = None
    if skip_rows == 0 and lines:
        m = re.fullmatch(r"\s*sep=(.)\s*", lines[0][0], re.I)
        if m:  # Excel's delimiter line
            i = 1
            if delimiter is None:
                delimiter = m.group(1)
            notes.append(f"first line {lines[0][0].strip()!r} (for Excel) skipped")
    if skip_rows == 0 and i < len(lines):
        first = lines[i][0]
        if first.startswith("Format Version,"):
            m = _motive(lines, i)
            if m is not None:
                i, motive_names = m
                vendor = "motive"
                position_unit = _motive_length_unit(first)
        elif first.startswith("NO_OF_FRAMES"):
            while i < len(lines) and _QTM_KEY.match(lines[i][0]):
                i += 1
            vendor = "qualisys"
            angle_unit = "deg"  # QTM writes its 6DOF Euler angles in degrees
            position_unit = "mm"  # and its 6DOF positions in millimetres (QTM's TSV export, always)
        else:
            for k in range(min(len(lines), 200)):
                if lines[k][0].strip().lower() == "endheader":
                    i = k + 1
                    vendor = "opensim"
                    angle_unit = _declared_unit([ln[0] for ln in lines[:k]])
                    break
    prefixes = (comment,) if comment else DEFAULT_COMMENTS
    last_comment = None
    last_lead = ""
    if motive_names is None:
        while i < len(lines):
            text = lines[i][0]
            p = _starts_with_comment(text, prefixes)
            if p is not None:
                last_comment = text.lstrip()[len(p):]
                last_lead = text.lstrip()[: len(p) + len(last_comment) - len(last_comment.lstrip())]
                i += 1
            elif not text.strip():
                i += 1
            else:
                break
    if i >= len(lines):
        if not lines and at_eof:
            raise RotcliError(f"{source}: the file is empty")
        if not at_eof and len(sample) > (1 << 20) and sample.find(b"\n", lines[-1][2] if lines else 0) < 0:
            raise RotcliError(
                f"{source}: no line end in the first {len(sample) >> 20} MB after line {len(lines)}; "
                "a header that long is not supported (is this a text table?)"
            )
        raise RotcliError(
            f"{source}: no header or data line found"
            + (f" after skipping {skip_rows} line(s)" if skip_rows else "")
            + "; check --skip-rows and --comment"
        )
    body = [t for t, _, _ in lines[i + 1 : i + 65] if t.strip() and _starts_with_comment(t, prefixes) is None]
    head_text = lines[i][0]
    if delimiter is None:
        if motive_names is not None:
            delimiter = ","
        else:
            delimiter = sniff_delimiter([head_text] + body, fmt)
            if skip_rows == 0 and vendor is None:
                delimiter = _sniff_past_preamble(lines, i, prefixes, fmt, delimiter)
    if skip_rows == 0 and vendor is None and motive_names is None and not no_header:
        k = _table_start(lines, i, prefixes, delimiter)
        if k != i:
            notes.append(f"{k - i} line(s) before the header skipped (a metadata block: the header is "
                         f"line {k + 1}, the first line with as many fields as the data)")
            i = k
            body = [t for t, _, _ in lines[i + 1 : i + 65] if t.strip() and _starts_with_comment(t, prefixes) is None]
            head_text = lines[i][0]
    head_fields = split_line(head_text, delimiter)
    ncols_data = _count(body[0], delimiter) if body else None

    header_from_comment = False
    data_index = i + 1
    if motive_names is not None:
        raw_names = motive_names
    elif no_header:
        data_index = i
        raw_names = None
    elif _looks_like_data(head_fields) or _comment_names_integer_row(head_fields, last_comment, delimiter):
        data_index = i
        n = _count(head_text, delimiter)
        cf = split_line(last_comment.strip(), delimiter) if last_comment is not None else None
        if cf is not None and len([c for c in cf if c.strip() or delimiter != WHITESPACE]) == n:
            raw_names = cf
            header_from_comment = True
            notes.append("header taken from the comment line above the data")
        else:
            raw_names = None
            no_header = True
            notes.append("no header line (the first line is numbers): columns named 0, 1, 2, ...")
    else:
        raw_names = head_fields
        _check_utf8_header(sample[lines[i][1]:lines[i][2]], sample.count(b"\n", 0, lines[i][1]) + 1,
                           delimiter, source)

    # Trailing delimiter on every line (Qualisys): one empty field at the end.
    trailing = False
    ref_text = lines[data_index][0] if data_index < len(lines) else None
    if delimiter != WHITESPACE and ref_text is not None:
        data_fields = split_line(ref_text, delimiter)
        if raw_names is None:
            if ref_text.endswith(delimiter) and len(data_fields) > 1:
                trailing = True
                raw_names = [str(k) for k in range(len(data_fields) - 1)]
            else:
                raw_names = [str(k) for k in range(len(data_fields))]
        else:
            if len(raw_names) > 1 and raw_names[-1].strip() == "" and len(data_fields) == len(raw_names):
                if data_fields[-1].strip() == "":
                    raw_names = raw_names[:-1]
                    trailing = True
            elif len(data_fields) == len(raw_names) + 1 and data_fields[-1].strip() == "":
                trailing = True
    elif raw_names is None:
        n = len(split_line(ref_text, delimiter)) if ref_text is not None else 0
        raw_names = [str(k) for k in range(n)]
    del ncols_data
    names = unique_names(raw_names)
    if header_from_comment and names and names[0].startswith(("#", "//")):
        names[0] = names[0].lstrip("#/ ")
    renamed = duplicate_renames(raw_names, names)
    raw_text = {}
    if not no_header and motive_names is None:
        cells = list(raw_names)
        if header_from_comment and cells:
            cells[0] = last_lead + cells[0].strip()
        raw_text = {n: c for n, c in zip(names, cells) if c != n and n not in renamed and c.strip()}
    for new_name, old_name in renamed.items():
        notes.append(f"column name {old_name!r} appears more than once: a later one is called {new_name!r}")
    off = lines[data_index][1] if data_index < len(lines) else (lines[-1][2] if lines else 0)
    return Header(
        names=names,
        delimiter=delimiter,
        data_offset=off,
        data_line=sample.count(b"\n", 0, off) + 1,  # physical: a quoted header name may hold a newline
        trailing_empty=trailing,
        vendor=vendor,
        angle_unit=angle_unit,
        position_unit=position_unit,
        notes=notes,
        header_from_comment=header_from_comment,
        no_header=no_header,
        renamed=renamed,
        raw_text=raw_text,
    )
