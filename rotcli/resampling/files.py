"""``resample`` from a file to a file: :class:`ResampleJob` (what to do, checked once) and
:func:`resample_file`, through every input and output format (CSV, TSV, text, Parquet, BVH,
TUM, KITTI, EuRoC).

The table is read whole, with ``by`` too: a track needs all its keys, and a column's type
(interpolated float, or held integer/text) is inferred over the whole column, so the answer
does not depend on the order of the rows.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from typing import Sequence

from ..conversion.arrays import open_converter
from ..conversion.files import FileResult, Notes, RotationOptions, NoProgress, say_renamed
from ..conversion.relative import reference_index
from ..errors import RotcliError, RotcliUsageError, about
from ..io import find_groups, infer_types, open_table, resolve_names, resolve_time
from ..io.bvh_writer import frame_time_text
from ..io.columns import check_out_columns
from ..io.budget import WholeFile, output_bound
from ..io.timecols import (OwnTimes, choose, default_time_column, own_unit, parse_time_option, resolve,
                           time_candidates, times_in,
)
from ..io.timecols import pick_time  # noqa: F401 - the one rule (io/timecols.py); importable here as before
from ..timebase import MAX_SAMPLES, check_time_base, exact, seconds
from .streaming import plan_stream
from .table_options import TableResample
from .tables import require_rows, resample_table


def _angle_units(given) -> tuple:
    """--angle-unit values -> ((column or None (every angle column), 'deg' | 'rad' | 'none'), ...)."""
    out = {}
    for g in given or ():
        col, _, unit = g.rpartition("=")
        if unit.strip().lower() not in ("deg", "rad", "none") or (not col and unit.strip().lower() == "none"):
            raise RotcliUsageError(f"--angle-unit {g!r}: give deg, rad, COL=deg, COL=rad or COL=none",
                                   option="--angle-unit")
        out[col or None] = unit.strip().lower()
    return tuple(out.items())


@dataclass(frozen=True)
class ResampleJob(RotationOptions):
    """What ``rotcli resample`` does, checked once when it is made (frozen, picklable).

    Attributes
    ----------
    from_spec, to_spec, columns, out_columns, axes, pre, post, ...
        The shared :class:`RotationOptions`, as in :class:`rotcli.ConvertJob`.
    rate, step, times
        The output times, exactly one: ``rate`` (Hz), ``step`` (seconds) or ``times``
        ('FILE[:COL]'), from ``start`` to ``end``.
    time, time_unit : str or None
        The time column (None: found) and its unit.
    method : {'squad', 'slerp'}
    extrapolate : {'error', 'clamp', 'nan'}
        What output times outside the keys get.
    by : tuple of str or None
        The track columns ('a,b' or names).
    max_gap : float or str or None
        Seconds: output times inside a longer gap are NaN.
    max_samples : int or None
        The most output rows allowed.
    angle_units : tuple of (str, str)
        '[COL=]deg|rad|none' each: the units of angle columns that are interpolated.
    sort, dedupe
        Accept unsorted / repeated input times.
    stream : bool or None
        None streams a sorted input from 128 MiB, True at any size, False never
        (resampling/streaming.py).

    Raises
    ------
    rotcli.errors.RotcliUsageError
        Not exactly one of ``rate``, ``step``, ``times``; fields that do not parse.

    Examples
    --------
    >>> import rotcli
    >>> job = rotcli.ResampleJob(rate=30, by="robot,run")
    >>> job.by, job.method
    (('robot', 'run'), 'squad')
    >>> rotcli.ResampleJob(rate=30, step=0.1)
    Traceback (most recent call last):
    ...
    rotcli.errors.RotcliUsageError: ...exactly one of --rate HZ, --step DT or --times FILE[:COL] (got --rate and --step)
    """

    time: str | None = None
    rate: str | float | None = None
    step: str | float | None = None
    times: str | None = None
    method: str = "squad"
    time_unit: str | None = None
    start: str | float | None = None
    end: str | float | None = None
    extrapolate: str = "error"
    by: Sequence[str] | str | None = None
    max_gap: str | float | None = None
    max_samples: int | None = None
    angle_units: Sequence = ()
    sort: bool = False
    dedupe: str | None = None
    stream: bool | None = None

    def __post_init__(self):
        with about("rate"):
            check_time_base(self.rate, self.step, self.times, forms=("--rate HZ", "--step DT", "--times FILE[:COL]"))
        for name, option in (("rate", "--rate"), ("step", "--step"), ("max_gap", "--max-gap")):
            if getattr(self, name) is not None:  # absurd values are refused before the input is read
                with about(name):
                    seconds(getattr(self, name), option, hertz=option == "--rate")
        super().__post_init__()
        by = self.by.split(",") if isinstance(self.by, str) else self.by
        object.__setattr__(self, "by", tuple(c.strip() for c in by) if by else None)
        units = self.angle_units
        if not (units and isinstance(units[0], tuple)):
            with about("angle_units"):
                units = _angle_units(units)
        object.__setattr__(self, "angle_units", units)


@dataclass
class _SourcePlan:
    """What one input holds for the resampling: its time column and groups, and the columns
    that are linear or angles whatever their names say."""

    time: str | None
    by: list | None
    own_unit: str | None
    time_parts: list
    groups: list
    specs: list
    positions: list
    rotation_columns: list
    linear: list
    angle_units: dict
    declared_angle_unit: str | None
    rate_names: list | None = None  # --out-columns' names of the rate columns, per group


def resample_file(input, output, job: ResampleJob, *, on_note=None, progress=None) -> FileResult:
    """Resample the rotation tracks of ``input`` onto the new times of ``job`` into ``output``.

    Parameters
    ----------
    input : str or file object
        A path ('-': stdin) in any input format (``job.read``).
    output : str or None
        A path (None or '-': stdout); its format from ``job.write.format`` or its extension.
    job : ResampleJob
    on_note : callable, optional
        Hears each note as it arises (the CLI: stderr).
    progress : object, optional
        ``update(rows)``, ``stage(text)`` and ``close()`` (rotcli.cli.progress.Progress).

    Returns
    -------
    FileResult
        The notes, in order.

    Examples
    --------
    >>> import os, tempfile, rotcli
    >>> out = os.path.join(tempfile.mkdtemp(), "poses10.csv")
    >>> _ = rotcli.resample_file("sample_data/poses.csv", out, rotcli.ResampleJob(time="t", rate=10))
    >>> lines = open(out).read().splitlines()
    >>> len(lines), lines[0], lines[2][:4]          # 5 s of keys at 10 Hz: 51 rows
    (52, 't,qx,qy,qz,qw', '0.1,')
    """
    if job.skeleton is not None:  # --global, --skeleton, --bvh-order, ... (rotcli/skeleton/options.py)
        done = job.skeleton.route("resample", input, output, job, on_note=on_note, progress=progress,
                                  again=resample_file)
        if done is not None:
            return done
    say = Notes(on_note)
    tell = say.if_not(job.quiet)
    progress = progress or NoProgress()
    write = dataclasses.replace(job.write)  # the input's header text is kept in it
    plan = job.output_plan(output, by=job.by, times_file=job.times)
    if job.clean is not None:
        job.clean.check_layout(plan.layout)
    if job.rates:  # --angvel/--angacc add columns: a table only
        from ..rates.files import check_layout

        check_layout(plan, job.rates)
        if job.clean is not None and job.clean.changes_rotations:
            raise RotcliUsageError(
                f"{job.rates[0].option} with --smooth/--despike/--fill/--tare: resample's rates are its curve's, "
                "not the cleaned rotations'; resample with the clean options first, then convert --angvel/--angacc "
                "the output", option=job.rates[0].option)
    # A named device is set up (and checked) first; the default waits for the row count, so
    # that a small input never starts OpenCL nor waits for a kernel build (as convert)
    converter = open_converter(job.backend, on_note=tell) if job.backend.named else None
    new_times = read_times(job.times, job.time, job.read, say) if job.times else None
    with open_table(input, job.read) as src:
        if job.skeleton is not None:
            src, job = job.skeleton.source(src, job, plan, tell)
        source = _plan_source(src, plan, job, say, tell)
        frame_time = _frame_time(job.rate, job.step) if plan.layout == "bvh" else None
        if plan.layout is None:
            src.keep_header_text(write)
        stream = plan_stream(input, src, plan, job, source, tell)  # None: the whole file, as below
        if stream is None:
            src.guard = WholeFile(src, "resample", "rotcli convert streams a file of any size (without "
                                  "resampling); or resample parts of it (split by --by values or time)")
        inputs = [input] + ([job.times] if job.times else [])
        with plan.open(write, inputs, frame_time=frame_time) as sink:
            # a BVH's channels are numbers (whole-number text too: never an integer column)
            rotation_columns = source.rotation_columns
            numeric = rotation_columns + [c for c in getattr(src, "channel_columns", ()) if c not in rotation_columns]
            if stream is not None:
                stream.run(src, sink, converter, say, tell, progress)
            else:
                table = src.read_all(numeric=numeric, on_rows=progress.update)
                progress.stage(f"resample: interpolating {table.num_rows:,} rows")
                out = _resample_whole(table, src, plan, job, source, new_times, converter, say, tell)
                progress.stage(f"resample: writing {out.num_rows:,} rows")
                sink.write(out)
        progress.close()
        for line in list(src.warnings) + ([] if job.quiet else getattr(sink, "notes", [])):
            say(line)
    return FileResult(tuple(say.lines))


def _plan_source(src, plan, job, say, tell) -> _SourcePlan:
    """The time column, groups, positions and column roles of an open input (usage errors
    before any output is opened)."""
    time_col = resolve_time(src, default_time_column(src, job.time))
    by_cols = resolve_names(src, job.by, "--by") if job.by else None
    own_unit = getattr(src, "time_unit", None)  # a format's own (EuRoC: ns)
    if time_col is not None:
        time_parts = parse_time_option(time_col, src.columns, src.name).parts
    else:  # chosen from the values when the table is read (see pick_time)
        time_parts = [p for candidate in time_candidates(src.columns) for p in candidate.parts]
    for c in by_cols or ():
        if c not in src.columns:
            raise RotcliUsageError(f"{src.name}: --by column {c!r} is not a column", option="--by")
    candidates = [c for c in src.columns if c not in time_parts and c not in (by_cols or ())]
    groups = plan.groups(src, lambda: find_groups(src, job.columns, job.from_spec, candidates, on_note=say,
                                                  tell=not job.quiet),
                         tell, hinges=job.frame is None and job.relative_to is None)
    plan.bind(src, groups, time=time_col, time_unit=job.time_unit or own_unit, tell=tell)
    positions = plan.positions(groups, job.frame, job.relative_to, tell)
    if plan.pose is not None and job.max_gap is not None:
        plan.pose.drop_gaps = True  # no 'nan' lines in TUM/KITTI/EuRoC
    if not job.quiet:
        say_renamed(src, say)
    out_groups, rate_names = plan.out_columns(job.out_columns), None
    if job.rates:  # --angvel/--angacc: --out-columns may name the rate columns too
        from ..rates.files import split_out_columns

        out_groups, rate_names = split_out_columns(out_groups, groups, plan.dst(job.to_spec), job.rates)
    check_out_columns(out_groups or None, len(groups), "; give it once per group")
    specs = [dataclasses.replace(g, out_names=tuple(out_groups[i]) if out_groups else None)
             for i, g in enumerate(groups)]
    if job.relative_to is not None:  # a bad name fails before any output is opened
        reference_index(groups, job.relative_to)
    rotation_columns = [c for g in groups for c in g.columns if c is not None]
    linear, units = _bvh_columns(src, rotation_columns)  # positions: always linear, as floats
    units.update(dict(job.angle_units))
    if plan.pose is not None:
        linear += list(plan.pose.positions)
    linear += [c for _, triple in positions for c in triple if c not in linear]
    declared = getattr(getattr(src, "header", None), "angle_unit", None)
    return _SourcePlan(time_col, by_cols, own_unit, list(time_parts), groups, specs, positions, rotation_columns, linear,
                       units, declared, rate_names)


def _resample_whole(table, src, plan, job, source: _SourcePlan, new_times, converter, say, tell):
    # the time column is chosen on its text: decimal seconds beyond a double's digits are
    # then read exactly (resample_table), every other column as its numbers
    require_rows(table, f"{src.name}: ")
    rotation_columns = source.rotation_columns
    texts = [c for c in source.time_parts if c in table.column_names and c not in rotation_columns]
    table = infer_types(table, [c for c in table.column_names if c not in rotation_columns and c not in texts])
    label, unit, values = pick_time(table, source.time, src.name, job.time_unit, source.own_unit, tell)
    if plan.pose is not None and source.time is None and values is not None:
        plan.pose.time = label  # TUM/KITTI/EuRoC lines: the time the grid is made of
        if values.kind == "number" and plan.pose.time_unit is None:
            plan.pose.time_unit = unit
    table = infer_types(table, [c for c in texts if c != label])
    if converter is None:
        converter = open_converter(job.backend, on_note=tell, rows=table.num_rows)
    integer = values is not None and values.values.dtype.kind == "i"
    own = new_times
    new_times = times_in(own, unit, integer) if own is not None else None
    new_times_ns = times_in(own, "ns", True, unit) if own is not None else None  # exact decimals
    # --max-samples not given: the default bound, or fewer rows where memory is short
    bound = job.max_samples if job.max_samples is not None else output_bound(MAX_SAMPLES, table.num_columns)
    return resample_table(table, options=TableResample(
        label, new_times=new_times, new_times_ns=new_times_ns, groups=source.specs, rate=job.rate, step=job.step,
        start=job.start, end=job.end, time_unit=unit, method=job.method, to=plan.dst(job.to_spec),
        extrapolate=job.extrapolate, max_gap=job.max_gap, by=source.by, sort=job.sort, dedupe=job.dedupe,
        converter=converter, source_name=src.name, unwrap=plan.unwrap, on_warning=say,
        max_samples=bound, frame=job.frame, relative_to=job.relative_to,
        drop_reference=job.drop_reference, positions=source.positions, linear=source.linear,
        angle_units=source.angle_units, declared_angle_unit=source.declared_angle_unit,
        on_note=tell or _ignore, clean=job.clean, rates=_curve_rates(job, source),
    ))


def _curve_rates(job, source):
    """--angvel/--angacc: the rates of the curve drawn (rotcli/rates/resampled.py), or None."""
    if not job.rates:
        return None
    from ..rates.resampled import CurveRates

    return CurveRates(job.rates, source.rate_names)


def _ignore(line) -> None:
    """quiet: notes are not shown."""


def _bvh_columns(src, rotation_columns):
    """A BVH input's position channels (always linear) and its rotation channels outside the
    rotation groups ({column: 'deg'}: on the circle)."""
    if getattr(src, "hierarchy_text", None) is None:
        return [], {}
    channels = list(src.channel_columns)
    return ([c for c in channels if c.endswith("position")],
            {c: "deg" for c in channels if c.endswith("rotation") and c not in rotation_columns})


def _frame_time(rate, step) -> str:
    """BVH output: 'Frame Time:' for the output step (exactly 1/rate)."""
    return frame_time_text(1 / exact(rate, "--rate") if rate is not None else exact(step, "--step"))


def read_times(spec: str, time_col, read_options, say):
    """The output times from ``FILE[:COL]`` (read with the input's read options, its format from
    its own name) as a numpy array (ints stay ints; secs+nsecs and ISO text as int64 ns)."""
    path, col = spec, None
    if not os.path.exists(spec) and ":" in spec:
        path, col = spec.rsplit(":", 1)
    options = dataclasses.replace(read_options, format=None, times_file=None)
    with open_table(path, options) as src:
        table = src.read_all()
        for warning in src.warnings:
            say(warning)
        if col is None:
            if time_col is not None and time_col in src.columns:
                col = time_col
            elif getattr(src, "time_column", None) in src.columns:  # a layout's own (TUM, EuRoC)
                col = src.time_column
            else:
                found = choose(src.columns, table.column)
                col = found.col.label if found is not None else src.columns[0]
        try:
            column = parse_time_option(col, src.columns, f"--times {spec}")
        except RotcliUsageError:
            raise RotcliUsageError(
                f"--times {spec}: {src.name} has no column {col!r} (columns: {', '.join(src.columns[:12])})",
                option="--times",
            ) from None
        values = resolve(column, table.column)
    if values is None:
        raise RotcliUsageError(f"--times {spec}: column {col!r} of {path} is not numeric", option="--times")
    if len(values.values) == 0:  # was an internal error writing ISO-8601 times (found by the fuzz)
        raise RotcliError(f"--times {spec}: {src.name} holds no times (a header and no rows)")
    # FILE's own unit (its layout's, its name's, an epoch magnitude), converted to the input's
    # once that is known (times_in); None: the input's unit, as before
    return OwnTimes(values, table.column(column.parts[0]), own_unit(values, getattr(src, "time_unit", None)),
                    src.name)
