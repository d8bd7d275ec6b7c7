"""Times as exact text for trajectory files: decimal seconds (TUM, KITTI times) or integer ns (EuRoC).

A time column arrives as raw text (CSV), integers, floats or an Arrow timestamp, in a unit
(s, ms, us, ns).  Text and integers are exact decimal numbers; a float is the decimal of its
shortest text (0.1 is 0.1).  Seconds are written with as many decimals as the value has
(integer ns: always nine, 1403715524907143168 -> 1403715524.907143168); ns are whole
numbers, a value finer than 1 ns rounded to the nearest one (half to even).
"""

from __future__ import annotations

import re
from decimal import Decimal, InvalidOperation

import numpy as np

from ..errors import RotcliError
from .arrays import bool_column_to_numpy, int_column_to_numpy
from .decimalbytes import plain_decimal_ns

PLACES = {"s": 0, "ms": 3, "us": 6, "ns": 9}
_INT = r"^\s*[-+]?[0-9]+\s*$"


def _decimals(col, name: str, where: str, row0: int) -> list:
    """The exact values of a column as Decimals (None for a missing value)."""
    import pyarrow as pa

    out = []
    if pa.types.is_floating(col.type):
        vals = col.to_pylist()
        return [None if v is None or v != v else Decimal(repr(float(v))) for v in vals]
    vals = col.cast(pa.string()).to_pylist() if not pa.types.is_string(col.type) else col.to_pylist()
    for i, v in enumerate(vals):
        t = (v or "").strip()
        if t == "":
            out.append(None)
            continue
        try:
            d = Decimal(t)
        except InvalidOperation:
            d = None
        if d is None or not d.is_finite():
            raise RotcliError(f"{where}: row {row0 + i + 1}: time {v!r} in column {name!r} is not a number")
        out.append(d)
    return out


_NUMBER = r"^[-+]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?$"


def _numbers_only(col, name: str, where: str, row0: int) -> None:
    """Text seconds pass through as written, so each must read as a number (a TUM file's
    '1403715##524.93' was written at exit 0; found by the fuzz).  Missing times are refused
    by the writer, naming their row."""
    import pyarrow as pa
    import pyarrow.compute as pc

    blank = pc.is_in(pc.utf8_lower(col), value_set=pa.array(["", "nan", "-nan", "+nan"]))
    ok = pc.fill_null(pc.or_(pc.match_substring_regex(col, _NUMBER), blank), True)
    if not pc.all(ok).as_py():
        i = int(np.flatnonzero(~ok.to_numpy(zero_copy_only=False))[0])
        raise RotcliError(f"{where}: row {row0 + i + 1}: time {col[i].as_py()!r} in column {name!r} is not a number")


