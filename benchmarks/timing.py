"""Timing helpers: medians of wall-clock repeats, with a repeat count that fits a budget."""

from __future__ import annotations

import statistics
import subprocess
import time


def median_time(fn, budget_s: float = 0.5, max_repeat: int = 15, min_repeat: int = 3, warm: bool = True):
    """Median wall time of ``fn()`` in seconds.  A first (warm-up) call sets the repeat
    count: as many as fit in ``budget_s`` within [min_repeat, max_repeat]; a call slower
    than ``budget_s`` is timed once more, one slower than 4 x ``budget_s`` not again."""
    t0 = time.perf_counter()
    fn()
    first = time.perf_counter() - t0
    if first > 4 * budget_s:
        return first  # slow pure-NumPy peers at 1e7 (seconds a call): one sample keeps the run short
    if first > budget_s:
        samples = [first] if not warm else []
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
        return statistics.median(samples)
    reps = int(max(min_repeat, min(max_repeat, budget_s / max(first, 1e-6))))
    samples = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples)


def best_time(fn, repeat: int = 20) -> float:
    """Shortest wall time of ``repeat`` calls of ``fn()`` (after one warm-up call): for a
    ceiling such as the copy bandwidth, where the median would understate the machine."""
    fn()
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def wall(cmd, repeat: int = 1) -> float:
    """Best wall time of ``repeat`` runs of the process ``cmd``; a failure is an error."""
    cmd = [str(c) for c in cmd]
    best = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True)
        dt = time.perf_counter() - t0
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed: {p.stderr.strip()[-300:]}")
        best = dt if best is None else min(best, dt)
    return best


def alternate(calls, repeat: int) -> list:
    """Median seconds of each call, the calls run in turn ``repeat`` times after one warm-up
    each (a machine that slows down mid-run slows every call alike)."""
    import statistics
    import time

    for c in calls:
        c()
    times = [[] for _ in calls]
    for _ in range(repeat):
        for i, c in enumerate(calls):
            t0 = time.perf_counter()
            c()
            times[i].append(time.perf_counter() - t0)
    return [statistics.median(t) for t in times]
