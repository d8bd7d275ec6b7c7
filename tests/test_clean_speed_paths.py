"""The fast paths of issue #27's speed work (rotcli/clean, kernels/clean.cl), each against an
independent oracle on inputs above the 1,024-row chunk floor."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import rotcli
from clean_util import angle_between, wander

RNG = np.random.default_rng(2027)


def _scipy_box(q, i, size):
    lo, hi = max(i - (size - 1) // 2, 0), min(i + size // 2 + 1, len(q))
    ok = np.all(np.isfinite(q[lo:hi]), axis=1)
    return Rotation.from_quat(q[lo:hi][ok], scalar_first=True).mean().as_quat(scalar_first=True)


@pytest.mark.parametrize("step, size", [(0.01, 5), (0.3, 25), (1.5, 7)])
def test_device_power_iteration_is_numpys_and_scipys(step, size):
    """kernels/clean.cl's window_means runs the power iteration of clean/common.py on the
    device: narrow windows (all rows converge there), wide ones and nearly uniform ones (rows
    the trace bound does not accept go to eigh on the host).  Box means: byte-identical to the
    NumPy path, and scipy's Rotation.mean to 1e-12 rad, on 1,500 rows with NaN rows.
    Planted bugs caught (the bytes differ): 7 steps instead of 8 in the kernel; every row
    accepted as done (no trace bound in the kernel)."""
    from conftest import get_converter

    conv = get_converter("opencl", "double")
    n = 1500
    t = np.arange(n) * 0.01
    q = wander(n, RNG, step=step)
    q[RNG.choice(n, 20, replace=False)] = np.nan
    ref = rotcli.moving_mean(t, q, "mean", size)
    got = rotcli.moving_mean(t, q, "mean", size, converter=conv)
    assert got.tobytes() == ref.tobytes()
    some = np.arange(0, n, 11)
    sc = np.array([_scipy_box(q, i, size) for i in some])
    assert angle_between(sc, got[some]).max() < 1e-12
