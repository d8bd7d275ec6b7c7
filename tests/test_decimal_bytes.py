"""rotcli.io.decimalbytes.plain_decimal_ns: the one-pass reading of plain decimal time text
(issue 24's speed) gives decimal_ns's answer, against Python's Decimal and the general path."""

from __future__ import annotations

from decimal import Decimal

import numpy as np
import pyarrow as pa
import pytest

from rotcli.io.decimalbytes import plain_decimal_ns
from rotcli.io.timetext import PLACES, decimal_ns

UNITS = ("s", "ms", "us", "ns")


def _cell(rng) -> str:
    """Mostly plain decimals; sometimes a sign, blanks, an exponent, no digits, long wholes."""
    r = rng.random()
    whole = "".join(str(d) for d in rng.integers(0, 10, int(rng.integers(0, 12))))
    frac = "".join(str(d) for d in rng.integers(0, 10, int(rng.integers(0, 11))))
    text = whole + ("." + frac if rng.random() < 0.8 else "")
    if r < 0.15:
        text = "-" + text
    elif r < 0.17:
        text = "+" + text
    elif r < 0.19:
        text = " " + text + " "
    elif r < 0.2:
        text = text + "e1"
    elif r < 0.21:
        text = rng.choice(["-", ".", "-.", "", "1-2", "1.2.3", "nan", "0x1"])
    elif r < 0.22:
        text = "9" * int(rng.integers(10, 21)) + ".5"
    return text


def _oracle(cells, unit):
    """decimal_ns's documented answer from Decimal: None unless every cell is a plain decimal
    (sign, digits, at most one point) and one has a point; values rounded half to even."""
    import re

    places = 9 - PLACES[unit]
    plain = re.compile(r"^\s*[-+]?([0-9]+\.?[0-9]*|\.[0-9]+)\s*$")
    if not cells or not all(plain.match(c) for c in cells) or not any("." in c for c in cells):
        return None
    wholes = [c.strip().lstrip("+-").split(".")[0] or "0" for c in cells]
    if max(len(w) for w in wholes) > 19 - places or max(int(w) for w in wholes) >= 2 ** 62 // 10 ** places:
        return None  # beyond int64 ns
    vals = [int((Decimal(c.strip()) * 10 ** places).to_integral_value()) for c in cells]
    if any(abs(v) >= 2 ** 62 for v in vals):
        return None
    digits = max(len(c.strip().split(".")[1]) if "." in c else 0 for c in cells)
    return vals, digits


def _general(col, unit):
    """decimal_ns with the one-pass reading turned off."""
    import rotcli.io.decimalbytes as db

    orig = db.plain_decimal_ns
    db.plain_decimal_ns = lambda *a: None
    try:
        return decimal_ns(col, unit)
    finally:
        db.plain_decimal_ns = orig


def test_plain_decimal_text_matches_decimal_and_the_general_path():
    """400 random columns of plain and not-so-plain time text, sliced (Arrow offsets), in each
    unit: plain_decimal_ns is either None or decimal_ns's exact answer (values and digits),
    and decimal_ns is the Decimal oracle.  Planted bug: the fraction digits counted one too
    many (from the point itself) fails here."""
    rng = np.random.default_rng(24)
    fast_used = 0
    for k in range(400):
        n = int(rng.integers(1, 12))
        plain = rng.random() < 0.6
        cells = [_cell(rng) if not plain else
                 f"{'-' if rng.random() < 0.2 else ''}{rng.integers(0, 10**6)}.{rng.integers(0, 10**5):05d}"[
                     : int(rng.integers(3, 16))] for _ in range(n)]
        lead = int(rng.integers(0, 3))
        arr = pa.array(["x"] * lead + cells).slice(lead)
        unit = UNITS[k % 4]
        want = _oracle(cells, unit)
        got = decimal_ns(arr, unit)
        general = _general(arr, unit)
        fast = plain_decimal_ns(arr, 9 - PLACES[unit])
        if want is None:
            assert got is None and general is None, (cells, unit)
            assert fast is None, (cells, unit)
            continue
        assert got is not None and got[0].tolist() == want[0] and got[1] == want[1], (cells, unit, got, want)
        assert general[0].tolist() == want[0] and general[1] == want[1]
        if fast is not None:
            fast_used += 1
            assert fast[0].tolist() == want[0] and fast[1] == want[1] and fast[0].dtype == np.int64
    assert fast_used > 100  # the plain columns take the one pass


@pytest.mark.parametrize("cells, why", [
    (["1.5", "1.2.3"], "two points"), (["1.5", "1-2"], "inner minus"), (["1.5", "-"], "no digits"),
    (["1.5", ""], "empty"), (["1.5", " 2.5"], "blank"), (["1.5", "+2.5"], "plus"), (["1.5", "1e3"], "exponent"),
    (["1.0000000001"], "finer than a ns"), (["12345678901.5"], "whole seconds beyond int64 ns"),
    (["1", "2"], "no point"), (["4611686018.5"], "2**62 ns"),
])
def test_not_plain_text_goes_the_general_way(cells, why):
    """Each form the one pass does not take returns None (decimal_ns decides it).  Planted bug:
    the byte check dropped (Arrow's cast reads '1e3') fails the exponent case."""
    assert plain_decimal_ns(pa.array(cells), 9) is None, why


def test_epoch_nanoseconds_and_negative_zero():
    got = plain_decimal_ns(pa.array(["1403715524.907143168", "-0.0", "-.5", "5."]), 9)
    assert got[0].tolist() == [1403715524907143168, 0, -500000000, 5000000000] and got[1] == 9


def test_the_double_path_and_the_exact_cast_meet_at_2_49_units():
    """Below 2**49 units the value is the rounded double of the text, above it Arrow's exact
    decimal cast: around that bound, at epoch magnitudes with nine decimals, and at 16-19
    significant digits, every value is Decimal's.  Planted bugs: the bound at 2**62 (the
    double path for epoch ns) and at 2**53 (3-6% of the values at 2**51-2**53 units are a
    unit off) fail here."""
    rng = np.random.default_rng(49)
    near = []
    for k in range(-2000, 2000, 7):  # N = 2**49 + k units of 1e-9 s, and its negative
        n = 2 ** 49 + k
        near += [f"{n // 10**9}.{n % 10**9:09d}", f"-{n // 10**9}.{n % 10**9:09d}"]
    nine = [f"{w}.{f:09d}" for w, f in zip(rng.integers(10**9, 4 * 10**9, 2000), rng.integers(0, 10**9, 2000))]
    mid = [f"{w}.{f:09d}" for w, f in zip(rng.integers(2_251_800, 8_000_000, 2000), rng.integers(0, 10**9, 2000))]
    six = [f"{w}.{f:06d}" for w, f in zip(rng.integers(10**8, 10**10 - 1, 2000), rng.integers(0, 10**6, 2000))]
    for unit, columns in (("s", (near, nine, mid, six)), ("ms", (six,))):
        for cells in columns:
            want = _oracle(cells, unit)
            got = plain_decimal_ns(pa.array(cells), 9 - PLACES[unit])
            if want is None:
                assert got is None
                continue
            assert got is not None and got[0].tolist() == want[0] and got[1] == want[1]
