"""Time handling shared by the verbs that work on time: units, exact user numbers,
time arrays, track order (sort, dedupe) and output time bases.

Integer times (int64 nanoseconds for example) are never rounded through float64
seconds: offsets from an origin are taken in exact integer arithmetic and only then
turned into float64 (exact up to 2**53 units, 104 days of nanoseconds).
"""

from __future__ import annotations

import functools
import math
import re
from fractions import Fraction

import numpy as np

from .errors import RotcliError, RotcliUsageError

DEDUPE = ("first", "last")
UNIT_SECONDS = {"s": 1, "ms": Fraction(1, 10**3), "us": Fraction(1, 10**6), "ns": Fraction(1, 10**9)}

# Durations a user may give (--step, --max-gap, 1 / --rate, a BVH Frame Time), in seconds:
# from a femtosecond to 31.7 million years.  Beyond them a value is a typo, not a request.
SECONDS_MIN, SECONDS_MAX = Fraction(1, 10**15), Fraction(10**15)
MAX_SAMPLES = 10**9  # output samples one resample may make unless --max-samples says more


class TimeError(RotcliError):
    """A bad time value; ``index`` is the 0-based position in the array given (or None)."""

    def __init__(self, message, index=None):
        super().__init__(message)
        self.index = index


def check_choice(value, choices, option):
    if value not in choices:
        raise RotcliUsageError(
            f"{option} {value!r}: use one of {', '.join(choices)}", option=option
        )
    return value


def unit_seconds(time_unit: str) -> Fraction:
    if time_unit not in UNIT_SECONDS:
        raise RotcliUsageError(
            f"--time-unit {time_unit!r}: use one of {', '.join(UNIT_SECONDS)}", option="--time-unit"
        )
    return Fraction(UNIT_SECONDS[time_unit])


def show(x) -> str:
    """A user or data number as people write it (no ``np.float64(...)`` reprs), cut to 40 chars."""
    if isinstance(x, str):
        text = x
    else:
        v = x.item() if hasattr(x, "item") else x
        text = repr(v) if isinstance(v, float) else str(v)
    return text if len(text) <= 40 else text[:37] + "..."


def count_text(n: int) -> str:
    """A sample count: 1,000,000,000 up to 10**12, then 1.84e+19."""
    return f"{n:,}" if n < 10**12 else f"{float(n):.3g}"


_EXPONENT = re.compile(r"[eE]([+-]?\d+)$")


def exact(x, option) -> Fraction:
    """A user number (int, float, decimal string) as an exact fraction of its decimal form."""
    try:
        if isinstance(x, (int, np.integer)):
            return Fraction(int(x))
        if isinstance(x, str):
            e = _EXPONENT.search(x.strip())
            if e and abs(int(e.group(1))) > 1000:  # Fraction('1e999...9') would compute 10**(huge)
                raise RotcliUsageError(f"{option} {show(x)}: the number is out of range", option=option)
        f = Fraction(repr(float(x))) if not isinstance(x, str) else Fraction(x.strip())
    except (TypeError, ValueError, OverflowError, ZeroDivisionError):
        raise RotcliUsageError(f"{option} {show(x)}: expected a number", option=option) from None
    return f


def seconds(x, option, *, hertz: bool = False) -> Fraction:
    """A positive duration in seconds (or a rate in Hz) within [1e-15, 1e15], exactly.

    NaN, infinities, zero, negatives and values outside the range (1e400, 1e-300) are
    usage errors naming the option.
    """
    if type(x) in (str, int, float):
        return _seconds_cached(x, option, hertz)  # the same --rate for each of 1e5 tracks
    return _seconds(x, option, hertz)


@functools.lru_cache(maxsize=64)
def _seconds_cached(x, option, hertz):
    return _seconds(x, option, hertz)


def _seconds(x, option, hertz) -> Fraction:
    v = exact(x, option)
    unit = "Hz" if hertz else "seconds"
    if not v > 0:
        raise RotcliUsageError(f"{option} {show(x)}: must be a positive number of {unit}", option=option)
    if not SECONDS_MIN <= v <= SECONDS_MAX:
        raise RotcliUsageError(
            f"{option} {show(x)}: must be between 1e-15 and 1e15 {unit}", option=option
        )
    return v


