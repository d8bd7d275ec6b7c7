"""The time column of a table: which column, its unit, two-part and text times.

Recognised (``rotcli info`` and ``rotcli resample`` without ``--time``):
- names: time, timestamp, t, stamp, ``%time`` (rostopic echo -p), ``#timestamp`` (EuRoC),
  ``Time (Seconds)`` (OptiTrack), any name with a time/timestamp/stamp part (``field.header.stamp``,
  ``time_boot_ms``, ``SampleTimeFine``, ``loggingTime``);
- two-part stamps ``secs`` + ``nsecs`` (ROS 1) and ``sec`` + ``nanosec`` (ROS 2) with one
  prefix, combined as ``secs+nsecs`` into exact int64 nanoseconds;
- ISO-8601 text (``2021-08-30T17:05:05.123456Z``, with or without a zone), as int64 ns.
The unit comes from the name first (``[ns]``, ``_ns``, ``_us``, ``time_boot_ms``, ``(Seconds)``,
``%time`` = ns), then from the values: epoch magnitudes (19 digits = ns, 16 = us, 13 = ms,
10 = s), then for other integer counters the coarsest unit whose median step is at most 2 s
(a PX4 microsecond counter is not seconds, ROS nanoseconds since boot are not milliseconds).
A column that does not increase (whole seconds beside a finer column) is passed over.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass
from decimal import Decimal
from fractions import Fraction
from typing import Callable, Sequence

import numpy as np

from ..errors import RotcliError, RotcliUsageError
from ..timebase import median, exact
from .arrays import float_column_to_numpy, int_column_to_numpy

_WORDS = {"time", "timestamp", "timestamps", "t", "ts", "stamp", "date", "datetime", "%time", "#timestamp", "frame time", "times",
          "time_s", "#time"}
_PARTS = ("time", "timestamp", "timestamps", "stamp", "%time", "#timestamp", "#time")
_UNITS = {"ns": "ns", "nsec": "ns", "nanosec": "ns", "nanoseconds": "ns", "us": "us", "usec": "us",
          "µs": "us", "microseconds": "us", "ms": "ms", "msec": "ms", "milliseconds": "ms",
          "s": "s", "sec": "s", "secs": "s", "seconds": "s", "second": "s"}
_HI = ("secs", "sec")
_LO = ("nsecs", "nsec", "nanosec", "nanosecs")
_ISO = re.compile(r"^\s*\d{4}-\d{2}-\d{2}[T ]\d{2}:\d{2}(:\d{2}(\.\d+)?)?\s*(Z|[+-]\d{2}:?\d{2})?\s*$")
SCALE = {"s": 1, "ms": 10**3, "us": 10**6, "ns": 10**9}  # units per second


def _words(name: str) -> list[str]:
    n = re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", str(name).strip())
    return [w for w in re.split(r"[\s_.\-:/\[\]()]+", n.lower()) if w]


def unit_from_name(name: str) -> str | None:
    """'#timestamp [ns]' -> ns, 'timestamp_us' -> us, 'time_boot_ms' -> ms, 'Time (Seconds)' -> s."""
    w = _words(name)
    if str(name).strip().lower() == "%time":
        return "ns"
    for part in reversed(w[1:] if len(w) > 1 else []):
        if part in _UNITS:
            return _UNITS[part]
    if w and w[0] in ("secs", "seconds"):
        return "s"
    return None


@dataclass
class TimeCol:
    """A time column: ``label`` is what ``--time`` takes ('t', 'secs+nsecs')."""

    label: str
    parts: tuple
    rank: float

    @property
    def split(self) -> bool:
        return len(self.parts) == 2


def time_candidates(columns: Sequence[str]) -> list[TimeCol]:
    """Columns (and secs+nsecs pairs) whose names say time, best first."""
    cols = [str(c) for c in columns]
    out: list[TimeCol] = []
    paired = set()
    for c in cols:
        w = _words(c)
        if not w or w[-1] not in _HI:
            continue
        pre = re.sub(r"(secs|sec)\s*$", "", c, flags=re.I)
        for lo in cols:
            lw = _words(lo)
            if lw and lw[-1] in _LO and lo not in paired and \
                    re.sub(r"(nsecs|nsec|nanosecs|nanosec)\s*$", "", lo, flags=re.I) == pre:
                out.append(TimeCol(f"{c}+{lo}", (c, lo), 0))
                paired.update((c, lo))
                break
    for c in cols:
        if c in paired:
            continue
        low = str(c).strip().lower()
        w = _words(c)
        bare = re.sub(r"\s*[\[(][^\])]*[\])]\s*$", "", low)
        if bare in _WORDS or low in _WORDS:
            rank = 1.5 if low == "%time" else 1
        elif "header" in w and "stamp" in w:
            rank = 1
        elif any(p in _PARTS for p in w) or (w and w[0] in ("seconds", "secs") and len(w) > 1):
            rank = 2
        else:
            continue
        out.append(TimeCol(c, (c,), rank))
    out.sort(key=lambda t: t.rank)
    return out


def default_time_column(src, time_col):
    """``time_col``, else the input's own (BVH: 'time'; TUM/KITTI/EuRoC), else None."""
    if time_col is not None:
        return time_col
    if getattr(src, "hierarchy_text", None) is not None:
        return "time"
    return getattr(src, "time_column", None)


