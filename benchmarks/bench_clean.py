"""The clean options (docs/clean.md, issue #27) against a plain convert of the same file:
the issue's target is at most 1.5x for each operation on 1e6 rows.

    python -m benchmarks.bench_clean                 # 1e6 rows, CSV, NumPy and the default device
    python -m benchmarks.bench_clean --quick         # 3,000 rows (smoke test; no figures)

Each case is a whole `rotcli convert` process (read, frames, clean, output conversion,
write), run in turn with the plain convert, so a slow minute of a shared machine hits both
alike; each figure is the median of its repeats, the ratio is of the two medians.  Figures
are only worth writing down (docs/benchmarks.md) from a quiet machine.
"""

from __future__ import annotations

import argparse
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


def _run(args) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "rotcli", *args], check=True, capture_output=True)
    return time.perf_counter() - t0


def bench(n: int, repeat: int, device: str | None, log=print) -> list[dict]:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        plain_in, gaps_in = write_input(folder, n), write_input(folder, n, missing=0.01)
        out = folder / "out.csv"
        dev = ["--device", device] if device else []
        for label, extra in CASES:
            src = gaps_in if "--fill" in extra else plain_in
            base = ["convert", str(src), "-o", str(out), "--to", "euler:ZYX", "--overwrite", "-q"] + dev
            calls = [lambda: _run(base), lambda: _run(base + extra)]
            for c in calls:  # warm-up (kernel cache, page cache)
                c()
            times = [[], []]
            for _ in range(repeat):
                for i, c in enumerate(calls):
                    times[i].append(c())
            plain, cleaned = (statistics.median(t) for t in times)
            rows.append({"what": label, "n": n, "plain": plain, "clean": cleaned, "ratio": cleaned / plain})
            log(f"clean {label:38s} n={n:>9,d}  plain {plain:7.3f} s  clean {cleaned:7.3f} s  x{cleaned / plain:.2f}"
                f"{'' if cleaned / plain <= 1.5 else '  (over 1.5x)'}")
    return rows


def markdown(rows, device) -> list[str]:
    out = [f"### Clean options against plain convert ({device or 'default device'})", "",
           "| option | rows | plain convert s | with the option s | ratio (target <= 1.5) |", "|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| `{r['what']}` | {r['n']:,} | {r['plain']:.3f} | {r['clean']:.3f} | {r['ratio']:.2f} |")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="3,000 rows, one repeat (a smoke test)")
    ap.add_argument("--rows", type=int, default=10**6)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--device", default=None, help="as --device (default: rotcli's own choice)")
    args = ap.parse_args(argv)
    n, repeat = (3000, 1) if args.quick else (args.rows, args.repeat)
    rows = bench(n, repeat, args.device)
    print("\n".join(markdown(rows, args.device)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
