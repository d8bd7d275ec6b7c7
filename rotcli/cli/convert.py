"""``rotcli convert``: convert the rotation columns of a file, streaming it chunk by chunk."""

from __future__ import annotations

import click

from .clean_options import clean_from, clean_options
from .datasets import dataset_options, run_if_dataset
from .io_options import (input_options, layout_options, output_options, read_options_from, time_options,
                         write_options_from)
from .options import CONTEXT_SETTINGS, SPEC, debug_option, engine_options, frame_options, note
from .progress import Progress
from .skeleton_options import skeleton_from, skeleton_options
from .rate_options import convert_track_options, rate_options


@click.command("convert", context_settings=CONTEXT_SETTINGS)
@click.argument("inputs", metavar="INPUT...", nargs=-1, required=True)
@output_options
@dataset_options
@click.option("--from", "from_spec", type=SPEC, default=None,
              help="Input representation (e.g. quat, quat:xyzw, matrix:col, euler:ZYX:deg). "
              "Found from the column names when omitted.")
@click.option("--to", "to_spec", type=SPEC, default=None,
              help="Output representation, same forms as --from (required, except for BVH, TUM, "
              "KITTI and EuRoC output, which have their own).")
@click.option("-c", "--columns", "columns", multiple=True, metavar="A,B,C,...",
              help="Input columns of one rotation group, in --from order; repeat for several groups.")
@click.option("--out-columns", "out_columns", multiple=True, metavar="A,B,C,...",
              help="Output column names of one group; repeat in the order of --columns.")
@click.option("--keep-input", is_flag=True, help="Keep the input rotation columns as well.")
@engine_options
@click.option("--sign", type=click.Choice(["keep", "positive", "continuous"]), default=None,
              help="Quaternion output sign: keep (default for quaternion input), positive (w >= 0), "
              "continuous (default otherwise: no flips between consecutive rows).")
@click.option("--strict", is_flag=True, help="Stop with an error at the first row that is not a rotation.")
@layout_options
@time_options
@skeleton_options
@rate_options
@convert_track_options
@frame_options
@clean_options(max_gap=False)
@input_options
@click.option("--progress/--no-progress", default=None,
              help="Progress on stderr (default: when stderr is a terminal).")
@click.option("-q", "--quiet", is_flag=True, help="No notes on stderr (warnings and errors still show).")
@debug_option
def convert(inputs, from_spec, to_spec, columns, out_columns, keep_input, device, precision, sign,
            strict, axes, pre, post, invert, relative_to, drop_reference, progress, quiet, unwrap,
            position, times_output, time_col, time_unit, angvel, angacc, by, max_gap, **io_kwargs):
    """Convert rotation columns of INPUT from one representation to another.

    Every other column passes through unchanged and in place. INPUT may be '-' (stdin);
    OUTPUT defaults to stdout.  Several INPUTs, a folder or a quoted glob go to -o OUTDIR,
    mirroring their paths (see docs/scale.md; --jobs N, --scheduler ADDRESS).

    \b
    Examples:
      rotcli convert poses.csv -o euler.csv --from quat:xyzw --to euler:ZYX:deg
      rotcli convert mocap.parquet -o m.parquet --to matrix          (groups found from names)
      rotcli convert in.csv --from quat -c Hips_qw,Hips_qx,Hips_qy,Hips_qz \\
                            -c Head_qw,Head_qx,Head_qy,Head_qz --to rotvec
      cat in.csv | rotcli convert - --from quat --to 6d | head
      rotcli convert walk.bvh -o walk_unwrapped.bvh            (continuous angles, same skeleton)
      rotcli convert euroc.csv --output-format tum -o poses.tum.txt
      rotcli convert unity.csv -o ros.csv --from quat:xyzw --to quat:xyzw --axes unity-to-ros
      rotcli convert imus.sto -o joints.csv --to euler:ZXY:deg --relative-to pelvis_imu
      rotcli convert archive/ -o euler/ --to euler:ZYX:deg --jobs 2
      rotcli convert track.csv -o gyro.csv --to quat --angvel body      (+ wx,wy,wz in rad/s)

    \b
    Frames: Order: --axes, then --pre/--post, then --relative-to, then --invert
    (R' = PRE . P R P^T . POST); see docs/frames.md.
    """
    from ..conversion.files import ConvertJob, convert_file

    clean = clean_from(io_kwargs, max_gap=max_gap)  # one --max-gap: --fill's gaps and the rates' tracks
    job = ConvertJob(
        from_spec=from_spec, to_spec=to_spec, columns=columns, out_columns=out_columns, keep_input=keep_input,
        device=device, precision=precision, sign=sign, strict=strict, axes=axes, pre=pre, post=post,
        invert=invert, relative_to=relative_to, drop_reference=drop_reference, unwrap=unwrap, position=position,
        times_output=times_output, time=time_col, time_unit=time_unit, quiet=quiet, clean=clean,
        skeleton=skeleton_from(io_kwargs), angvel=angvel, angacc=angacc, by=by, max_gap=max_gap,
        read=read_options_from(io_kwargs), write=write_options_from(io_kwargs),
    )
    if run_if_dataset("convert", inputs, io_kwargs, job):
        return
    convert_file(inputs[0], io_kwargs.get("output"), job, on_note=note,
                 progress=Progress(enabled=progress, label="converting"))
