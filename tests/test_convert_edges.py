"""Edge cases of the conversion engine, on every backend and precision (see conftest).

Identity, 180 degrees about axes and diagonals, matrix -> quaternion at and near 180
degrees, gimbal lock exactly and 1e-9 rad from it, tiny angles, non-unit quaternions,
noisy/scaled/reflected/singular matrices, NaN and Inf rows, --strict, sign modes, and
array layouts (dtype, order, strides, sizes around the vector width and local size).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import oracle
from conftest import DTYPE, TOL, get_converter, tol
from rotcli.conversion.arrays import Track
from rotcli.conversion.tables import convert
from rotcli.errors import InvalidRowsError
from rotcli.reference.convert import STATUS_GIMBAL
from rotcli.specs import all_specs, parse_spec

SPECS = all_specs()
IDS = [s.text for s in SPECS]
EULER = [s for s in SPECS if s.kind == "euler"]
QUAT = parse_spec("quat")


def run(conv, a, src, dst, **kw):
    src, dst = parse_spec(src), parse_spec(dst)
    return conv.convert_array(np.asarray(a, dtype=conv.dtype), src, dst, **kw)


def assert_rotation(conv, dst, res, truth, what=""):
    """No row flagged invalid, and every row describes ``truth`` within the tolerance."""
    assert res.n_invalid == 0, what
    assert np.all(np.isfinite(res.values)), what
    err = oracle.angular_error(dst, res.values, truth)
    assert err.max() <= tol(conv), f"{what}: {parse_spec(dst).text} error {err.max():.3g} rad at row {err.argmax()}"
    if parse_spec(dst).kind == "euler":
        assert_euler_ranges(dst, res.values, what)


def assert_euler_ranges(dst, values, what=""):
    """scipy's ranges: first and third in [-pi, pi], middle in [-pi/2, pi/2] or [0, pi]."""
    dst = parse_spec(dst)
    rad = np.radians(values.astype(float)) if dst.degrees else values.astype(float)
    lo, hi = oracle.euler_bounds(dst)
    slack = 4e-16 if values.dtype == np.float64 else 4e-7  # pi rounded to the dtype
    assert np.all(np.abs(rad[:, [0, 2]]) <= np.pi + slack), f"{what}: {dst.text} first/third angle out of range"
    bad = (rad[:, 1] < lo - slack) | (rad[:, 1] > hi + slack)
    assert not np.any(bad), f"{what}: {dst.text} middle angle out of [{lo:.4f}, {hi:.4f}]: {rad[bad, 1]}"


# ------------------------------------------------------------------ identity, 180 degrees

HALF_TURN_AXES = [
    (1, 0, 0), (0, 1, 0), (0, 0, 1), (-1, 0, 0), (0, -1, 0), (0, 0, -1),
    (1, 1, 0), (1, -1, 0), (0, 1, 1), (0, 1, -1), (1, 0, 1), (-1, 0, 1),
    (1, 1, 1), (1, -1, 1), (-1, -1, 1), (1, 2, 3), (-3, 1, 2),
]


def _half_turns():
    ax = np.array(HALF_TURN_AXES, dtype=float)
    ax /= np.linalg.norm(ax, axis=1, keepdims=True)
    return Rotation.from_rotvec(np.pi * ax)


def test_identity_and_half_turns_every_pair(conv):
    """Every (source, output) pair, each converting one array: 3 identity rows, then 180
    degrees about the axes and diagonals (one call a pair: the per-call cost is most of
    this test's time, and the rows of a call are independent).

    The identity is written as scipy writes it (+0 or -0 alike), to an ulp of pi/2 in
    single (PoCL's float atan2(1, 1) may be one ulp off pi/4); it is gimbal lock for proper
    Euler sequences (middle angle 0) only.  The half turns are the right rotation (Gibbs
    vectors are huge there: v / w with w = cos(pi/2) ~ 6e-17)."""
    ident, rot = Rotation.identity(3), _half_turns()
    k = len(ident)
    both = Rotation.concatenate([ident, rot])
    inputs = [oracle.to_values(src, both) for src in SPECS]
    every = Rotation.concatenate([rot] * len(SPECS))
    for dst in SPECS:
        expected = oracle.to_values(dst, ident)
        atol = 1e-15 if conv.precision == "double" else 2.5e-7 * (180 / np.pi if dst.degrees else 1)
        proper = dst.kind == "euler" and dst.layout[0].lower() == dst.layout[2].lower()
        outs = [run(conv, a, src, dst) for src, a in zip(SPECS, inputs)]
        for src, res in zip(SPECS, outs):
            what = f"{src.text} -> {dst.text}"
            assert res.n_invalid == 0, what
            gimbal = (res.status[:k] & STATUS_GIMBAL) != 0
            assert gimbal.sum() == k * proper, what
            assert np.abs(res.values[:k] - expected).max() <= atol, (what, res.values[:k])
        values = np.concatenate([r.values[k:] for r in outs])
        err = oracle.angular_error(dst, values, every).reshape(len(SPECS), -1).max(axis=1)
        bad = [f"{src.text}: {e:.3g}" for src, e in zip(SPECS, err) if e > tol(conv)]
        assert not bad, f"to {dst.text}: " + ", ".join(bad)
        if dst.kind == "euler":
            assert_euler_ranges(dst, values, f"to {dst.text}")


@pytest.mark.parametrize("dst", ["rotvec", "rotvec:deg", "axisangle", "axisangle:deg", "mrp"])
def test_half_turns_canonical_like_scipy(conv64, dst):
    """At 180 degrees q and -q are both valid; the vector outputs pick scipy's one."""
    rot = _half_turns()
    # exactly w = 0 (no rounding from cos(pi/2)), in both signs
    q = np.concatenate([np.zeros((len(HALF_TURN_AXES), 1)), np.array(HALF_TURN_AXES, float)], axis=1)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    for qq in (q, -q):
        res = run(conv64, qq, QUAT, dst)
        expect = oracle.to_values(dst, Rotation.from_quat(qq, scalar_first=True))
        if dst == "mrp":
            # scipy keeps the sign of v when w == 0, so its MRPs of q and -q differ
            # (both of norm 1: the same rotation); rotcli makes the first non-zero
            # component positive, so that q and -q give one output
            first = expect[np.arange(len(expect)), np.argmax(expect != 0, axis=1)]
            expect = expect * np.sign(first)[:, None]
        np.testing.assert_allclose(res.values, expect, rtol=1e-13, atol=1e-13)
    assert_rotation(conv64, dst, run(conv64, oracle.to_values("quat", rot), QUAT, dst), rot)


