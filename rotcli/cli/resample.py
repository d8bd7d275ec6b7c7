"""``rotcli resample``: rotation tracks onto a new time base (slerp or squad)."""

from __future__ import annotations

import click

from .clean_options import clean_from, clean_options
from .datasets import dataset_options, run_if_dataset
from .io_options import input_options, layout_options, output_options, read_options_from, write_options_from
from .options import CONTEXT_SETTINGS, SPEC, debug_option, engine_options, frame_options, note
from .progress import Progress
from .skeleton_options import skeleton_from, skeleton_options
from .rate_options import rate_options


@click.command("resample", context_settings=CONTEXT_SETTINGS)
@click.argument("inputs", metavar="INPUT...", nargs=-1, required=True)
@output_options
@dataset_options
@click.option("--time", "time_col", default=None, metavar="COL",
              help="The time column, or SECS+NSECS for a two-part ROS stamp (default: the format's own "
              "(BVH, TUM, KITTI with --times-input, EuRoC), else the one `rotcli info` names; resample "
              "says which).")
@click.option("--rate", type=str, default=None, metavar="HZ", help="Output sample rate in Hz.")
@click.option("--step", type=str, default=None, metavar="DT", help="Output time step in seconds.")
@click.option("--times", "times_file", default=None, metavar="FILE[:COL]",
              help="Take the output times from a column of another file, read with the same read "
              "options (default column: the --time column's name if it has one, else its own time "
              "column, else its first column), in the --time column's units.")
@click.option("--method", type=click.Choice(["slerp", "squad"]), default="squad", show_default=True,
              help="slerp: piecewise great-circle; squad: C1-smooth (continuous angular velocity).")
@click.option("--from", "from_spec", type=SPEC, default=None,
              help="Input representation (found from the column names when omitted).")
@click.option("-c", "--columns", "columns", multiple=True, metavar="A,B,C,...",
              help="Columns of one rotation group, in --from order; repeat for several groups.")
@click.option("--to", "to_spec", type=SPEC, default=None,
              help="Output representation (default: the input's), converted in the same pass.")
@click.option("--out-columns", "out_columns", multiple=True, metavar="A,B,C,...",
              help="Output column names of one group; repeat in the order of --columns.")
@click.option("--time-unit", type=click.Choice(["s", "ms", "us", "ns"]), default=None,
              help="Unit of the time column (default: EuRoC: ns; else from its name, else its values, as "
              "`rotcli info` says; --rate is in Hz and --step in seconds whatever it is).")
@click.option("--start", type=str, default=None, metavar="T",
              help="First output time, in the time column's units (default: the track's first time).")
@click.option("--end", type=str, default=None, metavar="T",
              help="Last output time, in the time column's units (default: the track's last time).")
@click.option("--extrapolate", type=click.Choice(["clamp", "nan", "error"]), default="error",
              show_default=True, help="Output times outside a track's range.")
@click.option("--by", default=None, metavar="COL[,COL]",
              help="Resample every group of rows with the same values in these columns on its own.")
@click.option("--max-gap", type=str, default=None, metavar="DT",
              help="Seconds: output samples inside a longer gap between keys are NaN, not invented.")
@click.option("--max-samples", type=click.IntRange(min=1), default=None, metavar="N",
              help="Refuse, before computing anything, an output of more than N rows (default 1e9).")
@click.option("--angle-unit", "angle_units", multiple=True, metavar="[COL=]deg|rad|none",
              help="The unit of an angle column among the other columns (default: from its name, the "
              "file's declared units, then its values); COL=none: not an angle (linear). Repeatable.")
@click.option("--sort", is_flag=True, help="Sort rows by time first (otherwise unsorted times are an error).")
@click.option("--dedupe", type=click.Choice(["first", "last"]), default=None,
              help="Keep the first or last of rows with the same time (otherwise an error).")
@rate_options
@engine_options
@layout_options
@frame_options
@clean_options(max_gap=False)
@skeleton_options
@input_options
@click.option("--progress/--no-progress", default=None,
              help="Progress on stderr (default: when stderr is a terminal).")
