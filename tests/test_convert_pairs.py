"""Every ordered pair of the 59 specs against scipy, on OpenCL and on the NumPy reference.

One test per (backend, precision, output spec) converts the ~200 random rotations from
all 59 source specs; the scipy oracle (input values, expected Euler angles) is computed
once per spec and reads the outputs of all sources in one call.  Failures are collected
per pair, so one run names every pair that is wrong.
"""

from __future__ import annotations

import warnings
from functools import lru_cache

import numpy as np
import pytest

import oracle
from conftest import DTYPE, TOL, get_converter
from rotcli.specs import all_specs

SPECS = all_specs()
IDS = [s.text for s in SPECS]
N = 200
ROT = oracle.random_rotations(N, seed=20240611)


def test_there_are_59_distinct_specs():
    assert len(SPECS) == 59 == len(set(SPECS))
    assert sum(s.kind == "euler" for s in SPECS) == 48


@lru_cache(maxsize=None)
def _input(spec):
    """The random rotations written in ``spec`` by scipy (float64, read-only)."""
    a = oracle.to_values(spec, ROT)
    a.setflags(write=False)
    return a


@lru_cache(maxsize=None)
def _scipy_out(spec):
    a = oracle.to_values(spec, ROT)
    a.setflags(write=False)
    return a


def check_output(conv, dst, outs, statuses, problems, values_tol=None):
    """Append a line to ``problems`` for every source whose output in ``dst`` is wrong.

    ``outs``/``statuses``: per source spec (in SPECS order), that source's conversion of
    the N random rotations to ``dst``.  The oracle reads all of them in one call.
    """
    shapes_ok = [o.shape == (N, dst.ncols) and o.dtype == conv.dtype for o in outs]
    for src, ok in zip(SPECS, shapes_ok):
        if not ok:
            problems.append(f"{src.text} -> {dst.text}: wrong shape/dtype")
    if not all(shapes_ok):
        return
    out = np.concatenate(outs).astype(np.float64)
    status = np.concatenate(statuses)
    flagged = (status != 0) | ~np.all(np.isfinite(out), axis=1)
    err = np.full(len(out), np.inf)
    ok = ~flagged
    err[ok] = oracle.angle_between(oracle.from_values(dst, out[ok]), ROT_ALL[np.flatnonzero(ok)])
    err = err.reshape(len(SPECS), N)
    vals_bad = np.zeros(len(SPECS), dtype=bool)
    range_bad = np.zeros(len(SPECS), dtype=bool)
    if dst.kind == "euler":
        lo, hi = oracle.euler_bounds(dst)
        rad = np.radians(out) if dst.degrees else out
        r = ((np.abs(rad[:, 0]) > np.pi) | (np.abs(rad[:, 2]) > np.pi) | (rad[:, 1] < lo) | (rad[:, 1] > hi))
        range_bad = r.reshape(len(SPECS), N).any(axis=1)
        if values_tol is not None:
            # Euler values (not just the rotation) equal scipy's as_euler
            d = np.abs(out - np.tile(_scipy_out(dst), (len(SPECS), 1))).max(axis=1)
            vals_bad = (d > values_tol).reshape(len(SPECS), N).any(axis=1)
            dmax = d.reshape(len(SPECS), N).max(axis=1)
    for i, src in enumerate(SPECS):
        name = f"{src.text} -> {dst.text}"
        if err[i].max() > TOL[conv.precision]:
            worst = err[i].max()
            what = "rows flagged invalid or non-finite" if np.isinf(worst) else f"angular error {worst:.3g} rad"
            problems.append(f"{name}: {what} (row {int(err[i].argmax())})")
        if range_bad[i]:
            problems.append(f"{name}: Euler angles outside scipy's ranges")
        if vals_bad[i]:
            problems.append(f"{name}: Euler values differ from scipy's as_euler by {dmax[i]:.3g}")


ROT_ALL = oracle.Rotation.concatenate([ROT] * len(SPECS))

