"""``rotcli resample``: rotation tracks onto a new time base (slerp or squad)."""

from __future__ import annotations

import click

from .frame_options import check_relative, frame_options, make_frame
from .datasets import dataset_options, run_if_dataset
from .io_options import input_options, output_options, read_options_from, write_options_from
from .layouts import OutputPlan, default_time_column, layout_options
from .options import (CONTEXT_SETTINGS, SPEC, column_groups, debug_option, device_named, engine_options,
                      group_finder, make_converter, note, note_renamed)
from .progress import Progress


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
@engine_options
@layout_options
@frame_options
@input_options
@click.option("--progress/--no-progress", default=None,
              help="Progress on stderr (default: when stderr is a terminal).")
@click.option("-q", "--quiet", is_flag=True, help="No notes on stderr (warnings and errors still show).")
@debug_option
def resample(inputs, time_col, rate, step, times_file, method, from_spec, columns, to_spec, out_columns,
             time_unit, start, end, extrapolate, by, max_gap, max_samples, angle_units, sort, dedupe, device, precision,
             progress, quiet, axes, pre, post, invert, relative_to, drop_reference, unwrap, position,
             times_output, **io_kwargs):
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

    \b
    Frames (docs/frames.md): --axes, then --pre/--post, then --relative-to, then --invert,
    applied to the resampled rotations (the constant ones commute with slerp and squad).

    Several INPUTs, a folder (Hive key=value partitions included) or a quoted glob go to
    -o OUTDIR, one output per file; with --by, every track is resampled whole wherever its
    rows lie, into OUTDIR/KEY=VALUE/part-0.parquet (see docs/scale.md).
    """
    if run_if_dataset("resample", inputs, io_kwargs):
        return
    input = inputs[0]
    from ..errors import RotcliUsageError

    given = [o for o, v in (("--rate", rate), ("--step", step), ("--times", times_file)) if v is not None]
    if len(given) != 1:
        raise RotcliUsageError(
            "give the output times with exactly one of --rate HZ, --step DT or --times FILE[:COL]"
            + (f" (got {' and '.join(given)})" if given else ""),
            option="--rate",
        )
    from ..timebase import seconds

    for value, option in ((rate, "--rate"), (step, "--step"), (max_gap, "--max-gap")):
        if value is not None:  # absurd values are refused before the input is read
            seconds(value, option, hertz=option == "--rate")
    ropts = read_options_from(io_kwargs)
    wopts = write_options_from(io_kwargs)
    col_groups, out_groups = column_groups(columns, out_columns, from_spec)
    check_relative(relative_to, drop_reference)
    frame = make_frame(axes, pre, post, invert)
    by_cols = [c.strip() for c in by.split(",")] if by else None
    plan = OutputPlan(io_kwargs.get("output"), wopts.format, unwrap=unwrap, position=position,
                      times_output=times_output, to_spec=to_spec, from_spec=from_spec, col_groups=col_groups,
                      out_groups=out_groups, by=by_cols, times_file=times_file)
    # A named device is set up (and checked) first; the default waits for the row count, so
    # that a small input never starts OpenCL nor waits for a kernel build (as convert)
    if device_named(device):
        conv = make_converter(device, precision, quiet)
    else:
        def conv(rows):
            return make_converter(device, precision, quiet, rows=rows)
    new_times = _read_times(times_file, time_col, ropts) if times_file else None
    job = dict(
        time_col=time_col, new_times=new_times, col_groups=col_groups, out_groups=out_groups,
        from_spec=from_spec, rate=rate, step=step, start=start, end=end, time_unit=time_unit,
        method=method, to_spec=to_spec, extrapolate=extrapolate, max_gap=max_gap, by_cols=by_cols,
        sort=sort, dedupe=dedupe, conv=conv, quiet=quiet, plan=plan, progress=progress, frame=frame,
        relative_to=relative_to, drop_reference=drop_reference, angle_units=_angle_units(angle_units),
    )
    output = io_kwargs.get("output")
    inputs = [input] + ([times_file] if times_file else [])
    _run(input, ropts, output, wopts, inputs, tell=not quiet, max_samples=max_samples, **job)


def _run(input, ropts, output, wopts, inputs, *, tell, time_col, new_times, col_groups, out_groups,
         from_spec, rate, step, start, end, time_unit, method, to_spec, extrapolate, max_gap, by_cols,
         sort, dedupe, conv, quiet, plan, progress, max_samples, frame, relative_to, drop_reference,
         angle_units=None):
    """Resample INPUT into OUTPUT.

    The table is read whole, with --by too: a track needs all its keys, and a column's type
    (interpolated float, or held integer/text) is inferred over the whole column, so the
    answer does not depend on the order of the rows.
    """
    from ..errors import RotcliUsageError
    from ..io import infer_types, open_table
    from ..io.timecols import choose, describe, parse_time_option, resolve, time_candidates, times_in
    from ..resampling.tables import require_rows, resample_table

    from ..io import resolve_names, resolve_time

    with open_table(input, ropts) as src:
        time_col = resolve_time(src, default_time_column(src, time_col))
        by_cols = resolve_names(src, by_cols, "--by") if by_cols else by_cols
        own_unit = getattr(src, "time_unit", None)  # a format's own (EuRoC: ns)
        if time_col is not None:
            tparts = parse_time_option(time_col, src.columns, src.name).parts
        else:  # chosen from the values when the table is read (see pick_time)
            tparts = [p for tc in time_candidates(src.columns) for p in tc.parts]
        for c in by_cols or ():
            if c not in src.columns:
                raise RotcliUsageError(f"{src.name}: --by column {c!r} is not a column", option="--by")
        candidates = [c for c in src.columns if c not in tparts and c not in (by_cols or ())]

        groups = plan.groups(src, group_finder(src, col_groups, from_spec, candidates, tell=tell),
                             note if tell else None, hinges=frame is None and relative_to is None)
        plan.bind(src, groups, time=time_col, time_unit=time_unit or own_unit)
        positions = plan.positions(groups, frame, relative_to, None if quiet else note)
        if plan.pose is not None and max_gap is not None:
            plan.pose.drop_gaps = True  # no 'nan' lines in TUM/KITTI/EuRoC
        if not quiet:
            note_renamed(src)
        chosen: dict = {}

        def pick_time(table):
            """The time column and its unit, chosen once (on the first track) and said once."""
            if not chosen:
                if time_col is None:
                    tv = choose(table.column_names, table.column)
                    if tv is None:
                        raise RotcliUsageError(
                            f"{src.name}: no time column recognised (see `rotcli info`); give --time COL",
                            option="--time")
                    if not quiet:
                        note(f"{src.name}: time column {describe(tv)}"
                             + (f", --time-unit {time_unit} given" if time_unit and tv.kind == "number" else ""))
                else:
                    tv = resolve(parse_time_option(time_col, table.column_names, src.name), table.column)
                chosen["label"] = tv.col.label if tv is not None else time_col
                found = tv.unit if tv is not None and tv.kind == "number" else None
                # secs+nsecs and ISO text are int64 ns whatever --time-unit (as resample_table)
                chosen["unit"] = "ns" if tv is not None and tv.kind != "number" else (time_unit or own_unit
                                                                                      or found or "s")
                chosen["integer"] = tv is not None and tv.values.dtype.kind == "i"
                pose = getattr(plan, "pose", None)
                if pose is not None and time_col is None and tv is not None:
                    pose.time = tv.col.label  # TUM/KITTI/EuRoC lines: the time the grid is made of
                    if tv.kind == "number" and pose.time_unit is None:
                        pose.time_unit = chosen["unit"]
            return chosen["label"], chosen["unit"], chosen["integer"]
        to_spec, out_groups = plan.dst(to_spec), plan.out_columns(out_groups)
        if out_groups and len(out_groups) != len(groups):
            raise RotcliUsageError(
                f"--out-columns was given {len(out_groups)} time(s) but there are {len(groups)} "
                "rotation group(s); give it once per group",
                option="--out-columns",
            )
        specs = [
            (list(g.columns), g.spec, out_groups[i] if out_groups else None, g.prefix)
            for i, g in enumerate(groups)
        ]
        if relative_to is not None:  # a bad name fails before any output is opened
            from ..conversion.relative import reference_index

            reference_index([(g.columns, g.prefix) for g in groups], relative_to)
        rot_cols = [c for g in groups for c in g.columns if c is not None]
        linear, units = _bvh_columns(src, rot_cols)  # positions: always linear, as floats
        units.update(angle_units or {})
        if plan.pose is not None:
            linear += list(plan.pose.positions)
        linear += [c for _, triple in positions for c in triple if c not in linear]
        declared = getattr(getattr(src, "header", None), "angle_unit", None)

        def resample_whole(table):
            require_rows(table, f"{src.name}: ")
            # the time column is chosen on its text: decimal seconds beyond a double's digits are
            # then read exactly (resample_table), every other column as its numbers
            texts = [c for c in tparts if c in table.column_names and c not in rot_cols]
            table = infer_types(table, [c for c in table.column_names if c not in rot_cols and c not in texts])
            tcol, tunit, integer = pick_time(table)
            table = infer_types(table, [c for c in texts if c != tcol])
            converter = conv(table.num_rows) if callable(conv) and not hasattr(conv, "convert_array") else conv
            nt = times_in(new_times, tunit, integer) if new_times is not None else None
            nt_ns = times_in(new_times, "ns", True, tunit) if new_times is not None else None
            bound = max_samples
            if bound is None:  # not given: the default bound, or fewer rows where memory is short
                from ..io.budget import output_bound
                from ..timebase import MAX_SAMPLES

                bound = output_bound(MAX_SAMPLES, table.num_columns)
            return resample_table(
                table, tcol, new_times=nt, new_times_ns=nt_ns, groups=specs, rate=rate, step=step, start=start,
                end=end, time_unit=tunit, method=method, to=to_spec, extrapolate=extrapolate,
                max_gap=max_gap, by=by_cols, sort=sort, dedupe=dedupe, converter=converter,
                source_name=src.name, unwrap=plan.unwrap, on_warning=note, max_samples=bound,
                frame=frame, relative_to=relative_to, drop_reference=drop_reference, positions=positions,
                linear=linear, angle_units=units, declared_angle_unit=declared,
                on_note=_quiet if quiet else note,
            )

        frame_time = _frame_time(rate, step) if plan.layout == "bvh" else None
        if plan.layout is None:
            src.keep_header_text(wopts)
        bar = Progress(enabled=progress, label="resample: reading")
        from ..io.budget import WholeFile

        src.guard = WholeFile(src, "resample", "rotcli convert streams a file of any size (without "
                              "resampling); or resample parts of it (split by --by values or time)")
        with plan.open(wopts, inputs, frame_time=frame_time) as sink:
            # a BVH's channels are numbers (whole-number text too: never an integer column)
            numeric = rot_cols + [c for c in getattr(src, "channel_columns", ()) if c not in rot_cols]
            table = src.read_all(numeric=numeric, on_rows=bar.update)
            bar.stage(f"resample: interpolating {table.num_rows:,} rows")
            out = resample_whole(table)
            bar.stage(f"resample: writing {out.num_rows:,} rows")
            sink.write(out)
        bar.close()
        for line in list(src.warnings) + ([] if quiet else getattr(sink, "notes", [])):
            note(line)


def _quiet(msg) -> None:
    """-q: notes are not shown."""


def _angle_units(given) -> dict:
    """--angle-unit values -> {column or None (every angle column): 'deg' | 'rad' | 'none'}."""
    from ..errors import RotcliUsageError

    out = {}
    for g in given or ():
        col, _, unit = g.rpartition("=")
        if unit.strip().lower() not in ("deg", "rad", "none") or (not col and unit.strip().lower() == "none"):
            raise RotcliUsageError(f"--angle-unit {g!r}: give deg, rad, COL=deg, COL=rad or COL=none",
                                   option="--angle-unit")
        out[col or None] = unit.strip().lower()
    return out


def _bvh_columns(src, rot_cols):
    """A BVH input's position channels (always linear) and its rotation channels outside the
    rotation groups ({column: 'deg'}: on the circle)."""
    if getattr(src, "hierarchy_text", None) is None:
        return [], {}
    chans = list(src.channel_columns)
    return ([c for c in chans if c.endswith("position")],
            {c: "deg" for c in chans if c.endswith("rotation") and c not in rot_cols})


def _frame_time(rate, step) -> str:
    """BVH output: 'Frame Time:' for the output step (exactly 1/rate)."""
    from ..io.bvh_writer import frame_time_text
    from ..timebase import exact

    return frame_time_text(1 / exact(rate, "--rate") if rate is not None else exact(step, "--step"))


def _read_times(spec: str, time_col, ropts):
    """The output times from ``FILE[:COL]`` (read with the input's read options, its format from
    its own name) as a numpy array (ints stay ints; secs+nsecs and ISO text as int64 ns)."""
    import dataclasses
    import os

    from ..errors import RotcliUsageError
    from ..io import open_table
    from ..io.timecols import OwnTimes, choose, own_unit, parse_time_option, resolve

    path, col = spec, None
    if not os.path.exists(spec) and ":" in spec:
        path, col = spec.rsplit(":", 1)
    opts = dataclasses.replace(ropts, format=None, times_file=None)
    with open_table(path, opts) as src:
        table = src.read_all()
        for w in src.warnings:
            click.echo(w, err=True)
        if col is None:
            if time_col is not None and time_col in src.columns:
                col = time_col
            elif getattr(src, "time_column", None) in src.columns:  # a layout's own (TUM, EuRoC)
                col = src.time_column
            else:
                found = choose(src.columns, table.column)
                col = found.col.label if found is not None else src.columns[0]
        try:
            tc = parse_time_option(col, src.columns, f"--times {spec}")
        except RotcliUsageError:
            raise RotcliUsageError(
                f"--times {spec}: {src.name} has no column {col!r} (columns: {', '.join(src.columns[:12])})",
                option="--times",
            ) from None
        tv = resolve(tc, table.column)
    if tv is None:
        raise RotcliUsageError(
            f"--times {spec}: column {col!r} of {path} is not numeric", option="--times"
        )
    if len(tv.values) == 0:  # was an internal error writing ISO-8601 times (found by the fuzz)
        from ..errors import RotcliError

        raise RotcliError(f"--times {spec}: {src.name} holds no times (a header and no rows)")
    # FILE's own unit (its layout's, its name's, an epoch magnitude), converted to the input's
    # once that is known (times_in); None: the input's unit, as before
    return OwnTimes(tv, table.column(tc.parts[0]), own_unit(tv, getattr(src, "time_unit", None)), src.name)
