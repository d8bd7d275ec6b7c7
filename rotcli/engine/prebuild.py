"""Build every OpenCL program of a device ahead of time (``rotcli devices --build``).

A conversion builds one small program per (input kind, output kind) on first use, and
``--relative-to`` one per output kind: a few seconds each, once per device and precision,
then a cached binary loads in about 10 ms.  Building them all at install time means no
job waits for one later."""

from __future__ import annotations

import time

from ..specs import KIND_CODES, parse_spec
from .context import DeviceContext, ProgramRef
from .clean import MEANS
from .compare import COMPARE
from .convert import conversion_program, relative_program
from .fk import FK
from .guess import guess_program
from .rates import RATES
from .resample import RESAMPLING

# One spec per kind: layouts, Euler axes and units are kernel arguments, not programs.
_ONE_SPEC = {"euler": "euler:ZYX"}


def programs(ctx: DeviceContext) -> list[ProgramRef]:
    """Every program a job may build on ``ctx``: the conversions, the --relative-to
    passes, resampling, the angular rates, forward kinematics, compare's sync and errors,
    guess's fits, then (in double) the clean package's window means."""
    specs = [parse_spec(_ONE_SPEC.get(k, k)) for k in KIND_CODES]
    refs = [conversion_program(ctx, s, d) for s in specs for d in specs]
    refs += [relative_program(ctx, d) for d in specs]
    refs += [RESAMPLING, RATES, FK, COMPARE, guess_program(ctx)]
    if ctx.precision == "double":  # the moving chordal mean's windows: double only
        refs.append(MEANS)
    return refs


def program_jobs(ctx: DeviceContext) -> list:
    """Callables, each building (or loading) one program of :func:`programs`."""
    return [lambda r=r: ctx.kernel_of(r) for r in programs(ctx)]


def uncached(ctx: DeviceContext) -> list[ProgramRef]:
    """The programs of :func:`programs` that rotcli's binary cache does not hold yet:
    hashes and file lookups, no build."""
    return [r for r in programs(ctx) if not ctx.is_cached(r)]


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
