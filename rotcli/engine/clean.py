"""Dispatch of the moving chordal mean (kernels/clean.cl, docs/clean.md).

``window_means`` sums K = sum_j w_j q_j q_j^T over each row's window and runs
the power iteration of rotcli/clean/common.py on each K (the same bits), and the host
(rotcli/clean/means.py) solves the rows it did not prove converged with eigh.  Double
precision only: a single-precision context uses NumPy.
"""

from __future__ import annotations

import numpy as np

from ..errors import RotcliError
from .context import DeviceContext, ProgramRef

MEANS = ProgramRef("clean.cl", "window_means", 1, (), "clean")
MEANS_LANES = 4  # rows a work-item of window_means, one in each lane of a real4 (fixed in its source)
_TRIU = np.array([[0, 1, 2, 3], [1, 4, 5, 6], [2, 5, 7, 8], [3, 6, 8, 9]])


def window_means_cl(ctx: DeviceContext, t, q, ok, rows, gaussian: bool, size: float, ref, bounds, scratch=None):
    """((m, 10) window sums K (:func:`symmetric` makes them matrices), (m, 4) power-iteration
    eigenvectors from ``ref`` (m, 4), (m,) whether each converged provably), by the
    ``window_means`` kernel (four rows per work-item, one in each lane of a vector), which
    finds each row's window in the buffer ``t`` itself from ``bounds`` (before, after, reach:
    rotcli/clean/means.py's _bounds, as its _windows does).  ``scratch``: a float64 array of
    at least (m, 15) that the kernel writes into (a caller's passes reuse it: a fresh 8 MB
    output a pass was mapped and faulted in page by page); the sums returned are a view of it."""
    m = rows.shape[0]
    if m == 0:
        return np.empty((0, 10)), np.empty((0, 4)), np.empty(0, dtype=bool)
    out = means_scratch(m) if scratch is None or scratch.shape[0] < m else scratch[:m]
    i32 = np.int32
    before, after, reach = bounds
    try:
        args = (ctx.in_buffer(np.ascontiguousarray(q, dtype=np.float64)),
                ctx.in_buffer(np.ascontiguousarray(t, dtype=np.float64)),
                ctx.in_buffer(np.ascontiguousarray(ok, dtype=i32)),
                ctx.in_buffer(np.ascontiguousarray(rows, dtype=i32)))
        b_ref = ctx.in_buffer(np.ascontiguousarray(ref, dtype=np.float64))
        b_out = ctx.out_buffer(out)
        ctx.launch(ctx.kernel_of(MEANS), ctx.global_size(-(-m // MEANS_LANES)), *args, i32(t.shape[0]), i32(before),
                   i32(after), i32(gaussian), np.float64(size), np.float64(reach), b_ref, b_out, i32(m))
        ctx.read_back(b_out, out)
    except ctx.cl.Error as exc:
        raise RotcliError(f"OpenCL error on {ctx.choice.label} while averaging {m} windows: {exc}; "
                          "try --device numpy") from None
    return out[:, :10], np.ascontiguousarray(out[:, 10:14]), out[:, 14] == 1.0


def means_scratch(rows: int) -> np.ndarray:
    """An output array of :func:`window_means_cl` for up to ``rows`` rows (its ``scratch``)."""
    return np.empty((rows, 15), dtype=np.float64)


def symmetric(sums: np.ndarray) -> np.ndarray:
    """(m, 4, 4) matrices of the kernels' (m, 10) sums (k00 k01 k02 k03 k11 k12 k13 k22 k23 k33)."""
    return sums[:, _TRIU]
