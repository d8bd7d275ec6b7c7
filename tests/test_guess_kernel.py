"""rotcli guess on the device (issue 26): kernels/guess.cl evaluates every candidate of a
family on every row in one launch; its fits must be those of the NumPy reference
(rotcli.guessing.gyro.fit_candidate on the same rows, the scipy-written tracks of
tests/guess_util.py), in double and in single precision, and the decision the same.

Agreement measured here (1,500 rows; relative to each fit's residual): double about 1e-14,
single about 5e-6 (the rates in float, the sums in double).  Tolerances: 1e-10 and 1e-4.

Planted bugs these tests caught (each put in, run, taken out):
- the world rate as R^T w_b in guess.cl (``ox - qi.w * tx`` ...): all ten cases of
  test_kernel_fits_equal_the_reference and test_all_rows_on_the_device_same_decision failed.
- quaternions not divided by their largest component on the host (rotcli/guessing/fused.py,
  family): rows 1e20 and 1e-20 times a rotation overflowed and underflowed in single
  precision, and both quaternion cases in single failed.
- the fraction h ignored in fit_family (each gyro sample given the rate of the track row
  before it): the six interleaved cases and test_cli_device_and_numpy_agree failed.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from clirun import run
from guess_util import columns_for, gyro, rotation, written
from rotcli.guessing.gyro import fit_candidate, make_gyro
from rotcli.guessing.ranking import conventions, rank_gyro

N = 1500  # above the 1,024-row chunk floor
T = np.arange(N) * 0.01
TOL = {"double": 1e-10, "single": 1e-4}


@pytest.fixture(scope="module")
def converters():
    from rotcli.conversion.arrays import Converter

    out = {p: Converter(None, p) for p in ("double", "single")}
    if out["double"].choice.is_numpy:
        pytest.skip("no OpenCL device: the NumPy reference is the only path")
    return out


def _track(convention, interleaved):
    """The track's values by column, and the gyro: on the track's rows, or on times between
    them (every gyro sample interpolated) 3.7 ms later, world frame, with bias and noise."""
    cols = columns_for(convention)
    vals = written(rotation(T), convention)
    if convention.startswith("quat"):  # quaternions far from unit size are rotations too
        vals[700] *= 1e20
        vals[701] *= 1e-20
    tg = T + 0.0037 if interleaved else T
    g = gyro(tg, "world", "rad/s", (0.01, -0.02, 0.005), 0.0, 0.01)
    return {c: vals[:, i] for i, c in enumerate(cols)}, cols, make_gyro(tg, g, "k")


CASES = [("quat:xyzw", False, ("unity-to-ros",)), ("quat:wxyz --invert", True, ()),
         ("euler:ZYX:deg", False, ()), ("rotvec", True, ()), ("matrix:col", True, ())]


@pytest.mark.parametrize("precision", ["double", "single"])
@pytest.mark.parametrize("convention,interleaved,presets", CASES, ids=[f"{c}-{i}" for c, i, _ in CASES])
def test_kernel_fits_equal_the_reference(converters, precision, convention, interleaved, presets):
    """Every convention of the family (3 columns: all 50), both frames and units: the
    kernel's residual, bias, scale and rows against fit_candidate on all rows, at offset
    0.013 s where the gyro is between the rows."""
    from rotcli.guessing.fused import device_fits

    values, cols, g = _track(convention, interleaved)
    convs = conventions(values, cols, np.arange(N), axes_presets=presets)
    groups = list(range(len(convs)))
    off = 0.013 if interleaved else 0.0
    got = device_fits(converters[precision], T, values, cols, convs, groups, g, dict.fromkeys(groups, off))
    want = [f for k in groups for f in fit_candidate(k, T, convs[k][1], None, g, off)]
    assert len(got) == len(want) == 4 * len(groups)
    tol = TOL[precision]
    for a, b in zip(got, want):
        assert (a.group, a.frame, a.unit, a.rows, a.offset) == (b.group, b.frame, b.unit, b.rows, b.offset)
        assert b.rows > N - 10
        assert abs(a.residual - b.residual) <= tol * b.residual, (a, b)
        np.testing.assert_allclose(a.bias, b.bias, rtol=0, atol=tol * b.residual)
        assert abs(a.scale - b.scale) <= tol, (a, b)


def test_all_rows_on_the_device_same_decision(converters):
    """More rows than the NumPy path evaluates (max_rows 800 of 1,500): on the device every
    row counts, and the answer is the NumPy path's."""
    values, cols, g = _track("quat:wxyz --invert", True)
    dev = rank_gyro(T, values, cols, g, max_rows=800, converter=converters["double"])
    ref = rank_gyro(T, values, cols, g, max_rows=800)
    assert dev.rows == N and ref.rows == 800
    assert dev.decided and ref.decided
    assert dev.winner.options == ref.winner.options == ["-c", ",".join(cols), "--from", "quat:wxyz", "--invert"]
    assert (dev.winner.frame, dev.winner.unit) == (ref.winner.frame, ref.winner.unit) == ("world", "rad/s")


def test_cli_device_and_numpy_agree(tmp_path):
    """Through the CLI, Euler angles above the chunk floor with --estimate-offset: the device
    (the offsets searched on the evaluation rows, then every fit on the device) and
    --device numpy give the same answer, residual and offset."""
    e = written(rotation(T), "euler:ZYX:deg")
    g = gyro(T, "body", "deg/s", (0.5, -1.0, 0.25), 0.02, 0.5, seed=5)
    path = tmp_path / "imu.csv"
    pd.DataFrame({"time": T, "yaw": e[:, 0], "pitch": e[:, 1], "roll": e[:, 2],
                  "gx": g[:, 0], "gy": g[:, 1], "gz": g[:, 2]}).to_csv(path, index=False)
    base = ["guess", str(path), "-c", "yaw,pitch,roll", "--gyro", "gx,gy,gz", "--estimate-offset", "--json", "-q"]
    dev, ref = run(base), run(base + ["--device", "numpy"])
    assert dev.code == 0 and ref.code == 0, dev.err + ref.err
    a, b = json.loads(dev.out), json.loads(ref.out)
    assert a["decided"] and a["options"] == b["options"] == ["-c", "yaw,pitch,roll", "--from", "euler:ZYX:deg"]
    assert (a["frame"], a["gyro_unit"]) == (b["frame"], b["gyro_unit"]) == ("body", "deg/s")
    assert abs(a["offset_s"] - 0.02) <= 0.001 and a["offset_s"] == b["offset_s"]
    assert abs(a["residual"] - b["residual"]) <= 1e-10 * b["residual"]
