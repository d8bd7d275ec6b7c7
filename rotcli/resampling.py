"""Resampling rotation tracks onto new times: the public API (SPEC section 2).

Arrays::

    q2 = rotcli.resample(times, quats, new_times, method="squad")
    e2 = rotcli.resample(t, euler_deg, t2, from_="euler:ZYX:deg", to="quat", extrapolate="clamp")

Tables (pandas DataFrame or pyarrow Table, returned as the same kind)::

    df2 = rotcli.resample_table(df, time="t", rate=100.0, groups=[(["qw", "qx", "qy", "qz"], "quat")])

The math (slerp, and a squad that is C1 on uneven steps and never wraps) is documented in
:mod:`rotcli.reference.resample`; the OpenCL dispatch is :mod:`rotcli.engine.resample`.

Times
    Any real or integer numbers in one unit (seconds, nanoseconds, ...), or numpy
    datetime64.  Integer times (int64 nanoseconds for example) are never rounded through
    float64 seconds: offsets from the first key are taken in exact integer arithmetic and
    only then turned into float64 (exact up to 2**53 units, 104 days of nanoseconds).
    Input times must increase strictly; unsorted or duplicate times are an error naming
    the first offending row (1-based), unless ``sort=True`` / ``dedupe="first"|"last"``.
    NaN times are an error.  Rows whose rotation is NaN (or not a rotation) are not keys.
"""

from __future__ import annotations

import math
import os
from fractions import Fraction
from typing import Sequence

import numpy as np

from .errors import RotcliError, RotcliUsageError
from .reference import resample as ref
from .specs import Spec, parse_spec

__all__ = [
    "resample",
    "resample_table",
    "time_base",
    "TimeError",
    "UNIT_SECONDS",
    "METHODS",
    "EXTRAPOLATE",
    "DEDUPE",
]

METHODS = ref.METHODS
EXTRAPOLATE = ref.EXTRAPOLATE
DEDUPE = ("first", "last")
UNIT_SECONDS = {"s": 1, "ms": Fraction(1, 10**3), "us": Fraction(1, 10**6), "ns": Fraction(1, 10**9)}


class TimeError(RotcliError):
    """A bad time value; ``index`` is the 0-based position in the array given (or None)."""

    def __init__(self, message, index=None):
        super().__init__(message)
        self.index = index


# --------------------------------------------------------------------------- options


def _check_choice(value, choices, option):
    if value not in choices:
        raise RotcliUsageError(
            f"{option} {value!r}: use one of {', '.join(choices)}", option=option
        )
    return value


def _unit(time_unit: str) -> Fraction:
    if time_unit not in UNIT_SECONDS:
        raise RotcliUsageError(
            f"--time-unit {time_unit!r}: use one of {', '.join(UNIT_SECONDS)}", option="--time-unit"
        )
    return Fraction(UNIT_SECONDS[time_unit])


def _exact(x, option) -> Fraction:
    """A user number (int, float, decimal string) as an exact fraction of its decimal form."""
    try:
        if isinstance(x, (int, np.integer)):
            return Fraction(int(x))
        f = Fraction(repr(float(x))) if not isinstance(x, str) else Fraction(x)
    except (TypeError, ValueError, OverflowError, ZeroDivisionError):
        raise RotcliUsageError(f"{option} {x!r}: expected a number", option=option) from None
    return f


# --------------------------------------------------------------------------- time axis


class _Times:
    """Times of one kind (integer or float) and the origin offsets are taken from.

    ``kind`` is ``"i"`` (int64, exact) or ``"f"`` (float64).  datetime64 becomes int64 of
    its own unit; ``dt_dtype`` remembers it so outputs can be given back in that type.
    """

    def __init__(self, kind: str, dt_dtype=None):
        self.kind = kind
        self.dt_dtype = dt_dtype


def _as_time_array(t, name: str):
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


def _first_nan(a: np.ndarray):
    if a.dtype.kind == "f":
        bad = ~np.isfinite(a)
        if bad.any():
            return int(np.flatnonzero(bad)[0])
    return None