def check_samples(count: int, what, max_samples=None, option: str = "--rate") -> None:
    """Refuse, before anything is allocated, a grid of more than ``max_samples`` samples.

    ``what``: the text (or a function giving it, called only on failure) naming the grid."""
    why = getattr(max_samples, "why", None)  # a bound from the memory available (io.budget)
    if why and count > MAX_SAMPLES:
        max_samples, why = None, None  # past the default bound too: say that one (--max-samples)
    bound = MAX_SAMPLES if max_samples is None else int(max_samples)
    if count > bound:
        what = what() if callable(what) else what
        if why:
            raise RotcliUsageError(f"{what} would give {count_text(count)} output samples; {max_samples.why}",
                                   option=option)
        raise RotcliUsageError(
            f"{what} would give {count_text(count)} output samples, more than the bound of "
            f"{count_text(bound)}; use a coarser --rate/--step, a shorter --start/--end, or "
            "raise the bound with --max-samples N",
            option=option,
        )


class _Times:
    """Times of one kind (integer or float) and the origin offsets are taken from.

    ``kind`` is ``"i"`` (int64, exact) or ``"f"`` (float64).  datetime64 becomes int64 of
    its own unit; ``dt_dtype`` remembers it so outputs can be given back in that type.
    """

    def __init__(self, kind: str, dt_dtype=None):
        self.kind = kind
        self.dt_dtype = dt_dtype


def as_time_array(t, name: str):
    """(array int64 or float64, datetime dtype or None); non-numeric -> RotcliError."""
    a = np.asarray(t)
    if a.ndim == 0:
        a = a.reshape(1)
    if a.ndim != 1:
        raise RotcliUsageError(f"{name} must be one-dimensional, got shape {a.shape}")
    k = a.dtype.kind
    if k == "M":
        if np.isnat(a).any():
            i = int(np.flatnonzero(np.isnat(a))[0])
            raise TimeError(f"{name}: row {i + 1} has no time (NaT); every row needs a time", i)
        return a.view(np.int64), a.dtype
    if k in "iu":
        if k == "u" and a.dtype.itemsize >= 8 and a.size and a.max() > np.iinfo(np.int64).max:
            raise TimeError(f"{name}: times above 2**63 are not supported")
        return a.astype(np.int64, copy=False), None
    if k == "b":
        raise TimeError(f"{name} is boolean, not a time; give numbers (seconds, nanoseconds, ...)")
    if k == "f":
        return a.astype(np.float64, copy=False), None
    if k == "O":
        try:
            f = a.astype(np.float64)
        except (TypeError, ValueError):
            bad = next((i for i, v in enumerate(a) if not _is_number(v)), None)
            at = f" (row {bad + 1}: {a[bad]!r})" if bad is not None else ""
            raise TimeError(f"{name} is not numeric{at}; give numbers (seconds, nanoseconds, ...)", bad) from None
        if all(isinstance(v, (int, np.integer)) for v in a):
            return a.astype(np.int64), None
        return f, None
    raise TimeError(
        f"{name} is not numeric (type {a.dtype}); give numbers (seconds, nanoseconds, ...) "
        "or convert the column first"
    )


def _is_number(v) -> bool:
    try:
        float(v)
        return True
    except (TypeError, ValueError):
        return False


def first_nan(a: np.ndarray):
    if a.dtype.kind == "f":
        bad = ~np.isfinite(a)
        if bad.any():
            return int(np.flatnonzero(bad)[0])
    return None


def fmt_t(v) -> str:
    return repr(v.item() if hasattr(v, "item") else v)


def order_track(t: np.ndarray, sort: bool = False, dedupe: str | None = None, name: str = "times",
                rows: np.ndarray | None = None) -> np.ndarray | None:
    """Row order that makes ``t`` strictly increasing, or None when it already is.

    Raises :class:`TimeError` naming the first offending row (``rows`` maps positions to
    the 1-based row numbers shown; default position + 1): NaN times always; a decrease
    unless ``sort``; a repeated time unless ``dedupe`` ("first" keeps the first row of
    each run of equal times, "last" the last).
    """
    if dedupe is not None:
        check_choice(dedupe, DEDUPE, "--dedupe")

    def row(i):
        return int(rows[i]) if rows is not None else int(i) + 1

    i = first_nan(t)
    if i is not None:
        raise TimeError(f"{name}: row {row(i)} has time {t[i]}; every row needs a finite time", i)
    order = None
    if t.shape[0] > 1:
        dec = t[1:] < t[:-1]
        if dec.any():
            if not sort:
                j = int(np.flatnonzero(dec)[0]) + 1
                raise TimeError(
                    f"{name}: times must increase, but row {row(j)} ({fmt_t(t[j])}) comes "
                    f"before row {row(j - 1)} ({fmt_t(t[j - 1])}); use --sort to sort them",
                    j,
                )
            order = np.argsort(t, kind="stable")
    ts = t if order is None else t[order]
    if ts.shape[0] > 1:
        same = ts[1:] == ts[:-1]
        if same.any():
            if dedupe is None:
                j = int(np.flatnonzero(same)[0]) + 1
                pj = j if order is None else int(order[j])
                pp = j - 1 if order is None else int(order[j - 1])
                raise TimeError(
                    f"{name}: row {row(pj)} repeats the time {fmt_t(ts[j])} of row {row(pp)}; "
                    "use --dedupe first|last to keep one of them",
                    pj,
                )
            keep = np.ones(ts.shape[0], dtype=bool)
            if dedupe == "first":
                keep[1:] = ~same
            else:
                keep[:-1] = ~same
            base = np.arange(ts.shape[0]) if order is None else order
            order = base[keep]
    return order


