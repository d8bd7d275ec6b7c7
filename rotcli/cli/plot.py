"""``rotcli plot``: draw the rotation tracks of a file (and files to compare) to PNG, SVG or PDF."""

from __future__ import annotations

import click

from .io_options import input_options, read_options_from
from .options import CONTEXT_SETTINGS, SPEC, debug_option, engine_options, note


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
    from ..plot.files import PlotJob, plot_file  # numpy: not at start-up (rotcli --help)

    job = PlotJob(time=time_col, time_unit=time_unit, from_spec=from_spec, columns=columns, shown=shown,
                  compare=compare, unwrap=not no_unwrap, world=world, joints=joints, device=device,
                  precision=precision, read=read_options_from(io_kwargs), overwrite=overwrite, quiet=quiet)
    plot_file(input, output, job, on_note=note)