def _integer_rotation_matrices():
    """The 24 rotations that map axes onto axes (exact 90/180 degree matrices)."""
    import itertools

    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            m = np.zeros((3, 3))
            for i, (p, s) in enumerate(zip(perm, signs)):
                m[i, p] = s
            if np.linalg.det(m) > 0:
                out.append(m)
    return np.array(out)


def test_matrix_to_quat_exact_axis_maps(conv):
    m = _integer_rotation_matrices()
    assert len(m) == 24
    truth = Rotation.from_matrix(m)
    for src in ("matrix", "matrix:col"):
        a = oracle.to_values(src, truth)
        for dst in ("quat", "quat:xyzw", "rotvec", "euler:ZYX", "6d"):
            assert_rotation(conv, dst, run(conv, a, src, dst), truth, f"{src} -> {dst}")


@pytest.mark.parametrize("offset", [0.0, 1e-9, -1e-9, 1e-6])
def test_matrix_to_quat_at_and_near_half_turn(conv, offset):
    """Shepperd's branch keeps full accuracy at and near 180 degrees (1e-9 off), where the
    off-diagonal differences are tiny."""
    rng = np.random.default_rng(7)
    axes = np.concatenate([np.array(HALF_TURN_AXES, float), rng.normal(size=(40, 3))])
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    truth = Rotation.from_rotvec((np.pi - offset) * axes)
    m = truth.as_matrix().reshape(-1, 9)
    res = run(conv, m, "matrix", "quat")
    assert_rotation(conv, "quat", res, truth, f"offset {offset}")
    # the small component w = cos(angle / 2) keeps its relative accuracy in double
    if conv.precision == "double" and offset != 0:
        # (the matrix holds w only in its antisymmetric part, to a few epsilons absolute)
        w = np.abs(res.values[:, 0])
        np.testing.assert_allclose(w, np.sin(offset / 2) * np.sign(offset), rtol=0, atol=4e-15)


# ------------------------------------------------------------------------- gimbal lock

def _singular_middles(spec):
    lo, hi = oracle.euler_bounds(spec)
    return (lo, hi)


@pytest.mark.parametrize("dst", EULER, ids=[s.text for s in EULER])
def test_gimbal_lock_exact(conv, dst):
    """Middle angle exactly at its singularity (radians or degrees): third angle 0, the
    row counted, the rotation kept, and the same angles as scipy's as_euler."""
    mids = _singular_middles(dst)
    first = np.array([0.7, -2.5, 3.0, 0.0])
    third = np.array([-1.9, 0.4, 2.0, 1.0])
    rows = []
    for mid in mids:
        for f, t in zip(first, third):
            rows.append([f, mid, t])
    rad = np.array(rows)
    vals = np.degrees(rad) if dst.degrees else rad
    if dst.degrees:  # exact degree values: 90, -90, 0, 180
        vals[:, 1] = np.round(vals[:, 1])
    truth = oracle.from_values(dst, vals.astype(conv.dtype))
    for src, a in ((dst, vals), (QUAT, truth.as_quat(scalar_first=True))):
        res = run(conv, a, src, dst)
        what = f"{parse_spec(src).text} -> {dst.text}"
        assert res.n_gimbal == len(rows), what
        assert np.all(res.status == 2), what
        assert np.all(res.values[:, 2] == 0), what
        assert_rotation(conv, dst, res, truth, what)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            expect = truth.as_euler(dst.layout, degrees=dst.degrees)
        full = 360.0 if dst.degrees else 2 * np.pi
        d = np.abs((res.values - expect + full / 2) % full - full / 2)
        limit = (1e-9 if conv.precision == "double" else 1e-4) * (180 / np.pi if dst.degrees else 1)
        assert d.max() <= limit, f"{what}: differs from scipy by {d.max():.3g}"


@pytest.mark.parametrize("offset", [1e-9, 1e-8, 9e-8])
def test_near_gimbal_lock_keeps_full_accuracy(conv64, offset):
    """Within 1e-9 (and up to 1e-7) rad of the singularity the angles describe the input
    rotation within 1e-12 rad, and are not counted as gimbal lock; scipy's fixed 1e-7
    tolerance loses up to the distance itself there."""
    worst_ours = worst_scipy = 0.0
    for dst in EULER:
        lo, hi = oracle.euler_bounds(dst)
        rows = []
        for mid in (lo + offset, hi - offset):
            rows += [[0.7, mid, -1.9], [2.9, mid, 3.0], [-3.1, mid, 1.3]]
        truth = Rotation.from_euler(dst.layout, np.array(rows))
        res = run(conv64, truth.as_quat(scalar_first=True), QUAT, dst)
        assert res.n_gimbal == 0, dst.text
        err = oracle.angular_error(dst, res.values, truth)
        worst_ours = max(worst_ours, err.max())
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sc = truth.as_euler(dst.layout, degrees=dst.degrees)
        worst_scipy = max(worst_scipy, oracle.angular_error(dst, sc, truth).max())
    assert worst_ours <= 1e-12, worst_ours
    # scipy's error is about the offset itself (it snaps these rows to gimbal lock)
    assert worst_scipy > 0.5 * offset > 1e3 * worst_ours, (worst_scipy, worst_ours)


def test_gimbal_tolerance_scales_with_precision(conv):
    """1e-5 rad from the singularity is not gimbal lock in either precision; 1e-7 is in
    single only (below its tolerance of 10 float32 epsilons ~ 1.2e-6 rad)."""
    spec = parse_spec("euler:ZYX")
    for off, locked in ((1e-5, False), (0.0, True)):
        truth = Rotation.from_euler("ZYX", [[0.3, np.pi / 2 - off, 0.2]])
        res = run(conv, truth.as_quat(scalar_first=True), QUAT, spec)
        assert (res.n_gimbal == 1) == locked, (off, conv.precision)
        assert_rotation(conv, spec, res, truth)
    truth = Rotation.from_euler("ZYX", [[0.3, np.pi / 2 - 1e-7, 0.2]])
    res = run(conv, truth.as_quat(scalar_first=True), QUAT, spec)
    assert res.n_gimbal == (1 if conv.precision == "single" else 0)
    assert_rotation(conv, spec, res, truth)


