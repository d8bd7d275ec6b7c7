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

from ..errors import RotcliError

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
    import numpy as np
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
        import numpy as np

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
        import numpy as np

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
