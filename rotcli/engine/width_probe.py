"""The probe of engine/widths.py, run in a child process (a width a driver gets wrong can
write out of bounds and crash the process that runs it: PoCL 3.0, float16, seen here).

``python width_probe.py PLATFORM DEVICE PRECISION WIDTH...``: builds the probe for one
row per work-item, then for each WIDTH in turn, and prints ``ok W`` or ``bad W`` for each
as it goes, stopping at the first bad one.  Imports only numpy and pyopencl (not rotcli).
"""

from __future__ import annotations

import sys
import warnings

import numpy as np

_HEAD = """
#if PRECISION_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
typedef double real;
#else
typedef float real;
#endif
"""

# One kernel a width: W rows of two inputs through the built-ins rotcli's kernels call
# (maths, comparisons as masks, select, isnan/isfinite, the uchar conversion of a status)
_KERNEL = """
__kernel void probe_{w}(__global const real *x, __global real *y, __global uchar *s, const int n)
{{
    const int i = (int)get_global_id(0);
    {rv} a = {load}(i, x);
    {rv} b = {load}(i, x + n);
    {rv} u = a / (({rv})(2.0) + fabs(a));
    {store}(sin(a), i, y);
    {store}(cos(b), i, y + n);
    {store}(atan2(a, b), i, y + 2 * n);
    {store}(sqrt(fabs(a)) + exp(u), i, y + 3 * n);
    {store}(acos(u) + asin(u) + tan(u), i, y + 4 * n);
    {store}(select(fmax(a, b), fmin(a, b), {mask}(a > b)) + copysign(({rv})(1.0), b), i, y + 5 * n);
    {iv} st = ({mask}(isnan(a)) & ({iv})(1)) | ({mask}(a > b) & ({iv})(2)) | ({mask}(isfinite(b)) & ({iv})(4));
    {store}({uchar}(st), i, s);
}}
"""

_SCALAR_MACROS = """
#define LOAD1(i, p) ((p)[i])
#define STORE1(v, i, p) ((p)[i] = (v))
"""


def probe_source(precision: str, width: int) -> str:
    """The probe program for ``width`` rows per work-item (1: the reference, whose
    comparisons are 1, so the mask negates them to the -1 of a vector lane)."""
    real = "double" if precision == "double" else "float"
    ireal = "long" if precision == "double" else "int"
    if width == 1:
        kernel = _KERNEL.format(w=1, rv=real, iv=ireal, load="LOAD1", store="STORE1",
                                mask=f"({ireal})-", uchar="(uchar)")
    else:
        kernel = _KERNEL.format(w=width, rv=f"{real}{width}", iv=f"{ireal}{width}", load=f"vload{width}",
                                store=f"vstore{width}", mask="", uchar=f"convert_uchar{width}")
    return _HEAD + _SCALAR_MACROS + kernel


_OUTPUTS = 6
_ROWS = 64  # a multiple of every width probed (16 at most)


def main(argv: list[str]) -> int:
    import pyopencl as cl

    platform, device, precision = int(argv[0]), int(argv[1]), argv[2]
    widths = [int(w) for w in argv[3:]]
    dev = cl.get_platforms()[platform].get_devices()[device]
    context = cl.Context([dev])
    queue = cl.CommandQueue(context)
    inputs = _inputs(np.float64 if precision == "double" else np.float32)
    reference = run_probe(context, queue, precision, 1, inputs)
    for width in widths:
        # each width its own program, built only after the narrower ones have answered: a
        # wrong width may crash this process while it builds (seen with a warm PoCL cache)
        got = None if reference is None else run_probe(context, queue, precision, width, inputs)
        good = got is not None and lanes_agree(got, reference, precision)
        print(f"{'ok' if good else 'bad'} {width}", flush=True)
        if not good:
            break
    return 0


def _inputs(dtype) -> np.ndarray:
    """Two rows of ``_ROWS`` values: signs, zeros, a NaN, an infinity, ties (a == b)."""
    rng = np.random.default_rng(20261220)
    x = rng.uniform(-3.0, 3.0, size=(2, _ROWS))
    x[0, 5] = np.nan
    x[1, 9] = np.inf
    x[:, 12] = 0.0
    x[1, 17] = x[0, 17]
    x[0, 30] = -0.0
    return np.ascontiguousarray(x.astype(dtype))


def run_probe(context, queue, precision: str, width: int, inputs: np.ndarray):
    """(values, status) of the probe built for ``width`` rows per work-item, or None when
    it does not build or run."""
    import pyopencl as cl

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # PoCL's ABI notes are what this probe tests
            options = [f"-DPRECISION_DOUBLE={1 if precision == 'double' else 0}"]
            prog = cl.Program(context, probe_source(precision, width)).build(options=options)
        mf = cl.mem_flags
        n = inputs.shape[1]
        x = cl.Buffer(context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=inputs)
        values = np.empty(_OUTPUTS * n, dtype=inputs.dtype)
        status = np.empty(n, dtype=np.uint8)
        y = cl.Buffer(context, mf.WRITE_ONLY, values.nbytes)
        s = cl.Buffer(context, mf.WRITE_ONLY, status.nbytes)
        kernel = cl.Kernel(prog, f"probe_{width}")
        kernel(queue, (n // width,), None, x, y, s, np.int32(n))
        cl.enqueue_copy(queue, values, y)
        cl.enqueue_copy(queue, status, s)
        queue.finish()
    except cl.Error:
        return None
    return values.reshape(_OUTPUTS, n), status


def lanes_agree(got, reference, precision: str) -> bool:
    """Every lane within a few units in the last place of the one-row build (the vector
    and scalar built-ins may round differently), NaN where it is NaN, and the same
    status bytes."""
    values, status = got
    ref_values, ref_status = reference
    if not np.array_equal(status, ref_status):
        return False
    tol = 1e-12 if precision == "double" else 1e-5
    with np.errstate(invalid="ignore"):
        close = np.isclose(values, ref_values, rtol=tol, atol=tol, equal_nan=True)
    return bool(close.all())



if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
