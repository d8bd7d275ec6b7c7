"""The clean options of ``convert`` and ``resample`` (docs/clean.md, issue #27):
:class:`CleanOptions`, checked once, when the job is made; frozen and picklable, so the
workers of a many-file run get it with the job.  The verbs reach the stage through its
methods (``convert_stage``, ``on_grid``), so rotcli.conversion and rotcli.resampling do not
import rotcli.clean.  The operations of one track: rotcli/clean/track.py."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import RotcliUsageError
from ..specs import parse_spec
from .common import preload_scipy_signal
from .means import parse_smooth_mean
from .taring import MODES, up_axis
from .track import clean_track

SMOOTH_FORMS = "lowpass:HZ[:ORDER], mean:N or gaussian:SECONDS"
FILL_METHODS = ("slerp", "squad")


def parse_smooth(text) -> tuple:
    """``lowpass:HZ[:ORDER]`` -> ('lowpass', HZ, ORDER); ``mean:N`` -> ('mean', N);
    ``gaussian:SECONDS`` -> ('gaussian', SECONDS).  Usage errors name --smooth."""
    parts = str(text).strip().split(":")
    kind = parts[0].strip().lower()
    if kind == "lowpass":
        if len(parts) not in (2, 3):
            raise RotcliUsageError(f"--smooth {text}: give lowpass:HZ or lowpass:HZ:ORDER", option="--smooth")
        try:
            hz = float(parts[1])
        except ValueError:
            hz = math.nan
        if not (math.isfinite(hz) and hz > 0):
            raise RotcliUsageError(f"--smooth {text}: HZ must be a positive frequency", option="--smooth")
        order = parts[2] if len(parts) == 3 else "2"
        try:
            o = int(order)
        except ValueError:
            o = 0
        if o < 1 or str(o) != order.strip():
            raise RotcliUsageError(f"--smooth {text}: ORDER must be a whole number >= 1", option="--smooth")
        return ("lowpass", hz, o)
    if kind in ("mean", "gaussian") and len(parts) == 2:
        return parse_smooth_mean(kind, parts[1].strip())
    raise RotcliUsageError(f"--smooth {text}: expected {SMOOTH_FORMS}", option="--smooth")


def parse_tare(text) -> tuple[float, float, str]:
    """``START:END[:world|body|heading]`` -> (START, END, mode)."""
    parts = str(text).strip().split(":")
    mode = parts[2].strip().lower() if len(parts) == 3 else "world"
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        start, end = float(parts[0]), float(parts[1])
    except ValueError:
        raise RotcliUsageError(f"--tare {text}: give START:END or START:END:MODE (two times, in the time "
                               "column's units)", option="--tare") from None
    if mode not in MODES:
        raise RotcliUsageError(f"--tare {text}: the mode is one of {', '.join(MODES)}", option="--tare")
    if not (math.isfinite(start) and math.isfinite(end)) or start > end:
        raise RotcliUsageError(f"--tare {text}: START must be a time not after END", option="--tare")
    return start, end, mode


def _positive_seconds(value, option: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    if not (math.isfinite(v) and v > 0):
        raise RotcliUsageError(f"{option} {value}: must be a positive number of seconds", option=option)
    return v


@dataclass(frozen=True)
class CleanOptions:
    """``--smooth``, ``--despike``, ``--fill``/``--max-gap``, ``--mark``, ``--tare``/``--up``
    (docs/clean.md), checked when made; a job's ``clean`` field.

    Parameters
    ----------
    smooth : str, optional
        'lowpass:HZ[:ORDER]', 'mean:N' or 'gaussian:SECONDS' (``--smooth``).
    despike : float or str, optional
        DEG_PER_S: a row both neighbours reach faster than this while they agree with each
        other becomes NaN (``--despike``).
    fill : {'slerp', 'squad'}, optional
        Interpolate missing and rejected rows, up to ``max_gap`` (``--fill``).
    max_gap : float or str, optional
        Seconds; in ``resample`` it is the verb's own ``--max-gap``.
    mark : bool, optional
        A column per group (PREFIXmark): key, filled, rejected or gap (``--mark``).
    tare, up : str, optional
        'START:END[:world|body|heading]' (``--tare``) and the up axis of heading.

    Attributes
    ----------
    smoothing : tuple or None
        ``smooth`` parsed: (kind, size).

    Examples
    --------
    >>> import rotcli
    >>> rotcli.CleanOptions(smooth="gaussian:0.02", despike=500, fill="squad").smoothing
    ('gaussian', 0.02)
    """

    smooth: str | None = None
    despike: float | str | None = None
    fill: str | None = None
    max_gap: float | str | None = None
    mark: bool = False
    tare: str | None = None
    up: str = "z"
    smoothing: tuple | None = field(init=False, default=None, compare=False)
    limit: float | None = field(init=False, default=None, compare=False)
    gap: float | None = field(init=False, default=None, compare=False)
    taring: tuple | None = field(init=False, default=None, compare=False)

    def __post_init__(self):
        put = object.__setattr__
        if self.smooth is not None:
            put(self, "smoothing", parse_smooth(self.smooth))
        if self.despike is not None:
            try:
                lim = float(self.despike)
            except (TypeError, ValueError):
                lim = math.nan
            if not (math.isfinite(lim) and lim > 0):
                raise RotcliUsageError(f"--despike {self.despike}: DEG_PER_S must be a positive angular speed "
                                       "(degrees per second)", option="--despike")
            put(self, "limit", lim)
        if self.fill is not None and self.fill not in FILL_METHODS:
            raise RotcliUsageError(f"--fill {self.fill}: use slerp or squad", option="--fill")
        if self.max_gap is not None:
            put(self, "gap", _positive_seconds(self.max_gap, "--max-gap"))
        if self.tare is not None:
            put(self, "taring", parse_tare(self.tare))
        up_axis(self.up)  # a bad --up is a usage error now, not after the file is read

    @property
    def active(self) -> bool:
        """Whether any clean operation (or --mark) is asked for."""
        return any(v is not None for v in (self.smoothing, self.limit, self.fill, self.taring)) or self.mark

    @property
    def changes_rotations(self) -> bool:
        """Whether an operation changes the rotations (all but --mark alone)."""
        return any(v is not None for v in (self.smoothing, self.limit, self.fill, self.taring))

    @property
    def needs_times(self) -> bool:
        """Every operation but ``mean:N`` (and --mark alone) needs the track's times."""
        return (self.limit is not None or self.fill is not None or self.taring is not None
                or (self.smoothing is not None and self.smoothing[0] != "mean"))

    @property
    def streams(self) -> bool:
        """Whether the track streams in chunks: a moving mean alone (chunks overlap by its
        window; byte-identical for every chunk size); the others read the track whole."""
        return (self.limit is None and self.fill is None and self.taring is None
                and (self.smoothing is None or self.smoothing[0] != "lowpass"))

    def preload(self) -> None:
        """Before the input is read: a low-pass starts importing scipy.signal in the
        background (rotcli.clean.common.preload_scipy_signal)."""
        if self.smoothing is not None and self.smoothing[0] == "lowpass":
            preload_scipy_signal()

    def convert_stage(self, src, table_converter, groups, plan, job, say=None, tell=None):
        """The stage of :func:`rotcli.convert_file` (rotcli.clean.files.ConvertStage)."""
        from .files import ConvertStage

        self.preload()

        return ConvertStage(self, src, table_converter, groups, plan, time=job.time, time_unit=job.time_unit,
                            say=say, tell=tell, relative_to=job.relative_to)

    def check_layout(self, layout) -> None:
        """--mark needs a table to add its column to (not BVH, TUM, KITTI, EuRoC)."""
        if self.mark and layout is not None:
            raise RotcliUsageError(f"--mark adds a column, which {layout.upper()} output has no room for; "
                                   "write a table (CSV, TSV, Parquet)", option="--mark")

    def for_grid(self, relative_to=None):
        """These options for ``resample``'s new grid (None when none is active)."""
        if not self.active:
            return None
        if relative_to is not None:
            raise RotcliUsageError("the clean options do not work with --relative-to yet; resample with "
                                   "--relative-to first, then clean the output", option="--relative-to")
        self.preload()
        return self

    def mark_layout(self, names, groups) -> list:
        """``names`` with each group's --mark column after the group's last output column;
        ``groups``: (prefix, output names) each."""
        if not self.mark:
            return names
        from .files import mark_columns

        names = list(names)
        for name, after in mark_columns(names, [(p, [n for n in out if n]) for p, out in groups], True)[::-1]:
            names.insert(names.index(after) + 1, name)
        return names

    def on_grid(self, quats, times, scale, converter, frame=None, where="", say=None):
        """The clean operations on resampled tracks (``resample``: after the interpolation
        and the frame, before the output conversion): ``quats`` each group's (m, 4)
        resampled rotations before ``frame``; ``times`` the output times in the time column's
        units, ``scale`` seconds per unit.  Returns (cleaned rotations after the frame, marks)."""
        nt = np.asarray(times)
        t_sec = (nt - nt[0]).astype(np.float64) * scale if nt.size else nt.astype(np.float64)
        t_units = nt.astype(np.float64)
        out, marks = [], []
        for gi, q in enumerate(quats):
            q = np.asarray(q, dtype=np.float64)
            if frame is not None:
                quat = parse_spec("quat")
                q = np.asarray(converter.convert_array(q, quat, quat, frame=frame).values, dtype=np.float64)
            gw = where + (f"group {gi + 1}: " if len(quats) > 1 else "")
            r = clean_track(self, t_sec, t_units, q, gw, row_label=lambda i: f"output row {i + 1}", say=say,
                            converter=converter)
            out.append(r.quats)
            marks.append(r.marks)
        return out, marks

    def describe(self) -> str:
        """The options as given, for messages."""
        out = []
        for name, v in (("--despike", self.despike), ("--fill", self.fill), ("--tare", self.tare),
                        ("--smooth", self.smooth)):
            if v is not None:
                out.append(f"{name} {v}")
        return " ".join(out + (["--mark"] if self.mark else []))