def median(v: np.ndarray) -> float:
    """``float(np.median(v))`` of a 1-d array without NaN, to the bit, without importing
    numpy.ma (np.median's NaN check does: 10-50 ms of a process, issue 29)."""
    n = v.shape[0]
    if n == 0:
        return float("nan")
    k = n // 2
    if n % 2:
        return float(np.partition(v, k)[k])
    return float(np.mean(np.partition(v, [k - 1, k])[k - 1:k + 1]))


def relative(t: np.ndarray, origin, kind: str) -> np.ndarray:
    """Offsets from ``origin`` as float64; exact integer subtraction for integer times."""
    if kind == "i" and t.dtype.kind == "i":
        return (t - np.int64(origin)).astype(np.float64)
    return np.subtract(t, float(origin), dtype=np.float64)


def check_time_base(rate=None, step=None, times=None, *, times_allowed: bool = True,
                    forms=("--rate", "--step", "--times")) -> None:
    """The one check of "exactly one of --rate, --step or --times" (``times_allowed``: False
    where only a grid can be made: --rate or --step).  ``forms``: how the message shows the
    three (the CLI: with their metavars)."""
    if not times_allowed:
        if (rate is None) == (step is None):
            raise RotcliUsageError("give exactly one of --rate or --step", option="--rate")
        return
    given = [o for o, v in (("--rate", rate), ("--step", step), ("--times", times)) if v is not None]
    if len(given) != 1:
        raise RotcliUsageError(
            f"give the output times with exactly one of {forms[0]}, {forms[1]} or {forms[2]}"
            + (f" (got {' and '.join(given)})" if given else ""),
            option="--rate",
        )


