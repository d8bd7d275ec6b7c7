"""Dispatch of kernels/guess.cl: every candidate of one family against a gyro, all rows, one
launch; per-candidate sums reduced per work-group, returned for the host to finish.

The host does the O(n) integer work (each row's rate window, each gyro sample's track
interval) and the fits (rotcli/guessing/fused.py); the NumPy reference is
rotcli/guessing/gyro.py.
"""

from __future__ import annotations

import numpy as np

from ..errors import RotcliError
from .context import DeviceContext, ProgramRef

SPAN = 16  # gyro samples per work-item
NSUM = 30  # sums per candidate (kernels/guess.cl)
LOCAL = 64  # work-items per group at most (the group's sums: LOCAL * NSUM in local memory)
LABEL = "guess"


def acc_double(ctx: DeviceContext) -> bool:
    """Whether the sums are kept in double: double precision, or a device with fp64."""
    return ctx.precision == "double" or bool(getattr(ctx.choice.info, "fp64", False))


def guess_program(ctx: DeviceContext) -> ProgramRef:
    return ProgramRef("guess.cl", "fit_family", 1, (f"-DSPAN={SPAN}", f"-DACC_DOUBLE={int(acc_double(ctx))}"), LABEL)


def fit_sums_cl(ctx: DeviceContext, vals, dt, lo, hi, gk, gh, g, cand_int, cand_real) -> np.ndarray:
    """(C, NSUM) float64: the sums of kernels/guess.cl for each of the C candidates
    (``cand_int`` (C, 9), ``cand_real`` (C, 17)) over the m gyro samples (``gk``, ``gh``, ``g``)."""
    c_count, m = int(cand_int.shape[0]), int(gk.shape[0])
    if c_count == 0 or m == 0:
        return np.zeros((c_count, NSUM))
    acc = np.dtype(np.float64 if acc_double(ctx) else np.float32)
    ls = max(1, min(LOCAL, ctx.local_size))
    groups = -(-m // (ls * SPAN))
    partial = np.empty((c_count, groups, NSUM), dtype=acc)
    arrays = [np.ascontiguousarray(vals, dtype=ctx.dtype), np.ascontiguousarray(dt, dtype=ctx.dtype),
              np.ascontiguousarray(lo, dtype=np.int8), np.ascontiguousarray(hi, dtype=np.int8),
              np.ascontiguousarray(gk, dtype=np.int32), np.ascontiguousarray(gh, dtype=ctx.dtype),
              np.ascontiguousarray(g, dtype=ctx.dtype)]
    ci = np.ascontiguousarray(cand_int, dtype=np.int32)
    cr = np.ascontiguousarray(cand_real, dtype=ctx.dtype)
    kern = ctx.kernel_of(guess_program(ctx))
    try:
        bufs = [ctx.in_buffer(a) for a in arrays]
        b_ci, b_cr = ctx.in_buffer(ci), ctx.in_buffer(cr)
        b_out = ctx.out_buffer(partial)
        args = bufs[:6] + [bufs[6], np.int32(m), b_ci, b_cr, b_out, ctx.cl.LocalMemory(ls * NSUM * acc.itemsize)]
        if id(kern) not in ctx._typed:
            kern.set_scalar_arg_dtypes([a.dtype if isinstance(a, np.generic) else None for a in args])
            ctx._typed.add(id(kern))
        kern(ctx.queue, (groups * ls, c_count), (ls, 1), *args)
        ctx.read_back(b_out, partial)
    except ctx.cl.Error as exc:
        raise RotcliError(f"OpenCL error on {ctx.choice.label} while guessing over {m} gyro samples: {exc}; "
                          "try --device numpy") from None
    return partial.sum(axis=1, dtype=np.float64)
