"""The whole process against its floor (issue 18): each case is a ratio of rotcli's whole
process to a bare script doing the same job, measured in alternating pairs in one run (so a
machine that slows down mid-run slows both sides), reported as the median ratio of the pairs.

    python -m benchmarks.process [--pairs N] [--rows N] [--out docs/process.md]

Cases:
- a 100-row CSV convert (quat -> matrix) against ``python -c "import numpy, pyarrow, pyarrow.csv"``;
- a 1e6-row CSV -> CSV quat -> matrix against a polars read + numpy math + polars write
  script (exact shortest floats; skipped where polars is not installed), and against the
  same with pyarrow's reader and writer;
- a 1e6-row Parquet -> Parquet against pyarrow read + numpy + pyarrow write;
- a 1e6-row CSV resample (200 Hz -> 100 Hz, squad), split into read, math and write.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .e2e import write_inputs
from .timing import wall

PY = sys.executable

# quat -> matrix in numpy (the floor scripts' math): the standard expansion of q q^T
_MATH = """
def q2m(w, x, y, z):
    n = 1.0 / np.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w * n, x * n, y * n, z * n
    return [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]
NAMES = ['r11', 'r12', 'r13', 'r21', 'r22', 'r23', 'r31', 'r32', 'r33']
"""

POLARS_CSV = "import sys, numpy as np, polars as pl\n" + _MATH + """
df = pl.read_csv(sys.argv[1])
m = q2m(*(df[c].to_numpy() for c in ('qw', 'qx', 'qy', 'qz')))
df = df.drop(['qw', 'qx', 'qy', 'qz']).with_columns([pl.Series(n, v) for n, v in zip(NAMES, m)])
df.write_csv(sys.argv[2])
"""

ARROW_CSV = "import sys, numpy as np, pyarrow as pa, pyarrow.csv as pc\n" + _MATH + """
t = pc.read_csv(sys.argv[1])
m = q2m(*(t.column(c).to_numpy() for c in ('qw', 'qx', 'qy', 'qz')))
t = t.drop_columns(['qw', 'qx', 'qy', 'qz'])
for n, v in zip(NAMES, m):
    t = t.append_column(n, pa.array(v))
pc.write_csv(t, sys.argv[2])
"""

ARROW_PARQUET = "import sys, numpy as np, pyarrow as pa, pyarrow.parquet as pq\n" + _MATH + """
t = pq.read_table(sys.argv[1])
m = q2m(*(t.column(c).to_numpy() for c in ('qw', 'qx', 'qy', 'qz')))
t = t.drop_columns(['qw', 'qx', 'qy', 'qz'])
for n, v in zip(NAMES, m):
    t = t.append_column(n, pa.array(v))
