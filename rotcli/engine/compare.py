"""Dispatch of kernels/compare.cl: EST slerped at REF's times, A . EST . B, and the per-row
error rotations and angles of compare, one REF row per work-item (VW=1).

The NumPy reference is :func:`rotcli.reference.compare.sync_errors`; the host does the O(n)
work that decides which rows are used (rotcli.comparison.sync) and brings EST's keys into
one hemisphere.
"""

from __future__ import annotations

import numpy as np

from ..errors import RotcliError
from .context import DeviceContext, ProgramRef

COMPARE = ProgramRef("compare.cl", "sync_errors", 1, (), "compare")


def _split(t: np.ndarray, dtype) -> tuple:
    """(hi, lo) in ``dtype`` with hi + lo = t to about dtype's precision squared."""
    hi = np.ascontiguousarray(t, dtype=dtype)
    if dtype == np.float64:
        return hi, np.zeros_like(hi)
    return hi, np.ascontiguousarray(t - hi.astype(np.float64), dtype=dtype)


def sync_errors_cl(ctx: DeviceContext, key_t, key_q, tau, ref_q, world: bool = False, a=None, b=None):
    """(EST at tau (m, 4), error rotations (m, 4), angles (m,)), float64, computed on the
    device in its precision: :func:`rotcli.reference.compare.sync_errors`."""
    m, nk = int(np.shape(tau)[0]), int(np.shape(key_t)[0])
    est = np.empty((m, 4), dtype=ctx.dtype)
    err = np.empty((m, 4), dtype=ctx.dtype)
    ang = np.empty(m, dtype=ctx.dtype)
    if m == 0:
        return est.astype(np.float64), err.astype(np.float64), ang.astype(np.float64)
    kt, kt_lo = _split(np.asarray(key_t, dtype=np.float64), ctx.dtype)
    tt, tt_lo = _split(np.asarray(tau, dtype=np.float64), ctx.dtype)
    one = np.array([1.0, 0.0, 0.0, 0.0])
    ab = np.ascontiguousarray(np.stack([one if a is None else a, one if b is None else b]), dtype=ctx.dtype)
    kq = np.ascontiguousarray(key_q, dtype=ctx.dtype)
    rq = np.ascontiguousarray(ref_q, dtype=ctx.dtype)
    try:
        bufs = [ctx.in_buffer(x) for x in (kt, kt_lo, kq)]
        tb = [ctx.in_buffer(x) for x in (tt, tt_lo, rq)]
        b_ab = ctx.in_buffer(ab)
        b_est, b_err, b_ang = ctx.out_buffer(est), ctx.out_buffer(err), ctx.out_buffer(ang)
        ctx.launch(ctx.kernel_of(COMPARE), ctx.global_size(m), *bufs, np.int32(nk), *tb, np.int32(m),
                   np.int32(bool(world)), b_ab, b_est, b_err, b_ang)
        ctx.read_back(b_est, est, (b_err, err), (b_ang, ang))
    except ctx.cl.Error as exc:
        raise RotcliError(f"OpenCL error on {ctx.choice.label} while comparing {m} rows: {exc}; "
                          "try --device numpy") from None
    return (est.astype(np.float64, copy=False), err.astype(np.float64, copy=False),
            ang.astype(np.float64, copy=False))
