"""rotcli guess, the slow part (issue 26): every candidate convention with an offset, and a
sweep of motion amplitudes and noise levels in which a decided answer is never wrong and a
motion under the noise is never decided (run with --runslow)."""

from __future__ import annotations

import numpy as np
import pytest

from guess_util import CONVENTIONS, columns_for, expected_options, gyro, rotation, written
from rotcli.guessing.gyro import make_gyro
from rotcli.guessing.ranking import rank_gyro

T = np.arange(1200) * 0.01
CASES = [(c, ("body", "world")[i % 2], ("rad/s", "deg/s")[(i // 2) % 2]) for i, c in enumerate(CONVENTIONS)]


def _rank(convention, frame, unit, t, *, amp=1.0, noise=0.01, bias=(0.0, 0.0, 0.0), offset=0.0, seed=0, **kw):
    vals = written(rotation(t, amp), convention)
    cols = columns_for(convention)
    g = gyro(t, frame, unit, bias, offset, noise, amp, seed)
    return rank_gyro(t, {c: vals[:, i] for i, c in enumerate(cols)}, cols, make_gyro(t, g, "sweep"), **kw), cols


@pytest.mark.slow
@pytest.mark.parametrize("convention,frame,unit", CASES, ids=["-".join(c) for c in CASES])
def test_every_convention_with_offset(convention, frame, unit):
    """Each of the 56 conventions: found with frame, unit, bias and a 0.02 s offset."""
    s = 1.0 if unit == "rad/s" else 180 / np.pi
    bias = np.array([-0.02, 0.04, 0.01]) * s
    rk, cols = _rank(convention, frame, unit, T, noise=0.02 * s, bias=bias, offset=0.02, estimate_offset=True,
                     seed=len(convention))
    w = rk.winner
    assert rk.decided, rk.reason
    assert w.options == expected_options(convention, cols) and (w.frame, w.unit) == (frame, unit)
    assert abs(w.offset - 0.02) <= 0.001
    np.testing.assert_allclose(w.bias, bias, rtol=0, atol=5 * 0.02 * s / np.sqrt(T.shape[0]))


SWEEP = [(c, a, n) for c in ("quat:xyzw", "euler:ZYX:deg", "euler:xyz", "matrix:col")
         for a in (0.001, 0.01, 0.05, 0.2, 1.0) for n in (0.001, 0.01, 0.1, 1.0)]


@pytest.mark.slow
@pytest.mark.parametrize("convention,amp,noise", SWEEP, ids=[f"{c}-{a}-{n}" for c, a, n in SWEEP])
def test_sweep_never_wrong(convention, amp, noise):
    """Decided answers are right at every amplitude and noise; a motion whose rate stays well
    under the noise (peak rate about 2.5 amp rad/s, below noise / 4) is undecided."""
    rk, cols = _rank(convention, "body", "rad/s", T[:600], amp=amp, noise=noise, seed=int(amp * 1e3 + noise * 1e4))
    if rk.decided:
        assert rk.winner.options == expected_options(convention, cols)
        assert (rk.winner.frame, rk.winner.unit) == ("body", "rad/s")
    if 2.5 * amp < noise / 4:
        assert not rk.decided, rk.reason
    if amp >= 0.2 and noise <= 0.01:
        assert rk.decided, rk.reason
