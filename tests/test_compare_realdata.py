"""rotcli.compare's time-offset estimate on real tracks: a known 0.137 s shift is found to
better than a tenth of a sample period.

EST is REF resampled (slerp) on a grid that falls between REF's samples at a chosen phase,
its clock then moved 0.137 s late (EST(t) = REF(t - 0.137)), so the offset to add to EST's
times is -0.137 s.  Files come from ../shared/realdata (ROTCLI_REALDATA chooses another
folder); each test skips when absent.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import rotcli

REAL = Path(os.environ.get("ROTCLI_REALDATA", Path(__file__).resolve().parents[2] / "shared" / "realdata"))
SHIFT = 0.137


def need(name):
    p = REAL / name
    if not p.exists():
        pytest.skip(f"{p} is not here")
    return p


@pytest.mark.parametrize("phase", [0.0013, 0.0043, 0.0071])
def test_tum_shift_found(phase):
    """TUM freiburg1_xyz (3000 rows at 100 Hz, 4-decimal quaternions, a 0.11 s gap), float s.
    Planted: one-step speeds (no smoothing) -> 0.26 of a sample off at phase 0.0071, caught;
    the golden-section refinement left out (the grid's best) -> up to half a sample, caught."""
    a = np.loadtxt(need("tum_freiburg1_xyz-groundtruth.txt"), comments="#")
    t, q = a[:, 0], a[:, [7, 4, 5, 6]]
    step = float(np.median(np.diff(t)))
    grid = np.arange(t[0] + phase, t[-1], step)
    qe = rotcli.resample(t, q, grid, method="slerp")
    found = rotcli.estimate_time_offset(t, q, grid + SHIFT, qe)
    assert abs(found.offset + SHIFT) < 0.1 * step, (found, (found.offset + SHIFT) / step)
    res = rotcli.compare(t, q, grid + SHIFT, qe, estimate_offset=True)
    assert res.time_offset == found.offset and res.offset.correlation > 0.99
    assert res.stats["angle"]["count"] > 2900


@pytest.mark.parametrize("phase_ns", [1_234_567, 3_456_789])
def test_euroc_shift_found_in_ns(phase_ns):
    """EuRoC V102 (2000 rows at 200 Hz with jitter), int64 ns on both sides, against itself
    shifted by 137,000,000 ns.  Planted: EST's origin taken in REF's unit (ns read as s)
    -> no overlap, caught."""
    df = pd.read_csv(need("euroc_V102_groundtruth_first2000.csv"))
    t, q = df.iloc[:, 0].to_numpy(), df.iloc[:, 4:8].to_numpy()
    step = int(np.median(np.diff(t)))
    grid = np.arange(t[0] + phase_ns, t[-1], step)
    qe = rotcli.resample(t, q, grid, method="slerp")
    found = rotcli.estimate_time_offset(t, q, grid + 137_000_000, qe, ref_time_unit="ns", est_time_unit="ns")
    assert abs(found.offset + SHIFT) < 0.1 * step * 1e-9, found
    res = rotcli.compare(t, q, grid + 137_000_000, qe, ref_time_unit="ns", est_time_unit="ns",
                         estimate_offset=True, unit="rad")
    assert res.stats["angle"]["median"] < 1e-3