pq.write_table(t, sys.argv[2])
"""

SMALL_FLOOR = "import numpy, pyarrow, pyarrow.csv"

CONVERT = ["convert", "--from", "quat", "-c", "qw,qx,qy,qz", "--to", "matrix", "-q", "--overwrite"]


def pairs(ours, floor, n: int):
    """(median ours, median floor, median ratio) of ``n`` alternating runs, after a warm-up of each."""
    wall(ours)
    wall(floor)
    a, b = [], []
    for _ in range(n):
        a.append(wall(ours))
        b.append(wall(floor))
    return statistics.median(a), statistics.median(b), statistics.median(x / y for x, y in zip(a, b))


def resample_split(csv: Path, out: Path) -> dict:
    """read / math / write seconds of one in-process resample of ``csv`` (200 Hz -> 100 Hz),
    on the default device, its context and programs made before the clock starts."""
    from rotcli.conversion.arrays import Converter
    from rotcli.io import ReadOptions, infer_types, open_output, open_table
    from rotcli.io.options import WriteOptions
    from rotcli.resampling.tables import resample_table

    import pyarrow as pa

    conv = Converter()
    warm = pa.table({"t": np.arange(4.0), "qw": np.ones(4), "qx": np.zeros(4), "qy": np.zeros(4), "qz": np.zeros(4)})
    resample_table(warm, "t", rate=1, groups=[(["qw", "qx", "qy", "qz"], "quat")], converter=conv)
    t0 = time.perf_counter()
    with open_table(str(csv), ReadOptions()) as src:
        table = src.read_all(numeric=["qw", "qx", "qy", "qz"])
    table = infer_types(table, ["t"])
    t1 = time.perf_counter()
    res = resample_table(table, "t", rate=100, groups=[(["qw", "qx", "qy", "qz"], "quat")], converter=conv)
    t2 = time.perf_counter()
    with open_output(str(out), WriteOptions(overwrite=True)) as sink:
        sink.write(res)
    t3 = time.perf_counter()
    return {"read": t1 - t0, "math": t2 - t1, "write": t3 - t2}


def run(n_rows: int = 1_000_000, n_pairs: int = 5, log=print) -> list[str]:
    import importlib.util

    have_polars = importlib.util.find_spec("polars") is not None
    lines = ["## The whole process against its floor", "",
             f"Alternating pairs, {n_pairs} of each; the ratio is the median of the pairs' ratios "
             "(rotcli / floor: below 1 is faster than the floor).", "",
             "| case | rotcli (s) | floor (s) | ratio | floor |", "|---|---:|---:|---:|---|"]
    with tempfile.TemporaryDirectory(prefix="rotcli-process-") as d:
        d = Path(d)
        csv, parquet = write_inputs(d, n_rows, rate=200.0)
        small, _ = write_inputs(d, 100, rate=200.0)
        cases = [("100-row CSV convert", [PY, "-m", "rotcli", *CONVERT[:1], small, "-o", d / "s.csv", *CONVERT[1:]],
                  [PY, "-c", SMALL_FLOOR], "`python -c \"import numpy, pyarrow, pyarrow.csv\"`")]
        if have_polars:
            cases.append((f"{n_rows:,} rows CSV -> CSV quat -> matrix",
                          [PY, "-m", "rotcli", *CONVERT[:1], csv, "-o", d / "o.csv", *CONVERT[1:]],
                          [PY, "-c", POLARS_CSV, csv, d / "pl.csv"], "polars read + numpy + polars write"))
        cases.append((f"{n_rows:,} rows CSV -> CSV quat -> matrix",
                      [PY, "-m", "rotcli", *CONVERT[:1], csv, "-o", d / "o.csv", *CONVERT[1:]],
                      [PY, "-c", ARROW_CSV, csv, d / "pa.csv"], "pyarrow read + numpy + pyarrow write"))
        cases.append((f"{n_rows:,} rows Parquet -> Parquet quat -> matrix",
                      [PY, "-m", "rotcli", *CONVERT[:1], parquet, "-o", d / "o.parquet", *CONVERT[1:]],
                      [PY, "-c", ARROW_PARQUET, parquet, d / "pa.parquet"], "pyarrow read + numpy + pyarrow write"))
        for name, ours, floor, what in cases:
            a, b, r = pairs(ours, floor, n_pairs)
            log(f"{name}: rotcli {a:.3f} s, floor {b:.3f} s, ratio {r:.2f}")
            lines.append(f"| {name} | {a:.3f} | {b:.3f} | {r:.2f}x | {what} |")
        if not have_polars:
            lines += ["", "(polars is not installed: `pip install polars` for the polars floor.)"]
        split = resample_split(csv, d / "r.csv")
        whole = wall([PY, "-m", "rotcli", "resample", csv, "--time", "t", "--rate", "100", "-q",
                       "-o", d / "r2.csv", "--overwrite"])
        log(f"resample {n_rows:,} rows CSV 200 -> 100 Hz: whole process {whole:.2f} s; in-process "
            + ", ".join(f"{k} {v:.2f} s" for k, v in split.items()))
        lines += ["", f"`rotcli resample` of the {n_rows:,}-row CSV from 200 Hz to 100 Hz (squad): whole "
                  f"process {whole:.2f} s; in-process read {split['read']:.2f} s, math "
                  f"{split['math']:.2f} s, write {split['write']:.2f} s.", ""]
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=1_000_000)
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--out", default=None, help="write the markdown here too")
    args = ap.parse_args(argv)
    lines = run(args.rows, args.pairs)
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        Path(args.out).write_text(text)


if __name__ == "__main__":
    main()
