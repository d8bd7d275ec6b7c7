"""``rotcli guess``: which convention is this file in (docs/guess.md)."""

from __future__ import annotations

import json

import click

from .io_options import input_options, read_options_from
from .options import CONTEXT_SETTINGS, SPEC, debug_option, engine_options, note


@click.command("guess", context_settings=CONTEXT_SETTINGS)
@click.argument("input", metavar="INPUT")
@click.option("-c", "--columns", "columns", default=None, metavar="A,B,C,...",
              help="The rotation columns (3, 4 or 9), in the file's order; default: found by name.")
@click.option("--gyro", metavar="GX,GY,GZ", default=None,
              help="Gyro columns recorded beside the rotation: every candidate's angular velocity is "
              "compared with them (body and world frame, rad/s and deg/s, a constant bias).")
@click.option("--ref", metavar="FILE", default=None,
              help="A file with the same motion in a known convention: candidates are ranked by their "
              "error against it after a world alignment.")
@click.option("--ref-columns", metavar="A,B,C,...", default=None, help="The reference's rotation columns.")
@click.option("--ref-from", type=SPEC, default=None, help="The reference's representation (default: by name).")
@click.option("--from", "from_spec", type=SPEC, default=None,
              help="Check this one convention (with --invert / --axes) against --gyro or --ref.")
@click.option("--invert", is_flag=True, help="With --from: the convention to check is inverted.")
@click.option("--axes", metavar="MAP", default=None, help="With --from: and re-expressed with --axes MAP.")
@click.option("--axes-candidates", is_flag=True,
              help="Also try every --axes preset (unity-to-ros, ros-to-unity, enu-to-ned, ned-to-enu).")
@click.option("--estimate-offset", is_flag=True,
              help="Estimate a time offset between the rotation and the gyro or reference.")
@click.option("--offset-range", metavar="S", default="1", show_default=True,
              help="With --estimate-offset: search shifts within +-S seconds.")
@click.option("--time", "time_col", metavar="COL", default=None, help="The time column (default: found by name).")
@click.option("--time-unit", type=click.Choice(["s", "ms", "us", "ns"]), default=None,
              help="Unit of the time column (default: from its name or values).")
@click.option("--rate", metavar="HZ", default=None, help="Evenly spaced rows at HZ, for a file without a time column.")
@click.option("--json", "as_json", is_flag=True, help="Print the answer as JSON.")
@input_options
@engine_options
@click.option("-q", "--quiet", is_flag=True, help="No notes on stderr.")
@debug_option
def guess(input, columns, gyro, ref, ref_columns, ref_from, from_spec, invert, axes, axes_candidates,
          estimate_offset, offset_range, time_col, time_unit, rate, as_json, quiet, device, precision, **io_kwargs):
    """Guess the convention of INPUT's rotation columns from the data.

    With --gyro, each candidate convention (4 columns: scalar first or last, and the
    conjugate; 3: the 12 Euler sequences intrinsic and extrinsic in rad and deg, and rotation
    vectors; 9: row- or column-major matrices) is differentiated and compared with the gyro;
    with --ref, compared with the reference; with neither, only what the values decide is
    reported.  The answer is decided only with a clear margin over the runner-up; otherwise
    "undecided" with the tied candidates.  The last line gives the options for convert.

    \b
    Examples:
      rotcli guess imu.csv -c qx,qy,qz,qw --gyro gx,gy,gz
      rotcli guess imu.csv -c roll,pitch,yaw --gyro gx,gy,gz --estimate-offset
      eval rotcli convert imu.csv --to euler:ZYX:deg $(rotcli guess imu.csv --gyro gx,gy,gz --json | jq -r '.options | @sh')
      rotcli guess est.csv --ref groundtruth.csv
      rotcli guess imu.csv --from quat:xyzw --gyro gx,gy,gz      (a consistency check)
    """
    from ..guessing.files import GuessJob, guess_file
    from ..guessing.report import format_text

    job = GuessJob(columns=columns or (), from_spec=from_spec, invert=invert, axes=axes, gyro=gyro, ref=ref,
                   ref_columns=ref_columns or (), ref_from=ref_from, time=time_col, time_unit=time_unit, rate=rate,
                   estimate_offset=estimate_offset, offset_range=offset_range, axes_candidates=axes_candidates,
                   device=device, precision=precision, read=read_options_from(io_kwargs), quiet=quiet)
    result = guess_file(input, job, on_note=note)
    if as_json:
        click.echo(json.dumps(result.report, indent=2, allow_nan=False))
    else:
        click.echo(format_text(result.report, input))
