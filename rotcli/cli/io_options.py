"""Click options for reading and writing tables, shared by convert, resample and info, and the
output layout options of convert and resample (BVH, TUM / KITTI / EuRoC, --unwrap)."""

from __future__ import annotations

import click

from .options import apply_options

_FORMATS = ["csv", "tsv", "txt", "parquet", "bvh", "tum", "kitti", "euroc"]
_INPUT_FORMATS = _FORMATS

# --chunk-rows: below MIN_CHUNK_ROWS the fixed cost of a chunk (a device call, Arrow
# compute calls per column) dominates, about a millisecond a chunk, so smaller values are
# raised to it (1024 rows of 100 columns is under 1 MB); above MAX_CHUNK_ROWS is a typo.
MIN_CHUNK_ROWS = 1024
MAX_CHUNK_ROWS = 1 << 30


class ChunkRows(click.ParamType):
    """A whole number of rows from 1 to MAX_CHUNK_ROWS."""

    name = "N"

    def convert(self, value, param, ctx):
        if isinstance(value, int) and not isinstance(value, bool):
            n = value
        else:
            text = str(value).strip()
            n = int(text) if text.lstrip("+").isdigit() or (text.startswith("-") and text[1:].isdigit()) else None
        if n is None or not 1 <= n <= MAX_CHUNK_ROWS:
            self.fail(f"{str(value)[:40]!r}: give a whole number of rows from 1 to {MAX_CHUNK_ROWS}", param, ctx)
        return n


def input_options(f):
    """--input-format, --delimiter, --skip-rows, --comment, --no-header, --chunk-rows."""
    opts = [
        click.option("--input-format", type=click.Choice(_INPUT_FORMATS, case_sensitive=False), default=None,
                     help="Input format (default: from the extension; stdin: csv). "
                     "txt = whitespace-separated; bvh = BVH motion capture; tum, kitti, euroc = "
                     "trajectory files."),
        click.option("--delimiter", metavar="CHAR", default=None,
                     help="Input field delimiter: one character, or tab, comma, semicolon, space, "
                     "whitespace (default: sniffed)."),
        click.option("--skip-rows", type=click.IntRange(min=0), default=0, metavar="N",
                     help="Skip N lines at the top before the header (known exporter headers such as "
                     "OptiTrack, Qualisys and OpenSim are found without it)."),
        click.option("--comment", metavar="PREFIX", default=None,
                     help="Skip lines starting with PREFIX, e.g. '#' or '//' (leading '#' and '//' "
                     "lines are skipped anyway)."),
        click.option("--no-header", is_flag=True,
                     help="The first line is data; columns are named 0, 1, 2, ..."),
        click.option("--bad-lines", type=click.Choice(["error", "skip"]), default="error", show_default=True,
                     help="Lines with the wrong number of fields: an error naming the line, or skip and "
                     "count them (a cut-off last line is always skipped with a warning)."),
        click.option("--chunk-rows", type=ChunkRows(), default=262144, show_default=True,
                     metavar="N", help=f"Rows per chunk when streaming (bounds memory; at least {MIN_CHUNK_ROWS})."),
        click.option("--times-input", metavar="FILE", default=None,
                     help="KITTI poses (--input-format kitti): their times file, one time in seconds "
                     "per line, read as the column 'timestamp'."),
    ]
    return apply_options(f, opts)


def output_options(f):
    """-o/--output, --output-format, --float-format, --overwrite."""
    opts = [
        click.option("-o", "--output", metavar="OUTPUT", default=None,
                     help="Output file (default: stdout; '-' = stdout). Format from its extension; "
                     ".gz compresses text."),
        click.option("--output-format", type=click.Choice(_FORMATS, case_sensitive=False), default=None,
                     help="Output format (default: from the extension; stdout: csv). bvh: the input "
                     "BVH's skeleton with the new frames; tum, kitti, euroc: one pose a line."),
        click.option("--float-format", metavar="FMT", default=None,
                     help="printf-style format for computed floats, e.g. %.6f (default: the shortest "
                     "text that reads back to the same number)."),
        click.option("--overwrite", is_flag=True, help="Replace OUTPUT if it exists."),
    ]
    return apply_options(f, opts)


def read_options_from(kwargs: dict):
    """ReadOptions from the values of :func:`input_options` in a command's kwargs."""
    from ..io import ReadOptions

    return ReadOptions(
        format=kwargs.get("input_format"),
        delimiter=kwargs.get("delimiter"),
        skip_rows=kwargs.get("skip_rows") or 0,
        comment=kwargs.get("comment"),
        no_header=bool(kwargs.get("no_header")),
        chunk_rows=max(MIN_CHUNK_ROWS, kwargs.get("chunk_rows") or 262144),
        times_file=kwargs.get("times_input"),
        bad_lines=kwargs.get("bad_lines") or "error",
    )


def write_options_from(kwargs: dict):
    """WriteOptions from the values of :func:`output_options` in a command's kwargs."""
    from ..io import WriteOptions

    return WriteOptions(
        format=kwargs.get("output_format"),
        float_format=kwargs.get("float_format"),
        overwrite=bool(kwargs.get("overwrite")),
    )


def layout_options(f):
    """--unwrap/--no-unwrap, --position, --times-output."""
    opts = [
        click.option("--unwrap/--no-unwrap", "unwrap", default=None,
                     help="Euler, rotation-vector and axis-angle output: each row the equivalent value "
                     "closest to the previous row's (no jumps of a turn; default: on for BVH output, "
                     "else off: scipy's ranges)."),
        click.option("--position", metavar="X,Y,Z", multiple=True,
                     help="The position columns, moved with --axes/--pre/--invert/--relative-to as the "
                     "rotations are. TUM/KITTI/EuRoC output: default found by name (x,y,z, tx.., p_*_x, "
                     "pos_x, 'Position X', KITTI's translation). A table: once per rotation group, in "
                     "group order ('-' for a group without)."),
        click.option("--times-output", metavar="FILE", default=None,
                     help="KITTI output: write the times (seconds, one a line) to FILE."),
    ]
    return apply_options(f, opts)


def time_options(f):
    """--time, --time-unit (convert: for pose output; resample has its own)."""
    f = click.option("--time-unit", type=click.Choice(["s", "ms", "us", "ns"]), default=None,
                     help="The unit of the time column (TUM/KITTI/EuRoC output, the clean options; "
                     "default: the input layout's, else from its name or size).")(f)
    f = click.option("--time", "time_col", metavar="COL", default=None,
                     help="The time column of TUM/KITTI/EuRoC output and of the clean options "
                     "(default: found by name).")(f)
    return f
