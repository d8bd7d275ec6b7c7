"""kernels/compare.cl (rotcli.engine.compare) against its NumPy reference
(rotcli.reference.compare) and scipy: EST slerped at REF's times, A . EST . B, the error
rotations and angles, on 3000 rows (uneven key steps, REF times on keys and between them),
in double (1e-12 rad) and single (1e-5 rad) precision; and `rotcli compare --device` giving
the numbers of `--device numpy`.  Skipped without an OpenCL device."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as R
from scipy.spatial.transform import Slerp

import oracle
from clirun import run

N = 3000


def _ctx(precision):
    from rotcli.engine.device import list_devices
    from rotcli.conversion.arrays import Converter

    if not any(d.default for d in list_devices()):
        pytest.skip("no OpenCL device on this machine")
    ctx = Converter(None, precision)._ctx
    if ctx is None:
        pytest.skip("no OpenCL context")
    return ctx


@pytest.fixture(scope="module")
def track():
    from rotcli.reference.resample import align_keys

    rng = np.random.default_rng(250)
    kt = 1.7e3 + np.cumsum(rng.uniform(0.004, 0.016, N))  # seconds from REF's first time, long track
    kr = R.from_rotvec(np.cumsum(rng.normal(scale=0.05, size=(N, 3)), axis=0))
    kq = align_keys(kr.as_quat(scalar_first=True) * np.where(rng.random(N) < 0.3, -1, 1)[:, None])
    tau = np.sort(np.concatenate([rng.uniform(kt[0], kt[-1], N - 300), kt[::10]]))
    rr = R.from_rotvec(rng.normal(size=(tau.size, 3)))
    a = R.from_rotvec([0.3, -0.2, 0.1])
    b = R.from_rotvec([-0.1, 0.5, 0.2])
    return kt, kq, kr, tau, rr, a, b


def _angle(q1, q2):
    return oracle.quat_angle(q1, q2)  # sign-aware: q and -q are one rotation


@pytest.mark.parametrize("precision,tol", [("double", 1e-12), ("single", 1e-5)])
@pytest.mark.parametrize("world", [False, True])
def test_kernel_matches_reference_and_scipy(track, precision, tol, world):
    """Planted: the kernel's slerp fraction from the key after (t_k+1 - tau) / dt -> 0.05 rad off,
    caught; the world error REF^-1 . EST in the kernel -> caught (world)."""
    from rotcli.engine.compare import sync_errors_cl
    from rotcli.reference.compare import sync_errors

    kt, kq, kr, tau, rr, a, b = track
    ctx = _ctx(precision)
    qa, qb = a.as_quat(scalar_first=True), b.as_quat(scalar_first=True)
    rq = rr.as_quat(scalar_first=True)
    est, err, ang = sync_errors_cl(ctx, kt, kq, tau, rq, world, qa, qb)
    e0, r0, g0 = sync_errors(kt, kq, tau, rq, world, qa, qb)
    assert est.dtype == np.float64 and est.shape == (tau.size, 4)
    assert _angle(est, e0).max() <= tol and _angle(err, r0).max() <= tol
    np.testing.assert_allclose(ang, g0, rtol=0, atol=tol)
    se = a * Slerp(kt, kr)(tau) * b  # scipy, independently
    want = se * rr.inv() if world else rr.inv() * se
    assert _angle(est, se.as_quat(scalar_first=True)).max() <= tol
    np.testing.assert_allclose(ang, want.magnitude(), rtol=0, atol=tol)


def test_cli_device_matches_numpy(tmp_path):
    """`rotcli compare --device cpu` (the kernel, forced past the small-job rule) and
    `--device numpy` agree to 1e-10 deg on every statistic, with --align both and Euler errors."""
    _ctx("double")
    rng = np.random.default_rng(9)
    t = np.arange(2000) * 0.01
    qr = R.from_rotvec(np.cumsum(rng.normal(scale=0.03, size=(2000, 3)), axis=0))
    te = t + 0.0043
    qe = R.from_rotvec([0.2, 0.1, -0.3]) * qr * R.from_rotvec(rng.normal(scale=0.01, size=(2000, 3)))
    for name, tt, q in (("r.csv", t, qr), ("e.csv", te, qe)):
        np.savetxt(tmp_path / name, np.hstack([tt[:, None], q.as_quat(scalar_first=True)]), delimiter=",",
                   header="t,qw,qx,qy,qz", comments="", fmt="%.17g")
    outs = {}
    for dev in ("numpy", "cpu"):
        res = run(["compare", tmp_path / "r.csv", tmp_path / "e.csv", "--align", "both", "--axes-error", "ZYX",
                   "--delta", "0.5s", "--json", "-q", "--device", dev, "--precision", "double"])
        assert res.code == 0, res.err
        outs[dev] = json.loads(res.text)["groups"][0]["stats"]
    for col, st in outs["numpy"].items():
        for k in ("rmse", "mean", "median", "max", "p95"):
            assert abs(outs["cpu"][col][k] - st[k]) <= 1e-10, (col, k, outs["cpu"][col][k], st[k])
        assert outs["cpu"][col]["count"] == st["count"]
