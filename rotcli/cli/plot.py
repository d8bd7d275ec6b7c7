"""``rotcli plot``: draw the rotation tracks of a file (and files to compare) to PNG, SVG or PDF."""

from __future__ import annotations

import os

import click

from .io_options import input_options, read_options_from
from .options import CONTEXT_SETTINGS, SPEC, column_groups, debug_option, engine_options, make_converter, note


@click.command("plot", context_settings=CONTEXT_SETTINGS)
@click.argument("input", metavar="INPUT")
@click.option("-o", "--output", metavar="FILE", default=None,
              help="FILE.png, FILE.svg or FILE.pdf (default: INPUT's name with .png, in the current folder).")
@click.option("--overwrite", is_flag=True, help="Replace the output file if it exists.")
@click.option("--time", "time_col", default=None, metavar="COL",
              help="The time column, or SECS+NSECS (default: found as `rotcli info` finds it, else the "
              "x axis is the row number).")
@click.option("--time-unit", type=click.Choice(["s", "ms", "us", "ns"]), default=None,
              help="Unit of the time column (default: from its name, then its values, as `rotcli info` says).")
@click.option("--from", "from_spec", type=SPEC, default=None,
              help="Input representation (found from the column names when omitted).")
@click.option("-c", "--columns", "columns", multiple=True, metavar="A,B,C,...",
              help="Columns of one rotation group, in --from order; repeat for several groups.")
@click.option("--as", "shown", default=None, metavar="SPEC|speed|rates",
              help="Draw the components as this representation (e.g. euler:ZYX:deg, quat, rotvec), "
              "'speed' for the angular speed alone, or 'rates' ('rates:world') for the angular velocity "
              "components in deg/s (default: the file's own representation).")
@click.option("--compare", multiple=True, metavar="FILE[:FORMAT]",
              help="Overlay another file (e.g. the resampled output) as dots; groups are matched by "
              "column names, then group names. Repeat for several. Read by its own layout: FORMAT as "
              "--input-format (gt.txt:tum, data.csv:euroc; default from its extension, delimiter sniffed); "
              "its time: INPUT's column name if it has one, else its own, in its own unit.")
@click.option("--no-unwrap", is_flag=True, help="Draw Euler angles in their ranges (default: unwrapped).")
@click.option("--global", "world", is_flag=True,
              help="BVH input: draw each joint's world rotation (its parent chain composed), not the local one.")
@click.option("--joints", metavar="A,B,...", default=None, help="With --global: only these joints.")
@engine_options
@input_options
@click.option("-q", "--quiet", is_flag=True, help="No notes on stderr (warnings and errors still show).")
@debug_option
def plot(input, output, overwrite, time_col, time_unit, from_spec, columns, shown, compare, no_unwrap, world,
         joints, device, precision, quiet, **io_kwargs):
    """Draw the rotation groups of INPUT over time, to a PNG, SVG or PDF file.

    Per group: the components (Euler angles unwrapped) and the angular speed in deg/s
    from consecutive rows, with marks for NaN rows, gimbal-lock rows, quaternion sign
    flips and gaps longer than 10 median steps.  Long files are drawn at the figure's
    resolution (the first, last, lowest and highest row of each pixel column).
    Needs matplotlib: pip install "rotcli[plot]".

    \b
    Examples:
      rotcli plot track.csv                            (writes track.png)
      rotcli plot track.csv --as euler:ZYX:deg -o track.svg
      rotcli resample track.csv --time t --rate 30 -o t30.csv
      rotcli plot track.csv --time t --compare t30.csv -o check.png
      rotcli plot gt.csv --input-format euroc --compare est.txt:tum -o overlay.png
      rotcli plot imu.csv --from quat:xyzw -c qx,qy,qz,qw --as speed -o speed.pdf
      rotcli plot walk.bvh --global --joints LeftKnee --as euler:ZXY:deg -o knee.png
    """
    from ..errors import RotcliUsageError
    from ..plot.data import parse_shown
    from ..plot.figure import FORMATS, import_matplotlib

    import_matplotlib()  # before any work: say at once what to install
    path = output or _default_output(input)
    fmt = FORMATS.get(os.path.splitext(path)[1].lower())
    if fmt is None:
        raise RotcliUsageError(f"-o {path}: give a file name ending in .png, .svg or .pdf", option="--output")
    from ..plot.data import compare_source

    compared = [compare_source(c)[0] for c in compare]
    _check_output(path, overwrite, [input, *compared])
    if "-" in compared:
        raise RotcliUsageError("--compare -: stdin can only be INPUT", option="--compare")
    view = parse_shown(shown)
    col_groups, _ = column_groups(columns, (), from_spec)
    # a named device is set up (and checked) at once; the default waits for the row count,
    # so that a small file never starts OpenCL (see make_converter)
    from ..engine.backend import Backend

    backend = Backend(device, precision)
    if backend.named:
        conv = make_converter(backend, precision, quiet)
    else:
        def conv(rows):
            return make_converter(backend, precision, quiet, rows=rows)

    from ..io.atomic import AtomicFile
    from ..plot.data import prepare
    from ..plot.figure import render

    ropts = read_options_from(io_kwargs)
    if joints and not world:
        raise RotcliUsageError("--joints applies with --global", option="--joints")
    import contextlib

    from ..skeleton.files import WorldTable
    from ..skeleton.options import SkeletonOptions

    world_opts = SkeletonOptions(world=True, joints=joints) if world else None
    with WorldTable(input, world_opts, ropts, device, precision) if world else contextlib.nullcontext(input) as source:
        data = prepare(source, ropts if not world else type(ropts)(format="parquet"), conv, col_groups=col_groups,
                       from_spec=from_spec, shown=view, time_col=time_col, time_unit=time_unit, compare=compare,
                       unwrap=not no_unwrap)
        data.notes = [line.replace(source, input) for line in data.notes]
        data.source = input if world else data.source
    if not quiet:
        for line in data.notes:
            note(line)
    with AtomicFile(path) as f:
        render(data, f, fmt)
    if not quiet:
        note(f"wrote {path} ({len(data.groups)} group{'s' if len(data.groups) != 1 else ''}, "
             f"{data.rows:,d} rows)")


def _default_output(input: str) -> str:
    from ..errors import RotcliUsageError

    if input == "-":
        raise RotcliUsageError("reading stdin: give the output file with -o FILE.png", option="--output")
    base = os.path.basename(input)
    if base.lower().endswith(".gz"):
        base = base[:-3]
    return os.path.splitext(base)[0] + ".png"


def _check_output(path: str, overwrite: bool, inputs) -> None:
    """Refuse a directory, an input file, or an existing file without --overwrite."""
    from ..errors import RotcliUsageError

    if os.path.isdir(path):
        raise RotcliUsageError(f"output {path} is a directory; give a file name", option="--output")
    if not os.path.exists(path):
        return
    for src in inputs:
        if src not in (None, "-"):
            try:
                same = os.path.samefile(src, path)
            except OSError:
                same = False
            if same:
                raise RotcliUsageError(f"output {path} is an input file; write to another file", option="--output")
    if not overwrite:
        raise RotcliUsageError(f"output {path} exists; pass --overwrite to replace it", option="--overwrite")
