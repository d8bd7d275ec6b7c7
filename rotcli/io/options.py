"""Options for reading and writing tables, and how a file's format is chosen."""

from __future__ import annotations

import os
from dataclasses import dataclass

from ..errors import RotcliUsageError

TEXT_FORMATS = ("csv", "tsv", "txt")
POSE_LAYOUTS = ("tum", "kitti", "euroc")  # trajectory files (rotcli/io/poses.py)
# formats with a fixed layout of their own: written by the commands (rotcli/io/bvh_writer.py,
# rotcli/io/poses.py), which know the skeleton or the pose columns, not by a plain TableSink
LAYOUT_FORMATS = ("bvh",) + POSE_LAYOUTS
FORMATS = TEXT_FORMATS + ("parquet",) + LAYOUT_FORMATS

_EXTENSIONS = {
    ".csv": "csv",
    ".tsv": "tsv",
    ".tab": "tsv",
    ".txt": "txt",
    ".dat": "txt",
    ".sto": "tsv",  # OpenSim storage files: tab-separated after an 'endheader' line
    ".mot": "tsv",
    ".parquet": "parquet",
    ".pq": "parquet",
    ".bvh": "bvh",
    ".tum": "tum",  # trajectory layouts by their own names (issue 30: -o out.kitti wrote CSV)
    ".kitti": "kitti",
    ".euroc": "euroc",
}

_ALIASES = {"text": "txt", "whitespace": "txt", "ws": "txt", "tab": "tsv", "pq": "parquet"}


@dataclass
class ReadOptions:
    """How to read an input table (SPEC 4)."""

    format: str | None = None  # 'csv'|'tsv'|'txt'|'parquet'; None: from the extension
    delimiter: str | None = None  # None: sniffed (comma, tab, semicolon, whitespace)
    skip_rows: int = 0  # physical lines skipped before anything else
    comment: str | None = None  # lines starting with it are skipped (may be several chars)
    no_header: bool = False  # columns are named '0', '1', ...
    chunk_rows: int = 262144  # rows per batch when streaming
    times_file: str | None = None  # KITTI poses: the times file, one time (seconds) per line
    bad_lines: str = "error"  # 'error' or 'skip': lines with the wrong number of fields


@dataclass
class WriteOptions:
    """How to write an output table (SPEC 4)."""

    format: str | None = None  # None: from the output extension; stdout -> csv
    float_format: str | None = None  # printf style, e.g. '%.6f'; None: shortest round trip
    overwrite: bool = False
    delimiter: str | None = None  # None: ',' csv, '\t' tsv, ' ' txt
    # Parquet output: turn raw-text columns into int64/float64 where exact.  None: when an
    # input is a text file (or stdin), not when every input is Parquet.
    infer_text: bool | None = None
    # The input's header cells as written ('#timestamp', ' p_RS_R_x [m]'): output columns of the
    # same names are headed so (text output with the input's delimiter), for tools that read
    # EuRoC / TUM files by their header text.
    header_text: dict | None = None
    header_delimiter: str | None = None


def normalise_format(fmt: str | None, option: str) -> str | None:
    if fmt is None:
        return None
    f = str(fmt).strip().lower().lstrip(".")
    f = _ALIASES.get(f, f)
    if f not in FORMATS:
        raise RotcliUsageError(
            f"{option} {fmt!r}: unknown format; use one of {', '.join(FORMATS)}", option=option
        )
    return f


def split_gz(path: str) -> tuple[str, bool]:
    """('a.csv.gz') -> ('a.csv', True)."""
    if path.lower().endswith(".gz"):
        return path[:-3], True
    return path, False


def format_from_path(path: str | None) -> str | None:
    """The format the extension names, or None (stdin/stdout, unknown extension)."""
    if path is None or path == "-":
        return None
    base, _ = split_gz(path)
    ext = os.path.splitext(base)[1].lower()
    return _EXTENSIONS.get(ext)


def resolve_format(path: str | None, fmt: str | None, option: str, *, default: str = "csv") -> str:
    """Explicit format, else from the extension, else ``default`` (for '-' and unknown).

    For a table sink: a format with a layout of its own (BVH, TUM, KITTI, EuRoC) is a usage
    error; the commands write those (see output_layout).
    """
    f = normalise_format(fmt, option)
    if f is None:
        f = format_from_path(path)
    if f is None:
        f = default
    if f in LAYOUT_FORMATS:
        where = path if fmt is None and path not in (None, "-") else f"{option} {fmt}"
        raise RotcliUsageError(
            f"{where}: {f.upper()} output is written by rotcli convert and resample, which know its "
            "skeleton or pose columns; a plain table is .csv, .tsv, .txt or .parquet", option=option
        )
    if f == "parquet" and path not in (None, "-") and split_gz(path)[1]:
        raise RotcliUsageError(
            f"{path}: Parquet is compressed inside the file; drop the .gz", option=option
        )
    return f


def output_layout(path: str | None, fmt: str | None) -> str | None:
    """'bvh', 'tum', 'kitti' or 'euroc' when the output has a layout of its own, else None."""
    f = normalise_format(fmt, "--output-format") or format_from_path(None if path == "-" else path)
    return f if f in LAYOUT_FORMATS else None


def unknown_extension_note(path: str | None, fmt: str | None) -> str | None:
    """One note where ``-o PATH``'s extension names no format and --output-format is not
    given: what is written instead (CSV), and how to choose (issue 30)."""
    if fmt is not None or path in (None, "-") or format_from_path(path) is not None:
        return None
    base, gz = split_gz(path)
    ext = os.path.splitext(base)[1]
    what = f"extension {ext!r} names no format" if ext else "no extension names the format"
    return (f"note: {path}: {what}; writing CSV{' (gzip)' if gz else ''} (choose with --output-format "
            f"{'|'.join(f for f in FORMATS if f != 'bvh')})")
