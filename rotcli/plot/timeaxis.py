"""The x axis of a plot: a time column in seconds, or the row number.

The time column is found as `rotcli info` and `rotcli resample` find it
(:mod:`rotcli.io.timecols`: ``--time COL`` or ``SECS+NSECS``, a format's own column, else
the best time-like name whose values increase; units from the name, then the values;
ISO-8601 text and secs+nsecs pairs as int64 nanoseconds).  Times that look like epoch
stamps are drawn relative to the first one, so the axis reads in seconds from the start.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import RotcliError, RotcliUsageError
from ..io.numeric import NA_TOKENS
from ..io.timecols import ColumnView, parse_time_option, pick_time, time_candidates, to_seconds_scale

_EPOCH_S = 1e5  # a first time beyond this many seconds is shown relative to itself


@dataclass
class TimeRequest:
    """Which columns may hold a file's time, before it is read."""

    source: str
    candidates: list  # rotcli.io.timecols.TimeCol, best first
    explicit: bool  # --time (or INPUT's time column, for a --compare file): must resolve
    own_unit: str | None  # a format's own unit (EuRoC, TUM, KITTI, BVH)

    @property
    def parts(self) -> set:
        return {p for tc in self.candidates for p in tc.parts}


def time_request(src, time: str | None, auto: bool, compare_to: str | None = None) -> TimeRequest:
    """``time``: --time's text (or INPUT's time for a --compare file: used where the file has
    that column, else the file's own is found by its own rules); ``auto``: find one."""
    own = getattr(src, "time_column", None)
    if own is None and getattr(src, "hierarchy_text", None) is not None:
        own = "time"  # BVH
    if time is not None:
        try:
            tc = parse_time_option(time, src.columns, src.name)
        except RotcliUsageError:
            if not compare_to:
                raise
            tc = None  # a --compare file without INPUT's time column: its own, by its own rules
        if tc is not None:
            return TimeRequest(src.name, [tc], True, getattr(src, "time_unit", None) if time == own else None)
    if not auto:
        return TimeRequest(src.name, [], False, None)
    if own is not None and own in src.columns:
        return TimeRequest(src.name, [parse_time_option(own, src.columns, src.name)], False,
                           getattr(src, "time_unit", None))
    return TimeRequest(src.name, time_candidates(src.columns), False, None)


def resolve_time(req: TimeRequest, columns, raw: dict, rotation_columns):
    """(rotcli.io.timecols.TimeValues or None, a note or None) from the raw chunks read."""
    import pyarrow as pa

    def get(name):
        chunks = raw.get(name)
        if not chunks:
            return pa.array([], pa.string())
        return chunks[0] if len(chunks) == 1 else pa.chunked_array(chunks)

    if not req.candidates:
        return None, None
    if req.explicit:
        tc = req.candidates[0]
        _, _, tv = pick_time(ColumnView(columns, get), tc.label, req.source)
        if tv is None:
            _raise_not_times(req.source, tc, get)
        return tv, None
    rot = set(rotation_columns)
    try:  # the one rule of every verb (io/timecols.py)
        _, _, tv = pick_time(ColumnView([c for c in columns if c not in rot], get), None, req.source)
    except RotcliUsageError:  # none usable: a note, and the row number
        names = ", ".join(repr(tc.label) for tc in req.candidates[:3])
        return None, (f"note: {req.source}: {names} {'is' if len(req.candidates) == 1 else 'are'} not usable "
                      "times (not numbers, or not increasing); the x axis is the row number (give --time COL)")
    return tv, None


def _raise_not_times(source, tc, get):
    """--time names a column that is not times: name its first bad cell."""
    for part in tc.parts:
        for k, v in enumerate(get(part).to_pylist()):
            cell = (v if isinstance(v, str) else "" if v is None else str(v)).strip()
            if not cell or cell in NA_TOKENS:
                raise RotcliError(f"{source}: row {k + 1}, --time column {part!r}: an empty cell "
                                  "(times may not be missing)")
            try:
                float(cell)
            except ValueError:
                raise RotcliError(f"{source}: row {k + 1}, --time column {part!r}: {v!r} is not a number "
                                  "(nor ISO-8601 text)") from None
    raise RotcliError(f"{source}: --time {tc.label!r} does not hold times (integer seconds and "
                      "nanoseconds for SECS+NSECS)")


class TimeAxis:
    """Seconds (relative to the first time when that is an epoch stamp), or row numbers."""

    def __init__(self, tv, unit: str | None = None):
        self.tv = tv
        self.has_time = tv is not None
        if not self.has_time:
            self.scale, self.t0, self.unit = 1.0, None, None
            self.label, self.speed_unit = "row", "deg/row"
            return
        self.unit = unit or tv.unit
        self.scale = to_seconds_scale(self.unit)
        t = tv.values
        fin = t[np.isfinite(t)] if t.dtype.kind == "f" else t
        first = fin[0] if fin.size else 0
        self.t0 = first if abs(float(first) * self.scale) > _EPOCH_S else None
        self.speed_unit = "deg/s"
        name = tv.col.label
        self.label = f"{name} (s)" if self.t0 is None else f"{name} (s after {self.t0} {self.unit})"

    def x(self, t, n: int) -> np.ndarray:
        """x of ``n`` rows with raw times ``t`` (None: row numbers)."""
        if not self.has_time or t is None:
            return np.arange(n, dtype=np.float64)
        if self.t0 is None:
            return t.astype(np.float64) * self.scale
        if t.dtype.kind == "i" and isinstance(self.t0, (int, np.integer)):
            return (t - np.int64(self.t0)).astype(np.float64) * self.scale  # exact before the cast
        return (t.astype(np.float64) - float(self.t0)) * self.scale

    def x_in(self, t, n: int, unit: str | None) -> np.ndarray:
        """x of another file's ``n`` rows whose raw times ``t`` are in ``unit`` (a --compare
        file's own: TUM seconds beside EuRoC nanoseconds), on this axis."""
        if not self.has_time or t is None or unit is None or unit == self.unit:
            return self.x(t, n)
        x = t.astype(np.float64) * to_seconds_scale(unit)
        return x if self.t0 is None else x - float(self.t0) * self.scale
