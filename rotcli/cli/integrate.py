"""``rotcli integrate``: angular velocity columns (a gyro) to orientation (docs/rates.md)."""

from __future__ import annotations

import click

from .io_options import input_options, output_options, read_options_from, write_options_from
from .options import CONTEXT_SETTINGS, SPEC, debug_option, engine_options, note


@click.command("integrate", context_settings=CONTEXT_SETTINGS)
@click.argument("input", metavar="INPUT")
@output_options
@click.option("-c", "--columns", "columns", required=True, metavar="GX,GY,GZ",
              help="The three angular velocity columns (x, y, z).")
@click.option("--frame", type=click.Choice(["body", "world"]), default="body", show_default=True,
              help="body: a gyro on the body (q' = q (0, w) / 2); world: w in the fixed axes.")
@click.option("--unit", type=click.Choice(["rad", "deg"]), default="rad", show_default=True,
              help="rad/s or deg/s.")
@click.option("--to", "to_spec", type=SPEC, required=True, help="Output representation (quat, euler:ZYX:deg, ...).")
@click.option("--initial", metavar="SPEC=VALUES", default=None,
              help="The rotation at the first time, e.g. quat=1,0,0,0 or euler:ZYX:deg=90,0,0 (default: identity).")
@click.option("--initial-from", "initial_from", metavar="FILE", default=None,
              help="Take the initial rotation from FILE: the first valid row of its first rotation group.")
@click.option("--method", type=click.Choice(["zoh", "midpoint", "magnus4", "rk4"]), default="midpoint",
              show_default=True, help="zoh: each sample held over the next step (order 1); midpoint: the mean "
              "of a step's two samples (order 2); magnus4 (or rk4): fourth order.")
@click.option("--bias", metavar="BX,BY,BZ", default=None, help="A constant gyro bias, subtracted (in --unit).")
@click.option("--time", "time_col", metavar="COL", default=None,
              help="The time column (default: the one `rotcli info` names).")
@click.option("--time-unit", type=click.Choice(["s", "ms", "us", "ns"]), default=None,
              help="Unit of the time column (default: from its name, else its values).")
@click.option("--max-gap", type=str, default=None, metavar="DT",
              help="Seconds: a longer step is held (no rotation), like a NaN sample.")
@click.option("--out-columns", "out_columns", default=None, metavar="A,B,C,...",
              help="Names of the orientation columns (default: the --to spec's, e.g. qw,qx,qy,qz).")
@engine_options
@input_options
@click.option("-q", "--quiet", is_flag=True, help="No notes on stderr (warnings and errors still show).")
@debug_option
def integrate(input, columns, frame, unit, to_spec, initial, initial_from, method, bias, time_col, time_unit,
              max_gap, out_columns, device, precision, quiet, **io_kwargs):
    """Integrate angular velocity columns of INPUT into orientation columns.

    Each step's increment is the exact exponential of its rotation vector, renormalised.
    Every input column is kept; the orientation columns follow the angular velocity
    columns.  Steps across NaN samples or gaps (--max-gap) hold the rotation, and rows
    without a sample are NaN, with one warning giving the counts.

    \b
    Examples:
      rotcli integrate imu.csv -c gx,gy,gz --unit deg --to quat -o orientation.csv
      rotcli integrate imu.csv -c gx,gy,gz --to euler:ZYX:deg --initial euler:ZYX:deg=90,0,0
      rotcli integrate imu.csv -c gx,gy,gz --to quat --initial-from truth.csv --bias 0.01,0,-0.02
    """
    from ..rates.integrate_file import IntegrateJob, integrate_file

    job = IntegrateJob(columns=columns, to_spec=to_spec, frame=frame, unit=unit, method=method, initial=initial,
                       initial_from=initial_from, bias=bias, time=time_col, time_unit=time_unit, max_gap=max_gap,
                       out_columns=out_columns or (), device=device, precision=precision, quiet=quiet,
                       read=read_options_from(io_kwargs), write=write_options_from(io_kwargs))
    integrate_file(input, io_kwargs.get("output"), job, on_note=note)
