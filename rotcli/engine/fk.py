"""Dispatch of the forward-kinematics kernel (kernels/fk.cl) in chunks of frames.

The skeleton arrives as plain arrays (rotcli.skeleton.kinematics.node_table): this module
knows nothing of BVH.  One work-item per frame walks the nodes parents first (a fused
traversal); the context's local size, zero-copy buffers and typed scalar arguments are
those of the conversion kernels (engine/context.py).
"""

from __future__ import annotations

import numpy as np

from ..errors import RotcliError
from .context import DeviceContext, ProgramRef

FK = ProgramRef("fk.cl", "fk", 1, (), "forward kinematics")


def forward_cl(ctx: DeviceContext, values: np.ndarray, itab: np.ndarray, offs: np.ndarray,
               chunk_frames: int = 65536) -> tuple:
    """World rotations (frames, nodes, 4) and positions (frames, nodes, 3), float64, of the
    channel ``values`` (frames, channels) under the joint table ``itab`` (nodes, 10) int32 and
    OFFSETs ``offs`` (nodes, 3), computed in the context's precision, ``chunk_frames`` frames
    a dispatch."""
    cl = ctx.cl
    values = np.asarray(values)
    n, nch = values.shape
    nodes = itab.shape[0]
    wq = np.empty((n, nodes, 4), dtype=np.float64)
    wp = np.empty((n, nodes, 3), dtype=np.float64)
    if n == 0 or nodes == 0:
        return wq, wp
    kern = ctx.kernel_of(FK)
    tab = np.ascontiguousarray(itab, dtype=np.int32)
    off = np.ascontiguousarray(offs, dtype=ctx.dtype)
    per_frame = (nodes * 7 + max(nch, 1)) * ctx.dtype.itemsize
    piece = max(1, min(int(chunk_frames), ctx.max_alloc // per_frame))
    try:
        btab, boff = ctx.in_buffer(tab), ctx.in_buffer(off)
        for start in range(0, n, piece):
            stop = min(n, start + piece)
            m = stop - start
            v = np.ascontiguousarray(values[start:stop], dtype=ctx.dtype)
            oq = np.empty((m, nodes, 4), dtype=ctx.dtype)
            op = np.empty((m, nodes, 3), dtype=ctx.dtype)
            bv, bq, bp = ctx.in_buffer(v), ctx.out_buffer(oq), ctx.out_buffer(op)
            ctx.launch(kern, ctx.global_size(m), bv, np.int32(nch), btab, boff, np.int32(nodes), bq, bp,
                       np.int32(m))
            ctx.read_back(bq, oq, (bp, op))
            wq[start:stop] = oq
            wp[start:stop] = op
    except cl.Error as exc:
        raise RotcliError(f"OpenCL error on {ctx.choice.label} in forward kinematics of {n} frames x {nodes} "
                          f"nodes: {exc}; try --device numpy") from None
    return wq, wp
