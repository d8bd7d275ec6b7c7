"""``rotcli convert``: convert the rotation columns of a file, streaming it chunk by chunk."""

from __future__ import annotations

import itertools

import click

from .frame_options import check_relative, frame_options, make_frame
from .datasets import dataset_options, run_if_dataset
from .io_options import input_options, output_options, read_options_from, write_options_from
from .layouts import OutputPlan, layout_options, time_options
from .options import (
    CONTEXT_SETTINGS, SPEC, column_groups, debug_option, device_named, engine_options, group_finder, make_converter,
    note, note_renamed,
)
from .progress import Progress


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
@frame_options
@input_options
@click.option("--progress/--no-progress", default=None,
              help="Progress on stderr (default: when stderr is a terminal).")
@click.option("-q", "--quiet", is_flag=True, help="No notes on stderr (warnings and errors still show).")
@debug_option
def convert(inputs, from_spec, to_spec, columns, out_columns, keep_input, device, precision, sign,
            strict, axes, pre, post, invert, relative_to, drop_reference, progress, quiet, unwrap,
            position, times_output, time_col, time_unit, **io_kwargs):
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

    \b
    Frames: Order: --axes, then --pre/--post, then --relative-to, then --invert
    (R' = PRE . P R P^T . POST); see docs/frames.md.
    """
    if run_if_dataset("convert", inputs, io_kwargs):
        return
    input = inputs[0]
    from ..io import open_table
    from ..io.readahead import read_ahead
    from ..conversion.tables import TableConverter

    ropts = read_options_from(io_kwargs)
    wopts = write_options_from(io_kwargs)
    col_groups, out_groups = column_groups(columns, out_columns, from_spec)
    plan = OutputPlan(io_kwargs.get("output"), wopts.format, unwrap=unwrap, position=position,
                      times_output=times_output, to_spec=to_spec, from_spec=from_spec, col_groups=col_groups,
                      out_groups=out_groups, keep_input=keep_input)
    if to_spec is None and plan.layout is None:
        from ..errors import RotcliUsageError

        raise RotcliUsageError("--to SPEC is required: the output representation (e.g. quat, euler:ZYX:deg)",
                               option="--to")
    check_relative(relative_to, drop_reference)
    frame = make_frame(axes, pre, post, invert)
    # A named device is set up (and checked) first; the default waits for the first
    # chunks, so that a small input never starts OpenCL (see make_converter)
    conv = make_converter(device, precision, quiet) if device_named(device) else None
    with open_table(input, ropts) as src:

        groups = plan.groups(src, group_finder(src, col_groups, from_spec, src.columns, tell=not quiet),
                             None if quiet else note)
        plan.bind(src, groups, time=time_col, time_unit=time_unit)
        positions = plan.positions(groups, frame, relative_to, None if quiet else note)
        if not quiet:
            note_renamed(src)
        tc = TableConverter(
            src.columns,
            [(g.columns, g.spec, g.prefix) for g in groups],
            plan.dst(to_spec),
            out_columns=plan.out_columns(out_groups),
            converter=conv,
            sign=sign,
            strict=strict,
            keep_input=keep_input,
            source_name=src.name,
            unwrap=plan.unwrap,
            frame=frame,
            relative_to=relative_to,
            drop_reference=drop_reference,
            positions=positions,
        )
        if plan.layout is None:
            src.keep_header_text(wopts)
        bar = Progress(enabled=progress, label="converting")
        with plan.open(wopts, [input], frames=getattr(src, "frames", None)) as sink:
            wrote = False
            batches = read_ahead(src.batches(numeric=tc.numeric_columns))
            if conv is None:
                head = list(itertools.islice(batches, 2))
                rows = sum(b.num_rows for b in head) if len(head) < 2 else None
                tc.converter = make_converter(device, precision, quiet, rows=rows)
                batches = itertools.chain(_handed_on(head), batches)
                del head  # each batch freed once written, not held to the end of the run
            for batch in batches:
                sink.write(tc.convert_batch(batch))
                wrote = True
                bar.update(batch.num_rows)
            if not wrote:
                sink.write(tc.convert_batch(_empty_batch(src.columns, tc.numeric_columns)))
        bar.close()
    for line in list(src.warnings) + tc.summary_lines() + ([] if quiet else getattr(sink, "notes", [])):
        note(line)


def _handed_on(items: list):
    """Yield the items of ``items``, emptying the list as it goes."""
    while items:
        yield items.pop(0)


def _empty_batch(columns, numeric):
    import pyarrow as pa

    numeric = set(numeric)
    return pa.table(
        [pa.array([], type=pa.float64() if c in numeric else pa.string()) for c in columns],
        names=list(columns),
    )
