"""Property tests (hypothesis, bounded and deterministic) of the conversion engine.

Rotations are drawn as quaternions whose components mix ordinary values with the
awkward ones (0, +-1, tiny, equal magnitudes), which lands on 180 degree turns, gimbal
lock and the identity far more often than uniform sampling would.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

import oracle
from conftest import COMBO_IDS, COMBOS, get_converter
from rotcli.specs import all_specs, parse_spec

SPECS = all_specs()
QUAT = parse_spec("quat")
NON_QUAT = [s for s in SPECS if s.kind != "quat"]

SETTINGS = settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

_component = st.one_of(
    st.floats(-1, 1, allow_nan=False, width=64),
    st.sampled_from([0.0, 1.0, -1.0, 0.5, -0.5, 1e-9, -1e-9, 1e-15, np.sqrt(0.5), -np.sqrt(0.5)]),
)


@st.composite
def quaternions(draw, min_rows=1, max_rows=12):
    """(n, 4) unit quaternions (w, x, y, z), with special values frequent."""
    n = draw(st.integers(min_rows, max_rows))
    q = draw(arrays(np.float64, (n, 4), elements=_component))
    norms = np.linalg.norm(q, axis=1)
    q = q[norms > 1e-3]
    if len(q) == 0:
        q = np.array([[1.0, 0, 0, 0]])
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _finite_in(spec, q):
    """Rows of q that ``spec`` can hold finitely (Gibbs is infinite at 180 degrees)."""
    if spec.kind == "gibbs":
        return q[np.abs(q[:, 0]) > 1e-6]
    return q


def _angle_tol(conv, factor=1.0):
    return factor * (1e-12 if conv.precision == "double" else 1e-5)


@pytest.mark.parametrize("backend,precision", COMBOS, ids=COMBO_IDS)
@SETTINGS
@given(q=quaternions(), a=st.sampled_from(SPECS), b=st.sampled_from(SPECS))
def test_round_trip_is_the_same_rotation(backend, precision, q, a, b):
    """A -> B -> A describes the rotation that A described."""
    conv = get_converter(backend, precision)
    q = _finite_in(b, _finite_in(a, q))
    if len(q) == 0:
        return
    truth = Rotation.from_quat(q, scalar_first=True)
    va = oracle.to_values(a, truth).astype(conv.dtype)
    truth_a = oracle.from_values(a, va)  # the rotation the (rounded) A values describe
    vb = conv.convert_array(va, a, b)
    assert vb.n_invalid == 0
    back = conv.convert_array(vb.values, b, a)
    assert back.n_invalid == 0
    err = oracle.angular_error(a, back.values, truth_a)
    # single: the intermediate B values are rounded to float32 once more
    assert err.max() <= _angle_tol(conv, 2.0), (a.text, b.text, err.max())


@pytest.mark.parametrize("backend", ["opencl", "numpy"])
@SETTINGS
@given(q1=quaternions(min_rows=5, max_rows=5), q2=quaternions(min_rows=5, max_rows=5),
       dst=st.sampled_from(SPECS))
def test_composition_is_consistent(backend, q1, q2, dst):
    """matrix(q1 q2) = matrix(q1) matrix(q2), and converting the product through any spec
    gives the product of the rotations."""
    conv = get_converter(backend, "double")
    n = min(len(q1), len(q2))
    q1, q2 = q1[:n], q2[:n]
    m1 = conv.convert_array(q1, QUAT, parse_spec("matrix")).values.reshape(-1, 3, 3)
    m2 = conv.convert_array(q2, QUAT, parse_spec("matrix")).values.reshape(-1, 3, 3)
    # the product quaternion from scipy (the oracle), not from rotcli's own product
    truth = Rotation.from_quat(q1, scalar_first=True) * Rotation.from_quat(q2, scalar_first=True)
    prod = truth.as_quat(scalar_first=True)
    m12 = conv.convert_array(prod, QUAT, parse_spec("matrix")).values.reshape(-1, 3, 3)
    np.testing.assert_allclose(m12, m1 @ m2, rtol=0, atol=1e-14)
    # the product matrix read back gives the product quaternion (up to sign)
    qb = conv.convert_array((m1 @ m2).reshape(-1, 9), parse_spec("matrix"), QUAT).values
    assert oracle.quat_angle(qb, prod).max() <= 1e-12
    # and through any other spec
    ok = np.abs(prod[:, 0]) > 1e-6 if dst.kind == "gibbs" else np.ones(n, bool)
    if ok.any():
        out = conv.convert_array(prod[ok], QUAT, dst).values
        assert oracle.angular_error(dst, out, truth[np.flatnonzero(ok)]).max() <= 1e-12


EULER_RAD = [s for s in SPECS if s.kind == "euler" and not s.degrees]
_angle = st.one_of(st.floats(-np.pi, np.pi, allow_nan=False),
                   st.sampled_from([0.0, np.pi / 2, -np.pi / 2, np.pi, -np.pi]))


@pytest.mark.parametrize("backend", ["opencl", "numpy"])
@settings(SETTINGS, max_examples=10)
@given(angles=arrays(np.float64, (24, 3), elements=_angle, fill=st.nothing()))
def test_euler_is_the_composition_of_its_axis_rotations(backend, angles):
    """euler:ABC (a, b, c) = R_A(a) R_B(b) R_C(c) intrinsic, R_C(c) R_B(b) R_A(a) extrinsic;
    each factor an elementary rotation made by scipy from its rotation vector.

    Every sequence on every example (drawn from 24, 60 examples had missed XZX); the
    angles drawn one by one (no fill value), 24 rows of them."""
    conv = get_converter(backend, "double")
    for spec in EULER_RAD:
        seq = spec.layout  # read here, not through rotcli's Spec helpers
        ms = []
        for i, letter in enumerate(seq.lower()):
            rv = np.zeros((len(angles), 3))
            rv[:, "xyz".index(letter)] = angles[:, i]
            ms.append(Rotation.from_rotvec(rv).as_matrix())
        want = ms[2] @ ms[1] @ ms[0] if seq.islower() else ms[0] @ ms[1] @ ms[2]
        got = conv.convert_array(angles, spec, parse_spec("matrix")).values.reshape(-1, 3, 3)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-14, err_msg=spec.text)
        # and back: the angles written describe the same rotation (gimbal lock or not)
        back = conv.convert_array(angles, spec, spec)
        again = conv.convert_array(back.values, spec, parse_spec("matrix")).values.reshape(-1, 3, 3)
        np.testing.assert_allclose(again, want, rtol=0, atol=2e-15 * 8, err_msg=spec.text)


@pytest.mark.parametrize("backend,precision", COMBOS, ids=COMBO_IDS)
@SETTINGS
@given(q=quaternions(), dst=st.sampled_from(NON_QUAT))
def test_q_and_minus_q_give_the_same_output(backend, precision, q, dst):
    conv = get_converter(backend, precision)
    q = q.astype(conv.dtype)
    r1 = conv.convert_array(q, QUAT, dst)
    r2 = conv.convert_array(-q, QUAT, dst)
    assert np.array_equal(r1.status, r2.status)
    if dst.kind == "euler":
        # atan2(-b, -a) = atan2(b, a) -/+ pi: equal up to rounding and whole turns
        full = 360.0 if dst.degrees else 2 * np.pi
        d = np.abs((r1.values.astype(float) - r2.values + full / 2) % full - full / 2)
        assert d.max() <= (1e-12 if conv.precision == "double" else 2e-6) * full
    else:
        # matrix entries are products of two components and the vector outputs use the
        # canonical sign first: bit for bit the same
        np.testing.assert_array_equal(r1.values, r2.values)


@pytest.mark.parametrize("backend,precision", COMBOS, ids=COMBO_IDS)
@SETTINGS
@given(q=quaternions(), dst=st.sampled_from(SPECS), layout=st.sampled_from(["wxyz", "xyzw"]),
       scale=st.sampled_from([1e-200, 1e-30, 1e-9, 0.3, 3.7, 1e9, 1e30, 1e200]))
def test_output_is_invariant_to_quaternion_scale(backend, precision, q, dst, layout, scale):
    conv = get_converter(backend, precision)
    if conv.precision == "single" and not 1e-30 <= scale <= 1e30:
        scale = {1e-200: 1e-35, 1e200: 1e35}[scale]  # float32 holds about 1e-38 .. 3e38
    src = parse_spec(f"quat:{layout}")
    a = q if layout == "wxyz" else q[:, [1, 2, 3, 0]]
    unit = conv.convert_array(a.astype(conv.dtype), src, dst)
    scaled = conv.convert_array((a * scale).astype(conv.dtype), src, dst)
    assert scaled.n_invalid == 0 and np.array_equal(unit.status, scaled.status)
    truth = Rotation.from_quat(q, scalar_first=True)
    if dst.kind == "gibbs":
        ok = np.abs(q[:, 0]) > 1e-6
        truth, scaled_v = truth[np.flatnonzero(ok)], scaled.values[ok]
        if not ok.any():
            return
    else:
        scaled_v = scaled.values
    assert oracle.angular_error(dst, scaled_v, truth).max() <= _angle_tol(conv, 2.0)


@pytest.mark.parametrize("backend,precision", COMBOS, ids=COMBO_IDS)
@SETTINGS
@given(q=quaternions(min_rows=3, max_rows=40), dst=st.sampled_from(SPECS), data=st.data())
def test_rows_are_independent(backend, precision, q, dst, data):
    """A row's output does not depend on the rows around it (lanes of one vector)."""
    conv = get_converter(backend, precision)
    q = q.astype(conv.dtype)
    whole = conv.convert_array(q, QUAT, dst).values
    i = data.draw(st.integers(0, len(q) - 1))
    alone = conv.convert_array(q[i:i + 1], QUAT, dst).values
    np.testing.assert_array_equal(alone[0], whole[i])