# ---------------------------------------------------------------------- tiny rotations

@pytest.mark.parametrize("angle", [1e-9, 1e-15, 1e-100, 1e-300])
def test_tiny_angles_keep_relative_accuracy(conv64, angle):
    """rotvec/axis-angle/mrp/gibbs of tiny rotations keep their relative accuracy (small
    angle series), from quaternions, rotation vectors, matrices and Euler angles."""
    rng = np.random.default_rng(3)
    axis = rng.normal(size=(20, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    rotvec = axis * angle
    q = np.concatenate([np.ones((20, 1)), axis * (angle / 2)], axis=1)  # exact to double rounding
    expect = {
        "rotvec": rotvec,
        "rotvec:deg": np.degrees(rotvec),
        "mrp": axis * (angle / 4),
        "gibbs": axis * (angle / 2),
    }
    sources = {"quat": q, "rotvec": rotvec, "rotvec:deg": np.degrees(rotvec),
               "axisangle": np.concatenate([axis, np.full((20, 1), angle)], axis=1)}
    if angle >= 1e-15:
        # a matrix holds the rotation in its off-diagonals; Euler about one axis exactly
        sources["matrix"] = Rotation.from_rotvec(rotvec).as_matrix().reshape(-1, 9)
    for src, a in sources.items():
        for dst, e in expect.items():
            res = run(conv64, a, src, dst)
            rel = np.abs(res.values - e).max(axis=1) / np.abs(e).max(axis=1)
            assert rel.max() <= 1e-12, f"{src} -> {dst} at {angle}: relative error {rel.max():.3g}"
        if angle < 1e-150:
            continue  # |v|^2 underflows: axis-angle writes the identity (1, 0, 0, 0) there
        res = run(conv64, a, src, "axisangle")
        np.testing.assert_allclose(res.values[:, 3], angle, rtol=1e-12, err_msg=f"{src} -> axisangle")
        np.testing.assert_allclose(res.values[:, :3], axis, rtol=0, atol=1e-12 if src != "matrix" else 1e-6)
    # Euler angles about one axis
    for seq in ("XYZ", "zyx", "ZXZ"):
        res = run(conv64, [[angle, 0, 0]], f"euler:{seq}", "rotvec")
        ax = np.zeros(3)
        ax["xyz".index(seq[0].lower())] = angle
        np.testing.assert_allclose(res.values[0], ax, rtol=1e-12, atol=0)


def test_small_angle_series_is_continuous_at_its_switch(conv):
    """The rotvec series switches at 1e-3 rad: no jump there."""
    ang = np.array([1e-3 * (1 - 1e-9), 1e-3, 1e-3 * (1 + 1e-9), 0.5e-3, 2e-3])
    rv = np.stack([ang, np.zeros_like(ang), np.zeros_like(ang)], axis=1)
    q = np.stack([np.cos(ang / 2), np.sin(ang / 2), 0 * ang, 0 * ang], axis=1)
    r1 = run(conv, q, QUAT, "rotvec").values[:, 0]
    np.testing.assert_allclose(r1, ang, rtol=4 * np.finfo(conv.dtype).eps * 8)
    r2 = run(conv, rv, "rotvec", QUAT).values
    np.testing.assert_allclose(r2, q, rtol=4 * np.finfo(conv.dtype).eps * 8, atol=0)


# ------------------------------------------------------------------ non-unit quaternions

def test_non_unit_quaternions_are_normalised(conv):
    truth = oracle.random_rotations(30, seed=11)
    q = truth.as_quat(scalar_first=True)
    scales = (1e-200, 1e200, 3.7, 0.01) if conv.precision == "double" else (1e-30, 1e30, 3.7, 0.01)
    for s in scales:
        for src, a in (("quat", q * s), ("quat:xyzw", truth.as_quat() * s)):
            for dst in ("quat", "matrix", "euler:ZYX", "rotvec", "mrp", "6d"):
                res = run(conv, a, src, dst)
                assert_rotation(conv, dst, res, truth, f"scale {s} {src} -> {dst}")
            out = run(conv, a, src, "quat").values
            np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1, rtol=4 * np.finfo(conv.dtype).eps)


def test_zero_quaternion_is_a_nan_row(conv):
    a = np.array([[1, 0, 0, 0], [0, 0, 0, 0], [0.6, 0, 0.8, 0], [-0.0, 0, 0, 0]], dtype=float)
    for dst in SPECS:
        res = run(conv, a, QUAT, dst)
        assert res.n_invalid == 2, dst.text
        assert list(res.status & 1) == [0, 1, 0, 1]
        assert np.all(np.isnan(res.values[[1, 3]])), dst.text
        assert np.all(np.isfinite(res.values[[0, 2]])), dst.text


def test_huge_gibbs_and_any_size_axis(conv):
    """Gibbs vectors of rotations a hair from 180 degrees (|g| up to 1e200) and
    non-unit axis-angle axes of any size neither overflow nor underflow.  (A Gibbs vector
    of 1e200 used to give a zero quaternion that was counted as valid.)"""
    double = conv.precision == "double"
    rng = np.random.default_rng(21)
    axis = rng.normal(size=(9, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    for big in ((1e200, 1e100, 1e20) if double else (1e30, 1e15)):
        truth = Rotation.from_rotvec(np.pi * axis)  # 2 / big away from it: far below the tolerance
        for dst in ("quat", "matrix", "rotvec", "euler:XYZ"):
            assert_rotation(conv, dst, run(conv, axis * big, "gibbs", dst), truth, f"gibbs * {big}")
    truth = Rotation.from_rotvec(axis * 1.0)
    for size in ((1e200, 1e-200, 7.0, 1e-3) if double else (1e30, 1e-30, 7.0, 1e-3)):
        a = np.concatenate([axis * size, np.ones((9, 1))], axis=1)
        for dst in ("quat", "rotvec"):
            assert_rotation(conv, dst, run(conv, a, "axisangle", dst), truth, f"axis * {size}")



def test_subnormal_quaternions_and_axes(conv64):
    """Quaternions and axes whose largest component is subnormal (down to 5e-324) are
    rotations like any other: 1/size overflows there, and the OpenCL path used to turn
    them into NaN rows (flagged invalid, where the NumPy reference converted them)."""
    truth = oracle.random_rotations(24, seed=12)
    q = truth.as_quat(scalar_first=True)
    rng = np.random.default_rng(3)
    for size in (1e-308, 1e-310):
        a = q * size  # every component subnormal, with 44+ bits left (enough for the tolerance)
        for dst in ("quat", "matrix", "euler:ZYX", "rotvec", "axisangle", "mrp", "gibbs", "6d"):
            res = run(conv64, a, "quat", dst)
            assert_rotation(conv64, dst, res, truth, f"quat * {size} -> {dst}")
    # the smallest: 45 degrees about (1, 1, 0)/sqrt(2) from components of 2^-1074
    tiny = np.array([[2.0, 1.0, 1.0, 0.0]]) * 5e-324
    for dst in ("rotvec", "quat"):
        res = run(conv64, tiny, "quat", dst)
        want = Rotation.from_quat([[1.0, 1.0, 0.0, 2.0]])  # xyzw
        assert_rotation(conv64, dst, res, want, f"2^-1074 quaternion -> {dst}")
    axis = rng.normal(size=(24, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    truth = Rotation.from_rotvec(axis * 2.0)
    for size in (1e-308, 1e-310):
        a = np.concatenate([axis * size, np.full((24, 1), 2.0)], axis=1)
        for dst in ("quat", "rotvec", "matrix"):
            assert_rotation(conv64, dst, run(conv64, a, "axisangle", dst), truth, f"axis * {size} -> {dst}")
    exact = np.array([[0.0, 5e-324, 0.0, 2.0], [-5e-324, 0.0, 0.0, 1.0]])  # 2 rad about y, 1 rad about -x
    want = Rotation.from_rotvec([[0.0, 2.0, 0.0], [-1.0, 0.0, 0.0]])
    for dst in ("quat", "rotvec"):
        assert_rotation(conv64, dst, run(conv64, exact, "axisangle", dst), want, f"2^-1074 axes -> {dst}")

def test_values_beyond_float32_in_single(conv):
    """In single precision, float64 values beyond float32's range: rows of a scale-free
    kind (quaternion, matrix, 6d) are the same rotation scaled into range; other rows
    become NaN rows, counted, with no RuntimeWarning from the cast."""
    if conv.precision != "single":
        pytest.skip("single precision only")
    a = np.array([[1.0, 0, 0, 0], [1e300, 0, 0, 0], [0.0, 1e-300, 0, 1], [0, 0, 1e-300, 1e-300]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning from the cast to float32
        res = conv.convert_array(a, QUAT, parse_spec("matrix"))
        rv = conv.convert_array(np.array([[0.1, 0, 0], [1e300, 0, 0], [0, -1e300, 0]]),
                                parse_spec("rotvec"), QUAT)
    assert list(res.status) == [0, 0, 0, 0]
    m = res.values.reshape(-1, 3, 3)
    np.testing.assert_allclose(m[1], np.eye(3), rtol=0, atol=1e-6)
    np.testing.assert_allclose(m[2], np.diag([-1.0, -1, 1]), rtol=0, atol=1e-6)
    np.testing.assert_allclose(m[3], [[-1, 0, 0], [0, 0, 1], [0, 1, 0]], rtol=0, atol=1e-6)  # 180 about y+z
    assert list(rv.status) == [0, 1, 1] and np.all(np.isnan(rv.values[1:]))


# --------------------------------------------------------------------------- matrices

@pytest.mark.parametrize("sigma", [1e-6, 1e-2])
@pytest.mark.parametrize("layout", ["row", "col"])
def test_noisy_matrices_give_the_polar_factor(conv, sigma, layout):
    truth = oracle.random_rotations(64, seed=5)
    rng = np.random.default_rng(int(sigma * 1e7))
    m = truth.as_matrix() + rng.normal(scale=sigma, size=(64, 3, 3))
    nearest = Rotation.from_matrix(oracle.polar_rotation(m))
    # scipy.linalg.polar agrees with U @ Vt (sanity of the oracle)
    from scipy.linalg import polar

    np.testing.assert_allclose(polar(m[0])[0], oracle.polar_rotation(m[:1])[0], rtol=0, atol=1e-14)
    a = m if layout == "row" else m.transpose(0, 2, 1)
    src = f"matrix:{layout}"
    for dst in ("quat", "matrix", "euler:xyz", "rotvec"):
        res = run(conv, a.reshape(-1, 9), src, dst)
        assert_rotation(conv, dst, res, nearest, f"noise {sigma}: {src} -> {dst}")
    # the written matrix is orthonormal
    out = run(conv, a.reshape(-1, 9), src, "matrix").values.reshape(-1, 3, 3).astype(float)
    gram = np.einsum("nki,nkj->nij", out, out)
    assert np.abs(gram - np.eye(3)).max() <= 20 * np.finfo(conv.dtype).eps


def test_ill_conditioned_matrices_give_the_polar_factor(conv):
    """det > 0 but nearly singular (singular values 1, 1, c): still the nearest rotation.
    (In single, c must stay well above float32's epsilon for the sign of det to be known.)"""
    truth = oracle.random_rotations(20, seed=14)
    other = oracle.random_rotations(20, seed=15)
    for c in ((1e-3, 1e-6, 1e-9) if conv.precision == "double" else (1e-2, 1e-3)):
        m = truth.as_matrix() @ np.diag([1, 1, c]) @ other.as_matrix()
        nearest = Rotation.from_matrix(oracle.polar_rotation(m.astype(conv.dtype)))
        assert_rotation(conv, "quat", run(conv, m.reshape(-1, 9), "matrix", "quat"), nearest, f"c = {c}")


def test_scaled_matrices(conv):
    truth = oracle.random_rotations(20, seed=8)
    m = truth.as_matrix()
    for s in (2.0, 0.5, 1e3, 1e-3):
        assert_rotation(conv, "quat", run(conv, (s * m).reshape(-1, 9), "matrix", "quat"), truth, f"scale {s}")


def test_matrices_of_any_size_give_their_rotation(conv):
    # the nearest rotation to c R is R for any c > 0 (SPEC: polar decomposition); 1e100 R
    # had been a NaN row on OpenCL, 1e-200 R an invalid one, and the NumPy reference had
    # turned 1e160 R into a zero quaternion counted as valid
    truth = oracle.random_rotations(20, seed=18)
    m = truth.as_matrix().reshape(-1, 9)
    if conv.precision == "double":
        sizes = (1e20, 1e40, 1e100, 1e160, 1e200, 1e300, 1e-20, 1e-40, 1e-100, 1e-200, 1e-300, 1e-305)
    else:
        sizes = (1e4, 1e8, 1e15, 1e30, 1e-4, 1e-8, 1e-15, 1e-30)
    for s in sizes:
        for dst in ("quat", "rotvec", "euler:ZYX", "matrix"):
            assert_rotation(conv, dst, run(conv, m * s, "matrix", dst), truth, f"{s} R -> {dst}")
        for layout in ("matrix:col",):
            mc = truth.as_matrix().transpose(0, 2, 1).reshape(-1, 9) * s
            assert_rotation(conv, "quat", run(conv, mc, layout, "quat"), truth, f"{s} R ({layout})")
    refl = -m * 1e200 if conv.precision == "double" else -m * 1e30
    res = run(conv, refl, "matrix", "quat")
    assert res.n_invalid == len(m) and np.all(np.isnan(res.values))


def test_6d_reads_back_by_gram_schmidt(conv):
    truth = oracle.random_rotations(20, seed=9)
    m = truth.as_matrix()
    rng = np.random.default_rng(1)
    six = np.concatenate([3 * m[:, :, 0], 0.5 * m[:, :, 1] + 0.3 * m[:, :, 0]], axis=1)
    assert_rotation(conv, "quat", run(conv, six, "6d", "quat"), truth, "scaled, skewed 6d")
    noisy = six + rng.normal(scale=1e-3, size=six.shape)
    assert_rotation(conv, "quat", run(conv, noisy, "6d", "quat"), oracle.from_values("6d", noisy), "noisy 6d")
    bad = np.array([[0, 0, 0, 0, 1, 0], [1, 0, 0, 2, 0, 0], [1, 0, 0, 0, 0, 0]], dtype=float)
    res = run(conv, bad, "6d", "quat")
    assert list(res.status) == [1, 1, 1] and np.all(np.isnan(res.values))


def test_6d_of_any_size_and_nearly_parallel_columns(conv):
    """Columns far from unit length, or nearly parallel, take the kernels' rare path
    (normalise the first column first); mixed into blocks of ordinary rows, each row
    still gives its own Gram-Schmidt rotation, and the ordinary rows are unchanged."""
    truth = oracle.random_rotations(64, seed=4)
    m = truth.as_matrix()
    six = np.concatenate([m[:, :, 0], m[:, :, 1]], axis=1)
    odd = six.copy()
    big = 1e60 if conv.precision == "double" else 1e9  # |c|^2 ~ big^6 overflows
    odd[0:64:7] *= big
    odd[1:64:7] /= big
    # the second column nearly the first (ill-conditioned: the angle between them is all
    # the input says, so the tolerance allows only a mild case in single precision)
    near = 1e-3 if conv.precision == "double" else 0.1
    odd[2:64:7, 3:] = odd[2:64:7, :3] + near * odd[2:64:7, 3:]
    odd[3:64:7, :3] *= big  # only the first column huge
    plain = run(conv, six, "6d", "quat").values
    mixed = run(conv, odd, "6d", "quat")
    rare = np.zeros(64, dtype=bool)
    for k in range(4):
        rare[k:64:7] = True
    assert np.array_equal(plain[~rare], mixed.values[~rare])
    truth = oracle.from_values("6d", odd.astype(conv.dtype).astype(float))
    assert_rotation(conv, "quat", mixed, truth, "6d of any size")


def test_reflected_and_singular_matrices_are_nan_rows(conv):
    r = oracle.random_rotations(1, seed=2).as_matrix()[0]
    good = r.reshape(9)
    bad = [
        -r,  # det -1
        r @ np.diag([1, 1, -1]),  # a reflection
        np.diag([1.0, -1.0, 1.0]),
        np.zeros((3, 3)),
        np.outer([1, 2, 3], [1, 0, 0]),  # rank 1
        np.array([[1, 0, 0], [0, 1, 0], [0, 0, 0.0]]),  # rank 2
        np.array([[1, 0, 0], [0, 1, 0], [1, 0, 0.0]]),  # two equal rows
    ]
    rows = np.array([good] + [b.reshape(9) for b in bad] + [good])
    for layout in ("matrix", "matrix:col"):
        for dst in ("quat", "euler:ZYX", "matrix", "rotvec"):
            res = run(conv, rows, layout, dst)
            assert list(res.status & 1) == [0] + [1] * len(bad) + [0], f"{layout} -> {dst}"
            assert res.n_invalid == len(bad)
            assert np.all(np.isnan(res.values[1:-1]))
            assert np.all(np.isfinite(res.values[[0, -1]]))


# --------------------------------------------------------------------- NaN / Inf rows

@pytest.mark.parametrize("src", SPECS, ids=IDS)
def test_non_finite_anywhere_gives_a_nan_row_only(conv, src):
    truth = oracle.random_rotations(11, seed=4)
    clean = oracle.to_values(src, truth)
    rows, bad_rows = [], []
    for col in range(src.ncols):
        for v in (np.nan, np.inf, -np.inf):
            row = clean[len(rows) % len(clean)].copy()
            row[col] = v
            bad_rows.append(len(rows) + len(clean))
            rows.append(row)
    a = np.concatenate([clean, np.array(rows), clean])  # bad rows in the middle, n = 22 + 3k
    # the clean rows on their own are right (each output spec's own accuracy is the pair
    # tests' business; here: that they are the same with bad rows around them)
    assert_rotation(conv, "quat", run(conv, clean, src, "quat"), truth, what=f"{src.text} clean rows")
    for dst in ("quat", "matrix", "euler:zxz:deg", "rotvec", "gibbs", "6d", "axisangle"):
        res = run(conv, a, src, dst)
        want = np.zeros(len(a), dtype=np.uint8)
        want[bad_rows] = 1
        assert np.array_equal(res.status & 1, want), dst
        assert np.all(np.isnan(res.values[bad_rows])), dst
        n = len(clean)
        alone = run(conv, clean, src, dst)
        # the good rows around the bad ones: bit for bit what they give on their own
        np.testing.assert_array_equal(res.values[:n], alone.values)
        np.testing.assert_array_equal(res.values[-n:], alone.values)


# ------------------------------------------------------------------- strict and signs

def test_strict_names_the_row(conv):
    a = oracle.to_values("quat", oracle.random_rotations(10, seed=1))
    a[3] = np.nan
    a[7] = 0
    with pytest.raises(InvalidRowsError, match=r"row 4 is not a rotation") as info:
        conv.convert_chunk(a, QUAT, parse_spec("matrix"), strict=True)
    assert list(info.value.rows) == [3, 7]
    assert "2 such row" in str(info.value)
    track = Track(rows_done=1000)
    with pytest.raises(InvalidRowsError, match=r"^data\.csv: row 1004 ") as info:
        conv.convert_chunk(a, QUAT, parse_spec("matrix"), strict=True, track=track, where="data.csv: ")
    # without strict: NaN rows counted in the track, first bad rows remembered (1-based)
    track = Track()
    conv.convert_chunk(a, QUAT, parse_spec("matrix"), track=track)
    conv.convert_chunk(a, QUAT, parse_spec("matrix"), track=track)
    assert track.n_invalid == 4 and track.rows_done == 20
    assert track.first_invalid == [4, 8, 14, 18]
    m = a.copy()
    m[3] = 1
    m = run(conv, m, QUAT, "matrix").values
    m[5, :3] *= -1  # a reflection
    with pytest.raises(InvalidRowsError, match=r"row 6 .*determinant"):
        conv.convert_chunk(m, parse_spec("matrix"), QUAT, strict=True)


def test_strict_through_the_api():
    a = np.array([[1.0, 0, 0, 0], [np.nan, 0, 0, 0]])
    with pytest.raises(InvalidRowsError, match="row 2"):
        convert(a, "quat", "matrix", device="numpy", strict=True)
    out = convert(a, "quat", "matrix", device="numpy")
    assert np.all(np.isnan(out[1])) and np.allclose(out[0], np.eye(3).ravel(), rtol=0, atol=1e-15)


def _signed_track(n, seed):
    """A smooth quaternion track with random sign flips, w sometimes negative."""
    t = np.linspace(0, 6, n)
    truth = Rotation.from_rotvec(np.stack([2 * np.sin(t), np.cos(1.3 * t), 0.5 * t], axis=1))
    q = truth.as_quat(scalar_first=True)
    flips = np.random.default_rng(seed).random(n) < 0.4
    q[flips] *= -1
    return q, truth


def test_sign_keep_positive(conv):
    q, truth = _signed_track(101, seed=1)
    q = q.astype(conv.dtype)
    res = conv.convert_chunk(q, QUAT, QUAT)  # default for quaternion input: keep
    np.testing.assert_allclose(res.values, q, rtol=0, atol=4 * np.finfo(conv.dtype).eps)
    assert np.array_equal(np.sign(res.values[:, 0]), np.sign(q[:, 0]))
    res = conv.convert_chunk(q, QUAT, parse_spec("quat:xyzw"), sign="positive")
    assert np.all(res.values[:, 3] >= 0)
    assert_rotation(conv, "quat:xyzw", res, truth)
    # w == 0: the first non-zero of x, y, z is made positive
    zero_w = np.array([[0, -1, 0, 0], [0, 0, -1, 1], [0, 0, 0, -1], [-0.0, 1, 0, 0]], dtype=conv.dtype)
    res = conv.convert_chunk(zero_w, QUAT, QUAT, sign="positive")
    # magnitudes: the normalised input, to the 4 eps of the keep case above (the kernels
    # normalise by sqrt(n2) * (1/n2); NumPy's 1/sqrt(2) is the other neighbour of 1/sqrt 2)
    np.testing.assert_allclose(np.abs(res.values), np.abs(zero_w) / np.linalg.norm(zero_w, axis=1)[:, None],
                               rtol=0, atol=4 * np.finfo(conv.dtype).eps)
    assert np.array_equal(res.values == 0, zero_w == 0)
    first_nonzero = res.values[np.arange(4), 1 + np.argmax(res.values[:, 1:] != 0, axis=1)]
    assert np.all(first_nonzero > 0)


def test_sign_continuous_across_chunks_skipping_nan_rows(conv):
    q, truth = _signed_track(300, seed=2)
    q[[50, 51, 199, 200]] = np.nan  # NaN rows, one at a chunk boundary below
    src_specs = {"quat": q, "matrix": oracle.to_values("matrix", truth)}
    src_specs["matrix"][[50, 51, 199, 200]] = np.nan
    for name, a in src_specs.items():
        src = parse_spec(name)
        whole = conv.convert_chunk(a, src, QUAT, sign="continuous").values
        track = Track()
        parts = [conv.convert_chunk(a[i:j], src, QUAT, sign="continuous", track=track).values.copy()
                 for i, j in ((0, 7), (7, 200), (200, 201), (201, 256), (256, 300))]
        chunked = np.concatenate(parts)
        np.testing.assert_array_equal(np.isnan(chunked), np.isnan(whole))
        np.testing.assert_array_equal(chunked, whole)
        valid = chunked[~np.isnan(chunked[:, 0])]
        assert np.all(np.sum(valid[1:] * valid[:-1], axis=1) >= 0), name
        assert track.n_invalid == 4 and track.rows_done == 300
        ok = ~np.isnan(a[:, 0])
        err = oracle.angular_error("quat", chunked[ok], truth[np.flatnonzero(ok)])
        assert err.max() <= tol(conv)
    # matrix input defaults to continuous
    res = conv.convert_chunk(src_specs["matrix"], parse_spec("matrix"), QUAT).values
    v = res[~np.isnan(res[:, 0])]
    assert np.all(np.sum(v[1:] * v[:-1], axis=1) >= 0)


def test_bad_sign_mode(conv):
    from rotcli.errors import RotcliUsageError

    with pytest.raises(RotcliUsageError, match="--sign"):
        conv.convert_chunk(np.eye(4)[:1], QUAT, QUAT, sign="up")


# --------------------------------------------------------------- dtypes, layouts, sizes

def test_input_dtype_order_and_strides(conv):
    truth = oracle.random_rotations(37, seed=12)
    a = oracle.to_values("matrix", truth)
    want = run(conv, a, "matrix", "euler:YXZ").values
    big = np.zeros((74, 12))
    big[::2, 2:11] = a
    variants = {
        "fortran": np.asfortranarray(a),
        "strided rows and columns": big[::2, 2:11],
        "reversed rows": a[::-1][::-1],
        "float32" if conv.precision == "double" else "float64": a.astype(np.float32 if conv.precision == "double" else np.float64),
        "transposed view": np.ascontiguousarray(a.T).T,
    }
    for name, v in variants.items():
        res = conv.convert_array(v, parse_spec("matrix"), parse_spec("euler:YXZ"))
        assert res.values.dtype == conv.dtype and res.values.flags.c_contiguous, name
        if name.startswith("float"):
            rounded = Rotation.from_matrix(oracle.polar_rotation(v.astype(float).reshape(-1, 3, 3)))
            assert_rotation(conv, "euler:YXZ", res, rounded, name)
        else:
            np.testing.assert_array_equal(res.values, want, err_msg=name)
    # integer input: exact axis maps and integer quaternions
    ints = _integer_rotation_matrices().reshape(-1, 9).astype(np.int64)
    res = conv.convert_array(ints, parse_spec("matrix"), QUAT)
    assert_rotation(conv, "quat", res, Rotation.from_matrix(ints.reshape(-1, 3, 3).astype(float)))
    res = conv.convert_array(np.array([[2, 0, 0, 0], [0, 0, 0, 3]], dtype=np.int32), QUAT, parse_spec("rotvec"))
    np.testing.assert_allclose(res.values, [[0, 0, 0], [0, 0, np.pi]], rtol=0, atol=tol(conv))


@pytest.mark.parametrize("n", [0, 1, 2, 7, 8, 9, 15, 16, 17, 33, 255, 257, 2047, 2049, 4095, 4097, 5003])
def test_sizes_around_vector_width_and_local_size(conv, n):
    truth = oracle.random_rotations(max(n, 1), seed=n)[:n] if n else None
    src, dst = parse_spec("quat"), parse_spec("euler:zyz")
    a = truth.as_quat(scalar_first=True) if n else np.zeros((0, 4))
    res = conv.convert_array(a, src, dst)
    assert res.values.shape == (n, 3) and res.status.shape == (n,)
    assert res.n_invalid == 0 and res.n_gimbal == 0
    if n:
        assert_rotation(conv, dst, res, truth, f"n={n}")
        # the last row (in the partial vector) is right, not zero or stale
        ref = get_converter("numpy", conv.precision).convert_array(a, src, dst).values
        np.testing.assert_allclose(res.values, ref, rtol=0, atol=1e-9 if conv.precision == "double" else 2e-4)


def test_output_buffers_are_reused_or_replaced(conv):
    truth = oracle.random_rotations(10, seed=13)
    a = truth.as_quat(scalar_first=True)
    out = np.full((10, 9), 7.0, dtype=conv.dtype)
    st = np.full(10, 9, dtype=np.uint8)
    res = conv.convert_array(a, QUAT, parse_spec("matrix"), out=out, status=st)
    assert_rotation(conv, "matrix", res, truth)
    assert np.all(res.status == 0)
    wrong = np.zeros((3, 9), dtype=conv.dtype)
    res = conv.convert_array(a, QUAT, parse_spec("matrix"), out=wrong)
    assert res.values.shape == (10, 9)
    assert_rotation(conv, "matrix", res, truth)


def test_api_convert_shapes():
    q = np.array([1.0, 0, 0, 0])
    np.testing.assert_allclose(convert(q, "quat", "matrix", device="numpy"), np.eye(3).ravel(), rtol=0, atol=1e-15)
    np.testing.assert_allclose(convert([[1, 0, 0, 0]], "quat", "rotvec", device="numpy"), [[0, 0, 0]], rtol=0, atol=1e-15)
    from rotcli.errors import RotcliUsageError

    out = convert(np.zeros((0, 4)), "quat", "euler:ZYX", device="numpy")
    assert out.shape == (0, 3)
    with pytest.raises(RotcliUsageError, match=r"quat:wxyz has 4 columns.*\(5, 3\)"):
        convert(np.zeros((5, 3)), "quat", "matrix", device="numpy")


@pytest.mark.parametrize("scale", [1.0, 50.0, 3e4, 9e5, 3e6, 1e9])
def test_large_angles_reduce_exactly(conv64, scale):
    """Angles far beyond 2*pi: the kernels' inline sin/cos (four-part pi/2 reduction up
    to half-angles of 1.5e9 rad) give the same rotation as scipy's sin/cos of that double.
    (Beyond, PoCL's library sin/cos is used; there one ulp of the input is already 2e-7.)"""
    from scipy.spatial.transform import Rotation as Rot

    rng = np.random.default_rng(int(scale) % 1000)
    e = rng.uniform(-1, 1, size=(257, 3)) * scale
    got = conv64.convert_array(e, parse_spec("euler:ZYX"), parse_spec("quat")).values
    want = Rot.from_euler("ZYX", e).as_quat(scalar_first=True)
    d = np.abs(np.sum(got * want, axis=1))
    assert np.all(np.abs(1 - d) < 1e-15)
    axis = rng.normal(size=(257, 3))
    rv = axis / np.linalg.norm(axis, axis=1, keepdims=True) * rng.uniform(0, 2, size=(257, 1)) * scale
    got = conv64.convert_array(rv, parse_spec("rotvec"), parse_spec("quat")).values
    want = Rot.from_rotvec(rv).as_quat(scalar_first=True)
    err = oracle.quat_angle(got, want)
    # |rv| itself is only known to an ulp or so (it is a rounded norm): 4 ulps of the angle
    assert np.all(err <= 1e-12 + 4 * np.finfo(float).eps * np.linalg.norm(rv, axis=1))


@pytest.mark.parametrize("src", ["rotvec", "quat", "mrp", "gibbs"])
def test_rare_paths_do_not_change_the_neighbouring_rows(conv, src):
    """A row on a rare path (rotvec beyond pi, huge quaternion/MRP/Gibbs) shares its
    vector block with ordinary rows: theirs stay bit-identical to a run without it, and
    the rare rows themselves are right."""
    base = Rotation.random(64, random_state=3)
    a = {"rotvec": base.as_rotvec(), "quat": base.as_quat(scalar_first=True), "mrp": base.as_mrp(),
         "gibbs": run(conv, base.as_quat(scalar_first=True), "quat", "gibbs").values}[src]
    a = np.asarray(a, dtype=conv.dtype)
    odd = a.copy()
    rare = np.random.default_rng(5).choice(64, size=9, replace=False)
    odd[rare] *= {"rotvec": 2.5, "quat": 1e20, "mrp": 1e9, "gibbs": 1e16}[src]
    keep = np.setdiff1d(np.arange(64), rare)
    for dst in ("quat", "matrix", "rotvec", "mrp", "euler:ZYX"):
        plain = run(conv, a, src, dst).values
        mixed = run(conv, odd, src, dst).values
        assert np.array_equal(plain[keep], mixed[keep]), (src, dst)
    got = Rotation.from_quat(run(conv, odd, src, "quat").values.astype(float), scalar_first=True)
    x = odd.astype(float)
    truth = {"rotvec": Rotation.from_rotvec, "quat": lambda v: Rotation.from_quat(v, scalar_first=True),
             "mrp": Rotation.from_mrp,
             "gibbs": lambda v: Rotation.from_quat(np.hstack([np.ones((64, 1)), v]), scalar_first=True)}[src](x)
    err = (got.inv() * truth).magnitude()
    assert err.max() < tol(conv), (src, err.max())


def test_rotvec_around_pi_where_the_series_hands_over(conv):
    """Rotation vectors within a few ulps to 1e-6 of pi, either side (the series in
    angle^2 below, sin/cos above), agree with scipy."""
    rng = np.random.default_rng(8)
    axis = rng.normal(size=(200, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    rel = np.array([1e-15, 1e-12, 1e-9, 1e-6] * 50)[:, None]
    rv = np.asarray(axis * np.pi * (1 + rng.uniform(-1, 1, size=(200, 1)) * rel), dtype=conv.dtype)
    got = Rotation.from_quat(run(conv, rv, "rotvec", "quat").values.astype(float), scalar_first=True)
    err = (got.inv() * Rotation.from_rotvec(rv.astype(float))).magnitude()
    assert err.max() < tol(conv), err.max()


def test_nearly_unit_quaternions_either_side_of_the_series_switch(conv):
    """|q|^2 within 2e-3 of 1 is normalised by a series, further out by a square root:
    quaternions on both sides (and mixed in one block) give scipy's rotation."""
    base = Rotation.random(240, random_state=12)
    q = base.as_quat(scalar_first=True)
    e = np.array([1e-12, -1e-7, 1e-4, -1e-4, 1.9e-3, -1.9e-3, 2.1e-3, -2.1e-3, 0.3, -0.3, 3.0, 1e-16])
    q = np.asarray(q * np.sqrt(1 + np.tile(e, 20))[:, None], dtype=conv.dtype)
    truth = Rotation.from_quat(q.astype(float), scalar_first=True)
    for dst in ("quat", "rotvec", "mrp", "matrix", "axisangle"):
        assert_rotation(conv, dst, run(conv, q, "quat", dst), truth, f"nearly unit -> {dst}")
    norm = np.linalg.norm(run(conv, q, "quat", "quat:xyzw").values.astype(float), axis=1)
    assert np.abs(norm - 1).max() <= 8 * np.finfo(conv.dtype).eps
    m = run(conv, q, "quat", "matrix").values.astype(float).reshape(-1, 3, 3)
    assert np.abs(m @ m.transpose(0, 2, 1) - np.eye(3)).max() <= 16 * np.finfo(conv.dtype).eps


def test_axis_angle_rare_rows_leave_their_neighbours_alone(conv):
    """Axis-angle rows with angles beyond pi or axes far from unit length (the kernels'
    rare paths) are right, and the ordinary rows of their blocks stay bit-identical."""
    rv = Rotation.random(64, random_state=21).as_rotvec()
    ang = np.linalg.norm(rv, axis=1, keepdims=True)
    a = np.hstack([rv / ang, ang])
    odd = a.copy()
    odd[0:64:5, 3] += 2 * np.pi * np.array([1, -1, 2, -3, 1, 1, -1, 2, 1, -1, 1, 3, 1])[:, None][:, 0]
    odd[1:64:5, :3] *= 7.0
    odd[2:64:5, :3] *= 1e-3
    a, odd = (np.asarray(x, dtype=conv.dtype) for x in (a, odd))
    keep = np.ones(64, dtype=bool)
    for k in range(3):
        keep[k:64:5] = False
    for dst in ("quat", "matrix", "rotvec"):
        assert np.array_equal(run(conv, a, "axisangle", dst).values[keep],
                              run(conv, odd, "axisangle", dst).values[keep]), dst
    x = odd.astype(float)
    truth = Rotation.from_rotvec(x[:, :3] / np.linalg.norm(x[:, :3], axis=1, keepdims=True) * x[:, 3:])
    assert_rotation(conv, "quat", run(conv, odd, "axisangle", "quat"), truth, "axis-angle rare rows")


def test_one_converter_keeps_every_spec_variant_apart(conv):
    # the OpenCL engine keeps one plan (kernel, constant arguments) per (src, dst,
    # positive): layouts, units, Euler sequences and the sign mode must each get their own
    truth = oracle.random_rotations(64, seed=11)
    q = truth.as_quat(scalar_first=True)
    q[::2] *= -1  # w < 0 on half the rows: "positive" changes them
    variants = ["quat", "quat:xyzw", "matrix", "matrix:col", "euler:ZYX", "euler:zyx", "euler:ZYX:deg",
                "euler:XYZ", "rotvec", "rotvec:deg", "axisangle", "axisangle:deg"]
    for _ in range(2):  # the second round runs from the cached plans
        for dst in variants:
            res = run(conv, q, "quat", dst)
            assert_rotation(conv, dst, res, truth, what=f"quat -> {dst}")
            if parse_spec(dst).kind != "quat":  # the values themselves, in this spec's units
                want = oracle.to_values(parse_spec(dst), truth)
                unit = 180 / np.pi if parse_spec(dst).degrees else 1.0  # the tolerance in degrees
                assert np.allclose(res.values, want, rtol=0, atol=tol(conv) * unit), dst
        kept = run(conv, q, "quat", "quat")
        pos = run(conv, q, "quat", "quat", positive=True)
        assert np.array_equal(np.sign(kept.values[:, 0]), np.sign(q[:, 0]))
        assert np.all(pos.values[:, 0] >= 0)
        assert np.allclose(np.abs(pos.values), np.abs(kept.values), rtol=0, atol=tol(conv))
