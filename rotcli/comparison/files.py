"""``compare`` from files: :class:`CompareJob` (what to do, checked once) and
:func:`compare_files` (REF and EST read, their groups matched, :func:`rotcli.compare` per
group, the report, the per-row table and the figure).

The CLI's ``rotcli compare`` is one call of :func:`compare_files`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from ..conversion.files import Notes
from ..errors import RotcliError, RotcliUsageError
from ..io import WriteOptions
from ..io.options import output_layout
from ..specs import parse_spec
from ..timebase import exact, seconds
from . import align as al
from . import metrics as mx
from .api import UNITS, CompareResult, compare, parse_delta
from .reading import SideOptions, match_groups, read_side, split_format
from .report import plot_errors, write_rows


@dataclass(frozen=True)
class CompareJob:
    """What ``rotcli compare`` does, checked once when it is made (frozen, picklable).

    Attributes
    ----------
    ref, est : rotcli.comparison.reading.SideOptions
        How to read each side: ``read``, ``columns`` (with ``from_spec``), ``time``,
        ``time_unit``, ``position``.
    max_dt, time_offset, estimate_offset, offset_range, error_frame, axes_error, unit, delta, \
pairs, align, up, align_positions
        The options of :func:`rotcli.compare`.
    align_window : str or tuple or None
        'START:END' in REF's time unit: the rows the alignment is fitted on.
    keep_est : bool
        The per-row table holds EST's interpolated (aligned) quaternion.
    device, precision : str
        Where the sync and per-row errors run (kernels/compare.cl; None: the default
        device, NumPy for a small job).
    write : rotcli.io.WriteOptions
        How the per-row table is written.
    quiet : bool
        No notes.

    Raises
    ------
    rotcli.errors.RotcliUsageError
        Fields that do not parse or do not fit together.

    Examples
    --------
    >>> import rotcli
    >>> job = rotcli.CompareJob(align="world", delta="1s")
    >>> job.align, job.error_frame, job.unit
    ('world', 'body', 'deg')
    """

    ref: SideOptions = field(default_factory=SideOptions)
    est: SideOptions = field(default_factory=SideOptions)
    max_dt: str | float | None = None
    time_offset: str | float = 0.0
    estimate_offset: bool = False
    offset_range: str | float = 1.0
    error_frame: str = "body"
    axes_error: str | None = None
    unit: str = "deg"
    delta: str | None = None
    pairs: str = "all"
    align: str = "none"
    up: str = "z"
    align_window: str | tuple | None = None
    align_positions: str = "none"
    keep_est: bool = False
    device: str | None = None
    precision: str = "auto"
    write: WriteOptions = field(default_factory=WriteOptions)
    quiet: bool = False

    def __post_init__(self):
        checks = {"--unit": (self.unit, UNITS), "--align": (self.align, al.ALIGN),
                  "--align-positions": (self.align_positions, al.ALIGN_POSITIONS),
                  "--error-frame": (self.error_frame, mx.ERROR_FRAMES), "--up": (self.up, tuple(al.UP)),
                  "--all-pairs": (self.pairs, mx.PAIRS)}
        for option, (value, choices) in checks.items():
            if value not in choices:
                raise RotcliUsageError(f"{option} {value!r}: use one of {', '.join(choices)}", option=option)
        if self.delta is not None:
            try:
                parse_delta(self.delta)
            except RotcliUsageError:
                raise RotcliUsageError(f"--delta {self.delta!r}: give seconds (1s, 0.5) or samples (10f)",
                                       option="--delta") from None

        exact(self.time_offset, "--time-offset")
        seconds(self.offset_range, "--offset-range")
        if self.max_dt is not None:
            seconds(self.max_dt, "--max-dt")
        if self.axes_error is not None:
            try:
                parse_spec(f"euler:{self.axes_error}")
            except RotcliUsageError:
                raise RotcliUsageError(f"--axes-error {self.axes_error!r}: give an Euler sequence such as ZYX "
                                       "(upper case intrinsic, lower case extrinsic)", option="--axes-error") from None
        object.__setattr__(self, "align_window", parse_window(self.align_window))
        if self.align_window is not None and self.align == "none" and self.align_positions == "none":
            raise RotcliUsageError("--align-window needs --align or --align-positions", option="--align-window")


def parse_window(text):
    """'START:END' (either may be empty) -> (start or None, end or None), in REF's time unit."""
    if text is None or isinstance(text, tuple):
        return text
    start, sep, end = str(text).partition(":")
    try:
        if not sep:
            raise ValueError
        return (float(start) if start.strip() else None, float(end) if end.strip() else None)
    except ValueError:
        raise RotcliUsageError(f"--align-window {text!r}: give START:END in REF's time unit (either may be "
                               "empty, e.g. 10:)", option="--align-window") from None


@dataclass(frozen=True)
class GroupComparison:
    """One matched pair of groups and what :func:`rotcli.compare` found for it."""

    name: str
    ref_columns: tuple
    est_columns: tuple
    result: CompareResult


