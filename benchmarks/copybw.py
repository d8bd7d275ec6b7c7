"""Memory-copy bandwidth of an OpenCL device over zero-copy (USE_HOST_PTR) host buffers,
the same kind of buffers the conversion kernels use: the best of a vload4/vstore4 copy
(one 32-byte piece per work-item), a blocked copy (256 bytes per work-item) and NumPy's
single-threaded copy, each its fastest of 20 runs.  On the 2-core EPYC of
docs/benchmarks.md they gave 33, 41 and 34 GB/s: taking only the first would flatter
every ratio against it."""

from __future__ import annotations

import numpy as np

from .timing import best_time

_SRC = """
__kernel void copy_v(__global const double *a, __global double *b, const int n)
{
    int i = get_global_id(0);
    if (i < n) vstore4(vload4(i, a), i, b);
}

__kernel void copy_blk(__global const double *a, __global double *b, const int n)
{
    int i = get_global_id(0);
    __global const double *s = a + 32 * (size_t)i;
    __global double *d = b + 32 * (size_t)i;
    if (i < n)
        for (int j = 0; j < 32; j++) d[j] = s[j];
}
"""


def copy_bandwidth(ctx, n_doubles: int = 40_000_000, repeat: int = 20) -> float:
    """Bytes read + written per second for a copy of ``n_doubles`` float64 values."""
    return max(copy_bandwidths(ctx, n_doubles, repeat).values())


def copy_bandwidths(ctx, n_doubles: int = 40_000_000, repeat: int = 20) -> dict:
    """{method: bytes read + written per second} for each way of copying."""
    cl = ctx.cl
    n_doubles -= n_doubles % 32
    prog = cl.Program(ctx.context, _SRC).build()
    a = np.random.default_rng(0).random(n_doubles)
    b = np.empty_like(a)
    mf = cl.mem_flags
    ba = cl.Buffer(ctx.context, mf.READ_ONLY | mf.USE_HOST_PTR, hostbuf=a)
    bb = cl.Buffer(ctx.context, mf.READ_WRITE | mf.USE_HOST_PTR, hostbuf=b)
    found = {}
    for name, per_item in (("copy_v", 4), ("copy_blk", 32)):
        kern = cl.Kernel(prog, name)
        items = n_doubles // per_item
        gs = ctx.global_size(items)

        def run():
            kern(ctx.queue, (gs,), (ctx.local_size,), ba, bb, np.int32(items))
            ctx.read_back(bb, b)
            ctx.queue.finish()

        b.fill(0.0)
        t = best_time(run, repeat)
        if not np.array_equal(a, b):
            raise RuntimeError(f"copy kernel {name} gave wrong results")
        found[f"OpenCL {name}"] = 2 * a.nbytes / t
    t = best_time(lambda: np.copyto(b, a), repeat)
    found["numpy copyto"] = 2 * a.nbytes / t
    return found
