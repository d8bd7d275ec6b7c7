"""The clean options (docs/clean.md, issue #27) against a plain convert of the same file:
the issue's target is at most 1.5x for each operation on 1e6 rows.

    python -m benchmarks.bench_clean                 # 1e6 rows, CSV, NumPy and the default device
    python -m benchmarks.bench_clean --quick         # 3,000 rows (smoke test; no figures)

Each case is a whole `rotcli convert` process (read, frames, clean, output conversion,
write), run in turn with the plain convert, so a slow minute of a shared machine hits both
alike; each figure is the median of its repeats, the ratio is of the two medians.  The
processes' CPU time (user + system), which a loaded machine distorts less than the wall
clock, and the load average during each case are printed too.  Figures
are only worth writing down (docs/benchmarks.md) from a quiet machine.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

CASES = [
    ("--smooth mean:5", ["--smooth", "mean:5"]),
    ("--smooth gaussian:0.02", ["--smooth", "gaussian:0.02"]),
    ("--smooth lowpass:5", ["--smooth", "lowpass:5"]),
    ("--despike 500", ["--despike", "500"]),
    ("--fill squad (1% missing)", ["--fill", "squad"]),
    ("--despike 500 --fill squad --mark", ["--despike", "500", "--fill", "squad", "--mark"]),
    ("--tare 0:2", ["--tare", "0:2"]),
]


def write_input(folder: Path, n: int, rate: float = 100.0, missing: float = 0.0) -> Path:
    """t, qw, qx, qy, qz of a smooth random track at ``rate`` Hz (``missing``: share of NaN rows)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(27)
    q = Rotation.from_rotvec(np.cumsum(rng.normal(0, 0.01, (n, 3)), axis=0)).as_quat(scalar_first=True)
    if missing:
        q[rng.random(n) < missing] = np.nan
    t = np.arange(n) / rate
    path = folder / f"track{n}{'_gaps' if missing else ''}.csv"
    table = pa.table({"t": t, "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2], "qz": q[:, 3]})
    pacsv.write_csv(table, path, pacsv.WriteOptions(quoting_style="needed"))
    return path


def _run(args) -> tuple[float, float]:
    """(wall s, CPU s: user + system) of one rotcli process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "rotcli", *args], check=True, capture_output=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def bench(n: int, repeat: int, device: str | None, log=print, only=None) -> list[dict]:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        plain_in, gaps_in = write_input(folder, n), write_input(folder, n, missing=0.01)
        out = folder / "out.csv"
        dev = ["--device", device] if device else []
        for label, extra in CASES:
            if only and not any(o in label for o in only):
                continue
            src = gaps_in if "--fill" in extra else plain_in
            base = ["convert", str(src), "-o", str(out), "--to", "euler:ZYX", "--overwrite", "-q"] + dev
            calls = [lambda: _run(base), lambda: _run(base + extra)]
            for c in calls:  # warm-up (kernel cache, page cache)
                c()
            times, cpus = [[], []], [[], []]
            load0 = os.getloadavg()[0]
            for _ in range(repeat):
                for i, c in enumerate(calls):
                    w, u = c()
                    times[i].append(w)
                    cpus[i].append(u)
            plain, cleaned = (statistics.median(t) for t in times)
            cpu_plain, cpu_clean = (statistics.median(t) for t in cpus)
            load = f"{min(load0, os.getloadavg()[0]):.1f}-{max(load0, os.getloadavg()[0]):.1f}"
            rows.append({"what": label, "n": n, "plain": plain, "clean": cleaned, "ratio": cleaned / plain,
                         "cpu_plain": cpu_plain, "cpu_clean": cpu_clean, "load": load})
            log(f"clean {label:38s} n={n:>9,d}  plain {plain:7.3f} s  clean {cleaned:7.3f} s  x{cleaned / plain:.2f}"
                f"{'' if cleaned / plain <= 1.5 else '  (over 1.5x)'}  CPU {cpu_plain:.2f} / {cpu_clean:.2f} s "
                f"x{cpu_clean / cpu_plain:.2f}  load {load}")
    return rows


def markdown(rows, device) -> list[str]:
    out = [f"### Clean options against plain convert ({device or 'default device'})", "",
           "| option | rows | plain convert s | with the option s | ratio (target <= 1.5) "
           "| CPU s plain / option | CPU ratio | load |",
           "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| `{r['what']}` | {r['n']:,} | {r['plain']:.3f} | {r['clean']:.3f} | {r['ratio']:.2f} | "
                   f"{r['cpu_plain']:.2f} / {r['cpu_clean']:.2f} | {r['cpu_clean'] / r['cpu_plain']:.2f} "
                   f"| {r['load']} |")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="3,000 rows, one repeat (a smoke test)")
    ap.add_argument("--rows", type=int, default=10**6)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--device", default=None, help="as --device (default: rotcli's own choice)")
    ap.add_argument("--only", action="append", help="only the cases whose label contains this (repeatable)")
    args = ap.parse_args(argv)
    n, repeat = (3000, 1) if args.quick else (args.rows, args.repeat)
    rows = bench(n, repeat, args.device, only=args.only)
    print("\n".join(markdown(rows, args.device)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