@dataclass(frozen=True)
class CompareFileResult:
    """``groups``: a :class:`GroupComparison` per matched pair; ``ref``/``est``: the file
    names; ``time_column``/``time_unit``: REF's; ``notes``."""

    ref: str
    est: str
    time_column: str
    time_unit: str
    est_time_unit: str
    groups: tuple
    notes: tuple = ()


def compare_files(ref, est, job: CompareJob, *, output=None, plot=None, on_note=None) -> CompareFileResult:
    """Compare EST's rotation groups with REF's (docs/compare.md).

    Parameters
    ----------
    ref, est : str
        Paths ('-': stdin, for one of them), ``FILE:FORMAT`` for a format by name.
    job : CompareJob
    output : str, optional
        The per-row table (REF's time, the error columns, EST with ``keep_est``); '-': stdout.
    plot : str, optional
        A figure of the errors over time and their distribution (.png, .svg, .pdf).
    on_note : callable, optional
        Hears each note as it arises.

    Returns
    -------
    CompareFileResult

    Examples
    --------
    >>> import os, tempfile, rotcli
    >>> est = os.path.join(tempfile.mkdtemp(), "est.csv")
    >>> _ = rotcli.resample_file("sample_data/poses.csv", est, rotcli.ResampleJob(rate=10, method="slerp"))
    >>> res = rotcli.compare_files("sample_data/poses.csv", est, rotcli.CompareJob())
    >>> g = res.groups[0]
    >>> g.name, g.result.stats["angle"]["count"], round(g.result.stats["angle"]["max"], 3)
    ('group 1', 251, 0.473)
    """
    if ref == "-" and est == "-":
        raise RotcliUsageError("REF and EST cannot both be stdin ('-')", option="EST")
    if output is not None:
        if output_layout(output, job.write.format) is not None:
            raise RotcliUsageError(f"-o {output}: the per-row errors are a table; write CSV, TSV, text or "
                                   "Parquet (e.g. -o errors.csv)", option="--output")
    if plot is not None:
        from ..plot.errors import check_plot_path

        check_plot_path(plot, job.write.overwrite)
    say = Notes(on_note)
    r = read_side(ref, job.ref, "REF", say, job.quiet)
    e = read_side(est, job.est, "EST", say, job.quiet)
    if (r.positions is None) != (e.positions is None) and job.align_positions != "none":
        side = "REF" if r.positions is None else "EST"
        raise RotcliUsageError(f"--align-positions {job.align_positions}: {side} has no positions; give "
                               f"--{side.lower()}-position X,Y,Z (TUM, KITTI and EuRoC have their own)",
                               option="--align-positions")
    both = r.positions is not None and e.positions is not None
    if job.align_positions != "none" and not both:
        raise RotcliUsageError("--align-positions needs positions on both sides (TUM, KITTI, EuRoC, or "
                               "--ref-position/--est-position)", option="--align-positions")
    if not both and (r.positions is not None or e.positions is not None) and not job.quiet:
        say(f"note: only {'REF' if r.positions is not None else 'EST'} has positions; translation errors "
            "need both (--ref-position/--est-position X,Y,Z)")
    out = []
    pairs = match_groups(r, e)
    for i, j in pairs:
        where = f"{r.name} against {e.name}" + (f", group {r.group_name(i)}" if len(pairs) > 1 else "")
        res = _compare_one(where,
            r.times, r.values[i], e.times, e.values[j], ref_from=r.groups[i].spec.text,
            est_from=e.groups[j].spec.text, ref_time_unit=r.unit, est_time_unit=e.unit,
            ref_positions=r.positions if both else None, est_positions=e.positions if both else None,
            time_offset=job.time_offset, estimate_offset=job.estimate_offset, offset_range=job.offset_range,
            max_dt=job.max_dt, error_frame=job.error_frame, axes_error=job.axes_error, unit=job.unit,
            delta=job.delta, pairs=job.pairs, align=job.align, up=job.up, align_window=job.align_window,
            align_positions=job.align_positions, device=job.device, precision=job.precision)
        out.append(GroupComparison(r.group_name(i), tuple(r.groups[i].columns), tuple(e.groups[j].columns), res))
    result = CompareFileResult(r.name, e.name, r.time_column, r.unit, e.unit, tuple(out))
    paths = [split_format(p)[0] for p in (ref, est)]  # -o and --plot may not replace an input
    if output is not None:
        write_rows(output, result, r, dataclasses.replace(job.write), job.keep_est, paths)
    if plot is not None:
        plot_errors(plot, result, job.write.overwrite, paths)
    return dataclasses.replace(result, notes=tuple(say.lines))


def _compare_one(where: str, *args, **kw):
    """:func:`rotcli.compare`, its data errors naming the files (and group) they are about."""
    try:
        return compare(*args, **kw)
    except RotcliUsageError:
        raise
    except RotcliError as exc:
        raise RotcliError(f"{where}: {exc}") from None
