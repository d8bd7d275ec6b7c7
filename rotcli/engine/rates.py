"""Dispatch of kernels/rates.cl: group differences of sampled rotations, and the prefix
scan that integrates angular velocity.

The host does the O(n) integer work (which rows are connected, each row's window) and,
for integration, the steps' rotation vectors, in float64 NumPy
(:mod:`rotcli.reference.rates`); the kernels do the relative rotations, logs, weights,
exponentials and the running product.  One row per work-item (VW=1).
"""

from __future__ import annotations

import numpy as np

from ..errors import RotcliError
from .context import DeviceContext, ProgramRef

ITEMS = 8  # steps per work-item in the scan (kernels/rates.cl)
LABEL = "angular rates"
# one program holds every kernel of kernels/rates.cl (derive, curve, scan_block, add_prefix)
RATES = ProgramRef("rates.cl", "derive", 1, (f"-DITEMS={ITEMS}",), LABEL)


def kernel(ctx: DeviceContext, name: str):
    """A kernel of kernels/rates.cl (one row per work-item)."""
    return ctx.kernel_of(RATES._replace(kernel=name))


def _error(ctx, what, exc):
    return RotcliError(f"OpenCL error on {ctx.choice.label} while {what}: {exc}; try --device numpy")


def _out(given, shape, dtype):
    """``given`` where it is a C-contiguous array of that shape and dtype, else a new one."""
    if given is not None and given.shape == shape and given.dtype == dtype and given.flags.c_contiguous:
        return given
    return np.empty(shape, dtype=dtype)


def derive_cl(ctx: DeviceContext, q: np.ndarray, dt: np.ndarray, lo: np.ndarray, hi: np.ndarray,
              order: int, frame: str = "body", out=None) -> np.ndarray:
    """(n, 3) in the context's dtype (``out`` if it fits):
    :func:`rotcli.reference.rates.differentiate` on the device."""
    n = q.shape[0]
    out = _out(out, (n, 3), ctx.dtype)
    if n == 0:
        return out
    qk = np.ascontiguousarray(q, dtype=ctx.dtype)
    dk = np.ascontiguousarray(dt, dtype=ctx.dtype)
    lk = np.ascontiguousarray(lo, dtype=np.int8)
    hk = np.ascontiguousarray(hi, dtype=np.int8)
    kern = kernel(ctx, "derive")
    try:
        b_out = ctx.out_buffer(out)
        ctx.launch(kern, ctx.global_size(n), ctx.in_buffer(qk), ctx.in_buffer(dk), ctx.in_buffer(lk),
                   ctx.in_buffer(hk), b_out, np.int32(n), np.int32(order), np.int32(frame == "world"))
        ctx.read_back(b_out, out)
    except ctx.cl.Error as exc:
        raise _error(ctx, f"differentiating {n} rows", exc) from None
    return out


def _pow2_local(ctx: DeviceContext) -> int:
    ls = 1
    while ls * 2 <= ctx.local_size:
        ls *= 2
    return ls


def _launch(ctx, kern, global_size, local_size, *args):
    """ctx.launch with a local size of the caller's (the scan needs a power of two)."""
    if id(kern) not in ctx._typed:
        kern.set_scalar_arg_dtypes([a.dtype if isinstance(a, np.generic) else None for a in args])
        ctx._typed.add(id(kern))
    return kern(ctx.queue, (global_size,), (local_size,), *args)


