"""Non-temporal stores of quaternion and matrix rows (kernels/convert.cl NT_STORES): when the engine
asks for them (use_nontemporal), how it places the outputs it allocates (alloc_out), and
that both store paths write the same bytes."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from conftest import get_converter
from scipy.spatial.transform import Rotation

from rotcli.engine import convert as convert_mod
from rotcli.engine.convert import alloc_out, use_nontemporal
from rotcli.reference.convert import from_quat
from rotcli.specs import parse_spec

CTX = SimpleNamespace(nontemporal=True, precision="double", convert_vector_width=4)


def _at(n: int, k: int, offset: int, base: np.ndarray | None = None, dtype=np.float64) -> np.ndarray:
    """An (n, k) array whose first byte lies ``offset`` bytes past a 4096-byte boundary."""
    item = np.dtype(dtype).itemsize
    raw = np.empty(n * k * item + 8192, dtype=np.uint8)
    start = (offset - raw.ctypes.data) % 4096
    return raw[start:start + n * k * item].view(dtype).reshape(n, k)


def test_nontemporal_only_for_aligned_four_and_nine_column_double_outputs():
    a4, a9 = _at(64, 4, 0), _at(64, 9, 0)
    assert use_nontemporal(CTX, a9, _at(64, 4, 0))
    assert use_nontemporal(CTX, a4, _at(64, 9, 0))
    assert not use_nontemporal(CTX, a9, _at(64, 4, 16))  # not 32-byte aligned
    assert not use_nontemporal(CTX, a4, _at(64, 9, 2056))
    assert not use_nontemporal(CTX, a4, _at(64, 3, 2048))  # 3 and 6 columns: plain stores
    assert not use_nontemporal(CTX, a4, _at(64, 6, 2048))
    assert not use_nontemporal(SimpleNamespace(**{**vars(CTX), "precision": "single"}), a9, _at(64, 4, 0))
    assert not use_nontemporal(SimpleNamespace(**{**vars(CTX), "nontemporal": False}), a9, _at(64, 4, 0))
    assert not use_nontemporal(SimpleNamespace(**{**vars(CTX), "convert_vector_width": 1}), a9, _at(64, 4, 0))
    assert not use_nontemporal(SimpleNamespace(), a9, _at(64, 4, 0))  # a context without the flag


@pytest.mark.parametrize("k", [4, 9])
@pytest.mark.parametrize("out_off,ok", [(0, False), (64, False), (480, False), (512, True), (2048, True),
                                        (4064, True)])
def test_same_width_outputs_keep_clear_of_the_input_modulo_4k(out_off, ok, k):
    """4K aliasing: an output trailing its same-width input by under 512 bytes (mod 4096)
    made the non-temporal kernel twice as slow; there the plain stores are used."""
    a = _at(64, k, 96)
    assert use_nontemporal(CTX, a, _at(64, k, 96 + out_off)) is ok


@pytest.mark.parametrize("k_out", [4, 9, 3])
@pytest.mark.parametrize("k_in,in_off", [(4, 0), (4, 16), (4, 4088), (9, 8), (9, 4072), (3, 24), (6, 0)])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_alloc_out_is_aligned_and_clear_of_the_input(k_in, in_off, dtype, k_out):
    a = _at(37, k_in, in_off, dtype=dtype)
    out = alloc_out(a, k_out, dtype)
    assert out.shape == (37, k_out) and out.dtype == dtype and out.flags.c_contiguous and out.flags.writeable
    assert out.ctypes.data % 64 == 0
    if dtype == np.float64 and k_out in (4, 9):
        assert use_nontemporal(CTX, a, out)
    out[:] = 1.0  # the whole view lies inside its allocation
    assert np.all(out == 1.0)
    assert alloc_out(a[:0], k_out, dtype).shape == (0, k_out)


# (input, output, positive: the w >= 0 sign rule)
PAIRS = [("quat", "quat:xyzw", False), ("gibbs", "quat", False), ("mrp", "quat", False), ("matrix", "quat", False),
         ("rotvec", "quat", False), ("6d", "quat", False), ("euler:ZYX", "quat", False),
         ("axisangle", "quat", False), ("quat", "quat", True), ("matrix", "quat:xyzw", True),
         ("quat", "matrix", False), ("rotvec", "matrix:col", False), ("matrix", "matrix:col", False),
         ("euler:zxz", "matrix", False), ("6d", "matrix", False)]


def _inputs(src, n):
    q = Rotation.random(max(n, 1), random_state=n).as_quat(scalar_first=True)[:n]
    a = np.ascontiguousarray(from_quat(q, src)[0])
    if n > 3:
        a[1] = np.nan  # a bad row: its neighbours must not change
        a[2] *= 3.0    # non-unit where the kind allows it
    return a


@pytest.mark.parametrize("n", [1, 3, 4, 7, 8, 16, 19, 1003])
@pytest.mark.parametrize("pair", PAIRS, ids=[f"{s}>{d}{'+' if p else ''}" for s, d, p in PAIRS])
def test_both_store_paths_write_the_same_bytes(pair, n, monkeypatch):
    conv = get_converter("opencl", "double")
    src, dst, positive = parse_spec(pair[0]), parse_spec(pair[1]), pair[2]
    a = _inputs(src, n)
    asked = []
    real = convert_mod.use_nontemporal

    def spy(ctx, ai, oi):
        asked.append(real(ctx, ai, oi))
        return asked[-1]

    monkeypatch.setattr(convert_mod, "use_nontemporal", spy)
    nt_out = alloc_out(a, dst.ncols, np.float64)
    res = conv.convert_array(a, src, dst, positive, out=nt_out, status=np.empty(n, np.uint8))
    nt_vals, nt_st = res.values.copy(), res.status.copy()
    plain_out = _at(n, dst.ncols, 8)  # not 32-byte aligned: plain stores
    res = conv.convert_array(a, src, dst, positive, out=plain_out, status=np.empty(n, np.uint8))
    plain_vals, plain_st = res.values, res.status
    ctx = conv._ctx
    assert asked[-1] is False
    assert asked[0] is bool(getattr(ctx, "nontemporal", False) and ctx.convert_vector_width >= 4)
    assert plain_vals.ctypes.data == plain_out.ctypes.data  # the buffer given was used
    np.testing.assert_array_equal(nt_vals, plain_vals)
    np.testing.assert_array_equal(nt_st, plain_st)
    ref = get_converter("numpy", "double").convert_array(a, src, dst, positive)
    np.testing.assert_array_equal(np.isnan(nt_vals), np.isnan(ref.values))
    np.testing.assert_allclose(nt_vals, ref.values, rtol=0, atol=1e-12, equal_nan=True)


@pytest.mark.parametrize("pair", [("quat", "quat:xyzw"), ("rotvec", "matrix")], ids=["quat>quat", "rotvec>matrix"])
def test_kernel_ignores_the_flag_for_a_misaligned_output(pair, monkeypatch):
    """The kernel checks the alignment itself: a host that asked for non-temporal stores
    into misaligned memory gets plain stores, not a crash."""
    conv = get_converter("opencl", "double")
    src, dst = parse_spec(pair[0]), parse_spec(pair[1])
    a = _inputs(src, 1003)
    monkeypatch.setattr(convert_mod, "use_nontemporal", lambda ctx, ai, oi: True)
    out = _at(1003, dst.ncols, 8)
    vals = conv.convert_array(a, src, dst, out=out, status=np.empty(1003, np.uint8)).values
    ref = get_converter("numpy", "double").convert_array(a, src, dst)
    np.testing.assert_allclose(vals, ref.values, rtol=0, atol=1e-12, equal_nan=True)