def _fmt_t(v) -> str:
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
        _check_choice(dedupe, DEDUPE, "--dedupe")

    def row(i):
        return int(rows[i]) if rows is not None else int(i) + 1

    i = _first_nan(t)
    if i is not None:
        raise TimeError(f"{name}: row {row(i)} has time {t[i]}; every row needs a finite time", i)
    order = None
    if t.shape[0] > 1:
        dec = t[1:] < t[:-1]
        if dec.any():
            if not sort:
                j = int(np.flatnonzero(dec)[0]) + 1
                raise TimeError(
                    f"{name}: times must increase, but row {row(j)} ({_fmt_t(t[j])}) comes "
                    f"before row {row(j - 1)} ({_fmt_t(t[j - 1])}); use --sort (sort=True) to sort them",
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
                    f"{name}: row {row(pj)} repeats the time {_fmt_t(ts[j])} of row {row(pp)}; "
                    "use --dedupe first|last (dedupe=) to keep one of them",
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


def _relative(t: np.ndarray, origin, kind: str) -> np.ndarray:
    """Offsets from ``origin`` as float64; exact integer subtraction for integer times."""
    if kind == "i" and t.dtype.kind == "i":
        return (t - np.int64(origin)).astype(np.float64)
    return np.subtract(t, float(origin), dtype=np.float64)


# --------------------------------------------------------------------------- rotations


_converters: dict = {}


def _converter(device, precision, converter=None):
    if converter is not None:
        return converter
    from .core import Converter

    key = (device if device is not None else os.environ.get("ROTCLI_DEVICE"), precision)
    conv = _converters.get(key)
    if conv is None:
        conv = Converter(device, precision)
        _converters[key] = conv
    return conv


_QUAT = parse_spec("quat")


def _to_quat(values: np.ndarray, src: Spec, conv) -> tuple[np.ndarray, np.ndarray]:
    """(valid mask, float64 unit quaternions of the valid rows)."""
    if src.kind == "quat":
        q = np.asarray(values, dtype=np.float64)
        if src.layout == "xyzw":
            q = q[:, [3, 0, 1, 2]]
        n2 = np.einsum("ij,ij->i", q, q)
        with np.errstate(invalid="ignore", over="ignore"):
            odd = ~((n2 > 1e-300) & (n2 < 1e300))
            nrm = np.sqrt(n2)
            if np.any(odd):
                # |q|^2 overflows above ~1e154 and underflows below ~1e-154 (such keys had
                # been dropped as invalid, where `convert` takes them): the norm of those
                # rows from q / max|q_i| (zero and non-finite rows stay invalid)
                qo = q[odd]
                big = np.max(np.abs(qo), axis=1)
                ok = np.isfinite(big) & (big > 0)
                qs = qo[ok] / big[ok, None]
                nrm_o = np.full(len(qo), np.nan)
                nrm_o[ok] = big[ok] * np.sqrt(np.einsum("ij,ij->i", qs, qs))
                nrm[odd] = nrm_o
            valid = np.isfinite(nrm) & (nrm > 0)
        return valid, q[valid] / nrm[valid, None]
    res = conv.convert_array(np.asarray(values, dtype=np.float64), src, _QUAT)
    valid = ~res.invalid
    q = np.asarray(res.values[valid], dtype=np.float64)
    q /= np.sqrt(np.einsum("ij,ij->i", q, q))[:, None]
    return valid, q


def _from_quat(q: np.ndarray, dst: Spec, conv) -> np.ndarray:
    if dst.kind == "quat" and dst.layout == "wxyz":
        return np.ascontiguousarray(q, dtype=conv.dtype)
    if dst.kind == "quat":
        return np.ascontiguousarray(q[:, [1, 2, 3, 0]], dtype=conv.dtype)
    return conv.convert_array(q, _QUAT, dst).values


def _evaluate(rel_keys, q_keys, rel_new, method, extrapolate, max_gap, conv, is_sorted):
    """Aligned keys -> (m, 4) quaternions, on the converter's device."""
    ctx = getattr(conv, "_ctx", None)
    mode = "nan" if extrapolate == "nan" else "clamp"
    if ctx is None:
        out = ref.resample_quat(rel_keys, q_keys, rel_new, method, mode, max_gap)
        return out.astype(conv.dtype, copy=False)
    from .engine.program import KernelBuildError
    from .engine.resample import prepare_track, resample_cl

    try:
        track = prepare_track(ctx, rel_keys, q_keys, method, max_gap)
        return resample_cl(ctx, track, rel_new, mode, is_sorted=is_sorted)
    except KernelBuildError as exc:
        conv.fall_back(exc)  # an error when the device was named, else NumPy with a note
        return _evaluate(rel_keys, q_keys, rel_new, method, extrapolate, max_gap, conv, is_sorted)


# --------------------------------------------------------------------------- arrays


def resample(
    times,
    rotations,
    new_times,
    method: str = "squad",
    from_="quat",
    to=None,
    extrapolate: str = "error",
    max_gap=None,
    device=None,
    precision: str = "auto",
    *,
    sort: bool = False,
    dedupe: str | None = None,
    converter=None,
    where: str = "",
):
    """Rotations at ``new_times`` interpolated from keys (``times``, ``rotations``).

    ``rotations``: (n, k) array in the spec ``from_`` (any SPEC-1 spec; a scipy
    ``Rotation`` is accepted as well).  Returns an (m, k') ndarray in the spec ``to``
    (default ``from_``), in the converter's precision, in the order of ``new_times``
    (any order; sorted is fastest).

    ``method``: "squad" (C1, the default) or "slerp".
    ``extrapolate``: what output times outside [first key, last key] get: "error" (raise),
    "clamp" (the end key) or "nan".
    ``max_gap``: output times strictly inside a gap between keys longer than this (in the
    units of ``times``) are NaN.
    ``sort`` / ``dedupe``: accept unsorted / repeated input times (see :func:`order_track`).
    ``device``, ``precision``: as ``--device`` / ``--precision``; ``converter`` reuses a
    :class:`rotcli.Converter` (and its device) instead.
    ``where``: a prefix for error messages (a file or group name).
    """
    _check_choice(method, METHODS, "--method")
    _check_choice(extrapolate, EXTRAPOLATE, "--extrapolate")
    src = parse_spec(from_, "--from")
    dst = parse_spec(to, "--to") if to is not None else src
    if hasattr(rotations, "as_quat") and not isinstance(rotations, np.ndarray) and src.kind == "quat":
        rotations = rotations.as_quat(scalar_first=(src.layout == "wxyz"))
    vals = np.asarray(rotations, dtype=np.float64)
    if vals.ndim == 1 and vals.shape[0] == src.ncols:
        vals = vals[None, :]
    if vals.ndim != 2 or vals.shape[1] != src.ncols:
        raise RotcliUsageError(
            f"{where}{src.text} has {src.ncols} columns: expected rotations of shape (n, {src.ncols}), got {vals.shape}"
        )
    t, _ = _as_time_array(times, f"{where}times")
    if t.shape[0] != vals.shape[0]:
        raise RotcliUsageError(
            f"{where}times has {t.shape[0]} values but rotations has {vals.shape[0]} rows"
        )
    scalar_out = np.ndim(new_times) == 0
    nt, _ = _as_time_array(new_times, f"{where}new_times")
    order = order_track(t, sort, dedupe, f"{where}times")
    if order is not None:
        t, vals = t[order], vals[order]
    conv = _converter(device, precision, converter)
    out = _resample_sorted_track(t, vals, nt, src, dst, method, extrapolate, max_gap, conv, where)
    return out[0] if scalar_out else out


def _resample_sorted_track(t, vals, nt, src, dst, method, extrapolate, max_gap, conv, where,
                           what="new_times"):
    """The work of :func:`resample` once input times increase strictly."""
    valid, q = _to_quat(vals, src, conv)
    n_keys = q.shape[0]
    if n_keys < 2:
        nan_note = f" ({vals.shape[0] - n_keys} row(s) have no valid rotation and are not keys)" if n_keys < vals.shape[0] else ""
        raise RotcliError(
            f"{where}resampling needs at least 2 keys (rows with a time and a valid rotation), "
            f"got {n_keys}{nan_note}"
        )
    tk = t[valid]
    kind = "i" if (tk.dtype.kind == "i" and nt.dtype.kind == "i") else "f"
    i = _first_nan(nt)
    if i is not None:
        raise TimeError(f"{where}{what}: sample {i + 1} has time {nt[i]}; output times must be finite", i)
    rel_keys = _relative(tk, tk[0], kind)
    rel_new = _relative(nt, tk[0], kind)
    m = rel_new.shape[0]
    is_sorted = bool(m < 2 or np.all(rel_new[1:] >= rel_new[:-1]))
    if extrapolate == "error" and m:
        lo, hi = (rel_new[0], rel_new[-1]) if is_sorted else (rel_new.min(), rel_new.max())
        if lo < 0 or hi > rel_keys[-1]:
            bad = rel_new < 0 if lo < 0 else rel_new > rel_keys[-1]
            j = int(np.flatnonzero(bad)[0])
            raise TimeError(
                f"{where}{what}: sample {j + 1} at {_fmt_t(nt[j])} is outside the input time range "
                f"[{_fmt_t(tk[0])}, {_fmt_t(tk[-1])}]; use --extrapolate clamp|nan "
                "(extrapolate=) or an output range inside the input",
                j,
            )
    gap = None
    if max_gap is not None:
        gap = float(max_gap)
        if not gap > 0:
            raise RotcliUsageError(f"--max-gap {max_gap!r}: must be a positive time", option="--max-gap")
    q = ref.align_keys(q)
    quats = _evaluate(rel_keys, q, rel_new, method, extrapolate, gap, conv, is_sorted)
    return _from_quat(quats, dst, conv)


# --------------------------------------------------------------------------- time bases


def time_base(first, last, *, rate=None, step=None, start=None, end=None, time_unit: str = "s",
              dtype=np.float64) -> np.ndarray:
    """Output times ``start, start + dt, ...`` up to and including ``end`` (when it falls on the grid).

    ``first``/``last``: the track's own first and last time (the defaults of ``start``/``end``),
    all times in the units of the time column (``time_unit``: s, ms, us or ns).  Exactly one
    of ``rate`` (Hz) or ``step`` (seconds).  ``dtype``: the time column's dtype.

    Integer columns (int64 nanoseconds, ...) are computed in exact integer arithmetic from
    the decimal value of ``rate``/``step`` (sample k is ``start + round(k * dt)``), so no
    float64 rounding creeps in whatever the magnitude of the timestamps; a step finer than
    one unit of an integer column is an error.  Float columns: ``start + k * dt`` in float64.
    """
    unit = _unit(time_unit)
    if (rate is None) == (step is None):
        raise RotcliUsageError("give exactly one of --rate or --step", option="--rate")
    if rate is not None:
        r = _exact(rate, "--rate")
        if not r > 0:
            raise RotcliUsageError(f"--rate {rate!r}: must be a positive number of Hz", option="--rate")
        dt = 1 / (r * unit)  # in column units
        what = f"--rate {rate} Hz"
    else:
        s = _exact(step, "--step")
        if not s > 0:
            raise RotcliUsageError(f"--step {step!r}: must be a positive number of seconds", option="--step")
        dt = s / unit
        what = f"--step {step} s"
    dtype = np.dtype(dtype)
    is_int = dtype.kind in "iuM"
    start = first if start is None else start
    end = last if end is None else end
    if is_int:
        if dt < 1:
            raise RotcliUsageError(
                f"{what} is finer than the resolution of the integer time column "
                f"(1 {time_unit}); use a coarser rate/step or the right --time-unit",
                option="--rate" if rate is not None else "--step",
            )
        s0, e0 = _exact(start, "--start"), _exact(end, "--end")
        if s0.denominator != 1 or e0.denominator != 1:
            raise RotcliUsageError(
                f"--start/--end must be whole {time_unit} for an integer time column, got {start!r}, {end!r}",
                option="--start",
            )
        s0, e0 = int(s0), int(e0)
        if e0 < s0:
            raise RotcliUsageError(f"--end {end!r} is before --start {start!r}", option="--end")
        num, den = dt.numerator, dt.denominator
        kmax = ((e0 - s0) * den) // num
        # round(k * num / den), half up, exactly
        if (kmax + 1) * 2 * num < 2**62:
            k = np.arange(kmax + 1, dtype=np.int64)
            off = (2 * k * num + den) // (2 * den)
        else:
            off = np.array([(2 * k * num + den) // (2 * den) for k in range(kmax + 1)], dtype=np.int64)
        out = np.int64(s0) + off
        return out.astype(np.int64).view(dtype) if dtype.kind == "M" else out.astype(dtype)
    s0, e0 = float(start), float(end)
    if not (np.isfinite(s0) and np.isfinite(e0)):
        raise RotcliUsageError(f"--start/--end must be finite, got {start!r}, {end!r}", option="--start")
    if e0 < s0:
        raise RotcliUsageError(f"--end {end!r} is before --start {start!r}", option="--end")
    dtf = float(dt)
    # The number of samples from the exact decimal values (0 to 1.4 by 0.05 is 29 samples,
    # though 28 * 0.05 is 1.4000000000000001 in float64) ...
    span = (_exact(end, "--end") - _exact(start, "--start")) / dt
    kmax = span.numerator // span.denominator
    if kmax > 2**40:
        raise RotcliUsageError(f"{what} from {start!r} to {end!r} would give {kmax + 1} samples", option="--rate")
    # Each sample is the double nearest to the exact decimal start + k * dt (0.3, not
    # 0.30000000000000004, so samples that fall on keys hit them exactly): (A + k B) / C
    # with integers below 2**53 is one correctly rounded division.
    s_f = _exact(start, "--start")
    c = math.lcm(s_f.denominator, dt.denominator)
    a, b = int(s_f * c), int(dt * c)
    if max(abs(a), abs(a + kmax * b), c) < 2**53:
        grid = (a + np.arange(kmax + 1, dtype=np.int64) * b).astype(np.float64) / float(c)
    else:
        grid = s0 + np.arange(kmax + 1, dtype=np.float64) * dtf
    # ... and a sample that rounding put past the end is the end itself.
    return np.minimum(grid, e0).astype(dtype)


# --------------------------------------------------------------------------- tables


def _float_kind(arrow_type) -> bool:
    import pyarrow as pa

    return pa.types.is_floating(arrow_type)


def _prefix(cols: Sequence[str]) -> str:
    """The group's name prefix for default output names (as rotcli.io derives it)."""
    try:
        from .io import derive_prefix
    except ImportError:  # pragma: no cover - io is part of the package
        p = os.path.commonprefix([str(c) for c in cols])
        while p and p[-1] not in "_.:-/ ":
            p = p[:-1]
        return p
    return derive_prefix(list(cols))


def _time_column(table, name):
    """(numpy times int64/float64, arrow type) of the time column; RotcliError if unusable."""
    import pyarrow as pa

    if name not in table.column_names:
        raise RotcliUsageError(f"time column {name!r} is not in the table (columns: {', '.join(table.column_names)})", option="--time")
    col = table.column(name)
    typ = col.type
    if pa.types.is_timestamp(typ) or pa.types.is_duration(typ):
        if col.null_count:
            i = int(np.flatnonzero(col.is_null().to_numpy(zero_copy_only=False))[0])
            raise TimeError(f"time column {name!r}: row {i + 1} has no time", i)
        return col.cast(pa.int64()).to_numpy(), typ
    if pa.types.is_integer(typ):
        if col.null_count:
            i = int(np.flatnonzero(col.is_null().to_numpy(zero_copy_only=False))[0])
            raise TimeError(f"time column {name!r}: row {i + 1} has no time", i)
        return col.cast(pa.int64()).to_numpy(), typ
    if pa.types.is_floating(typ):
        return col.cast(pa.float64()).to_numpy(zero_copy_only=False), typ
    raise TimeError(
        f"time column {name!r} is not numeric (type {typ}); give a column of numbers "
        "(seconds, nanoseconds, ...) with --time"
    )


def resample_table(
    data,
    time: str,
    new_times=None,
    groups=None,
    *,
    rate=None,
    step=None,
    start=None,
    end=None,
    time_unit: str = "s",
    method: str = "squad",
    to=None,
    out_columns=None,
    extrapolate: str = "error",
    max_gap=None,
    by=None,
    sort: bool = False,
    dedupe: str | None = None,
    device=None,
    precision: str = "auto",
    converter=None,
    source_name: str = "",
    row_offset: int = 0,
):
    """Resample the rotation groups of a pandas DataFrame or pyarrow Table onto new times.

    ``time``: the time column (numbers in ``time_unit``, or a timestamp type).  The output
    time base is ``new_times`` (values in the time column's units; the same for every
    track) or, without it, ``rate`` (Hz) / ``step`` (seconds) from ``start`` to ``end``
    (column units; default each track's first and last time), see :func:`time_base`.
    ``groups``: [(columns, spec)] or [(columns, spec, out_names)] per rotation group;
    None finds them from the column names (rotcli.io.discover_groups).
    ``to``: output spec for every group (default: each group's own spec, same column
    names); output names are ``out_columns[i]`` or the group's prefix + the spec's
    standard suffixes.
    ``max_gap``: seconds.  ``by``: column name(s); every distinct combination is a track
    of its own (output in order of first appearance).  ``sort``/``dedupe``/``extrapolate``
    /``method`` as in :func:`resample`.

    Other columns: floating point ones are interpolated linearly (NaN inside a
    ``max_gap`` gap and, with ``extrapolate="nan"``, outside the track); integer, boolean,
    text and every other type take the value of the nearest earlier row (the first row
    before the track starts).  The time column keeps its name and type: integer
    nanoseconds stay exact integers.  Returns the same container type as ``data``.
    ``row_offset``: rows before this table's first row in the file (for error messages).
    """
    import pyarrow as pa

    _check_choice(method, METHODS, "--method")
    _check_choice(extrapolate, EXTRAPOLATE, "--extrapolate")
    if dedupe is not None:
        _check_choice(dedupe, DEDUPE, "--dedupe")
    unit = _unit(time_unit)
    is_pandas = type(data).__module__.startswith("pandas")
    table = pa.Table.from_pandas(data, preserve_index=False) if is_pandas else data
    names = list(table.column_names)
    where = f"{source_name}: " if source_name else ""
    if new_times is None and rate is None and step is None:
        raise RotcliUsageError("give the output times: --rate, --step or --times (new_times=)", option="--rate")
    if new_times is not None and (rate is not None or step is not None):
        raise RotcliUsageError("give only one of --rate, --step or --times", option="--times")
    dst = parse_spec(to, "--to") if to is not None else None
    plans = _plan_groups(names, groups, dst, out_columns, time)
    if not plans.groups:
        raise RotcliUsageError("no rotation group to resample: give the columns with -c/--columns (groups=)", option="--columns")
    by_cols = [by] if isinstance(by, str) else list(by or [])
    for c in by_cols:
        if c not in names:
            raise RotcliUsageError(f"--by column {c!r} is not in the table", option="--by")
    t_all, t_type = _time_column(table, time)
    is_ts = pa.types.is_timestamp(t_type) or pa.types.is_duration(t_type)
    t_np_dtype = np.int64 if t_all.dtype.kind == "i" else np.float64
    gap_units = None
    if max_gap is not None:
        g = _exact(max_gap, "--max-gap")
        if not g > 0:
            raise RotcliUsageError(f"--max-gap {max_gap!r}: must be a positive number of seconds", option="--max-gap")
        gap_units = float(g / (unit if not is_ts else _ts_unit(t_type)))
    if new_times is not None:
        nt_given, _ = _as_time_array(new_times, f"{where}new_times")
        if t_all.dtype.kind == "i" and nt_given.dtype.kind == "f":
            if np.all(np.isfinite(nt_given)) and np.all(nt_given == np.round(nt_given)):
                nt_given = nt_given.astype(np.int64)
            else:
                raise RotcliUsageError(
                    f"the time column {time!r} holds integers but the output times are not whole numbers; "
                    "give output times in the column's own units",
                    option="--times",
                )
    conv = _converter(device, precision, converter)
    float_cols = [c for c in names if c != time and c not in by_cols and c not in plans.owned
                  and _float_kind(table.column(c).type)]
    tracks = _tracks(table, by_cols)
    pieces = []
    for rows in tracks:
        tt = t_all[rows]
        track_where = where + (_track_label(table, by_cols, rows[0]) if by_cols else "")
        order = order_track(tt, sort, dedupe, f"{track_where}time column {time!r}", rows=rows + 1 + row_offset)
        if order is not None:
            rows, tt = rows[order], tt[order]
        if new_times is not None:
            nt = nt_given
        else:
            ts_unit = None
            if is_ts:
                ts_unit = {Fraction(1): "s", Fraction(1, 10**3): "ms", Fraction(1, 10**6): "us", Fraction(1, 10**9): "ns"}[_ts_unit(t_type)]
            nt = time_base(tt[0], tt[-1], rate=rate, step=step, start=start, end=end,
                           time_unit=ts_unit or time_unit, dtype=t_np_dtype)
        pieces.append(_resample_track(table, rows, tt, nt, plans, float_cols, time, by_cols, method,
                                      extrapolate, gap_units, conv, track_where))
    out_names = _output_layout(names, plans)
    cols = {}
    for name in out_names:
        parts = [p[name] for p in pieces]
        if isinstance(parts[0], np.ndarray):
            arr = pa.array(np.concatenate(parts))
            if name == time:
                arr = arr.cast(pa.int64()).cast(t_type) if is_ts else arr.cast(t_type, safe=False)
            elif name in names and pa.types.is_floating(table.column(name).type):
                arr = arr.cast(table.column(name).type, safe=False)
            cols[name] = arr
        else:
            cols[name] = pa.chunked_array([c for p in parts for c in p.chunks], type=table.column(name).type)
    out = pa.table([cols[n] for n in out_names], names=out_names)
    if is_pandas:
        return out.to_pandas()
    return out


def _ts_unit(typ) -> Fraction:
    return {"s": Fraction(1), "ms": Fraction(1, 10**3), "us": Fraction(1, 10**6), "ns": Fraction(1, 10**9)}[typ.unit]


class _Plans:
    def __init__(self):
        self.groups = []  # (columns, src, dst, out_names)
        self.owned = set()


def _plan_groups(names, groups, dst, out_columns, time) -> _Plans:
    plans = _Plans()
    if groups is None:
        try:
            from .io import discover_groups
        except ImportError:
            raise RotcliUsageError("give the rotation groups: groups=[(columns, spec), ...]") from None
        found = discover_groups([n for n in names if n != time], None)
        groups = [(g.columns, g.spec, None, g.prefix) for g in found]
    if out_columns is not None and len(out_columns) != len(groups):
        raise RotcliUsageError(
            f"--out-columns was given {len(out_columns)} time(s) but there are {len(groups)} rotation "
            "group(s); give it once per group, in the order of --columns",
            option="--out-columns",
        )
    for gi, g in enumerate(groups):
        cols = tuple(g[0])
        src = parse_spec(g[1], "--from")
        given = g[2] if len(g) > 2 else None
        prefix = g[3] if len(g) > 3 else _prefix(cols)
        if out_columns is not None:
            given = out_columns[gi]
        if len(cols) != src.ncols:
            raise RotcliUsageError(
                f"--columns {','.join(cols)}: {src.text} has {src.ncols} columns, got {len(cols)}",
                option="--columns",
            )
        for c in cols:
            if c not in names:
                raise RotcliUsageError(f"column {c!r} is not in the input", option="--columns")
            if c in plans.owned:
                raise RotcliUsageError(f"column {c!r} is in two rotation groups", option="--columns")
            if c == time:
                raise RotcliUsageError(f"column {c!r} is the time column and cannot be a rotation column", option="--columns")
        plans.owned.update(cols)
        gdst = dst or src
        if given is not None:
            out_names = tuple(given)
            if len(out_names) != gdst.ncols:
                raise RotcliUsageError(
                    f"--out-columns {','.join(out_names)}: {gdst.text} has {gdst.ncols} columns, got {len(out_names)}",
                    option="--out-columns",
                )
        elif gdst == src or gdst.text == src.text:
            out_names = cols
        else:
            out_names = tuple(prefix + s for s in gdst.default_suffixes())
        plans.groups.append((cols, src, gdst, out_names))
    return plans


def _output_layout(names, plans: _Plans) -> list[str]:
    first = {g[0][0]: g for g in plans.groups}
    out = []
    for c in names:
        if c in first:
            out.extend(first[c][3])
        elif c not in plans.owned:
            out.append(c)
    if len(set(out)) != len(out):
        dup = next(n for n in out if out.count(n) > 1)
        raise RotcliUsageError(
            f"output column {dup!r} would appear twice; choose names with --out-columns", option="--out-columns"
        )
    return out


def _tracks(table, by_cols) -> list[np.ndarray]:
    n = table.num_rows
    if not by_cols:
        return [np.arange(n)]
    import pyarrow.compute as pc

    keys = [pc.dictionary_encode(table.column(c).combine_chunks()).indices.to_numpy(zero_copy_only=False) for c in by_cols]
    nulls = [table.column(c).is_null().to_numpy(zero_copy_only=False) for c in by_cols]
    codes = np.stack([np.where(nl, -1, k.astype(np.int64)) for k, nl in zip(keys, nulls)], axis=1) if n else np.empty((0, len(by_cols)), np.int64)
    _, first, inv = np.unique(codes, axis=0, return_index=True, return_inverse=True)
    inv = inv.reshape(-1)
    order = np.argsort(first)  # groups in order of first appearance
    rank = np.empty_like(order)
    rank[order] = np.arange(order.shape[0])
    g = rank[inv]
    srt = np.argsort(g, kind="stable")
    bounds = np.flatnonzero(np.diff(g[srt])) + 1
    return np.split(srt, bounds)


def _track_label(table, by_cols, row) -> str:
    vals = [table.column(c)[int(row)].as_py() for c in by_cols]
    return ", ".join(f"{c}={v!r}" for c, v in zip(by_cols, vals)) + ": "


def _segments(tt, nt, kind):
    """(idx, frac, outside) of output times in the track's rows (for the other columns)."""
    rel_k = _relative(tt, tt[0], kind)
    rel_n = _relative(nt, tt[0], kind)
    idx, frac = ref.find_segments(rel_k, rel_n)
    outside = (frac < 0) | (frac > 1)
    frac = np.clip(frac, 0.0, 1.0)
    prev = np.where(frac >= 1.0, idx + 1, idx)  # nearest earlier row (the last row at its own time)
    return idx, frac, prev, outside, rel_k


def _resample_track(table, rows, tt, nt, plans, float_cols, time, by_cols, method, extrapolate,
                    gap, conv, where):
    """One track: {output column name: numpy array or arrow array}."""
    res = {time: np.asarray(nt)}
    kind = "i" if (tt.dtype.kind == "i" and nt.dtype.kind == "i") else "f"
    for cols, src, gdst, out_names in plans.groups:
        vals = np.empty((rows.shape[0], len(cols)), dtype=np.float64)
        for j, c in enumerate(cols):
            vals[:, j] = _float_values(table.column(c), rows)
        gw = where + (f"group {','.join(cols)}: " if len(plans.groups) > 1 else "")
        out = _resample_sorted_track(tt, vals, nt, src, gdst, method, extrapolate, gap, conv, gw,
                                     what="output time")
        for j, name in enumerate(out_names):
            res[name] = np.ascontiguousarray(out[:, j])
    idx, frac, prev, outside, rel_k = _segments(tt, nt, kind)
    for c in table.column_names:
        if c == time or c in plans.owned:
            continue
        col = table.column(c)
        if c in float_cols:
            v = _float_values(col, rows)
            a, b = v[idx], v[idx + 1]
            with np.errstate(invalid="ignore"):
                r = np.where(frac == 0, a, np.where(frac == 1, b, a + frac * (b - a)))
            bad = np.zeros(r.shape[0], dtype=bool)
            if extrapolate == "nan":
                bad |= outside
            if gap is not None:
                bad |= (np.diff(rel_k)[idx] > gap) & (frac > 0) & (frac < 1)
            r[bad] = np.nan
            res[c] = r
        else:
            import pyarrow as pa

            res[c] = col.take(pa.array(rows[prev]))
    return res


def _float_values(col, rows) -> np.ndarray:
    import pyarrow as pa

    arr = col.take(pa.array(rows)) if rows is not None else col
    try:
        out = arr.to_numpy(zero_copy_only=False)
    except Exception:  # pragma: no cover - exotic chunking
        out = np.asarray(arr.to_pylist(), dtype=np.float64)
    if out.dtype.kind != "f" or out.dtype != np.float64:
        if out.dtype == object:
            out = np.array([np.nan if v is None else v for v in out], dtype=np.float64)
        else:
            out = out.astype(np.float64)
    return out
