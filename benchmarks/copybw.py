"""Memory-copy bandwidth of an OpenCL device over zero-copy (USE_HOST_PTR) host buffers,
the same kind of buffers the conversion kernels use: the best of a vload4/vstore4 copy
(one 32-byte piece per work-item), a blocked copy (256 bytes per work-item), a blocked
copy with non-temporal stores (where the device compiler is clang, as PoCL's is: they
write whole cache lines without first reading them) and NumPy's single-threaded copy,
each its fastest of 20 runs, on 64-byte aligned buffers.  On the 2-core EPYC of
docs/benchmarks.md they gave 33, 41, 64 and 34 GB/s: taking any but the best would
flatter every ratio against it."""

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

# clang's builtin; a compiler without it fails the build and the copy is left out
_SRC_NT = """
__kernel void copy_nt(__global const double *a, __global double *b, const int n)
{
    int i = get_global_id(0);
    __global const double4 *s = (__global const double4 *)(a + 32 * (size_t)i);
    __global double4 *d = (__global double4 *)(b + 32 * (size_t)i);
    if (i < n)
        for (int j = 0; j < 8; j++) __builtin_nontemporal_store(s[j], d + j);
}
"""


def _aligned(n: int, align: int = 64) -> np.ndarray:
    """An uninitialised float64 array of n values whose first byte is ``align``-aligned."""
    raw = np.empty(n + align // 8)
    off = (-raw.ctypes.data % align) // 8
    return raw[off:off + n]


def copy_bandwidth(ctx, n_doubles: int = 40_000_000, repeat: int = 20) -> float:
    """Bytes read + written per second for a copy of ``n_doubles`` float64 values."""
    return max(copy_bandwidths(ctx, n_doubles, repeat).values())


def copy_bandwidths(ctx, n_doubles: int = 40_000_000, repeat: int = 20) -> dict:
    """{method: bytes read + written per second} for each way of copying."""
    cl = ctx.cl
    n_doubles -= n_doubles % 32
    prog = cl.Program(ctx.context, _SRC).build()
    copies = [(prog, "copy_v", 4), (prog, "copy_blk", 32)]
    try:
        copies.append((cl.Program(ctx.context, _SRC_NT).build(), "copy_nt", 32))
    except cl.Error:
        pass
    a = _aligned(n_doubles)
    a[:] = np.random.default_rng(0).random(n_doubles)
    b = _aligned(n_doubles)
    mf = cl.mem_flags
    ba = cl.Buffer(ctx.context, mf.READ_ONLY | mf.USE_HOST_PTR, hostbuf=a)
    bb = cl.Buffer(ctx.context, mf.READ_WRITE | mf.USE_HOST_PTR, hostbuf=b)
    found = {}
    for prog, name, per_item in copies:
        kern = cl.Kernel(prog, name)
        items = n_doubles // per_item
        gs = ctx.global_size(items)

        def run():
            kern(ctx.queue, (gs,), (ctx.local_size,), ba, bb, np.int32(items))
            ctx.read_back(bb, b)

        b.fill(0.0)
        t = best_time(run, repeat)
        if not np.array_equal(a, b):
            raise RuntimeError(f"copy kernel {name} gave wrong results")
        found[f"OpenCL {name}"] = 2 * a.nbytes / t
    t = best_time(lambda: np.copyto(b, a), repeat)
    found["numpy copyto"] = 2 * a.nbytes / t
    return found
