"""The output grid of --rate/--step (rotcli.timebase.time_base, made in place since #29)
against exact rational arithmetic: every float sample is the double nearest to
start + k * dt (Python's float(Fraction) rounds correctly), the last one clamped to the
end; every integer sample is start + round-half-up(k * dt), exactly."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from rotcli.timebase import time_base

N = 1500  # samples: above the 1,024-row chunk floor


def _float_oracle(start: str, end: str, dt: Fraction, k0: int, k1: int) -> list[float]:
    s, e = Fraction(start), Fraction(end)
    return [min(float(s + k * dt), float(e)) for k in range(k0, k1)]


@pytest.mark.parametrize("start,rate,step,part", [
    ("0.3", "59.94", None, None),
    ("1403715273.262", "200", None, (700, 1400)),
    ("-12.5", None, "0.0125", None),
    ("7", None, "0.1", (3, N)),
])
def test_float_grid_is_the_nearest_double_of_each_exact_sample(start, rate, step, part):
    """Planted bug: dividing by c as a multiplication by 1/c (`grid *= 1.0 / c`) fails this."""
    dt = 1 / Fraction(rate) if rate is not None else Fraction(step)
    end = f"{float(Fraction(start) + (N - 1) * dt + dt / 3):.6f}"  # off the grid: the last sample inside
    got = time_base(float(start), float(end), rate=rate, step=step, start=start, end=end, part=part)
    k0, k1 = part if part is not None else (0, N)
    want = _float_oracle(start, end, dt, k0, k1)
    assert got.dtype == np.float64 and len(got) == len(want) and (part is not None or len(got) == N)
    assert got.tolist() == want


@pytest.mark.parametrize("rate,unit,dtype", [("59.94", "ns", np.int64), ("3", "ns", "datetime64[ns]"),
                                              ("1000", "us", np.int64)])
def test_integer_grid_rounds_each_sample_half_up_exactly(rate, unit, dtype):
    """Planted bug: `out //= den` for `out //= 2 * den` (or the origin added before the
    division) fails this."""
    per_s = {"ns": 10**9, "us": 10**6}[unit]
    dt = Fraction(per_s) / Fraction(rate)
    s0 = 1_403_715_273_262_142_976 // (10**9 // per_s)
    end = s0 + math.ceil((N - 1) * dt)
    got = time_base(s0, end, rate=rate, time_unit=unit, dtype=dtype)
    want = [s0 + math.floor(k * dt + Fraction(1, 2)) for k in range(N)]
    assert got.dtype == np.dtype(dtype) and len(got) == N
    assert got.view(np.int64).tolist() == want
