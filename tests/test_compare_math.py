"""rotcli.compare's math against scipy, written independently here (docs/compare.md).

Random tracks of 3000-5000 rows (above the 1,024-row chunk floor, although compare does
not chunk).  Each test names in its docstring the bug planted to show it fails.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize, minimize_scalar
from scipy.spatial.transform import Rotation, Slerp

import rotcli
from rotcli.errors import RotcliError, RotcliUsageError

N = 3000


def track(n=N, seed=0, step=0.01, jitter=0.0):
    """(times s, quats wxyz) of a smooth random motion, with uneven steps if ``jitter``."""
    rng = np.random.default_rng(seed)
    dt = step * (1 + jitter * rng.uniform(-1, 1, n))
    t = np.concatenate([[0.0], np.cumsum(dt[1:])]) + 10.0
    f = rng.uniform(0.05, 0.8, size=(4, 3))
    ph = rng.uniform(0, 2 * np.pi, size=(4, 3))
    amp = rng.uniform(0.3, 1.2, size=(4, 3))
    rv = np.sum(amp * np.sin(2 * np.pi * f * (t - t[0])[:, None, None] + ph), axis=1)
    return t, Rotation.from_rotvec(rv).as_quat(scalar_first=True)


def noisy(q, deg, seed):
    rng = np.random.default_rng(seed)
    return (Rotation.from_quat(q, scalar_first=True)
            * Rotation.from_rotvec(rng.normal(scale=np.radians(deg), size=(len(q), 3)))).as_quat(scalar_first=True)


def R(q):
    return Rotation.from_quat(q, scalar_first=True)


def ang(a, b):
    """Angle between rotations (scipy), radians."""
    return (R(a).inv() * R(b)).magnitude()


# --------------------------------------------------------------------------- per-row errors


@pytest.mark.parametrize("frame", ["body", "world"])
@pytest.mark.parametrize("seq", ["ZYX", "xyz", "ZYZ"])
def test_errors_per_row_against_scipy(frame, seq):
    """Planted: world error as REF^-1.EST (body's) -> the Euler columns differ, caught;
    Euler names for ZYZ without positions -> duplicate keys, caught."""
    t, q = track()
    qe = noisy(q, 5.0, 1)
    res = rotcli.compare(t, q, t, qe, error_frame=frame, axes_error=seq)
    e = R(q).inv() * R(qe) if frame == "body" else R(qe) * R(q).inv()
    np.testing.assert_allclose(res.errors["angle"], np.degrees(e.magnitude()), rtol=0, atol=1e-10)
    eul = np.degrees(e.as_euler(seq))
    low = seq.lower()
    names = [f"rot_{c}" + (str(i + 1) if low.count(c) > 1 else "") for i, c in enumerate(low)]
    assert list(res.errors) == ["angle"] + names
    for k, name in enumerate(names):
        np.testing.assert_allclose(res.errors[name], eul[:, k], rtol=0, atol=1e-9)
    rad = rotcli.compare(t, q, t, qe, error_frame=frame, axes_error=seq, unit="rad")
    np.testing.assert_allclose(rad.errors["angle"], e.magnitude(), rtol=0, atol=1e-12)


def test_tiny_errors_keep_their_digits():
    """Errors of 1e-9..1e-6 rad to 2e-15 rad (the rounding of EST's quaternions themselves).
    Planted: angle as 2 arccos(|w|) -> 0 or steps of 2e-8, caught."""
    t, q = track()
    rng = np.random.default_rng(3)
    v = rng.normal(size=(N, 3))
    mags = 10 ** rng.uniform(-9, -6, N)
    v *= (mags / np.linalg.norm(v, axis=1))[:, None]
    qe = (R(q) * Rotation.from_rotvec(v)).as_quat(scalar_first=True)
    res = rotcli.compare(t, q, t, qe, unit="rad")
    np.testing.assert_allclose(res.errors["angle"], mags, rtol=0, atol=2e-15)


# --------------------------------------------------------------------------- time sync


def test_sync_slerp_units_and_max_dt():
    """EST in int64 ns on uneven steps with a gap, REF in float s: EST slerped at REF's times
    (scipy Slerp), a REF row used only where EST's bracketing keys are <= max_dt apart.
    Planted: est's ns read as us (float(ue) of the wrong unit) -> no overlap, caught;
    max_dt ignored -> rows in the gap used, caught."""
    t, q = track(5000, seed=4)
    te_s, qe = track(4000, seed=4, step=0.0123, jitter=0.3)
    keep = np.ones(len(te_s), bool)
    keep[2000:2010] = False  # a gap of about 0.13 s in EST
    te_s, qe = te_s[keep], qe[keep]
    te_ns = np.round(te_s * 1e9).astype(np.int64) + 1_700_000_000 * 10**9
    tr = t + 1_700_000_000.0 - 10.0 + 2.0  # REF in epoch seconds, starting inside EST
    res = rotcli.compare(tr, q, te_ns, qe, est_time_unit="ns", unit="rad")
    # the oracle, on exact fractions of the ns times
    te_rel = (te_ns - te_ns[0]).astype(np.float64) * 1e-9
    origin = (te_ns[0] / 10**9) - tr[0]  # est's first time relative to REF's first, seconds
    tau = tr - tr[0] - origin  # REF times on EST's relative axis
    step = np.median(np.diff(te_rel))
    max_dt = 1.5 * step
    j = np.searchsorted(te_rel, tau, side="right") - 1
    used = []
    for i, x in enumerate(tau):
        k = j[i]
        if 0 <= k < len(te_rel) and te_rel[k] == x:
            used.append(i)
        elif 0 <= k < len(te_rel) - 1 and te_rel[k + 1] - te_rel[k] <= max_dt:
            used.append(i)
    used = np.array(used)
    np.testing.assert_array_equal(res.rows, used)
    assert abs(res.max_dt - max_dt) < 1e-12
    assert res.left_out["outside"] + res.left_out["est_gap"] == len(t) - len(used)
    assert res.left_out["est_gap"] > 5
    oracle = Slerp(te_rel, R(qe))(tau[used])
    np.testing.assert_allclose(ang(res.est_quats, oracle.as_quat(scalar_first=True)), 0, rtol=0, atol=2e-7)
    np.testing.assert_allclose(res.errors["angle"], (R(q[used]).inv() * oracle).magnitude(), rtol=0, atol=2e-7)


def test_time_offset_shifts_est():
    """EST's clock 0.25 s late, undone by time_offset=-0.25.  Planted: offset subtracted -> caught."""
    t, q = track()
    qe = noisy(q, 1.0, 2)
    base = rotcli.compare(t, q, t, qe)
    shifted = rotcli.compare(t, q, t + 0.25, qe, time_offset=-0.25)
    np.testing.assert_array_equal(shifted.rows, base.rows)
    np.testing.assert_allclose(shifted.errors["angle"], base.errors["angle"], rtol=0, atol=1e-9)


def test_estimate_offset_synthetic():
    """A 0.137 s shift on a resampled smooth track, to a tenth of a sample.  Planted: no
    golden-section refinement (the grid's best) -> off by 0.3 of a sample, caught."""
    t, q = track(4000, seed=5)
    grid = np.arange(t[0] + 0.0037, t[-1] - 0.01, 0.01)
    qe = rotcli.resample(t, q, grid, method="slerp")
    found = rotcli.estimate_time_offset(t, q, grid + 0.137, qe)
    assert abs(found.offset + 0.137) < 0.1 * 0.01, found
    res = rotcli.compare(t, q, grid + 0.137, qe, estimate_offset=True, unit="rad")
    assert abs(res.time_offset + 0.137) < 1e-3 and res.stats["angle"]["max"] < 1e-3


# --------------------------------------------------------------------------- relative errors


def _rel_oracle(q, qe, i, j):
    return ((R(q[i]).inv() * R(q[j])).inv() * (R(qe[i]).inv() * R(qe[j]))).magnitude()


@pytest.mark.parametrize("pairs", ["all", "consecutive"])
def test_relative_by_samples(pairs):
    """Planted: all pairs stop one short (m - delta - 1) -> counts differ, caught."""
    t, q = track()
    qe = noisy(q, 2.0, 6)
    res = rotcli.compare(t, q, t, qe, delta="7f", pairs=pairs, unit="rad")
    if pairs == "all":
        i = np.arange(N - 7)
    else:
        i = np.arange(0, N, 7)
        i = i[i + 7 < N]
    np.testing.assert_array_equal(res.pairs[0], i)
    np.testing.assert_allclose(res.relative["rel_angle"], _rel_oracle(q, qe, i, i + 7), rtol=0, atol=1e-12)


@pytest.mark.parametrize("pairs", ["all", "consecutive"])
def test_relative_by_seconds_matches_time(pairs):
    """Uneven steps: j is the row nearest to t_i + delta, within half the median step.
    Planted: j = i + round(delta / median step) (by index) -> other pairs, caught."""
    t, q = track(jitter=0.45, seed=7)
    qe = noisy(q, 2.0, 8)
    res = rotcli.compare(t, q, t, qe, delta="0.5s", pairs=pairs, unit="rad")
    tol = 0.5 * np.median(np.diff(t))
    ii, jj = [], []
    k = 0
    while k < N:
        j = int(np.argmin(np.abs(t - t[k] - 0.5)))
        ok = abs(t[j] - t[k] - 0.5) <= tol
        if ok:
            ii.append(k)
            jj.append(j)
        k = (j if ok else k + 1) if pairs == "consecutive" else k + 1
    np.testing.assert_array_equal(res.pairs[0], ii)
    np.testing.assert_array_equal(res.pairs[1], jj)
    np.testing.assert_allclose(res.relative["rel_angle"], _rel_oracle(q, qe, ii, jj), rtol=0, atol=1e-12)


def test_relative_translation_against_scipy():
    """Planted: EST_j's orientation instead of EST_i's in the relative translation -> caught."""
    t, q = track()
    rng = np.random.default_rng(9)
    p = np.cumsum(rng.normal(size=(N, 3)), axis=0) * 0.01
    qe, pe = noisy(q, 1.0, 10), p + rng.normal(scale=0.003, size=p.shape)
    res = rotcli.compare(t, q, t, qe, ref_positions=p, est_positions=pe, delta="20f")
    i, j = res.pairs
    d = R(qe[i]).inv().apply(pe[j] - pe[i]) - R(q[i]).inv().apply(p[j] - p[i])
    np.testing.assert_allclose(res.relative["rel_trans"], np.linalg.norm(d, axis=1), rtol=0, atol=1e-14)
    np.testing.assert_allclose(res.errors["trans"], np.linalg.norm(pe - p, axis=1), rtol=0, atol=1e-15)


# --------------------------------------------------------------------------- alignment


A = Rotation.from_euler("ZYX", [35.0, -20.0, 10.0], degrees=True)
B = Rotation.from_euler("xyz", [-5.0, 80.0, 30.0], degrees=True)


@pytest.mark.parametrize("method", ["world", "body", "both", "yaw"])
def test_known_offsets_recovered(method):
    """REF = A.EST.B built with rotcli's own --pre/--post frames; recovered to 1e-10 rad, and
    the printed specs reproduce the errors.  Planted: yaw on the (w, x) block for up=z -> caught;
    solve_body's product reversed (q_ref q_est^-1) -> caught."""
    t, q = track(seed=11)
    a = Rotation.from_euler("z", 35.0, degrees=True) if method == "yaw" else A
    pre = [a.as_quat(scalar_first=True)] if method in ("world", "both", "yaw") else []
    post = [B.as_quat(scalar_first=True)] if method in ("body", "both") else []
    est = rotcli.Frame.build(pre=pre, post=post).apply(q)  # EST = A . REF . B
    res = rotcli.compare(t, q, t, est, align=method, unit="rad")  # REF ~ A' . EST . B'
    al = res.alignment
    assert res.stats["angle"]["max"] < 1e-10
    if pre:
        assert (R(al.a) * a).magnitude() < 1e-10  # A' = A^-1
    if post:
        assert (B * R(al.b)).magnitude() < 1e-10
    assert al.converged
    again = rotcli.Frame.build(pre=al.pre, post=al.post).apply(est)  # what `convert --pre --post` writes
    res2 = rotcli.compare(t, q, t, again, unit="rad")
    np.testing.assert_allclose(res2.errors["angle"], res.errors["angle"], rtol=0, atol=1e-12)
    for s in al.pre + al.post:
        assert s.startswith("quat=") and s.count(",") == 3
    assert al.options == " ".join([f"--pre {s}" for s in al.pre] + [f"--post {s}" for s in al.post])


def _chordal(Rref, Rest, a=Rotation.identity(), b=Rotation.identity()):
    m = (a * Rest * b).as_matrix() - Rref.as_matrix()
    return float(np.sum(m * m))


def test_alignment_is_chordal_optimum_with_noise():
    """Noisy data: world and body equal the SVD projection of sum R_ref R_est^T (and of
    sum R_est^T R_ref), yaw the 1-D minimum, both no worse than a scipy minimisation.
    Planted: solve_both returning after its first round -> scipy finds a lower cost, caught."""
    t, q = track(1500, seed=12)
    qn = noisy(q, 3.0, 13)
    est = rotcli.Frame.build(pre=[A.as_quat(scalar_first=True)], post=[B.as_quat(scalar_first=True)]).apply(qn)
    Rr, Re = R(q), R(est)

    def proj(m):
        u, _, vt = np.linalg.svd(m)
        return Rotation.from_matrix(u @ np.diag([1, 1, np.linalg.det(u @ vt)]) @ vt)

    world = rotcli.align_rotations(q, est, "world")
    oracle = proj(np.einsum("nij,nkj->ik", Rr.as_matrix(), Re.as_matrix()))
    assert (R(world.a).inv() * oracle).magnitude() < 1e-12
    body = rotcli.align_rotations(q, est, "body")
    oracle = proj(np.einsum("nji,njk->ik", Re.as_matrix(), Rr.as_matrix()))
    assert (R(body.b).inv() * oracle).magnitude() < 1e-12
    yaw = rotcli.align_rotations(q, est, "yaw", up="y")
    f = minimize_scalar(lambda psi: _chordal(Rr, Re, Rotation.from_rotvec([0, psi, 0])), bounds=(-np.pi, np.pi),
                        method="bounded", options={"xatol": 1e-12})
    assert abs(yaw.a[0]) < 1 and yaw.a[1] == 0 and yaw.a[3] == 0
    assert _chordal(Rr, Re, R(yaw.a)) <= f.fun * (1 + 1e-12)
    both = rotcli.align_rotations(q, est, "both")
    ours = _chordal(Rr, Re, R(both.a), R(both.b))
    x0 = np.concatenate([R(both.a).as_rotvec(), R(both.b).as_rotvec()])
    opt = minimize(lambda x: _chordal(Rr, Re, Rotation.from_rotvec(x[:3]), Rotation.from_rotvec(x[3:])), x0,
                   method="BFGS", options={"gtol": 1e-10})
    assert ours <= opt.fun * (1 + 1e-12), (ours, opt.fun, both.iterations)
    assert both.converged and both.iterations > 1


def test_alignment_error_falls_as_one_over_root_n():
    """With noise (2 degrees per axis, body side) the error of the recovered A falls as
    1/sqrt(n): its RMS over 64 seeds is sigma sqrt(3 / n) (the mean of n isotropic errors)
    within 20 % at n = 1500 and at n = 6000, and the ratio is near 2.
    Planted: A solved on the first 500 rows only -> 6000 rows no better, caught."""
    sigma = np.radians(2.0)

    def rms_error(n):
        errs = []
        for seed in range(64):
            t, q = track(n, seed=100 + seed)
            est = rotcli.Frame.build(pre=[A.as_quat(scalar_first=True)]).apply(noisy(q, 2.0, 200 + seed))
            al = rotcli.align_rotations(q, est, "world")
            errs.append((R(al.a) * A).magnitude())
        return float(np.sqrt(np.mean(np.square(errs))))

    e1, e4 = rms_error(1500), rms_error(6000)
    print(f"RMS error of A: {e1:.3g} rad at n=1500, {e4:.3g} rad at n=6000, ratio {e1 / e4:.3f}")
    for n, e in ((1500, e1), (6000, e4)):
        assert 0.8 < e / (sigma * np.sqrt(3 / n)) < 1.2, (n, e)
    assert 1.6 < e1 / e4 < 2.5, (e1, e4)


def test_align_window_solves_on_part():
    """A differs after t = 25 s: solving on [10, 20] recovers the first A exactly there.
    Planted: the window ignored -> the errors before 20 s are not zero, caught."""
    t, q = track(seed=14)
    est = rotcli.Frame.build(pre=[A.as_quat(scalar_first=True)]).apply(q)
    late = t > 25
    est[late] = rotcli.Frame.build(pre=[B.as_quat(scalar_first=True)]).apply(est[late])
    res = rotcli.compare(t, q, t, est, align="world", align_window=(10.0, 20.0), unit="rad")
    assert res.errors["angle"][t[res.rows] <= 25].max() < 1e-10
    assert res.errors["angle"][t[res.rows] > 25].min() > 0.1


# --------------------------------------------------------------------------- statistics


def test_statistics_by_hand():
    """Planted: std with ddof=1 -> caught; p95 as the 95th order statistic -> caught."""
    x = np.random.default_rng(15).gamma(2.0, size=2049)
    s = rotcli.error_statistics(x)
    xs = sorted(x.tolist())
    n = len(xs)
    mean = sum(xs) / n
    pos = 0.95 * (n - 1)
    lo = int(pos)
    p95 = xs[lo] + (pos - lo) * (xs[lo + 1] - xs[lo])
    want = dict(rmse=(sum(v * v for v in xs) / n) ** 0.5, mean=mean, median=xs[n // 2],
                std=(sum((v - mean) ** 2 for v in xs) / n) ** 0.5, min=xs[0], max=xs[-1], p95=p95)
    for k, v in want.items():
        assert abs(s[k] - v) <= 1e-12 * max(1.0, abs(v)), k
    assert s["count"] == n


# --------------------------------------------------------------------------- bad input


def test_bad_input_messages():
    """Each bad input is one clear RotcliError (usage errors for bad choices).
    Planted: the no-overlap check removed -> an empty comparison, no error, caught."""
    t, q = track()
    with pytest.raises(RotcliError, match="no overlap in time"):
        rotcli.compare(t, q, t + 1000.0, q)
    with pytest.raises(RotcliError, match="more than max_dt 0.001 s apart; give a larger max_dt"):
        rotcli.compare(t, q, t[::2] + 0.005, q[::2], max_dt=0.001)
    with pytest.raises(RotcliError, match="at least 2 rows"):
        rotcli.compare(t[:1], q[:1], t, q)
    one = q.copy()
    one[1:] = np.nan
    with pytest.raises(RotcliError, match="EST needs at least 2 rows with a time and a valid rotation"):
        rotcli.compare(t, q, t, one)
    with pytest.raises(RotcliError, match="longer than the matched track"):
        rotcli.compare(t, q, t, q, delta="100s")
    with pytest.raises(RotcliError, match="longer than the track's 3000 matched rows"):
        rotcli.compare(t, q, t, q, delta="3000f")
    with pytest.raises(RotcliError, match="alignment needs at least 3 matched rows, got 2 in the align window"):
        rotcli.compare(t, q, t, q, align="world", align_window=(t[0], t[1]))
    with pytest.raises(RotcliError, match="at least 3 matched rows"):
        rotcli.align_rotations(q[:2], q[:2], "both")
    for kw, opt in ((dict(align="up"), "--align"), (dict(unit="grad"), "--unit"),
                    (dict(error_frame="local"), "--error-frame"), (dict(delta="1x"), "--delta"),
                    (dict(up="w", align="yaw"), "--up")):
        with pytest.raises(RotcliUsageError) as e:
            rotcli.compare(t, q, t, q, **kw)
        assert e.value.option == opt
    with pytest.raises(RotcliError, match="times must increase"):
        rotcli.compare(t[::-1], q, t, q)
