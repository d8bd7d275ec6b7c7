"""``integrate`` from a file to a file: :class:`IntegrateJob` (what to do, checked once) and
:func:`integrate_file`: angular velocity columns (a gyro) to orientation columns
(docs/rates.md).  ``rotcli integrate`` is one call of it.

The table is read whole (as resample does): the fourth-order method's stencil reaches two
rows ahead, and the running product is one scan over the track.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..conversion.arrays import Converter, open_converter
from ..conversion.files import FileResult, Notes, NoProgress, say_renamed
from ..errors import RotcliError, RotcliUsageError
from ..frames.constant import parse_rotation
from ..io import ReadOptions, WriteOptions, open_table, resolve_names, split_columns, find_groups
from ..io.arrays import float_column_to_numpy, numpy_to_arrow
from ..io.layouts import OutputPlan
from ..io.timecols import pick_time
from ..specs import Spec, parse_spec
from ..timebase import seconds, unit_seconds
from .files import exact_times
from .integration import METHODS, integrate

ALIASES = {"rk4": "magnus4"}  # the fourth-order method, by the name users look for


def _floats(text, option: str, n: int) -> tuple[float, ...] | None:
    if text is None:
        return None
    cells = [c.strip() for c in (text.split(",") if isinstance(text, str) else [str(v) for v in text])]
    try:
        vals = tuple(float(c) for c in cells)
    except ValueError:
        vals = ()
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise RotcliUsageError(f"{option} {text!r}: give {n} finite numbers separated by commas", option=option)
    return vals


@dataclass(frozen=True)
class IntegrateJob:
    """What ``rotcli integrate`` does, checked once when it is made (frozen, picklable).

    Attributes
    ----------
    columns : tuple of str
        The three angular velocity columns ('gx,gy,gz').
    to_spec : Spec
        The output representation.
    frame : {'body', 'world'}
    unit : {'rad', 'deg'}
        Of the angular velocity, per second.
    method : {'zoh', 'midpoint', 'magnus4'}
        rk4 is magnus4.
    initial, initial_from : str or None
        The first orientation: 'SPEC=VALUES', or a file (its first rotation).
    bias : str or sequence of float or None
        'bx,by,bz' in ``unit``, subtracted.
    time, time_unit : str or None
        The time column and unit (found as resample finds them).
    max_gap : float or str or None
        Seconds: a longer step holds the rotation.
    out_columns : tuple of str
        The output names.
    device, precision, read, write, quiet
        As in :class:`rotcli.ConvertJob`.

    Examples
    --------
    >>> import rotcli
    >>> job = rotcli.IntegrateJob(columns="gx,gy,gz", to_spec="quat", unit="deg")
    >>> job.columns, str(job.to_spec), job.method
    (('gx', 'gy', 'gz'), 'quat:wxyz', 'midpoint')
    """

    columns: Sequence[str] | str = ()
    to_spec: Spec | str | None = None
    frame: str = "body"
    unit: str = "rad"
    method: str = "midpoint"
    initial: str | None = None
    initial_from: str | None = None
    bias: str | Sequence[float] | None = None
    time: str | None = None
    time_unit: str | None = None
    max_gap: str | float | None = None
    out_columns: Sequence[str] | str = ()
    device: str | None = None
    precision: str = "auto"
    read: ReadOptions = field(default_factory=ReadOptions)
    write: WriteOptions = field(default_factory=WriteOptions)
    quiet: bool = False
    initial_quat: object = field(init=False, default=None, compare=False, repr=False)

    def __post_init__(self):
        put = object.__setattr__
        cols = split_columns([self.columns if isinstance(self.columns, str) else ",".join(self.columns)], "-c")
        if len(cols) != 1 or len(cols[0]) != 3:
            raise RotcliUsageError("-c/--columns: give the three angular velocity columns, e.g. -c gx,gy,gz",
                                   option="--columns")
        put(self, "columns", tuple(cols[0]))
        if self.to_spec is None:
            raise RotcliUsageError("--to SPEC is required: the output representation (e.g. quat, euler:ZYX:deg)",
                                   option="--to")
        if not isinstance(self.to_spec, Spec):
            put(self, "to_spec", parse_spec(str(self.to_spec), "--to"))
        for value, choices, option in ((self.frame, ("body", "world"), "--frame"),
                                       (self.unit, ("rad", "deg"), "--unit")):
            if value not in choices:
                raise RotcliUsageError(f"{option} {value!r}: use {' or '.join(choices)}", option=option)
        method = ALIASES.get(self.method, self.method)
        if method not in METHODS:
            raise RotcliUsageError(f"--method {self.method!r}: use one of {', '.join(METHODS)} (rk4: magnus4)",
                                   option="--method")
        put(self, "method", method)
        if self.initial is not None and self.initial_from is not None:
            raise RotcliUsageError("--initial and --initial-from: give one of them", option="--initial")
        if self.initial is not None:
            put(self, "initial_quat", parse_rotation(self.initial, "--initial"))
        put(self, "bias", _floats(self.bias, "--bias", 3))
        if self.max_gap is not None:
            seconds(self.max_gap, "--max-gap")
        out = [self.out_columns] if isinstance(self.out_columns, str) else (
            [",".join(self.out_columns)] if self.out_columns else [])
        names = split_columns(out, "--out-columns")
        if names and len(names[0]) != self.to_spec.ncols:
            raise RotcliUsageError(f"--out-columns: {self.to_spec.text} has {self.to_spec.ncols} columns "
                                   f"({', '.join(self.to_spec.default_suffixes())}), got {len(names[0])}",
                                   option="--out-columns")
        put(self, "out_columns", tuple(names[0]) if names else tuple(self.to_spec.default_suffixes()))


def initial_from_file(path: str, read: ReadOptions, say) -> np.ndarray:
    """The first valid rotation of the first rotation group of ``path`` (unit quaternion, wxyz)."""
    options = dataclasses.replace(read, format=None, times_file=None)
    with open_table(path, options) as src:
        groups = find_groups(src, (), None, on_note=say, tell=False)
        g = groups[0]
        table = src.read_all(numeric=list(g.columns))
    a = np.column_stack([table.column(c).to_numpy(zero_copy_only=False) for c in g.columns]).astype(np.float64)
    res = Converter("numpy").convert_array(a, g.spec, parse_spec("quat"))
    ok = np.flatnonzero(~res.invalid)
    if ok.size == 0:
        raise RotcliError(f"--initial-from {path}: no row of {','.join(g.columns)} is a rotation")
    say(f"{src.name}: initial rotation from row {ok[0] + 1} of {','.join(g.columns)} ({g.spec.text})")
    return np.asarray(res.values[ok[0]], dtype=np.float64)


def integrate_file(input, output, job: IntegrateJob, *, on_note=None, progress=None) -> FileResult:
    """Integrate the angular velocity columns of ``input`` into orientation columns of ``output``.

    Every input column is kept; the orientation columns (``job.out_columns``) follow the
    last angular velocity column.  Steps across NaN samples, non-finite times or gaps over
    ``max_gap`` hold the rotation, rows without a sample are NaN, and one warning gives the
    counts.

    Parameters
    ----------
    input, output : str
        Paths ('-': stdin, stdout) in any table format (``job.read``, ``job.write``).
    job : IntegrateJob
    on_note : callable, optional
        Hears each note as it arises (the CLI: stderr).
    progress : object, optional
        ``update(rows)`` and ``close()``.

    Returns
    -------
    FileResult
        The notes, in order.

    Examples
    --------
    >>> import os, tempfile, rotcli
    >>> tmp = tempfile.mkdtemp()
    >>> gyro, out = os.path.join(tmp, "gyro.csv"), os.path.join(tmp, "yaw.csv")
    >>> with open(gyro, "w") as f:                    # 90 deg/s about z for 1 s
    ...     _ = f.write("t,gx,gy,gz\\n" + "".join(f"{i / 10},0,0,90\\n" for i in range(11)))
    >>> job = rotcli.IntegrateJob(columns="gx,gy,gz", to_spec="euler:ZYX:deg", unit="deg")
    >>> _ = rotcli.integrate_file(gyro, out, job)
    >>> import numpy as np
    >>> np.round(np.loadtxt(out, delimiter=",", skiprows=1)[[5, 10], 4], 6)   # yaw at 0.5 s and 1 s
    array([45., 90.])
    """
    say = Notes(on_note)
    tell = say.if_not(job.quiet)
    progress = progress or NoProgress()
    write = dataclasses.replace(job.write)
    plan = OutputPlan(output, write.format, unwrap=None, position=(), times_output=None, to_spec=job.to_spec)
    if plan.layout is not None:
        raise RotcliUsageError(f"integrate writes a table (CSV, TSV, Parquet), not {plan.layout.upper()}",
                               option="--output-format")
    q0 = job.initial_quat if job.initial_from is None else initial_from_file(job.initial_from, job.read, say)
    with open_table(input, job.read) as src:
        cols = resolve_names(src, job.columns, "-c")
        for c in cols:
            if c not in src.columns:
                raise RotcliUsageError(f"{src.name}: -c column {c!r} is not a column (columns: "
                                       f"{', '.join(src.columns[:12])})", option="--columns")
        for c in job.out_columns:
            if c in src.columns:
                raise RotcliUsageError(f"output column {c!r} is also an input column; choose names with "
                                       "--out-columns", option="--out-columns")
        if not job.quiet:
            say_renamed(src, say)
        src.keep_header_text(write)
        with plan.open(write, [input]) as sink:
            table = src.read_all(numeric=cols, on_rows=progress.update)
            label, unit, values = pick_time(table, job.time, src.name, job.time_unit,
                                            getattr(src, "time_unit", None), tell)
            if values is None:
                raise RotcliUsageError(f"{src.name}: --time {label!r} does not hold times", option="--time")
            times = values.values
            ns = exact_times(values.col, unit, table) if values.kind == "number" else None
            if ns is not None:  # exact steps
                times, unit = ns, "ns"
            w = np.column_stack([float_column_to_numpy(table.column(c)) for c in cols])
            conv = open_converter(job.device, job.precision, tell, rows=table.num_rows)
            gap = None if job.max_gap is None else float(seconds(job.max_gap, "--max-gap") / unit_seconds(unit))
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                out, info = integrate(times, w, frame=job.frame, unit=job.unit, method=job.method,
                                      initial=q0, bias=job.bias, max_gap=gap, to=job.to_spec, time_unit=unit,
                                      converter=conv, return_info=True)
            at = table.column_names.index(cols[-1]) + 1
            for j, name in enumerate(job.out_columns):
                table = table.add_column(at + j, name, numpy_to_arrow(np.ascontiguousarray(out[:, j])))
            sink.write(table)
        progress.close()
    if info.held_steps:
        say(f"warning: {src.name}: {info.held_steps} step(s) across NaN samples or gaps were held (no rotation) "
            f"and {info.nan_rows} row(s) without an angular velocity sample were written as NaN")
    for line in list(src.warnings):
        say(line)
    return FileResult(tuple(say.lines))
