"""Build every OpenCL program of a device ahead of time (``rotcli devices --build``).

A conversion builds one small program per (input kind, output kind) on first use: a few
seconds each, once per device and precision, then a cached binary loads in about 10 ms.
Building them all at install time means no job waits for one later."""

from __future__ import annotations

import time

from ..specs import KIND_CODES, parse_spec
from .context import DeviceContext
from .convert import _plan
from .rates import kernel as rates_kernel

# One spec per kind: layouts, Euler axes and units are kernel arguments, not programs.
_ONE_SPEC = {"euler": "euler:ZYX"}


def program_jobs(ctx: DeviceContext) -> list:
    """Callables, each building one program of ``ctx`` (conversions, resampling, rates)."""
    specs = [parse_spec(_ONE_SPEC.get(k, k)) for k in KIND_CODES]
    jobs = [lambda s=s, d=d: _plan(ctx, s, d, False) for s in specs for d in specs]
    jobs.append(lambda: ctx.kernel("resample.cl", "segments", label="resampling"))
    jobs.append(lambda: rates_kernel(ctx, "derive"))  # one program: all of kernels/rates.cl
    return jobs


def build_all(ctx: DeviceContext, on_progress=None) -> tuple[int, float]:
    """Build (or load from the caches) every program of ``ctx``; returns (count, seconds).

    One after another: a build hides the compiler's output by pointing file descriptor 2
    elsewhere for its duration, which threads would race on.  ``on_progress(done,
    total)`` is called after each."""
    jobs = program_jobs(ctx)
    t0 = time.perf_counter()
    for done, job in enumerate(jobs, 1):
        job()
        if on_progress is not None:
            on_progress(done, len(jobs))
    return len(jobs), time.perf_counter() - t0
