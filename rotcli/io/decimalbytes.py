"""Plain decimal time text to exact int64 ns in one C pass, for the common case.

:func:`rotcli.io.timetext.decimal_ns` reads decimal text exactly through regexes and string
splits (about 0.15 s a 262,144-row batch).  :func:`plain_decimal_ns` gives the same answer
for the text most files hold (``0.005``, ``1403715524.907143168``: digits, one point, a
leading minus, no blanks, no finer digits than a ns) through Arrow's exact decimal cast,
checked on the bytes with NumPy (about 0.02 s); for anything else it returns None and
``decimal_ns`` takes its own path.
"""

from __future__ import annotations

import numpy as np

_ALLOWED = np.zeros(256, dtype=bool)
_ALLOWED[np.frombuffer(b"0123456789.-", dtype=np.uint8)] = True
_DOT, _MINUS = ord("."), ord("-")


def plain_decimal_ns(col, places: int):
    """(int64 values in units of 10**-places, fraction digits) of a string Array whose every
    cell is ``-?[0-9]*\\.?[0-9]*`` with a point in one cell or more and at most ``places``
    digits after it; None when the text is not all of that form (or the values reach 2**62:
    what decimal_ns refuses), so the caller takes the general path."""
    import pyarrow as pa

    n = len(col)
    if n == 0 or col.type != pa.string() or col.null_count:
        return None
    offs = np.frombuffer(col.buffers()[1], dtype=np.int32, count=n + 1, offset=4 * col.offset).astype(np.int64)
    data = col.buffers()[2]
    if data is None:
        return None
    raw = np.frombuffer(data, dtype=np.uint8, count=int(offs[-1]))[offs[0]:]
    offs -= offs[0]
    if not _ALLOWED[raw].all():
        return None
    lengths = np.diff(offs)
    dots = np.flatnonzero(raw == _DOT)
    if dots.size == 0 or not lengths.all():
        return None
    cell = np.searchsorted(offs, dots, side="right") - 1
    if np.any(cell[1:] == cell[:-1]):
        return None  # two points in a cell: not a number
    minus = np.flatnonzero(raw == _MINUS)
    if minus.size and not np.array_equal(offs[np.searchsorted(offs, minus, side="right") - 1], minus):
        return None  # a minus that does not start its cell
    frac = offs[cell + 1] - dots - 1
    digits = int(frac.max())
    if digits > places:
        return None  # finer than the unit: decimal_ns rounds half to even
    whole = lengths.copy()
    whole[cell] = dots - offs[cell]
    whole -= raw[offs[:-1]] == _MINUS
    if int(whole.max()) > 19 - places:
        return None  # decimal_ns: does not fit int64 ns
    try:
        dec = col.cast(pa.decimal128(19, places))  # 19 digits: the checks above
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
        return None  # '-', '.', '-.': no digits
    words = np.frombuffer(dec.buffers()[1], dtype=np.int64, count=2 * n, offset=16 * dec.offset)
    v, high = words[0::2], words[1::2]
    if not np.array_equal(high, v >> 63):
        return None
    a = np.abs(v)
    if int(a.max()) >= 2 ** 62 or int((a // np.int64(10 ** places)).max()) >= 2 ** 62 // 10 ** places:
        return None
    return v.copy(), digits
