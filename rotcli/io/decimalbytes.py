"""Plain decimal time text to exact int64 ns in a few C passes, for the common case.

:func:`rotcli.io.timetext.decimal_ns` reads decimal text exactly through regexes and string
splits (about 0.15 s a 262,144-row batch).  :func:`plain_decimal_ns` gives the same answer
for the text most files hold (``0.005``, ``1403715524.907143168``: digits, one point, a
leading minus, no blanks, no finer digits than a ns): the bytes checked with NumPy, then
the double of the text where its rounding is provably exact, else Arrow's exact decimal
cast (about 0.01-0.02 s); for anything else it returns None and ``decimal_ns`` takes its
own path.
"""

from __future__ import annotations

import numpy as np

_MINUS, _NINE = ord("-"), ord("9")  # the bytes "-./0123456789" lie in this range ('/' fails the casts)
_FLOAT_EXACT = 2.0 ** 49  # below this many units the double's rounding is exact (see below)


def plain_decimal_ns(col, places: int):
    """(int64 values in units of 10**-places, fraction digits) of a string Array whose every
    cell is ``-?[0-9]*\\.?[0-9]*`` with a point in one cell or more and at most ``places``
    digits after it; None when the text is not all of that form (or the values reach 2**62:
    what decimal_ns refuses), so the caller takes the general path.

    The bytes are checked to be of ``-./0-9`` only (no sign '+', blank, exponent or letter);
    Arrow's casts refuse the rest ('1-2', '1.2.3', '-', '.', '').  Below 2**49 units the
    value is ``rint(double(text) * 10**places)``: the text's value x is N / 10**places with N
    an integer, the cast is within 2**-52 |x| of it and the product adds 2**-53, so the
    result is within 1.5 * 2**-52 * |N| < 0.19 of N.  Larger values (epoch times) take
    Arrow's exact decimal cast."""
    import pyarrow as pa
    import pyarrow.compute as pc

    n = len(col)
    if n == 0 or col.type != pa.string() or col.null_count:
        return None
    # int32 offsets and lengths (a string array's), so that the temporaries stay below the
    # heap's mmap threshold: each new array of megabytes has its pages zeroed again
    offs = np.frombuffer(col.buffers()[1], dtype=np.int32, count=n + 1, offset=4 * col.offset)
    data = col.buffers()[2]
    if data is None:
        return None
    raw = np.frombuffer(data, dtype=np.uint8, count=int(offs[-1]))[int(offs[0]):]
    lengths = np.diff(offs)
    if raw.size == 0 or int(raw.min()) < _MINUS or int(raw.max()) > _NINE or not lengths.all():
        return None
    dot = _int32s(pc.find_substring(col, "."))  # -1: no point
    has = dot >= 0
    if not has.any():
        return None
    frac = lengths - dot
    frac -= 1
    frac[~has] = 0
    digits = int(frac.max())
    if digits > places:
        return None  # finer than the unit: decimal_ns rounds half to even
    if int(lengths.max()) > 19 - places:  # else no cell has that many whole digits
        whole = np.where(has, dot, lengths) - (raw[offs[:-1] - offs[0]] == _MINUS)
        if int(whole.max()) > 19 - places:
            return None  # decimal_ns: does not fit int64 ns (leading zeros count)
    try:
        f = col.cast(pa.float64())
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
        return None
    g = np.frombuffer(f.buffers()[1], dtype=np.float64, count=n, offset=8 * f.offset) * float(10 ** places)
    if max(float(g.max()), -float(g.min())) < _FLOAT_EXACT - 1:
        return np.rint(g, out=g).astype(np.int64), digits
    v = _exact_cast(col, places, n)
    return None if v is None else (v, digits)


def _exact_cast(col, places: int, n: int):
    """Arrow's exact decimal cast (the text is known plain); None past 2**62 units."""
    import pyarrow as pa

    try:
        dec = col.cast(pa.decimal128(19, places))  # 19 digits: the checks above
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
        return None
    words = np.frombuffer(dec.buffers()[1], dtype=np.int64, count=2 * n, offset=16 * dec.offset)
    v, high = words[0::2], words[1::2]
    if not np.array_equal(high, v >> 63):
        return None
    a = np.abs(v)
    if int(a.max()) >= 2 ** 62 or int((a // np.int64(10 ** places)).max()) >= 2 ** 62 // 10 ** places:
        return None
    return v.copy()


def _int32s(arr) -> np.ndarray:
    """An int32 Arrow array without nulls as numpy (through its buffer: no pandas import)."""
    return np.frombuffer(arr.buffers()[1], dtype=np.int32, count=len(arr), offset=4 * arr.offset)
