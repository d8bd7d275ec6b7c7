"""``convert`` from a file to a file: :class:`ConvertJob` (what to do, checked once) and
:func:`convert_file` (the streaming loop), through every input and output format: CSV, TSV,
whitespace text, Parquet, BVH (the input's skeleton), TUM, KITTI and EuRoC.

The CLI's ``rotcli convert`` is one call of :func:`convert_file`; so is each file of a
many-file run (rotcli.datasets).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Callable, Sequence

from ..errors import RotcliUsageError, about
from ..io import ReadOptions, WriteOptions, find_groups, open_table, split_columns
from ..io.layouts import OutputPlan
from ..io.readahead import read_ahead
from ..specs import Spec, parse_spec
from ..engine.backend import Backend
from .arrays import open_converter
from .relative import check_relative
from .tables import TableConverter


def _spec(value, option: str) -> Spec | None:
    if value is None or isinstance(value, Spec):
        return value
    return parse_spec(str(value))


def _column_lists(value, option: str) -> tuple[tuple[str, ...], ...]:
    """'a,b,c' or ['a', 'b', 'c'] per group -> ((a, b, c), ...)."""
    texts = [v if isinstance(v, str) else ",".join(str(c) for c in v) for v in value or ()]
    return tuple(tuple(g) for g in split_columns(texts, option))


def build_frame(axes, pre, post, invert):
    """The Frame of --axes/--pre/--post/--invert (None when none is given)."""
    if axes is None and not pre and not post and not invert:
        return None
    from ..frames import Frame  # only when a frame is asked for: not on every run's path

    return Frame.build(axes=axes, pre=list(pre), post=list(post), invert=invert)


@dataclass(frozen=True)
class RotationOptions:
    """What both verbs share: the rotation groups, the frame and the output layout options.

    ``columns``/``out_columns``: one entry per group ('a,b,c' or a sequence of names).
    ``axes``, ``pre``, ``post``, ``invert``, ``relative_to``, ``drop_reference``: the frame
    (docs/frames.md).  ``unwrap``, ``position``, ``times_output``: the output layout
    (rotcli.io.layouts.OutputPlan).  ``read``/``write``: how to read the input and write the
    output.  ``quiet``: no notes (warnings still come back).
    """

    from_spec: Spec | str | None = None
    to_spec: Spec | str | None = None
    columns: Sequence = ()
    out_columns: Sequence = ()
    device: str | None = None
    precision: str = "auto"
    axes: str | None = None
    pre: Sequence[str] = ()
    post: Sequence[str] = ()
    invert: bool = False
    relative_to: str | None = None
    drop_reference: bool = False
    unwrap: bool | None = None
    position: Sequence[str] = ()
    times_output: str | None = None
    skeleton: object = None  # rotcli.skeleton.options.SkeletonOptions (issue 28), or None
    read: ReadOptions = field(default_factory=ReadOptions)
    write: WriteOptions = field(default_factory=WriteOptions)
    quiet: bool = False
    clean: object = None  # rotcli.CleanOptions: --smooth/--despike/--fill/--mark/--tare (docs/clean.md)
    angvel: str | None = None
    angacc: str | None = None
    frame: object = field(init=False, default=None, compare=False, repr=False)
    rates: tuple = field(init=False, default=(), compare=False, repr=False)

    def __post_init__(self):
        put = object.__setattr__
        for name, option in (("from_spec", "--from"), ("to_spec", "--to")):
            with about(name):
                put(self, name, _spec(getattr(self, name), option))
        for name, option in (("columns", "--columns"), ("out_columns", "--out-columns")):
            with about(name):
                put(self, name, _column_lists(getattr(self, name), option))
        if self.columns and self.from_spec is None:
            raise RotcliUsageError("-c/--columns needs --from to say what the columns hold", option="--from",
                                   field="from_spec")
        put(self, "pre", tuple(self.pre))
        put(self, "post", tuple(self.post))
        put(self, "position", tuple(self.position))
        with about("drop_reference"):
            check_relative(self.relative_to, self.drop_reference)
        put(self, "frame", build_frame(self.axes, self.pre, self.post, self.invert))
        if self.angvel is None and self.angacc is None:
            put(self, "rates", ())  # none asked: rotcli.rates (3 ms of imports) stays unloaded (#29)
        else:
            from ..rates.options import rate_options  # --angvel/--angacc (docs/rates.md)

            put(self, "rates", rate_options(self.angvel, self.angacc))

    @property
    def backend(self) -> Backend:
        """The device and precision (:class:`rotcli.Backend`: the small-job rule, the fallback)."""
        return Backend(self.device, self.precision)

    def output_plan(self, output, **checks) -> OutputPlan:
        """The output side for ``output`` (usage errors where an option does not fit its layout)."""
        return OutputPlan(output, self.write.format, unwrap=self.unwrap, position=self.position,
                          times_output=self.times_output, to_spec=self.to_spec, from_spec=self.from_spec,
                          col_groups=self.columns, out_groups=self.out_columns, **checks)


@dataclass(frozen=True)
class ConvertJob(RotationOptions):
    """What ``rotcli convert`` does, checked once when it is made (frozen, picklable).

    Attributes
    ----------
    from_spec, to_spec, columns, out_columns, device, precision, axes, pre, post, invert, \