def time_base(first, last, *, rate=None, step=None, start=None, end=None, time_unit: str = "s",
              dtype=np.float64, max_samples=None, part=None, count: bool = False):
    """Output times ``start, start + dt, ...`` up to and including ``end`` (when it falls on the grid).

    ``first``/``last``: the track's own first and last time (the defaults of ``start``/``end``),
    all times in the units of the time column (``time_unit``: s, ms, us or ns).  Exactly one
    of ``rate`` (Hz) or ``step`` (seconds).  ``dtype``: the time column's dtype.

    Integer columns (int64 nanoseconds, ...) are computed in exact integer arithmetic from
    the decimal value of ``rate``/``step`` (sample k is ``start + round(k * dt)``), so no
    float64 rounding creeps in whatever the magnitude of the timestamps; a step finer than
    one unit of an integer column is an error.  Float columns: ``start + k * dt`` in float64.
    A grid of more than ``max_samples`` (default :data:`MAX_SAMPLES`) samples is refused
    before it is allocated.  ``part``: (k0, k1), only samples k0 <= k < k1 of that grid (the
    same values; the streamed resample makes its grid piece by piece, rotcli/resampling/streaming.py);
    ``count``: the number of samples instead (after the same checks).
    """
    unit = unit_seconds(time_unit)
    check_time_base(rate, step, times_allowed=False)
    if rate is not None:
        r = seconds(rate, "--rate", hertz=True)
        dt = 1 / (r * unit)  # in column units
    else:
        s = seconds(step, "--step")
        dt = s / unit

    def what():  # messages are made only when one is needed (once per track otherwise)
        return f"--rate {show(rate)} Hz" if rate is not None else f"--step {show(step)} s"

    def grid():
        return f"{what()} from {show(start)} to {show(end)} {time_unit}"

    option = "--rate" if rate is not None else "--step"
    dtype = np.dtype(dtype)
    is_int = dtype.kind in "iuM"
    given = (start is not None, end is not None)
    start = first if start is None else start
    end = last if end is None else end

    def reversed_range():  # the end the user did not give is the input's own: say so
        if given == (True, False):
            return RotcliUsageError(f"--start {show(start)} is after the input's last time {show(end)}",
                                    option="--start")
        if given == (False, True):
            return RotcliUsageError(f"--end {show(end)} is before the input's first time {show(start)}",
                                    option="--end")
        return RotcliUsageError(f"--end {show(end)} is before --start {show(start)}", option="--end")
    if is_int:
        if dt < 1:
            raise RotcliUsageError(
                f"{what()} is finer than the resolution of the integer time column "
                f"(1 {time_unit}); use a coarser rate/step or the right --time-unit",
                option="--rate" if rate is not None else "--step",
            )
        s0, e0 = exact(start, "--start"), exact(end, "--end")
        if s0.denominator != 1 or e0.denominator != 1:
            raise RotcliUsageError(
                f"--start/--end must be whole {time_unit} for an integer time column, got "
                f"{show(start)}, {show(end)}",
                option="--start",
            )
        s0, e0 = int(s0), int(e0)
        if e0 < s0:
            raise reversed_range()
        num, den = dt.numerator, dt.denominator
        kmax = ((e0 - s0) * den) // num
        check_samples(kmax + 1, grid, max_samples, option)
        if count:
            return kmax + 1
        k0, k1 = _part(part, kmax)
        # round(k * num / den), half up, exactly
        if k1 * 2 * num < 2**62:  # in place, exact: no temporaries of the grid's size (#29)
            out = np.arange(k0, k1, dtype=np.int64)
            out *= 2 * num
            out += den
            out //= 2 * den
        else:
            out = np.array([(2 * k * num + den) // (2 * den) for k in range(k0, k1)], dtype=np.int64)
        out += np.int64(s0)
        return out.view(dtype) if dtype.kind == "M" else out.astype(dtype, copy=False)
    try:
        s0, e0 = float(start), float(end)
    except (TypeError, ValueError, OverflowError):
        s0 = e0 = float("nan")
    if not (np.isfinite(s0) and np.isfinite(e0)):
        raise RotcliUsageError(f"--start/--end must be finite numbers, got {show(start)}, {show(end)}",
                               option="--start")
    if e0 < s0:
        raise reversed_range()
    dtf = float(dt)
    # The number of samples from the exact decimal values (0 to 1.4 by 0.05 is 29 samples,
    # though 28 * 0.05 is 1.4000000000000001 in float64) ...
    s_f = exact(start, "--start")
    span = (exact(end, "--end") - s_f) / dt
    kmax = span.numerator // span.denominator
    check_samples(kmax + 1, grid, max_samples, option)
    if count:
        return kmax + 1
    k0, k1 = _part(part, kmax)
    # Each sample is the double nearest to the exact decimal start + k * dt (0.3, not
    # 0.30000000000000004, so samples that fall on keys hit them exactly): (A + k B) / C
    # with integers below 2**53 is one correctly rounded division.
    c = math.lcm(s_f.denominator, dt.denominator)
    a, b = int(s_f * c), int(dt * c)
    # In place: the same operations as `(a + arange * b).astype(float64) / c` without five
    # temporaries of the grid's size (8 MB each at 1e6 samples, every page faulted afresh: #29)
    if max(abs(a), abs(a + kmax * b), c) < 2**53:
        k = np.arange(k0, k1, dtype=np.int64)
        k *= b
        k += a
        grid = k.astype(np.float64)
        del k
        grid /= float(c)
    else:
        grid = np.arange(k0, k1, dtype=np.float64)
        grid *= dtf
        grid += s0
    # ... and a sample that rounding put past the end is the end itself.
    np.minimum(grid, e0, out=grid)
    return grid.astype(dtype, copy=False)


def _part(part, kmax: int) -> tuple[int, int]:
    """The sample numbers [k0, k1) of ``part`` within a grid of kmax + 1 samples."""
    if part is None:
        return 0, kmax + 1
    return min(max(int(part[0]), 0), kmax + 1), min(max(int(part[1]), 0), kmax + 1)


def ts_unit(typ) -> Fraction:
    """Seconds per unit of an Arrow timestamp/duration type."""
    return {"s": Fraction(1), "ms": Fraction(1, 10**3), "us": Fraction(1, 10**6), "ns": Fraction(1, 10**9)}[typ.unit]
