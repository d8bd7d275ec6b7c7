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

ROWS = 128  # track rows per work-item (kernels/guess.cl)
NSUM = 30  # sums per candidate
ITEMS = 2048  # work-items per launch at most: partial sums of (ITEMS, CANDS, NSUM)
CANDS = 64  # candidates per launch at most
LABEL = "guess"


def acc_double(ctx: DeviceContext) -> bool:
    """Whether the sums are kept in double: double precision, or a device with fp64."""
    return ctx.precision == "double" or bool(getattr(ctx.choice.info, "fp64", False))


def guess_program(ctx: DeviceContext) -> ProgramRef:
    return ProgramRef("guess.cl", "fit_family", 1, (f"-DROWS={ROWS}", f"-DACC_DOUBLE={int(acc_double(ctx))}"), LABEL)


def fit_sums_cl(ctx: DeviceContext, vals, dt, lo, hi, gk, gh, g, cand_int, cand_m, scales) -> np.ndarray:
    """(C, NSUM) float64: the sums of kernels/guess.cl for each of the C candidates
    (``cand_int`` (C, 9), ``cand_m`` (C, 16); ``scales``: the two units' angle scales) over
    the gyro samples inside the track (``gk`` nondecreasing intervals, ``gh``, ``g``).
    One launch for up to ITEMS * ROWS rows and CANDS candidates (1e6 rows of 50: two)."""
    n, c_count = int(vals.shape[0]), int(cand_int.shape[0])
    out = np.zeros((c_count, NSUM))
    if c_count == 0 or gk.shape[0] == 0 or n == 0:
        return out
    acc = np.dtype(np.float64 if acc_double(ctx) else np.float32)
    items = -(-n // ROWS)
    sstart = np.searchsorted(gk, np.arange(items + 1, dtype=np.int64) * ROWS, side="left").astype(np.int32)
    k = int(vals.shape[1])
    arrays = [np.ascontiguousarray(vals, dtype=ctx.dtype), np.ascontiguousarray(dt, dtype=ctx.dtype),
              np.ascontiguousarray(lo, dtype=np.int8), np.ascontiguousarray(hi, dtype=np.int8),
              np.ascontiguousarray(gk, dtype=np.int32), np.ascontiguousarray(gh, dtype=ctx.dtype),
              np.ascontiguousarray(g, dtype=ctx.dtype), sstart]
    kern = ctx.kernel_of(guess_program(ctx))
    sc0, sc1 = (ctx.dtype.type(v) for v in scales)
    keep = []
    try:
        b = [ctx.in_buffer(a) for a in arrays]
        for c0 in range(0, c_count, CANDS):
            ci = np.ascontiguousarray(cand_int[c0: c0 + CANDS], dtype=np.int32)
            cm = np.ascontiguousarray(cand_m[c0: c0 + CANDS], dtype=ctx.dtype)
            nc = ci.shape[0]
            b_ci, b_cm = ctx.in_buffer(ci), ctx.in_buffer(cm)
            for p0 in range(0, items, ITEMS):
                m = min(ITEMS, items - p0)
                partial = np.empty((m, nc, NSUM), dtype=acc)
                b_out = ctx.out_buffer(partial)
                keep += [ci, cm, partial]
                ctx.launch(kern, ctx.global_size(m), b[0], np.int32(k), b[1], b[2], b[3], np.int32(n), b[4], b[5], b[6], b[7],
                           np.int32(p0), np.int32(m), b_ci, b_cm, np.int32(nc), sc0, sc1, b_out)
                ctx.read_back(b_out, partial)
                out[c0: c0 + nc] += partial.sum(axis=0, dtype=np.float64)
    except ctx.cl.Error as exc:
        raise RotcliError(f"OpenCL error on {ctx.choice.label} while guessing over {n} rows: {exc}; "
                          "try --device numpy") from None
    return out