def parse_time_option(text: str, columns: Sequence[str], source: str) -> TimeCol:
    """``--time COL`` or ``--time SECS+NSECS`` -> TimeCol (usage error naming the columns)."""
    cols = [str(c) for c in columns]
    if text in cols:
        return TimeCol(text, (text,), 0)
    if text.lstrip("#/ ") in cols and text.lstrip("#/ ") != text:  # '#timestamp' as the file writes it
        return TimeCol(text.lstrip("#/ "), (text.lstrip("#/ "),), 0)
    if "+" in text:
        a, b = (p.strip() for p in text.split("+", 1))
        if a in cols and b in cols:
            return TimeCol(f"{a}+{b}", (a, b), 0)
    found = ", ".join(t.label for t in time_candidates(cols)) or "none"
    raise RotcliUsageError(
        f"{source}: --time {text!r} is not a column (nor SECS+NSECS of two); time-like columns: {found}; "
        f"the columns are: {', '.join(cols[:12])}{', ...' if len(cols) > 12 else ''}",
        option="--time",
    )


def _combined(col):
    import pyarrow as pa

    return col.combine_chunks() if isinstance(col, pa.ChunkedArray) else col


def _is_iso(col) -> bool:
    import pyarrow as pa

    if not pa.types.is_string(col.type) or len(col) == 0:
        return False  # before combining chunks and importing pyarrow.compute: most columns are numbers
    import pyarrow.compute as pc

    col = _combined(col)
    first = next((v for v in col.slice(0, 64).to_pylist() if v and v.strip()), None)
    return bool(first and _ISO.match(first)) and bool(pc.all(pc.match_substring_regex(
        pc.utf8_trim_whitespace(col), _ISO.pattern.replace(r"^\s*", "^").replace(r"\s*$", "$"))).as_py())


