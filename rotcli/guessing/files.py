"""``guess`` from a file: :class:`GuessJob` (what to do, checked once) and :func:`guess_file`.

The rotation group comes from ``-c`` or the column names (``find_groups``, as convert), the
time column by resample's rules (``pick_time``; ``rate`` where a file has none), the gyro
from ``gyro`` and the reference from its own file by the same rules.  The file is read
whole; the candidates are evaluated on every row on an OpenCL device (rotcli.guessing.fused), else in
NumPy on at most ``max_rows`` of its rows (rotcli.guessing.ranking).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..conversion.files import Notes, say_renamed
from ..errors import RotcliError, RotcliUsageError
from ..frames import axes_matrix
from ..io import ReadOptions, find_groups, infer_types, open_table, resolve_names, split_columns
from ..io.budget import WholeFile
from ..io.timecols import time_candidates
from ..io.timecols import default_time_column, pick_time
from ..specs import parse_spec
from ..timebase import seconds as exact_seconds, unit_seconds
from .candidates import Candidate
from .gyro_names import find_gyro
from .ranking import MAX_ROWS
from .report import build_report

_PLACEHOLDER = {3: "euler:xyz", 4: "quat", 9: "matrix"}  # -c without --from: a spec of that width


def _one_group(value, option: str) -> tuple:
    groups = split_columns([value] if isinstance(value, str) else
                           ([",".join(map(str, value))] if value else []), option)
    return tuple(groups[0]) if groups else ()


@dataclass(frozen=True)
class GuessJob:
    """What ``rotcli guess`` does, checked once when it is made (frozen, picklable).

    Attributes
    ----------
    columns : tuple of str
        The one rotation group ('a,b,c'; empty: found by name).
    from_spec, invert, axes
        A convention to check for consistency (instead of guessing one).
    gyro : tuple of str or None
        The gyro columns ('GX,GY,GZ'); ``find_gyro``: found by name when not given.
    ref, ref_columns, ref_from
        A reference file in a known convention, its columns and spec.
    time, time_unit, rate
        The time column and unit (resample's rules); ``rate`` Hz when there is none.
    estimate_offset, offset_range
        Estimate a time offset within ``offset_range`` seconds.
    axes_candidates : bool
        Every ``--axes`` preset is a candidate too.
    max_rows : int
        The rows the candidates are evaluated on in NumPy (the reference and the fallback).
    device, precision
        As convert's: the OpenCL device that evaluates the candidates on every row.
    read, quiet
        How the input is read; no notes.

    Examples
    --------
    >>> import rotcli
    >>> job = rotcli.GuessJob(columns="qw,qx,qy,qz", gyro="gx,gy,gz")
    >>> job.columns, job.gyro
    (('qw', 'qx', 'qy', 'qz'), ('gx', 'gy', 'gz'))
    """

    columns: Sequence | str = ()
    from_spec: str | None = None
    invert: bool = False
    axes: str | None = None
    gyro: Sequence | str | None = None
    ref: str | None = None
    ref_columns: Sequence | str = ()
    ref_from: str | None = None
    time: str | None = None
    time_unit: str | None = None
    rate: float | str | None = None
    estimate_offset: bool = False
    offset_range: float | str = 1.0
    axes_candidates: bool = False
    max_rows: int = MAX_ROWS
    device: str | None = None  # as --device: kernels/guess.cl on every row (None: the default device)
    precision: str = "auto"
    read: ReadOptions = field(default_factory=ReadOptions)
    quiet: bool = False
    find_gyro: bool = True  # without ``gyro``: gyro columns found by name (rotcli/guessing/gyro_names.py)

    def __post_init__(self):
        put = object.__setattr__
        put(self, "columns", _one_group(self.columns, "--columns"))
        put(self, "gyro", _one_group(self.gyro, "--gyro"))
        put(self, "ref_columns", _one_group(self.ref_columns, "--ref-columns"))
        if self.gyro and len(self.gyro) != 3:
            raise RotcliUsageError(f"--gyro {','.join(self.gyro)}: give the three gyro columns GX,GY,GZ",
                                   option="--gyro")
        if self.from_spec is not None:
            put(self, "from_spec", parse_spec(str(self.from_spec)).text)
        elif self.invert or self.axes:
            raise RotcliUsageError("--invert and --axes go with --from (the convention to check)", option="--from")
        if self.axes is not None:
            axes_matrix(self.axes)  # a bad MAP is a usage error now, not after reading
        if self.ref_from is not None:
            put(self, "ref_from", parse_spec(str(self.ref_from)).text)
        if (self.ref_columns or self.ref_from) and self.ref is None:
            raise RotcliUsageError("--ref-columns and --ref-from go with --ref FILE", option="--ref")
        if not self.find_gyro:
            self.require_gyro_or_ref()
        put(self, "offset_range", float(exact_seconds(self.offset_range, "--offset-range")))
        if not self.offset_range > 0:
            raise RotcliUsageError("--offset-range: give a positive number of seconds", option="--offset-range")
        if self.rate is not None:
            put(self, "rate", float(exact_seconds(self.rate, "--rate", hertz=True)))
        if int(self.max_rows) < 10:
            raise RotcliUsageError("max_rows: at least 10", option="--max-rows")

    def require_gyro_or_ref(self, where: str = "") -> None:
        """--from and --estimate-offset need a gyro (given, or found by name) or --ref."""
        if self.from_spec is not None and not self.gyro and self.ref is None:
            raise RotcliUsageError(f"{where}--from checks one convention against --gyro GX,GY,GZ or --ref FILE; "
                                   "give one", option="--from")
        if self.estimate_offset and not self.gyro and self.ref is None:
            raise RotcliUsageError(f"{where}--estimate-offset needs --gyro or --ref", option="--estimate-offset")


@dataclass(frozen=True)
class GuessResult:
    """``report``: the JSON-ready answer (docs/guess.md); ``notes``: the notes, in order."""

    report: dict
    notes: tuple = ()


@dataclass
class _Read:
    name: str
    columns: tuple
    values: dict  # column -> float64 (n,)
    seconds: np.ndarray  # float64 (n,) absolute seconds (NaN where none)
    spec: str | None = None  # the group's spec (the reference's)
    extra: tuple = ()  # the gyro columns read (given, or found by name)


def _read(path, read: ReadOptions, columns, from_spec, extra, time, time_unit, rate, say, tell, what,
          need_time=True):
    """One file: its rotation group (given or found), the ``extra`` columns and its times."""
    with open_table(path, read) as src:
        if tell:
            say_renamed(src, say)
        if extra == "find":  # no --gyro: a triple found by name, if exactly one stands out

            found, note = find_gyro(src.columns, exclude=tuple(columns))
            if note and tell:
                say(f"{src.name}: {note}")
            extra, need_time = (found or ()), need_time or found is not None
        extra = tuple(resolve_names(src, extra, "--gyro")) if extra else ()
        for c in extra:
            if c not in src.columns:
                raise RotcliUsageError(f"{src.name}: --gyro column {c!r} is not a column "
                                       f"(columns: {', '.join(map(str, src.columns[:12]))})", option="--gyro")
        time_col = default_time_column(src, time)
        parts = [p for c in time_candidates(src.columns) for p in c.parts] if time_col is None else []
        candidates = [c for c in src.columns if c not in extra and c not in parts]
        spec = parse_spec(from_spec) if from_spec else (parse_spec(_PLACEHOLDER[len(columns)])
                                                        if len(columns) in _PLACEHOLDER else None)
        if columns and spec is None:
            raise RotcliUsageError(f"-c/--columns: {len(columns)} columns; guess knows conventions for 3, 4 and 9",
                                   option="--columns")
        keep = say if from_spec else (lambda line: None if line.startswith("warning: -c") else say(line))
        groups = find_groups(src, [list(columns)] if columns else (), spec, candidates, on_note=keep, tell=tell)
        if len(groups) != 1:
            listed = "; ".join(",".join(g.columns) for g in groups[:6])
            raise RotcliUsageError(f"{src.name}: {len(groups)} rotation groups ({listed}); {what} one at a time: "
                                   "give -c COLS" if what == "guess" else f"give {what}", option="--columns")
        g = groups[0]
        rot = [c for c in g.columns if c is not None]
        src.guard = WholeFile(src, "guess", "guess a part of it (e.g. head -n 200000 FILE > part.csv): "
                              "a few minutes of motion decide as well as the whole")
        table = src.read_all(numeric=rot + list(extra))
        texts = [c for c in parts if c in table.column_names and c not in rot]
        others = [c for c in table.column_names if c not in rot and c not in extra and c not in texts]
        table = infer_types(table, others)
        n = table.num_rows
        if n < 3:
            raise RotcliError(f"{src.name}: {n} rows; guess needs at least 3")
        if need_time or time_col is not None:
            secs = _seconds(table, time_col, src, time_unit, rate, n, tell and say, what == "guess")
        else:  # the values alone: no time is needed
            secs = np.arange(n, dtype=np.float64)
        values = {c: _floats(table.column(c)) for c in rot + list(extra)}
        for w in src.warnings:
            say(w)
        return _Read(src.name, tuple(rot), values, secs, g.spec.text, extra)


def _floats(col) -> np.ndarray:
    import pyarrow as pa
    import pyarrow.compute as pc

    if not pa.types.is_floating(col.type) and not pa.types.is_integer(col.type):
        col = pc.cast(col, pa.float64(), safe=False)
    return col.to_numpy(zero_copy_only=False).astype(np.float64)


def _seconds(table, time_col, src, time_unit, rate, n, tell, main=True) -> np.ndarray:
    if time_col is None and rate is not None:
        return np.arange(n, dtype=np.float64) / rate
    try:
        _, unit, tv = pick_time(table, time_col, src.name, time_unit, getattr(src, "time_unit", None),
                                tell or None)
    except RotcliUsageError as exc:
        if time_col is None:
            raise RotcliUsageError(f"{src.name}: no time column recognised (see `rotcli info`); "
                                   + ("give --time COL, or --rate HZ for evenly spaced rows" if main else
                                      "the reference needs a time column"), option="--time") from exc
        raise
    if tv is None:
        raise RotcliUsageError(f"{src.name}: time column {time_col!r} is not numeric", option="--time")
    v = tv.values
    scale = float(unit_seconds(unit)) if tv.kind == "number" else 1e-9
    return v.astype(np.float64) * scale


def guess_file(input, job: GuessJob, *, on_note=None) -> GuessResult:
    """Guess the convention of the rotation group of ``input`` (see docs/guess.md).

    With a gyro (``job.gyro``, or found by name) or a reference file (``job.ref``) the
    candidates are ranked against it; without either, only what the values alone decide.

    Parameters
    ----------
    input : str
        A path in any input format (``job.read``).
    job : GuessJob
    on_note : callable, optional
        Hears each note as it arises (the CLI: stderr).

    Returns
    -------
    GuessResult
        ``report`` (the dict ``rotcli guess --json`` prints: ``decided``, ``options``,
        ``candidates``, ``findings``, ...) and ``notes``.

    Examples
    --------
    >>> import rotcli
    >>> res = rotcli.guess_file("sample_data/imu.csv", rotcli.GuessJob())
    >>> res.report["mode"], res.report["columns"], res.report["decided"]
    ('data', ['qw', 'qx', 'qy', 'qz'], False)
    >>> res.report["findings"][0]
    'unit quaternions: norms 1 to 1'
    """
    say = Notes(on_note)
    tell = not job.quiet
    gyro = job.gyro or ("find" if job.find_gyro else ())
    main = _read(input, job.read, job.columns, job.from_spec, gyro, job.time, job.time_unit, job.rate,
                 say, tell, "guess", need_time=bool(job.gyro) or job.ref is not None)
    if not job.gyro and main.extra:
        job = dataclasses.replace(job, gyro=",".join(main.extra))
    job.require_gyro_or_ref(f"{main.name}: no gyro columns found by name; ")
    given = Candidate(main.columns, job.from_spec, job.invert, job.axes) if job.from_spec else None
    ref = None
    if job.ref is not None:
        ref_read = dataclasses.replace(job.read, format=None, times_file=None)
        ref = _read(job.ref, ref_read, job.ref_columns, job.ref_from, (), None, None, None, say, tell,
                    "--ref-columns for the reference's group")
    report = build_report(main, ref, job, given, on_note=say if tell else None)
    return GuessResult(report, tuple(say.lines))