def _plain(col):
    """``col`` as a string array without surrounding blanks (for text passed through as it is)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    if isinstance(col, pa.ChunkedArray):
        col = col.combine_chunks()
    if pa.types.is_dictionary(col.type):
        col = col.cast(col.type.value_type)
    if pa.types.is_timestamp(col.type) or pa.types.is_duration(col.type):
        col = col.cast(pa.int64())
    if pa.types.is_string(col.type) or pa.types.is_large_string(col.type):
        return pc.utf8_trim_whitespace(col.cast(pa.string()))
    return col


def unit_of(col, unit: str) -> str:
    """An Arrow timestamp/duration column carries its own unit."""
    import pyarrow as pa

    t = col.type
    if pa.types.is_timestamp(t) or pa.types.is_duration(t):
        return t.unit
    return unit


def seconds_text(col, unit: str, name: str, where: str, row0: int = 0):
    """Decimal seconds: a string array (or the float column itself, already in seconds)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    unit = unit_of(col, unit)
    col = _plain(col)
    if unit == "s" and not pa.types.is_floating(col.type):
        col = col.cast(pa.string()) if not pa.types.is_string(col.type) else col
        _numbers_only(col, name, where, row0)
        return col
    if unit == "s":
        return col  # written in its shortest form, which reads back to the same double
    places = PLACES[unit]
    if pa.types.is_integer(col.type) or (
        pa.types.is_string(col.type) and col.null_count == 0
        and bool(pc.all(pc.match_substring_regex(col, _INT)).as_py())
    ):
        # integer counts of a unit: exact, in vectorised integer arithmetic

        try:
            v = col.cast(pa.int64()).to_numpy(zero_copy_only=False)
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
            v = None
        if v is not None and (len(v) == 0 or np.abs(v).max() < 2 ** 62):
            neg = v < 0
            a = np.abs(v)
            whole = pa.array(a // 10 ** places).cast(pa.string())
            frac = pc.utf8_lpad(pa.array(a % 10 ** places).cast(pa.string()), width=places, padding="0")
            text = pc.binary_join_element_wise(whole, frac, ".")
            return pc.if_else(pa.array(neg), pc.binary_join_element_wise("-", text, ""), text)
    vals = _decimals(col, name, where, row0)
    scale = Decimal(10) ** -places
    return pa.array([None if d is None else _fmt(d * scale) for d in vals], pa.string())


def ns_integers(col, unit: str, name: str, where: str, row0: int = 0):
    """Whole nanoseconds: an int64 array (exact for integer and decimal input)."""
    import pyarrow as pa

    unit = unit_of(col, unit)
    col = _plain(col)
    factor = 10 ** (9 - PLACES[unit])
    if pa.types.is_integer(col.type):
        v = col.cast(pa.int64()).to_numpy(zero_copy_only=False)
        if len(v) and np.abs(v).max() > (2 ** 63 - 1) // factor:
            raise RotcliError(f"{where}: column {name!r}: a time does not fit in 64-bit nanoseconds")
        return pa.array(v * np.int64(factor))
    vals = _decimals(col, name, where, row0)
    out = []
    for i, d in enumerate(vals):
        if d is None:
            raise RotcliError(f"{where}: row {row0 + i + 1}: column {name!r} has no time; EuRoC needs one "
                              "on every line")
        n = int((d * factor).to_integral_value())
        if abs(n) >= 2 ** 63:
            raise RotcliError(f"{where}: row {row0 + i + 1}: time {d} does not fit in 64-bit nanoseconds")
        out.append(n)
    return pa.array(out, pa.int64())


def _fmt(d: Decimal) -> str:
    """A Decimal in plain notation, no exponent, no trailing zeros beyond the point."""
    s = format(d, "f")
    if "." in s:
        s = s.rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def looks_integer(text: str) -> bool:
    return re.match(_INT, text) is not None


_DECIMAL = r"^\s*[-+]?([0-9]+\.[0-9]*|\.[0-9]+)\s*$"
_PLAIN = r"^\s*[-+]?([0-9]+\.?[0-9]*|\.[0-9]+)\s*$"


def decimal_ns(col, unit: str, *, inexact_only: bool = False):
    """Decimal time text (``1403715524.907143168`` s) -> (int64 ns, fraction digits), exactly;
    None unless every cell is a plain decimal number and one has a fraction (integers and
    exponents keep their own paths).  Digits finer than 1 ns are rounded half to even.
    ``inexact_only``: None too when every cell is the shortest text of its double, so that the
    double gives back what was written (``0.01``, ``0.30000000000000004`` stay a float column;
    ``1403715524.907143168`` does not: its double reads back as ``1403715524.907143``)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    if isinstance(col, pa.ChunkedArray):
        col = col.combine_chunks()
    if not (pa.types.is_string(col.type) or pa.types.is_large_string(col.type)) or len(col) == 0 \
            or col.null_count:
        return None
    if not inexact_only:  # the common text in one C pass (the same answer; None: not that form)
        fast = plain_decimal_ns(col, 9 - PLACES[unit])
        if fast is not None:
            return fast
    t = pc.utf8_trim_whitespace(col.cast(pa.string()))
    if not pc.all(pc.match_substring_regex(t, _PLAIN)).as_py() or \
            not pc.any(pc.match_substring_regex(t, _DECIMAL)).as_py():
        return None
    if inexact_only:  # the same text as the double's shortest: the float path loses nothing
        norm = pc.replace_substring_regex(t, r"^\+", "")
        norm = pc.replace_substring_regex(norm, r"^(-?)0+([0-9])", r"\1\2")
        norm = pc.replace_substring_regex(norm, r"^(-?)\.", r"\10.")
        norm = pc.replace_substring_regex(pc.replace_substring_regex(norm, r"(\.[0-9]*?)0+$", r"\1"), r"\.$", "")
        if pc.all(pc.equal(norm, pc.cast(pc.cast(t, pa.float64()), pa.string()))).as_py():
            return None
    places = 9 - PLACES[unit]  # digits of a ns in this unit
    neg = bool_column_to_numpy(pc.starts_with(t, "-"))
    t = pc.replace_substring_regex(t, r"^[-+]", "")
    parts = pc.split_pattern(pc.binary_join_element_wise(t, ".", ""), ".")  # always 2 parts or more
    whole = pc.list_element(parts, 0)
    frac = pc.list_element(parts, 1)
    digits = int(pc.max(pc.utf8_length(frac)).as_py() or 0)
    whole = pc.if_else(pc.equal(whole, ""), "0", whole)
    if int(pc.max(pc.utf8_length(whole)).as_py()) > 19 - places:
        return None  # does not fit int64 ns: the float path says so
    w = int_column_to_numpy(whole.cast(pa.int64()))
    if np.abs(w).max() >= 2 ** 62 // 10 ** places:
        return None
    if digits <= places:
        f = pc.utf8_rpad(frac, width=places, padding="0") if places else frac
        fv = int_column_to_numpy(f.cast(pa.int64())) if places else np.zeros(len(w), np.int64)
        v = w * np.int64(10 ** places) + fv
    else:  # finer than 1 ns: exact decimals, half to even (vectorised: the digits as text)
        big = digits + 1
        keep = pc.utf8_rpad(pc.utf8_slice_codeunits(frac, 0, places), width=places, padding="0") if places \
            else None
        kept = int_column_to_numpy(keep.cast(pa.int64())) if places else np.zeros(len(w), np.int64)
        rest = pc.utf8_slice_codeunits(frac, places, big)
        first = pc.utf8_rpad(pc.utf8_slice_codeunits(rest, 0, 1), width=1, padding="0")
        d0 = int_column_to_numpy(first.cast(pa.int64()))
        after = bool_column_to_numpy(pc.match_substring_regex(pc.utf8_slice_codeunits(rest, 1, big), "[1-9]"))
        v = w * np.int64(10 ** places) + kept
        v = v + ((d0 > 5) | ((d0 == 5) & (after | (v % 2 == 1)))).astype(np.int64)
    if np.abs(v).max() >= 2 ** 62:
        return None
    return np.where(neg, -v, v), digits


def ns_decimal_text(ns, unit: str, digits: int):
    """int64 ns -> decimal text in ``unit``, with at least ``digits`` fraction digits (more where
    a time needs them, at most a ns's), the inverse of :func:`decimal_ns`."""
    import pyarrow as pa
    import pyarrow.compute as pc

    places = 9 - PLACES[unit]
    ns = np.asarray(ns, dtype=np.int64)
    k = max(0, min(digits, places))
    while k < places and np.any(ns % np.int64(10 ** (places - k))):
        k += 1
    a = np.abs(ns)
    scale = np.int64(10 ** places)
    whole = pa.array(a // scale).cast(pa.string())
    if k == 0:
        text = whole
    else:
        frac = pc.utf8_lpad(pa.array((a % scale) // np.int64(10 ** (places - k))).cast(pa.string()), width=k,
                            padding="0")
        text = pc.binary_join_element_wise(whole, frac, ".")
    return pc.if_else(pa.array(ns < 0), pc.binary_join_element_wise("-", text, ""), text)