relative_to, drop_reference, unwrap, position, times_output, skeleton, read, write, quiet, \
clean, angvel, angacc
        The shared :class:`RotationOptions` (``to_spec`` is needed unless the output is a
        BVH or a pose layout).
    keep_input : bool
        Keep the input columns beside the output ones.
    sign : {None, 'keep', 'positive', 'continuous'}
        Quaternion output signs (as :func:`rotcli.convert`).
    strict : bool
        Stop at the first row that is not a rotation.
    time, time_unit : str or None
        The time column and unit (TUM/KITTI/EuRoC output, and the times of the rates).
    by : tuple of str or None
        The track columns of ``angvel``/``angacc`` ('a,b' or names).
    max_gap : float or str or None
        Seconds: the gaps of the rates and of ``clean.fill``.

    Raises
    ------
    rotcli.errors.RotcliUsageError
        Fields that do not parse or do not fit together; ``.option`` names the CLI option.

    Examples
    --------
    >>> import rotcli
    >>> job = rotcli.ConvertJob(from_spec="quat", columns=["qw,qx,qy,qz"], to_spec="euler:ZYX:deg")
    >>> job.columns, str(job.to_spec)
    ((('qw', 'qx', 'qy', 'qz'),), 'euler:ZYX:deg')
    >>> rotcli.ConvertJob(to_spec="quat", by="track")
    Traceback (most recent call last):
    ...
    rotcli.errors.RotcliUsageError: convert's --by says where the tracks of --angvel/--angacc are; give one of those
    """

    keep_input: bool = False
    sign: str | None = None
    strict: bool = False
    time: str | None = None
    time_unit: str | None = None
    by: Sequence[str] | str | None = None
    max_gap: str | float | None = None

    def __post_init__(self):
        super().__post_init__()
        by = self.by.split(",") if isinstance(self.by, str) else self.by
        object.__setattr__(self, "by", tuple(c.strip() for c in by) if by else None)
        filling = self.clean is not None and self.clean.fill is not None
        if self.by and not self.rates:
            raise RotcliUsageError("convert's --by says where the tracks of --angvel/--angacc are; give one of those",
                                   option="--by", field="by")
        if self.max_gap is not None and not (self.rates or filling):
            raise RotcliUsageError("convert's --max-gap says where the gaps of --angvel/--angacc or --fill are; "
                                   "give one of those", option="--max-gap", field="max_gap")


@dataclass(frozen=True)
class FileResult:
    """What a file-level verb says: ``notes``, one line each, in the order they arose."""

    notes: tuple[str, ...] = ()


class Notes:
    """Collects the notes of one run and passes each on to ``on_note`` as it arises."""

    def __init__(self, on_note: Callable[[str], None] | None):
        self.lines: list[str] = []
        self.on_note = on_note

    def __call__(self, line: str) -> None:
        self.lines.append(line)
        if self.on_note is not None:
            self.on_note(line)

    def if_not(self, quiet: bool):
        return None if quiet else self


class NoProgress:
    """No progress shown (the default of the file-level functions)."""

    def update(self, rows):
        pass

    def stage(self, text):
        pass

    def close(self):
        pass


def convert_file(input, output, job: ConvertJob, *, on_note=None, progress=None) -> FileResult:
    """Convert the rotation groups of ``input`` into ``output``, streaming batch by batch.

    Parameters
    ----------
    input : str or file object
        A path ('-': stdin) in any input format (``job.read``).
    output : str or None
        A path (None or '-': stdout); its format from ``job.write.format`` or its extension.
    job : ConvertJob
    on_note : callable, optional
        Hears each note as it arises (the CLI: stderr).
    progress : object, optional
        ``update(rows)`` and ``close()`` (rotcli.cli.progress.Progress).

    Returns
    -------
    FileResult
        The notes, in order.

    Examples
    --------
    >>> import os, tempfile, rotcli
    >>> out = os.path.join(tempfile.mkdtemp(), "euler.csv")
    >>> res = rotcli.convert_file("sample_data/poses.csv", out, rotcli.ConvertJob(to_spec="euler:ZYX:deg"))
    >>> res.notes, open(out).readline().rstrip()
    (('sample_data/poses.csv: found 1 rotation group: quat:xyzw [qx, qy, qz, qw]',), 't,Z1_deg,Y2_deg,X3_deg')
    """
    if job.skeleton is not None:  # --global, --skeleton, --bvh-order, ... (rotcli/skeleton/options.py)
        done = job.skeleton.route("convert", input, output, job, on_note=on_note, progress=progress,
                                  again=convert_file)
        if done is not None:
            return done
    say = Notes(on_note)
    tell = say.if_not(job.quiet)
    progress = progress or NoProgress()
    write = dataclasses.replace(job.write)  # the input's header text is kept in it
    plan = job.output_plan(output, keep_input=job.keep_input)
    if job.clean is not None:
        job.clean.check_layout(plan.layout)
    if job.rates:  # --angvel/--angacc add columns: a table only
        from ..rates.files import check_layout

        check_layout(plan, job.rates)
    if job.to_spec is None and plan.layout is None:
        raise RotcliUsageError("--to SPEC is required: the output representation (e.g. quat, euler:ZYX:deg)",
                               option="--to")
    # A named device is set up (and checked) first; the default waits for the first
    # chunks, so that a small input never starts OpenCL (see open_converter)
    converter = open_converter(job.backend, on_note=tell) if job.backend.named else None
    with open_table(input, job.read) as src:
        if job.skeleton is not None:
            src, job = job.skeleton.source(src, job, plan, tell)
        groups = plan.groups(src, lambda: find_groups(src, job.columns, job.from_spec, on_note=say,
                                                      tell=not job.quiet), tell)
        plan.bind(src, groups, time=job.time, time_unit=job.time_unit, tell=tell)
        positions = plan.positions(groups, job.frame, job.relative_to, tell)
        if not job.quiet:
            say_renamed(src, say)
        out_columns, rate_names = plan.out_columns(job.out_columns), None
        if job.rates:
            from ..rates.files import split_out_columns

            out_columns, rate_names = split_out_columns(out_columns, groups, plan.dst(job.to_spec), job.rates)
        table_converter = TableConverter(
            src.columns, groups, plan.dst(job.to_spec),
            out_columns=out_columns, converter=converter, sign=job.sign,
            strict=job.strict, keep_input=job.keep_input, source_name=src.name, unwrap=plan.unwrap,
            frame=job.frame, relative_to=job.relative_to, drop_reference=job.drop_reference,
            positions=positions,
        )
        stage, rates = _stages(src, table_converter, groups, plan, job, rate_names, say, tell)
        if plan.layout is None:
            src.keep_header_text(write)
        with plan.open(write, [input], frames=getattr(src, "frames", None)) as sink:
            _stream(src, sink, table_converter, job, tell, progress, stage, rates)
        progress.close()
    rate_lines = rates.summary_lines() if rates is not None else []
    for line in list(src.warnings) + table_converter.summary_lines() + rate_lines + \
            ([] if job.quiet else getattr(sink, "notes", [])):
        say(line)
    return FileResult(tuple(say.lines))


def _stages(src, table_converter, groups, plan, job, rate_names, say, tell) -> tuple:
    """(clean stage or None, rates or None): the clean options between the frames and the
    output (rotcli/clean), then the rate columns of the cleaned rotations (docs/rates.md)."""
    stage = None
    if job.clean is not None and job.clean.active:
        stage = job.clean.convert_stage(src, table_converter, groups, plan, job, say, tell)
    rates = None
    if job.rates:
        from ..rates.files import ConvertRates

        rates = ConvertRates(job.rates, table_converter, [g.prefix for g in groups], job.time, job.time_unit,
                             job.by, job.max_gap, src.name, rate_names, tell,
                             columns=stage.output_columns() if stage is not None else None)
    return stage, rates


def _stream(src, sink, table_converter, job, tell, progress, stage=None, rates=None) -> None:
    """Every batch of ``src`` through ``table_converter`` into ``sink``; with no device named,
    the device is chosen once the input's row count says whether it is small (Backend.input_rows).
    ``stage``: the clean options' (rotcli.clean.files.ConvertStage), between the two;
    ``rates``: the rate columns (rotcli.rates.files.ConvertRates), of the cleaned rotations."""
    batches = read_ahead(src.batches(numeric=table_converter.numeric_columns))
    if table_converter.converter is None:
        rows, batches = job.backend.input_rows(src, batches)
        table_converter.converter = open_converter(job.backend, on_note=tell, rows=rows)
    wrote = False
    if stage is not None:
        for item in stage.cleaned(batches, progress):
            out = stage.output(item)
            if rates is not None:
                if rates.tcol is None:
                    rates.bind(src, item.batch)
                out = rates.push(item.batch, out, quats=stage.rate_quats(item, rates.groups))
            if out is not None:
                sink.write(out)
                wrote = True
    for batch in batches if stage is None else ():
        out = table_converter.convert_batch(batch)
        if rates is not None:
            if rates.tcol is None:
                rates.bind(src, batch)
            out = rates.push(batch, out)
        if out is not None:
            sink.write(out)
            wrote = True
        progress.update(batch.num_rows)
    last = rates.finish() if rates is not None and rates.tcol is not None else None
    if last is not None:
        sink.write(last)
        wrote = True
    if not wrote:
        empty = _empty_batch(src.columns, table_converter.numeric_columns)
        out = stage.empty(empty) if stage is not None else table_converter.convert_batch(empty)
        sink.write(out if rates is None else rates.empty(src, empty, out))


def say_renamed(src, say) -> None:
    """One note for each repeated column name the reader made unique."""
    for new_name, old_name in src.renamed.items():
        say(f"note: {src.name}: column name {old_name!r} appears more than once; "
            f"a later one is written as {new_name!r}")


def _empty_batch(columns, numeric):
    import pyarrow as pa

    numeric = set(numeric)
    return pa.table(
        [pa.array([], type=pa.float64() if c in numeric else pa.string()) for c in columns],
        names=list(columns),
    )