# Each output spec's tests (its four backend/precision conversions against scipy, then
# OpenCL against NumPy in both precisions) are one xdist group: one worker runs them one
# after the other, and the comparison reads the conversions the scipy tests made
# (_converted) instead of converting the 59 sources again.  Without xdist (-n 0) the
# scipy tests of every spec run first and the comparison converts again.
DSTS = [pytest.param(s, id=s.text, marks=pytest.mark.xdist_group(f"pairs to {s.text}")) for s in SPECS]


@lru_cache(maxsize=8)
def _converted(backend, precision, dst):
    """(values, status) of every source in SPECS order converted to ``dst`` (read-only)."""
    conv = get_converter(backend, precision)
    out = []
    for src in SPECS:
        r = conv.convert_array(_input(src).astype(DTYPE[precision]), src, dst)
        r.values.setflags(write=False)
        r.status.setflags(write=False)
        out.append((r.values, r.status))
    return tuple(out)


@pytest.mark.parametrize("dst", DSTS)
@pytest.mark.parametrize(
    "backend,precision",
    [("opencl", "double"), ("opencl", "single"), ("numpy", "double"), ("numpy", "single")],
    ids=["opencl-double", "opencl-single", "numpy-double", "numpy-single"],
)
def test_every_source_against_scipy(backend, precision, dst):
    """All 59 sources -> ``dst``: the rotation within 1e-12 rad (double) / 1e-5 (single)
    of scipy's; Euler output in scipy's ranges and, in double, equal to scipy's as_euler
    within 1e-9 rad (room for the conditioning of near-gimbal rows)."""
    conv = get_converter(backend, precision)
    results = _converted(backend, precision, dst)
    problems: list[str] = []
    vt = None
    if precision == "double":
        vt = 1e-9 * (180 / np.pi if dst.degrees else 1.0)
    check_output(conv, dst, [v for v, _ in results], [st for _, st in results], problems, values_tol=vt)
    assert not problems, f"{len(problems)} bad pair(s) to {dst.text}:\n" + "\n".join(problems)


@pytest.mark.parametrize("dst", DSTS)
@pytest.mark.parametrize("precision", ["double", "single"])
def test_opencl_matches_numpy_reference(precision, dst):
    get_converter("opencl", precision)  # the skip where there is no OpenCL device
    problems: list[str] = []
    v1, v2, s1, s2 = [], [], [], []
    for (val1, st1), (val2, st2) in zip(_converted("opencl", precision, dst), _converted("numpy", precision, dst)):
        v1.append(val1.astype(np.float64))
        v2.append(val2.astype(np.float64))
        s1.append(st1)
        s2.append(st2)
    v1, v2 = np.concatenate(v1), np.concatenate(v2)
    same_status = (np.concatenate(s1) == np.concatenate(s2)).reshape(len(SPECS), N).all(axis=1)
    err = oracle.angle_between(oracle.from_values(dst, v1), oracle.from_values(dst, v2))
    err = err.reshape(len(SPECS), N).max(axis=1)
    rel = (np.abs(v1 - v2) / np.maximum(1.0, np.abs(v2))).max(axis=1).reshape(len(SPECS), N).max(axis=1)
    vtol = (1e-10 if precision == "double" else 2e-4) * (180 / np.pi if dst.degrees else 1.0)
    for i, src in enumerate(SPECS):
        name = f"{src.text} -> {dst.text}"
        if not same_status[i]:
            problems.append(f"{name}: status differs")
        if err[i] > TOL[precision]:
            problems.append(f"{name}: OpenCL and NumPy differ by {err[i]:.3g} rad")
        if rel[i] > vtol:
            problems.append(f"{name}: values differ by {rel[i]:.3g} (relative)")
    assert not problems, f"{len(problems)} pair(s) to {dst.text} disagree:\n" + "\n".join(problems)


def test_scipy_oracle_round_trips():
    """The oracle itself: every spec written and read back by scipy is the same rotation."""
    for spec in SPECS:
        err = oracle.angular_error(spec, _input(spec), ROT)
        assert err.max() < 1e-14, spec.text
