"""The line the test run starts with about the kernel cache (issue 33): how many programs
a cold run will compile first, roughly how long that takes, and where the cache is.

Counting is hashes and file lookups (rotcli.engine.prebuild.uncached), no build: a warm run
pays a few milliseconds for it beyond the OpenCL context the suite opens anyway."""

from __future__ import annotations

# `rotcli devices --build` took 3.5 minutes for 65 programs (double) on a quiet 2-core
# machine (issue 33): about 3.2 s a program
SECONDS_PER_PROGRAM = 3.2


def cache_line(cache_dir: str, device: str | None) -> tuple[str, int]:
    """(the line, how many programs are not cached)."""
    if device is None:
        return f"rotcli kernel cache {cache_dir}: no OpenCL device, the OpenCL tests skip", 0
    try:
        from rotcli.conversion.arrays import Converter
        from rotcli.engine.prebuild import programs, uncached

        total = todo = 0
        precisions = []
        for precision in ("double", "single"):
            conv = Converter(device, precision)
            if conv._ctx is None or conv.precision != precision:
                continue
            precisions.append(precision)
            total += len(programs(conv._ctx))
            todo += len(uncached(conv._ctx))
    except Exception as exc:  # the header must never stop the run
        return f"rotcli kernel cache {cache_dir}: could not count its programs ({exc})", 0
    where = f"rotcli kernel cache {cache_dir} ({device}, {' and '.join(precisions)})"
    if not todo:
        return f"{where}: all {total} programs cached", 0
    minutes = todo * SECONDS_PER_PROGRAM / 60
    more = f"about {minutes:.0f} min" if minutes >= 1 else "under a minute"
    return (f"{where}: {todo} of the {total} programs of 'rotcli devices --build' are not cached "
            f"yet; this run compiles those the tests use, up to {more} more than a "
            f"warm run ({SECONDS_PER_PROGRAM:.0f} s a program on 2 cores); later runs load them"), todo
