"""The device-buffer path (issue 34): on a device without host-unified memory (a discrete
GPU, Oclgrind) rotcli copies into device buffers and back, in double-buffered pieces on
two queues (rotcli/engine/context.py, Pipeline).  Forced here on the default device (PoCL,
which has unified memory and otherwise keeps its zero-copy buffers), so that the path is
tested on every machine with OpenCL; tests/test_oclgrind.py runs it on Oclgrind."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

import oracle
from rotcli.engine.context import DeviceContext, get_context
from rotcli.engine.convert import convert_cl
from rotcli.engine.device import choose_device
from rotcli.engine.resample import prepare_track, resample_cl
from rotcli.reference import resample as ref
from rotcli.specs import parse_spec

SENTINEL = -7.25e33  # in the rows past a call's output: nothing may write there


@pytest.fixture(scope="module")
def contexts():
    from rotcli.engine.device import list_devices

    default = next((d for d in list_devices() if d.default), None)
    if default is None:
        pytest.skip("no OpenCL device on this machine")
    choice = choose_device(default.index)
    copying = DeviceContext(choice, "double")  # its own context: the shared one is left as it is
    copying.unified = False
    copying.transfer_rows = 1000  # several pieces, both queues
    return get_context(choice, "double"), copying


def _with_tail(n, k, dtype, fill):
    big = np.full((n + 5, k) if k else n + 5, fill, dtype=dtype)
    return big, big[:n]


@pytest.mark.parametrize("src, dst", [("quat", "euler:ZYX"), ("quat", "matrix"), ("rotvec", "quat")])
def test_device_buffers_agree_with_zero_copy_and_scipy(contexts, src, dst):
    """Planted bug: in_buffer of a non-unified device creates the buffer without the copy in."""
    zero, copying = contexts
    n = 4099  # above the chunk floor, no multiple of the pieces, work-groups or lanes
    truth = oracle.random_rotations(n, seed=34)
    a = oracle.to_values(parse_spec(src), truth).astype(np.float64)
    a[10] = np.nan
    got = {}
    for name, ctx in (("zero-copy", zero), ("copies", copying)):
        k = parse_spec(dst).ncols
        big, out = _with_tail(n, k, np.float64, SENTINEL)
        sbig, status = _with_tail(n, 0, np.uint8, 0xA5)
        values, st = convert_cl(ctx, a, parse_spec(src), parse_spec(dst), out=out, status=status)
        assert values is out and st is status
        assert np.all(big[n:] == SENTINEL) and np.all(sbig[n:] == 0xA5), name
        got[name] = (values.copy(), st.copy())
    assert copying._second_queue is not None  # the pieces went to two queues
    assert np.array_equal(got["copies"][0], got["zero-copy"][0], equal_nan=True)
    assert np.array_equal(got["copies"][1], got["zero-copy"][1])
    ok = np.ones(n, bool)
    ok[10] = False
    assert np.all(np.isnan(got["copies"][0][10])) and got["copies"][1][10] & 1
    err = oracle.angular_error(dst, got["copies"][0][ok], truth[ok])
    assert err.max() <= 1e-12


def test_device_buffers_resample_agrees_with_zero_copy_and_scipy(contexts):
    """Planted bug: read_back of a non-unified device queues no copy out (results never come back)."""
    zero, copying = contexts
    rng = np.random.default_rng(5)
    t = np.cumsum(rng.uniform(0.01, 0.03, 1500))
    t -= t[0]
    q = ref.align_keys(oracle.random_rotations(1500, seed=6).as_quat(scalar_first=True))
    new = np.sort(rng.uniform(0, t[-1], 5003))  # more than two pieces of 2048 samples
    got = {}
    for name, ctx in (("zero-copy", zero), ("copies", copying)):
        track = prepare_track(ctx, t, q, "slerp")
        big, out = _with_tail(new.shape[0], 4, np.float64, SENTINEL)
        res = resample_cl(ctx, track, new, "clamp", out=out)
        assert res is out and np.all(big[new.shape[0]:] == SENTINEL), name
        got[name] = res.copy()
    assert np.array_equal(got["copies"], got["zero-copy"])
    want = Slerp(t, Rotation.from_quat(q, scalar_first=True))(new)
    assert oracle.angle_between(Rotation.from_quat(got["copies"], scalar_first=True), want).max() <= 1e-12