def _scan(ctx, b_in, rotvecs: bool, m: int, world: bool, ls: int, out=None):
    """Block-scan ``m`` elements of ``b_in``: (block-inclusive products (``out`` if it
    fits), their buffer, block totals array, its buffer, number of blocks)."""
    cl = ctx.cl
    per_block = ls * ITEMS
    nb = -(-m // per_block)
    out = _out(out, (m, 4), ctx.dtype)
    sums = np.empty((nb, 4), dtype=ctx.dtype)
    b_out, b_sums = ctx.out_buffer(out), ctx.out_buffer(sums)
    _launch(ctx, kernel(ctx, "scan_block"), nb * ls, ls, b_in, np.int32(rotvecs), b_out, b_sums,
            cl.LocalMemory(4 * ls * ctx.dtype.itemsize), np.int32(m), np.int32(world))
    return out, b_out, sums, b_sums, nb


def _scan_all(ctx, b_in, rotvecs, m, world, ls, keep: list, q0=None, out=None):
    """Inclusive products of all ``m`` elements of ``b_in`` (recursing on the block
    totals); with ``q0`` the initial rotation goes first and each product is
    renormalised.  Returns (host array, its buffer); the array holds the products only
    after ``ctx.read_back``.  The block totals and their scans stay on the device (no
    copy back and in again on a device with its own memory); ``keep`` holds every
    intermediate array and buffer until the caller's read_back has waited for the queue
    (a zero-copy buffer reads its host array)."""
    out, b_out, sums, b_sums, nb = _scan(ctx, b_in, rotvecs, m, world, ls, out)
    keep += [out, b_out, sums, b_sums]
    b_scanned = _scan_all(ctx, b_sums, False, nb, world, ls, keep)[1] if nb > 1 else b_sums
    final = q0 is not None
    if nb > 1 or final:
        q0k = np.ascontiguousarray(q0 if final else np.array([1.0, 0, 0, 0]), dtype=ctx.dtype)
        keep += [q0k, ctx.in_buffer(q0k)]
        ctx.launch(kernel(ctx, "add_prefix"), ctx.global_size(m), b_out, b_scanned,
                   np.int32(ls * ITEMS), np.int32(m), np.int32(world), np.int32(final), keep[-1])
    return out, b_out


def integrate_cl(ctx: DeviceContext, theta: np.ndarray, q0: np.ndarray, frame: str = "body",
                 out=None) -> np.ndarray:
    """(m + 1, 4): q0, then q0 followed by the running product of exp(theta_k / 2)
    (renormalised), as :func:`rotcli.reference.rates.apply_initial` of
    :func:`~rotcli.reference.rates.prefix_products`, in the context's dtype (``out`` if
    it fits; the scan writes its rows 1.. in place)."""
    m = theta.shape[0]
    res = _out(out, (m + 1, 4), ctx.dtype)
    res[0] = q0
    if m == 0:
        return res
    th = np.ascontiguousarray(theta, dtype=ctx.dtype)
    ls = _pow2_local(ctx)
    keep: list = []
    try:
        b_th = ctx.in_buffer(th)
        rows, b_rows = _scan_all(ctx, b_th, True, m, frame == "world", ls, keep, q0=np.asarray(q0), out=res[1:])
        ctx.read_back(b_rows, rows)
    except ctx.cl.Error as exc:
        raise _error(ctx, f"integrating {m} steps", exc) from None
    if not np.shares_memory(rows, res):
        res[1:] = rows
    return res


def curve_cl(ctx: DeviceContext, seg: np.ndarray, idx: np.ndarray, t: np.ndarray, span: np.ndarray,
             method: str, frame: str = "body", out=None):
    """(velocity, acceleration), each (m, 3) in the context's dtype (``out``: a pair of
    arrays to use if they fit): the ``curve`` kernel,
    :func:`rotcli.reference.interp_rates.evaluate` on the device (segments ``seg``, one
    row per segment, indexed by ``idx``)."""
    m = idx.shape[0]
    vel = _out(None if out is None else out[0], (m, 3), ctx.dtype)
    acc = _out(None if out is None else out[1], (m, 3), ctx.dtype)
    if m == 0:
        return vel, acc
    args = [np.ascontiguousarray(seg, dtype=ctx.dtype), np.ascontiguousarray(idx, dtype=np.int32),
            np.ascontiguousarray(t, dtype=ctx.dtype), np.ascontiguousarray(span, dtype=ctx.dtype)]
    try:
        b_vel, b_acc = ctx.out_buffer(vel), ctx.out_buffer(acc)
        ctx.launch(kernel(ctx, "curve"), ctx.global_size(m), *[ctx.in_buffer(a) for a in args], b_vel, b_acc,
                   np.int32(m), np.int32(method == "squad"), np.int32(frame == "world"))
        ctx.read_back(b_vel, vel, (b_acc, acc))
    except ctx.cl.Error as exc:
        raise _error(ctx, f"differentiating the {method} curve at {m} times", exc) from None
    return vel, acc
