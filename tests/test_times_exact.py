"""Decimal time text is read exactly (issue 32): TUM's ``1403715524.907143168`` s is int64 ns
1403715524907143168, not the nearest double (168 ns early), in resample's grid, its
interpolation and every output layout.  Oracles: Python integers and numpy on the exact ns.

Planted bug that these catch: reading the time column as float64 seconds (resample's
``infer_types`` before the time was chosen, as before the fix) starts the grid at ...907143000.
"""

from __future__ import annotations

import os
from fractions import Fraction
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest

from clirun import run
from rotcli.io.timetext import decimal_ns, ns_decimal_text

HERE = Path(__file__).parent
REAL = Path(os.environ.get("ROTCLI_REALDATA", HERE.parents[1] / "shared" / "realdata"))
T0 = 1403715524907143168


def _tum(path, n=2000, seed=3):
    """TUM lines with 9-decimal times (uneven steps), unit quaternions, positions."""
    rng = np.random.default_rng(seed)
    ns = T0 + np.cumsum(np.r_[0, 5_000_000 + rng.integers(-977, 978, n - 1)])
    q = rng.normal(size=(n, 4)) * 0.02 + [0.0, 0.0, 0.0, 1.0]
    q /= np.linalg.norm(q, axis=1)[:, None]
    pos = np.cumsum(rng.normal(scale=0.01, size=(n, 3)), axis=0)
    lines = ["# timestamp tx ty tz qx qy qz qw"]
    for i in range(n):
        s = f"{ns[i] // 10**9}.{ns[i] % 10**9:09d}"
        lines.append(" ".join([s] + [repr(float(v)) for v in pos[i]] + [repr(float(v)) for v in q[i]]))
    Path(path).write_text("\n".join(lines) + "\n")
    return ns, pos


def _euroc_lines(text):
    rows = [ln.split(",") for ln in text.splitlines()[1:] if ln]
    return np.array([int(r[0]) for r in rows]), np.array([[float(v) for v in r[1:4]] for r in rows])


def test_tum_to_euroc_resample_starts_at_the_exact_ns_and_interpolates_on_them(tmp_path):
    ns, pos = _tum(tmp_path / "gt.tum.txt")
    r = run(["resample", str(tmp_path / "gt.tum.txt"), "--input-format", "tum", "--rate", "20",
             "--output-format", "euroc", "-q"])
    assert r.code == 0, r.err
    t, p = _euroc_lines(r.text)
    assert t[0] == T0 == 1403715524907143168
    want = T0 + 50_000_000 * np.arange(len(t))
    assert np.array_equal(t, want) and want[-1] <= ns[-1] < want[-1] + 50_000_000
    # oracle: linear interpolation on the exact ns (the fraction from integers)
    i = np.clip(np.searchsorted(ns, want, side="right") - 1, 0, len(ns) - 2)
    f = np.array([float(Fraction(int(a - ns[k]), int(ns[k + 1] - ns[k]))) for a, k in zip(want, i)])
    oracle = pos[i] + f[:, None] * (pos[i + 1] - pos[i])
    np.testing.assert_allclose(p, oracle, rtol=0, atol=1e-15)


def test_tum_output_and_csv_keep_the_exact_decimal_text(tmp_path):
    _tum(tmp_path / "gt.tum.txt")
    for fmt in ("tum", "csv"):
        r = run(["resample", str(tmp_path / "gt.tum.txt"), "--input-format", "tum", "--step", "0.0125",
                 "--output-format", fmt, "-q"])
        assert r.code == 0, r.err
        rows = [ln.replace(",", " ").split() for ln in r.text.splitlines() if ln and not ln.startswith(("#", "t"))]
        times = [row[0] for row in rows[:3]]
        assert times == ["1403715524.907143168", "1403715524.919643168", "1403715524.932143168"], fmt


def test_start_in_seconds_lands_on_its_ns(tmp_path):
    _tum(tmp_path / "gt.tum.txt")
    r = run(["resample", str(tmp_path / "gt.tum.txt"), "--input-format", "tum", "--rate", "10",
             "--start", "1403715525.000000001", "--output-format", "euroc", "-q"])
    assert r.code == 0, r.err
    t, _ = _euroc_lines(r.text)
    assert t[0] == 1403715525000000001 and t[1] == 1403715525100000001


def test_more_than_nine_decimals_round_half_to_even():
    """Finer than 1 ns: the nearest ns, ties to even (docs/resampling.md)."""
    cells = ["1.0000000005", "1.0000000015", "1.00000000250000001", "-2.5000000005", "7.1234567894999"]
    v, digits = decimal_ns(pa.array(cells), "s")
    assert v.tolist() == [1000000000, 1000000002, 1000000003, -2500000000, 7123456789]
    assert digits == 17
    assert decimal_ns(pa.array(["12.3456789", "13"]), "ms")[0].tolist() == [12345679, 13000000]
    assert ns_decimal_text(np.array([T0, -5]), "s", 3).to_pylist() == ["1403715524.907143168", "-0.000000005"]
    assert decimal_ns(pa.array(["0.01", "0.02"]), "s", inexact_only=True) is None  # a double holds these


def test_a_tum_round_trip_of_euroc_resamples_to_the_euroc_times(tmp_path):
    src = REAL / "euroc_V102_groundtruth_first2000.csv"
    if not src.exists():
        pytest.skip(f"{src} is absent")
    tum = tmp_path / "gt.tum.txt"
    r = run(["convert", str(src), "--input-format", "euroc", "--output-format", "tum", "-o", str(tum), "-q"])
    assert r.code == 0, r.err
    outs = []
    for path, fmt in ((src, "euroc"), (tum, "tum")):
        r = run(["resample", str(path), "--input-format", fmt, "--rate", "20", "--output-format", "euroc", "-q"])
        assert r.code == 0, r.err
        outs.append(_euroc_lines(r.text))
    (t1, p1), (t2, p2) = outs
    assert t1[0] == 1403715524907143168 and len(t1) == len(t2) == 200
    assert np.array_equal(t1, t2)
    assert np.array_equal(p1, p2)  # the same text positions, the same exact fractions


def test_digits_finer_than_a_ns_round_half_to_even_like_decimal():
    """decimal_ns rounds digits below 1 ns half to even, vectorised (it was a Python loop over
    Decimals: 0.5 s a 262,144-row batch); the oracle is Decimal's ROUND_HALF_EVEN on the same
    text.  Planted bug: ties rounded up (the parity term dropped) fails the '...5' cells."""
    from decimal import ROUND_HALF_EVEN, Decimal

    import pyarrow as pa

    from rotcli.io.timetext import decimal_ns

    rng = np.random.default_rng(9)
    cells = []
    for k in range(3000):
        frac = "".join(str(d) for d in rng.integers(0, 10, int(rng.integers(10, 19))))
        if k % 3 == 0:
            frac = frac[:9] + "5" + "0" * int(rng.integers(0, 4))  # exact ties
        if k % 17 == 0:
            frac = "999999999" + "6"  # carries into the whole seconds
        cells.append(f"{'-' if k % 5 == 0 else ''}{rng.integers(0, 10**9)}.{frac}")
    for unit, places in (("s", 9), ("ms", 6)):
        got, digits = decimal_ns(pa.array(cells), unit)
        want = [int((Decimal(c) * 10 ** places).to_integral_value(ROUND_HALF_EVEN)) for c in cells]
        assert got.tolist() == want and digits == max(len(c.split(".")[1]) for c in cells)