@click.option("-q", "--quiet", is_flag=True, help="No notes on stderr (warnings and errors still show).")
@debug_option
def resample(inputs, time_col, rate, step, times_file, method, from_spec, columns, to_spec, out_columns,
             time_unit, start, end, extrapolate, by, max_gap, max_samples, angle_units, sort, dedupe, device, precision,
             progress, quiet, axes, pre, post, invert, relative_to, drop_reference, unwrap, position,
             times_output, angvel, angacc, **io_kwargs):
    """Resample the rotation tracks of INPUT onto a new time base.

    Rotations are interpolated with slerp or squad (C1 at every key, also on uneven time
    steps; keys are brought into one hemisphere first and are passed through exactly).
    Positions are interpolated linearly; other float columns too, angles among them (roll,
    pitch, yaw, heading, deg/rad units; --angle-unit) on the circle; integer counters (seq,
    frame, counter, index, a constant step) are interpolated and rounded; ids, codes and other
    integer and text columns take the value of the nearest earlier key (docs/resampling.md).  The time
    column (found as `rotcli info` says when --time is omitted) keeps its name and type:
    integer nanoseconds stay integer nanoseconds, secs+nsecs and ISO text come back so.

    \b
    Examples:
      rotcli resample track.csv -o track_100hz.csv --time t --rate 100
      rotcli resample euroc.csv --rate 50 --method slerp        (time column and unit found)
      rotcli resample pose.csv --time .header.stamp.secs+.header.stamp.nsecs --rate 30
      rotcli resample imu.csv --time t --step 0.01 --from quat:xyzw -c qx,qy,qz,qw --to euler:ZYX:deg
      rotcli resample trials.csv --time t --rate 60 --by subject,trial --max-gap 0.1
      rotcli resample walk.bvh --rate 30 -o walk30.bvh
      rotcli resample euroc.csv --input-format euroc --rate 20 --output-format tum -o poses.txt
      rotcli resample imus.sto --time time --rate 200 --to euler:ZXY:deg --relative-to pelvis_imu
      rotcli resample fleet/ -o out/ --time t --rate 50 --by robot,run --jobs 2
      rotcli resample track.csv --rate 200 --angvel body -o gyro.csv     (squad's own rate)

    \b
    Frames (docs/frames.md): --axes, then --pre/--post, then --relative-to, then --invert,
    applied to the resampled rotations (the constant ones commute with slerp and squad).

    Several INPUTs, a folder (Hive key=value partitions included) or a quoted glob go to
    -o OUTDIR, one output per file; with --by, every track is resampled whole wherever its
    rows lie, into OUTDIR/KEY=VALUE/part-0.parquet (see docs/scale.md).
    """
    from ..resampling.files import ResampleJob, resample_file

    clean = clean_from(io_kwargs, max_gap=max_gap)
    job = ResampleJob(
        time=time_col, rate=rate, step=step, times=times_file, method=method, from_spec=from_spec,
        columns=columns, to_spec=to_spec, out_columns=out_columns, time_unit=time_unit, start=start, end=end,
        extrapolate=extrapolate, by=by, max_gap=max_gap, max_samples=max_samples, angle_units=angle_units,
        sort=sort, dedupe=dedupe, device=device, precision=precision, quiet=quiet, axes=axes, pre=pre,
        post=post, invert=invert, relative_to=relative_to, drop_reference=drop_reference, unwrap=unwrap,
        position=position, times_output=times_output, clean=clean,
        skeleton=skeleton_from(io_kwargs), angvel=angvel, angacc=angacc,
        read=read_options_from(io_kwargs), write=write_options_from(io_kwargs),
    )
    if run_if_dataset("resample", inputs, io_kwargs, job):
        return
    resample_file(inputs[0], io_kwargs.get("output"), job, on_note=note,
                  progress=Progress(enabled=progress, label="resample: reading"))
