"""``rotcli mean``: the chordal mean of each rotation group, one row per track (docs/clean.md)."""

from __future__ import annotations

import click

from ..errors import RotcliUsageError
from .io_options import input_options, output_options, read_options_from, write_options_from
from .options import CONTEXT_SETTINGS, SPEC, debug_option, engine_options, frame_options, note


@click.command("mean", context_settings=CONTEXT_SETTINGS)
@click.argument("input_path", metavar="INPUT")
@output_options
@click.option("--to", "to_spec", type=SPEC, required=True, help="Representation of the mean (e.g. quat).")
@click.option("--from", "from_spec", type=SPEC, default=None, help="Input representation (found when omitted).")
@click.option("-c", "--columns", "columns", multiple=True, metavar="A,B,C,...",
              help="Input columns of one rotation group, in --from order; repeat for several groups.")
@click.option("--out-columns", "out_columns", multiple=True, metavar="A,B,C,...",
              help="Output column names of one group; repeat in the order of --columns.")
@click.option("--by", default=None, metavar="COL[,COL]", help="One mean per track: rows with the same values.")
@click.option("--window", default=None, metavar="START:END",
              help="Only the rows with START <= time <= END (the time column's units).")
@click.option("--weights", default=None, metavar="COL", help="A column of non-negative weights.")
@click.option("--time", "time_col", default=None, metavar="COL", help="The time column of --window (default: found).")
@click.option("--time-unit", type=click.Choice(["s", "ms", "us", "ns"]), default=None,
              help="Unit of the time column (default: from its name or values).")
@engine_options
@frame_options
@input_options
@click.option("-q", "--quiet", is_flag=True, help="No notes on stderr (the spread still shows).")
@debug_option
def mean(input_path, to_spec, from_spec, columns, out_columns, by, window, weights, time_col, time_unit, device,
         precision, axes, pre, post, invert, relative_to, drop_reference, quiet, **io_kwargs):
    """Write the chordal mean rotation of each group of INPUT (scipy's Rotation.mean), one
    row per track with --by, and print its spread (rms and max angle from the mean).

    \b
    Examples:
      rotcli mean imu.csv --to quat
      rotcli mean trials.csv --by subject,trial --window 0:2 --to euler:ZYX:deg -o means.csv
    """
    from ..clean.meanfile import MeanJob, mean_file

    if relative_to is not None or drop_reference:
        raise RotcliUsageError("mean does not take --relative-to", option="--relative-to")
    job = MeanJob(from_spec=from_spec, to_spec=to_spec, columns=columns, out_columns=out_columns, device=device,
                  precision=precision, axes=axes, pre=pre, post=post, invert=invert, by=by, window=window,
                  weights=weights, time=time_col, time_unit=time_unit, quiet=quiet,
                  read=read_options_from(io_kwargs), write=write_options_from(io_kwargs))
    mean_file(input_path, io_kwargs.get("output"), job, on_note=note)