def iso_to_ns(col, name: str) -> np.ndarray:
    """ISO-8601 text -> int64 ns since the epoch (zones applied; no zone: taken as given)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    t = pc.utf8_replace_slice(pc.utf8_trim_whitespace(col), 10, 11, "T")
    t = pc.replace_substring_regex(t, r"\s+(Z|[+-]\d{2}:?\d{2})$", r"\1")  # SensorLog: '... +0100'

    zoned = pc.match_substring_regex(t, r"(Z|[+-]\d{2}:?\d{2})$")
    if pc.any(zoned).as_py() and not pc.all(zoned).as_py():
        raise RotcliError(f"time column {name!r}: some times have a zone and some do not")
    try:
        typ = pa.timestamp("ns", tz="UTC") if pc.all(zoned).as_py() else pa.timestamp("ns")
        return t.cast(typ).cast(pa.int64()).to_numpy(zero_copy_only=False).astype(np.int64)
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError) as exc:
        raise RotcliError(f"time column {name!r}: not ISO-8601 text ({' '.join(str(exc).split())[:200]})") from None


def numeric_times(col) -> np.ndarray | None:
    """A time column's numbers: int64 (exact) or float64; None when it is not numbers.
    (Through the buffers: pyarrow's to_numpy would import pandas, ~0.5 s.)"""
    import pyarrow as pa

    if isinstance(col, pa.ChunkedArray):
        col = col.combine_chunks()
    if pa.types.is_floating(col.type):  # no cast: it imports pyarrow.compute (0.1-0.2 s)
        return float_column_to_numpy(col if col.type == pa.float64() else col.cast(pa.float64()))
    import pyarrow.compute as pc

    if pa.types.is_timestamp(col.type):
        return int_column_to_numpy(pc.cast(pc.cast(col, pa.timestamp("ns")), pa.int64()))
    if pa.types.is_integer(col.type) and col.null_count == 0:
        return int_column_to_numpy(col)
    if pa.types.is_string(col.type):
        cells = [v for v in col.slice(0, 64).to_pylist() if v]
        # a failing int64 cast costs a whole slow pass (0.8 s on 1e6 rows, more than the float
        # cast): skip it when one of the first 64 cells is no integer ("0", "0.01", ...)
        head = [v.strip() for v in cells if v.strip()]
        whole = bool(head) and all(v.lstrip("+-").isdigit() for v in head)
        # ... nor when a later cell has a decimal point, which no int64 text has (one cheap search)
        whole = whole and not pc.any(pc.match_substring(col, ".")).as_py()
        # Arrow's casts take no blanks: with none around the first cells the column is cast as
        # read (trimming is a pass as long as the cast), trimmed only where that cast fails
        trimmed = None if all(v == v.strip() for v in cells) else pc.utf8_trim_whitespace(col)
        for typ in ((pa.int64(), pa.float64()) if whole else (pa.float64(),)):
            for t in ((col, None) if trimmed is None else (trimmed,)):
                if t is None:
                    t = trimmed = pc.utf8_trim_whitespace(col)
                try:
                    v = t.cast(typ)
                except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
                    continue
                return int_column_to_numpy(v) if typ == pa.int64() else float_column_to_numpy(v)
        return None
    if pa.types.is_floating(col.type) or pa.types.is_integer(col.type):
        return float_column_to_numpy(pc.cast(col, pa.float64()))
    return None


@dataclass
class TimeValues:
    """A resolved time: values (int64 or float64), their unit, how the unit was found, the kind."""

    col: TimeCol
    values: np.ndarray
    unit: str
    why: str
    kind: str  # 'number', 'split' (secs+nsecs: int64 ns), 'text' (ISO-8601: int64 ns), 'decimal'
    text_style: tuple = ("T", "", 0)  # text: (date-time separator, zone suffix, fraction digits);
    # decimal: (its unit, fraction digits)


def resolve(tc: TimeCol, get: Callable, guess_unit: bool = True) -> TimeValues | None:
    """Values and unit of ``tc``; ``get(name)`` gives a column (arrow).  None: not times.
    ``guess_unit=False``: a caller that knows the unit already (a stream's later chunks) gets
    the values without the unit from their magnitudes and steps (unit None for numbers)."""
    import pyarrow as pa

    if tc.split:
        hi, lo = (numeric_times(get(p)) for p in tc.parts)
        if hi is None or lo is None or hi.dtype.kind != "i" or lo.dtype.kind != "i":
            return None
        if len(lo) and (lo.min() < 0 or lo.max() >= 10**9):
            raise RotcliError(f"time {tc.label}: {tc.parts[1]!r} holds {int(lo.max())}, not nanoseconds "
                              "(0..999999999)")
        return TimeValues(tc, hi * np.int64(10**9) + lo, "ns", "seconds + nanoseconds", "split")
    col = get(tc.parts[0])
    if isinstance(col, pa.ChunkedArray):
        col = col.combine_chunks()
    if _is_iso(col):
        first = next(v for v in col.to_pylist() if v and v.strip()).strip()
        frac = re.search(r"\.(\d+)", first)
        zone = "Z" if re.search(r"(Z|[+-]\d{2}:?\d{2})$", first) else ""
        style = (first[10], zone, len(frac.group(1)) if frac else 0)
        return TimeValues(tc, iso_to_ns(col, tc.parts[0]), "ns", "ISO-8601 text", "text", style)
    v = numeric_times(col)
    if v is None:
        return None
    unit = unit_from_name(tc.parts[0])
    if unit is not None:
        return TimeValues(tc, v, unit, "unit from the name", "number")
    if not guess_unit:  # a median of the steps: 0.1 s a 1e6-row chunk
        return TimeValues(tc, v, None, "", "number")
    unit, why = unit_from_values(v)
    return TimeValues(tc, v, unit, why, "number")


EPOCH_UNITS = (("s", 1), ("ms", 10**3), ("us", 10**6), ("ns", 10**9))


def _epoch_like(mag: float, k) -> bool:
    """Whether ``mag`` is an epoch time of 2000..2040 in units of 1/k s."""
    return 9.46e8 * k <= mag < 2.21e9 * k


def unit_from_values(v: np.ndarray) -> tuple[str, str]:
    """(unit, why) from epoch magnitudes, then (integers) from the median step.  The step
    (a median: 0.05 s of a 262,144-row chunk) is found only where it can decide: floats of
    an epoch's magnitude, and integers."""
    fin = v[np.isfinite(v)] if v.dtype.kind == "f" else v
    if len(fin) == 0:
        return "s", "no values: seconds"
    mag = float(np.abs(fin.astype(np.float64)).max())
    if v.dtype.kind != "i" and not any(_epoch_like(mag, k) for _, k in EPOCH_UNITS):
        return "s", "seconds (no unit in the name)"  # as below, whatever the step
    d = np.diff(fin)
    d = d[d > 0]
    step = median(d) if len(d) else None
    for unit, k in EPOCH_UNITS:
        # epoch 2000..2040, with a step that is plausible in that unit (ns since boot look like
        # epoch ms by magnitude, but step 1e7 "ms" at a time)
        if _epoch_like(mag, k) and (step is None or step / k <= 2.0):
            return unit, f"epoch {unit} (magnitude {mag:.3g})"
    if v.dtype.kind != "i" or step is None:
        return "s", "seconds (no unit in the name)"
    for unit in ("s", "ms", "us", "ns"):
        if step / SCALE[unit] <= 2.0:
            return unit, f"integer steps of {step:.6g}: {unit}"
    return "ns", f"integer steps of {step:.6g}: ns"


def increasing_share(v: np.ndarray) -> float:
    if len(v) < 2:
        return 0.0
    d = np.diff(v[np.isfinite(v)] if v.dtype.kind == "f" else v)
    return float((d > 0).mean()) if len(d) else 0.0


def choose(columns: Sequence[str], get: Callable) -> TimeValues | None:
    """The best usable time column: name rank, then one that increases (whole seconds beside a
    finer column repeat, so they lose), then file order."""
    best, key = None, None
    cands = time_candidates(columns)
    named = {p for tc in cands for p in tc.parts}
    for c in columns:  # ISO-8601 text is a time whatever its name
        if c not in named and _is_iso(get(c)):
            cands.append(TimeCol(c, (c,), 3))
    for i, tc in enumerate(cands):
        try:
            tv = resolve(tc, get)
        except RotcliError:
            continue
        if tv is None or len(tv.values) == 0:
            continue
        share = increasing_share(tv.values)
        k = (share < 0.9, tc.rank, i)
        if share > 0 and (key is None or k < key):
            best, key = tv, k
    return best


def describe(tv: TimeValues) -> str:
    return f"{tv.col.label} ({tv.unit}: {tv.why})"


class ColumnView:
    """What :func:`pick_time` reads of a table (``column_names``, ``column(name)``) over a list
    of names and a getter: the raw chunks plot and `rotcli info` have read."""

    def __init__(self, names: Sequence[str], get: Callable):
        self.column_names = list(names)
        self.column = get


def pick_time(table, time_col, source_name: str, time_unit=None, own_unit=None, tell=None):
    """The time column of a table read whole: (its label, its unit, its values or None).

    The one rule for every verb (resample, rates, clean, mean, compare, guess, plot, `rotcli
    info`).  ``table``: a pyarrow Table or a :class:`ColumnView`.  ``time_col`` None: the one
    :func:`choose` finds (``tell`` hears which; none is a usage error); given: that column or
    SECS+NSECS (:func:`parse_time_option`; values None where it holds no times).  Its unit:
    ``time_unit``, else the format's ``own_unit``, else the one its name or values say, else
    seconds; secs+nsecs and ISO text are int64 ns whatever ``time_unit`` (as resample_table)."""
    if time_col is None:
        values = choose(table.column_names, table.column)
        if values is None:
            raise RotcliUsageError(f"{source_name}: no time column recognised (see `rotcli info`); give --time COL",
                                   option="--time")
        if tell is not None:
            tell(f"{source_name}: time column {describe(values)}"
                 + (f", --time-unit {time_unit} given" if time_unit and values.kind == "number" else ""))
    else:
        values = resolve(parse_time_option(time_col, table.column_names, source_name), table.column)
    label = values.col.label if values is not None else time_col
    found = values.unit if values is not None and values.kind == "number" else None
    if values is not None and values.kind != "number":
        return label, "ns", values
    return label, time_unit or own_unit or found or "s", values


def to_seconds_scale(unit: str) -> float:
    return 1.0 / SCALE[unit]


def output_columns(tv: TimeValues, nt: np.ndarray, types: dict) -> dict:
    """Output time columns from int64 ns ``nt``: secs/nsecs back in their types, ISO text back
    in its style; {name: arrow array}."""
    import pyarrow as pa

    if tv.kind == "decimal":
        from .timetext import ns_decimal_text

        return {tv.col.parts[0]: ns_decimal_text(nt, *tv.text_style)}
    if tv.kind == "split":
        hi, lo = tv.col.parts
        return {hi: pa.array(nt // np.int64(10**9)).cast(types[hi], safe=False),
                lo: pa.array(nt % np.int64(10**9)).cast(types[lo], safe=False)}
    sep, zone, digits = tv.text_style
    while digits < 9 and np.any(nt % np.int64(10 ** (9 - digits))):
        digits += 3 if digits % 3 == 0 else 3 - digits % 3
    unit = {0: "s", 3: "ms", 6: "us", 9: "ns"}.get(digits)
    txt = np.datetime_as_string(nt.astype("datetime64[ns]"), unit=unit or "ns")
    if unit is None:  # 1, 2, 4, 5, 7, 8 digits as in the input
        txt = np.array([s[: 20 + digits] for s in txt])
    if sep != "T":
        txt = np.char.replace(txt, "T", sep)
    return {tv.col.parts[0]: pa.array([s + zone for s in txt.tolist()], pa.string())}


def exact_decimal_time(tv: TimeValues, col, unit: str, start, end, new_times, new_times_ns=None):
    """A column of decimal time text that a double would change (``1403715524.907143168`` s):
    (its TimeValues as exact int64 ns of kind 'decimal', and ``start``/``end``/``new_times``,
    given in ``unit``, in ns); anything else comes back as it was.  Finer than 1 ns: rounded
    half to even (docs/resampling.md)."""
    from .timetext import decimal_ns

    found = decimal_ns(col, unit, inexact_only=True) if len(tv.col.parts) == 1 else None
    if found is None:
        return tv, start, end, new_times
    ns, digits = found
    k = SCALE["ns"] // SCALE[unit]

    def to_ns(x, option):
        return None if x is None else str(round(exact(x, option) * k))

    if new_times_ns is not None and np.asarray(new_times_ns).dtype.kind == "i":
        new_times = np.asarray(new_times_ns, dtype=np.int64)  # exact: no double in between
    elif new_times is not None:
        v = np.asarray(new_times)
        if v.dtype.kind in "iu":
            new_times = v.astype(np.int64) * np.int64(k)
        elif np.all(np.isfinite(v)):
            new_times = np.array([round(Fraction(repr(float(x))) * k) for x in v.reshape(-1)], dtype=np.int64)
        else:  # refused later, naming the sample
            new_times = v * k
    tv = dataclasses.replace(tv, values=ns, unit="ns", kind="decimal", why=tv.why + ", read exactly",
                             text_style=(unit, digits))
    return tv, to_ns(start, "--start"), to_ns(end, "--end"), new_times


@dataclass
class OwnTimes:
    """``resample --times FILE``: FILE's times and the unit FILE's own rules give (None: not
    known from FILE alone, so the input's)."""

    tv: TimeValues
    col: object  # the Arrow column(s) as read (exact text for decimal seconds)
    unit: str | None
    name: str


def own_unit(tv: TimeValues, fmt_unit: str | None) -> str | None:
    """FILE's unit by its own rules: secs+nsecs and ISO text are ns; a layout's own (EuRoC ns,
    TUM s); else a unit in the name ([ns], _ms); else an epoch magnitude; else None."""
    if tv.kind != "number":
        return "ns"
    if fmt_unit is not None:
        return fmt_unit
    if tv.why == "unit from the name" or tv.why.startswith("epoch"):
        return tv.unit
    return None


def times_in(own: OwnTimes, unit: str, integer: bool, input_unit: str | None = None) -> np.ndarray:
    """FILE's times in the input's ``unit``, converted exactly: whole numbers as int64 where the
    input's times are integers (a value that is not whole stays a float, which resample
    refuses by name), else the double nearest the exact value (issue 30: a EuRoC ns file onto
    a TUM file's seconds was read as seconds).  ``input_unit``: the input's unit, where
    ``unit`` is another (FILE's times without a unit of their own are in the input's)."""
    from .timetext import PLACES, _decimals

    v = own.tv.values
    src = own.unit or input_unit or unit
    if src == unit:
        return v
    shift = PLACES[unit] - PLACES[src]  # the value in `unit` is value * 10**shift
    if v.dtype.kind == "i" and integer and len(v) and np.abs(v).max() < 2**62 // 10**max(shift, 0):
        if shift >= 0:  # whole numbers of a coarser unit: exact in int64
            return v * np.int64(10**shift)
        if not np.any(v % np.int64(10**-shift)):
            return v // np.int64(10**-shift)
    if v.dtype.kind == "i" or own.tv.kind != "number":
        exact = [Decimal(int(x)) for x in v.tolist()]
    else:
        exact = _decimals(own.col, own.tv.col.label, own.name, 0)
        if any(d is None for d in exact):
            return v  # a missing time: refused downstream with its row, as before
    scaled = [d.scaleb(shift) for d in exact]
    if integer and all(d == d.to_integral_value() for d in scaled):
        return np.array([int(d) for d in scaled], dtype=np.int64)
    return np.array([float(d) for d in scaled], dtype=np.float64)
