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


# ---------------------------------------------------------------------- rates (kernels/rates.cl)


@pytest.fixture(scope="module")
def rate_contexts(contexts):
    """(zero-copy, copies) contexts of their own at 4 work-items a group: integrate's block
    scan covers 4 * ITEMS = 32 steps a block, so 4098 steps recurse twice (129 block
    totals, then 5)."""
    choice = contexts[0].choice
    pair = []
    for unified in (True, False):
        ctx = DeviceContext(choice, "double")
        ctx.unified = ctx.unified and unified
        ctx.local_size = 4
        pair.append(ctx)
    if not pair[0].unified:
        pytest.skip("the default device has no host-unified memory: no zero-copy path to compare")
    return tuple(pair)


def _rate_inputs(n=4099, seed=24):
    from rates_oracle import coning

    rng = np.random.default_rng(seed)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.002, 0.02, n - 1))])
    t[n // 2:] += 0.1  # a gap
    q, _, w_b, _, w_w, _ = coning(t)
    return t, q, w_b, w_w


def _both(rate_contexts, run):
    """(run(zero-copy context), run(copying context))."""
    return tuple(run(ctx) for ctx in rate_contexts)


def test_device_buffers_derive_agrees_with_zero_copy_and_numpy(rate_contexts):
    """angular_velocity / angular_acceleration of samples (uneven steps, NaN rows, a gap) on
    the device-buffer path: bitwise the zero-copy path's, sentinel rows past the output
    untouched, and NumPy's reference to 1e-12 relative (an acceleration relative to
    |w| / smallest step, the size of its terms).  Planted bug caught: read_back of a
    non-unified device queues no copy out."""
    from rotcli.engine.rates import derive_cl
    from rotcli.reference import rates as R

    t, q, w_b, _ = _rate_inputs()
    n = t.shape[0]
    valid = np.ones(n, bool)
    valid[[40, 41, 60, 62]] = False
    q[~valid] = np.nan
    dt = np.concatenate([np.diff(t), [0.0]])
    conn = R.connected_steps(dt[:-1], valid, 0.05)
    left, right = R.run_reach(conn, n)
    for order, frame in ((1, "body"), (2, "world")):
        lo, hi = R.windows(left, right, order)

        def run(ctx):
            big, out = _with_tail(n, 3, np.float64, SENTINEL)
            res = derive_cl(ctx, q, dt, lo, hi, order, frame, out=out)
            assert res is out and np.all(big[n:] == SENTINEL)
            return res.copy()

        zero, copies = _both(rate_contexts, run)
        assert np.array_equal(copies, zero, equal_nan=True)
        with np.errstate(invalid="ignore"):
            want = R.differentiate(q, dt, lo, hi, order, frame)
        ok = np.all(np.isfinite(want), axis=1)
        assert np.array_equal(ok, np.all(np.isfinite(copies), axis=1)) and ok.sum() > n - 20
        scale = 1.0 if order == 1 else np.linalg.norm(w_b, axis=1).max() / np.diff(t).min()
        err = np.linalg.norm(copies[ok] - want[ok], axis=1)
        assert (err <= 1e-12 * np.maximum(np.linalg.norm(want[ok], axis=1), scale)).all(), err.max()


@pytest.mark.parametrize("method", ["slerp", "squad"])
def test_device_buffers_curve_agrees_with_zero_copy_and_numpy(rate_contexts, method):
    """The curve kernel's velocity and acceleration (two outputs read back together) on
    the device-buffer path: bitwise the zero-copy path's, sentinels untouched, NumPy's
    reference to 1e-12 relative (acceleration: relative to |w| / smallest segment)."""
    from rotcli.engine.rates import curve_cl
    from rotcli.reference import interp_rates as IR

    t, q, w_b, _ = _rate_inputs(1500)
    nt = np.random.default_rng(3).uniform(t[0], t[-1], 4099)
    idx, tc, span, _, _ = IR.locate(t, nt, "clamp", None)
    seg = IR.segment_rows(t, ref.align_keys(q), method)
    m = nt.shape[0]

    def run(ctx):
        (bv, vel), (ba, acc) = _with_tail(m, 3, np.float64, SENTINEL), _with_tail(m, 3, np.float64, SENTINEL)
        rv, ra = curve_cl(ctx, seg, idx, tc, span, method, "world", out=(vel, acc))
        assert rv is vel and ra is acc and np.all(bv[m:] == SENTINEL) and np.all(ba[m:] == SENTINEL)
        return np.hstack([rv, ra])

    zero, copies = _both(rate_contexts, run)
    assert np.array_equal(copies, zero)
    want_v, want_a = IR.evaluate(seg[idx], tc, span, method, "world")
    scale = np.linalg.norm(w_b, axis=1).max() / np.diff(t).min()
    for got, want, s in ((copies[:, :3], want_v, 1.0), (copies[:, 3:], want_a, scale)):
        err = np.linalg.norm(got - want, axis=1)
        assert (err <= 1e-12 * np.maximum(np.linalg.norm(want, axis=1), s)).all(), err.max()


@pytest.mark.parametrize("frame", ["body", "world"])
def test_device_buffers_integrate_scan_agrees_with_zero_copy_and_sequential(rate_contexts, frame):
    """integrate's scan on the device-buffer path, recursing twice on the block totals
    (which stay on the device): bitwise the zero-copy path's, the sentinel row past the
    output untouched, and the plain sequential product (an independent loop) to 1e-12
    rad.  Planted bugs caught: the recursion scanning the block totals' host array before
    they are copied back; add_prefix taking the blocks' totals one block late."""
    import rotcli.engine.rates as er
    from rates_oracle import angle_between
    from rotcli.reference import rates as R

    m = 4098
    theta = np.random.default_rng(7).normal(size=(m, 3)) * 0.05
    q0 = np.array([0.9, 0.1, -0.3, 0.2]) / np.linalg.norm([0.9, 0.1, -0.3, 0.2])
    levels = []
    block_scan = er._scan

    def run(ctx):
        big, out = _with_tail(m + 1, 4, np.float64, SENTINEL)
        res = er.integrate_cl(ctx, theta, q0, frame, out=out)
        assert res is out and np.all(big[m + 1:] == SENTINEL)
        return res.copy()

    def counted(ctx, b_in, rotvecs, n, *more):
        levels.append(n)
        return block_scan(ctx, b_in, rotvecs, n, *more)

    er._scan = counted
    try:
        zero, copies = _both(rate_contexts, run)
    finally:
        er._scan = block_scan
    assert levels == [m, 129, 5] * 2  # two recursions, on both paths
    assert np.array_equal(copies, zero)
    want = R.integrate_sequential(q0, R.increments(theta), frame)
    assert angle_between(copies, want).max() <= 1e-12


# ------------------------------------------- forward kinematics and clean (fk.cl, clean.cl)


class _SentinelNumpy:
    """numpy, but ``empty`` of float64 gives the first rows of a SENTINEL-filled array five
    rows longer; ``tails`` collects (array, rows) to check that nothing wrote past them."""

    def __init__(self):
        self.tails = []

    def __getattr__(self, name):
        return getattr(np, name)

    def empty(self, shape, dtype=np.float64):
        shape = (shape,) if isinstance(shape, int) else tuple(shape)
        if np.dtype(dtype) != np.float64 or not shape:
            return np.empty(shape, dtype=dtype)
        big = np.full((shape[0] + 5,) + shape[1:], SENTINEL)
        self.tails.append((big, shape[0]))
        return big[:shape[0]]

    def untouched(self):
        return all(np.all(big[n:] == SENTINEL) for big, n in self.tails)


def test_device_buffers_forward_kinematics_agrees_with_zero_copy_and_matrix_chains(contexts, tmp_path, monkeypatch):
    """kernels/fk.cl on tests/test_skeleton.py's synthetic skeleton (hinges, position
    channels on a non-root joint, End Sites), 2,500 frames in dispatches of 1,000: the
    device-buffer path bitwise the zero-copy path's, the sentinel rows past every output
    untouched, and plain 4x4 matrix chains to 1e-12 rad / 1e-9.  Planted bug caught:
    in_buffer of a non-unified device creates the buffer without the copy in (PoCL then
    crashes the run on the garbage channel indices: a failure, if not an assertion)."""
    import rotcli
    import rotcli.engine.fk as engine_fk
    from rotcli.skeleton import kinematics
    from test_skeleton import oracle_world, rot_err, synthetic_bvh

    path = synthetic_bvh(tmp_path / "hinges.bvh")
    b = rotcli.read_bvh(path)
    itab, offs = kinematics.node_table(b.skeleton)
    got = {}
    for name, ctx in (("zero-copy", contexts[0]), ("copies", contexts[1])):
        shim = _SentinelNumpy()
        monkeypatch.setattr(engine_fk, "np", shim)
        wq, wp = engine_fk.forward_cl(ctx, b.values, itab, offs, chunk_frames=1000)
        monkeypatch.undo()
        assert len(shim.tails) == 2 + 2 * 3 and shim.untouched(), name  # the outputs and 3 dispatches'
        got[name] = (wq.copy(), wp.copy())
    assert np.array_equal(got["copies"][0], got["zero-copy"][0])
    assert np.array_equal(got["copies"][1], got["zero-copy"][1])
    _, m = oracle_world(path)
    assert rot_err(got["copies"][0], m) <= 1e-12
    assert np.abs(got["copies"][1] - m[..., :3, 3]).max() <= 1e-9


@pytest.mark.parametrize("kind, size", [("mean", 6), ("gaussian", 2.0)])
def test_device_buffers_window_sums_agree_with_zero_copy_and_numpy(contexts, monkeypatch, kind, size):
    """kernels/clean.cl's window sums (the moving chordal mean) of 4,099 rows with NaN rows,
    all rows and a row subset (the streamed form's passes): the device-buffer path bitwise
    the zero-copy path's, the sentinel rows past the output untouched; the means NumPy's
    to the bit (box) or within 1e-14 rad (gaussian: the device's exp), as in
    tests/test_clean_means.py, and scipy's Rotation.mean of some windows to 1e-12 rad.
    Planted bug caught: read_back of a non-unified device queues no copy out."""
    import rotcli.engine.clean as engine_clean
    from clean_util import angle_between, wander
    from rotcli.clean import means
    from test_clean_means import _scipy_window

    rng = np.random.default_rng(34)
    n = 4099
    t = np.cumsum(rng.uniform(0.5, 1.5, n))
    q = wander(n, rng)
    q[rng.choice(n, 40, replace=False)] = np.nan
    raw = q.copy()
    ok = np.all(np.isfinite(q), axis=1)
    q[~ok] = 0.0
    for rows in (np.arange(n), np.arange(1003, 3517)):
        want = means._window_means(t, q, ok, rows, kind, size)
        got = {}
        for name, ctx in (("zero-copy", contexts[0]), ("copies", contexts[1])):
            shim = _SentinelNumpy()
            monkeypatch.setattr(engine_clean, "np", shim)
            got[name] = means._window_means(t, q, ok, rows, kind, size, ctx)
            monkeypatch.undo()
            assert len(shim.tails) == 1 and shim.untouched(), name
        assert got["copies"].tobytes() == got["zero-copy"].tobytes()
        if kind == "mean":
            assert got["copies"].tobytes() == want.tobytes()
        assert angle_between(want, got["copies"]).max() < 1e-14
    some = np.arange(0, n, 97)
    sc = np.array([_scipy_window(t, raw, i, kind, size) for i in some])
    on_device = means._window_means(t, q, ok, some, kind, size, contexts[1])
    assert angle_between(sc, on_device).max() < 1e-12


def test_an_opencl_error_filling_the_window_sums_buffers_is_one_error(contexts, monkeypatch):
    """On a device with its own memory in_buffer allocates and queues a copy, either of
    which can fail (out of device memory): the moving mean stops with rotcli's one-line
    error naming the device and what to do, not a pyopencl traceback.  Planted bug caught:
    engine/clean.py creating its input buffers before its `try` (the old code)."""
    from rotcli.clean import means
    from rotcli.errors import RotcliError

    ctx = DeviceContext(contexts[1].choice, "double")
    ctx.unified = False

    def failing(arr, queue=None):
        raise ctx.cl.MemoryError("clEnqueueWriteBuffer failed: OUT_OF_RESOURCES")

    monkeypatch.setattr(ctx, "in_buffer", failing)
    t = np.arange(50.0)
    q = np.tile([1.0, 0.0, 0.0, 0.0], (50, 1))
    ok = np.ones(50, bool)
    with pytest.raises(RotcliError) as exc:
        means._window_means(t, q, ok, np.arange(50), "mean", 3, ctx)
    assert ctx.choice.label in str(exc.value) and "try --device numpy" in str(exc.value)
    assert "OUT_OF_RESOURCES" in str(exc.value) and "\n" not in str(exc.value)
