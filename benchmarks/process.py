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
- a 1e6-row CSV resample (200 Hz -> 100 Hz, squad), split into read, math and write;
- (issue 29, each row of its table) 1e5 keys -> 1e6 squad samples, Parquet, against a
  numpy-quaternion script; ``--jobs 2`` against ``--jobs 1`` on 8 files of 3e5 rows; the
  peak RSS (ru_maxrss of the child, ``os.wait4``) of a 5e6-row CSV convert quat -> matrix
  and of a resample of a sorted CSV (``--rss-rows``, 2e7 for the issue's figure).
  Peak RSS is a property of the process, not of the machine's load; the times are not.
- (issue 24) ``convert --angvel body`` against the plain convert of the 1e6-row CSV, and
  ``rotcli integrate`` of its rates (benchmarks/bench_rates.py).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .e2e import _compile_bytecode, write_inputs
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


KEYS, JOB_FILE_ROWS = 100_000, 300_000  # issue 29's sizes

QUAT_SQUAD = """import sys, numpy as np, pyarrow as pa, pyarrow.parquet as pq, quaternion
t = pq.read_table(sys.argv[1])
ts = t.column('t').to_numpy()
q = quaternion.as_quat_array(np.column_stack([t.column(c).to_numpy() for c in ('qw', 'qx', 'qy', 'qz')]))
tn = np.arange(ts[0], ts[-1], 1.0 / float(sys.argv[3]))
r = quaternion.as_float_array(quaternion.squad(q, ts, tn))
pq.write_table(pa.table({'t': tn, 'qw': r[:, 0], 'qx': r[:, 1], 'qy': r[:, 2], 'qz': r[:, 3]}), sys.argv[2])
"""


def peak_rss(cmd) -> float:
    """Peak resident set size (MB) of ``cmd`` under ``/usr/bin/time -v`` (benchmarks.memory).
    Not this process's os.wait4: a child's ru_maxrss starts at its parent's peak (Linux
    carries it through fork and exec), and this process holds the inputs it made."""
    from .memory import _measure

    return _measure([str(c) for c in cmd])[0]


def issue29_cases(d: Path, n_pairs: int, rss_rows: int, resample_rss_rows: int, log=print) -> list[str]:
    """The rows of issue 29's table that benchmarks.process did not measure yet."""
    import importlib.util

    import pyarrow as pa
    import pyarrow.parquet as pq

    lines = ["", "### Issue 29's table", "",
             "| case | rotcli | reference | ratio or figure | target |", "|---|---:|---:|---:|---|"]
    keys = d / "keys.parquet"  # 1e5 keys at 10 Hz -> 1e6 samples at 100 Hz
    rng = np.random.default_rng(29)
    q = rng.standard_normal((KEYS, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    pq.write_table(pa.table({"t": np.arange(KEYS) / 10.0, "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2],
                             "qz": q[:, 3]}), keys)
    if importlib.util.find_spec("quaternion") is not None:
        ours = [PY, "-m", "rotcli", "resample", keys, "--time", "t", "--rate", "100", "--method", "squad", "-q",
                "-o", d / "r.parquet", "--overwrite"]
        a, b, r = pairs(ours, [PY, "-c", QUAT_SQUAD, keys, d / "nq.parquet", "100"], n_pairs)
        log(f"squad 1e5 keys -> 1e6: rotcli {a:.3f} s, numpy-quaternion {b:.3f} s, {1 / r:.2f}x")
        lines.append(f"| resample 1e5 keys -> 1e6 squad, Parquet | {a:.3f} s | {b:.3f} s | {1 / r:.2f}x faster "
                     "| >= 4x (numpy-quaternion script) |")
    else:
        lines.append("| resample 1e5 keys -> 1e6 squad | - | - | numpy-quaternion not installed | >= 4x |")
    files = d / "many"
    files.mkdir(exist_ok=True)
    src, _ = write_inputs(d, JOB_FILE_ROWS, rate=200.0)
    for i in range(8):
        (files / f"f{i}.csv").write_bytes(src.read_bytes())
    jobs = [PY, "-m", "rotcli", *CONVERT[:1], files, "-o", d / "many_out", *CONVERT[1:]]
    a, b, r = pairs(jobs + ["--jobs", "2"], jobs + ["--jobs", "1"], n_pairs)
    log(f"--jobs 2 vs --jobs 1, 8 x 3e5 rows: {a:.3f} s vs {b:.3f} s, {1 / r:.2f}x")
    lines.append(f"| `--jobs 2` against `--jobs 1`, 8 files of 3e5 rows | {a:.3f} s | {b:.3f} s | {1 / r:.2f}x "
                 "| >= 1.8x |")
    big = d / f"rss_{rss_rows}.csv"
    _rss_input(big, rss_rows)
    mb = peak_rss([PY, "-m", "rotcli", *CONVERT[:1], big, "-o", d / "rss.csv", *CONVERT[1:]])
    log(f"peak RSS, {rss_rows:,}-row CSV convert quat -> matrix: {mb:.0f} MB")
    lines.append(f"| peak RSS, {rss_rows:,}-row CSV convert quat -> matrix | {mb:.0f} MB | - | - | <= 400 MB (5e6 rows) |")
    (d / "rss.csv").unlink(missing_ok=True)
    sorted_csv = d / f"rss_resample_{resample_rss_rows}.csv"
    _rss_input(sorted_csv, resample_rss_rows)
    mb = peak_rss([PY, "-m", "rotcli", "resample", sorted_csv, "--time", "t", "--rate", "60", "-q",
                   "-o", d / "rss_r.csv", "--overwrite"])
    log(f"peak RSS, resample of a {resample_rss_rows:,}-row sorted CSV: {mb:.0f} MB")
    lines.append(f"| peak RSS, resample of a {resample_rss_rows:,}-row sorted CSV | {mb:.0f} MB | - | - "
                 "| <= 500 MB (2e7 rows) |")
    return lines


def _rss_input(path: Path, rows: int, chunk: int = 1_000_000) -> None:
    """t (120 Hz), qw, qx, qy, qz of random rotations, written chunk by chunk."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    if path.exists():
        return
    rng = np.random.default_rng(5)
    with open(path, "wb") as f:
        f.write(b"t,qw,qx,qy,qz\n")
        for start in range(0, rows, chunk):
            n = min(chunk, rows - start)
            q = rng.standard_normal((n, 4))
            q /= np.linalg.norm(q, axis=1, keepdims=True)
            pacsv.write_csv(pa.table({"t": (start + np.arange(n)) / 120.0, "qw": q[:, 0], "qx": q[:, 1],
                                      "qy": q[:, 2], "qz": q[:, 3]}), f, pacsv.WriteOptions(include_header=False))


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


def run(n_rows: int = 1_000_000, n_pairs: int = 5, log=print, rss_rows: int = 5_000_000,
        resample_rss_rows: int = 20_000_000, issue29: bool = True, issue24: bool = True) -> list[str]:
    import importlib.util

    # rotcli byte-compiled as `pip install` leaves it, as benchmarks/e2e.py does: from a source
    # tree under PYTHONDONTWRITEBYTECODE=1 each process compiled its ~75 modules again
    # (0.2-0.26 s of CPU of the squad case, #29), a cost no installed rotcli pays
    _compile_bytecode()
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
        if issue29:
            lines += issue29_cases(d, n_pairs, rss_rows, resample_rss_rows, log)
        if issue24:
            from benchmarks.bench_rates import issue24_cases

            lines += issue24_cases(d, csv, n_pairs, log)
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=1_000_000)
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--rss-rows", type=int, default=5_000_000, help="rows of the peak-RSS convert")
    ap.add_argument("--resample-rss-rows", type=int, default=20_000_000, help="rows of the peak-RSS resample")
    ap.add_argument("--no-issue29", action="store_true", help="skip issue 29's cases")
    ap.add_argument("--no-issue24", action="store_true", help="skip issue 24's cases (convert --angvel, integrate)")
    ap.add_argument("--out", default=None, help="write the markdown here too")
    args = ap.parse_args(argv)
    lines = run(args.rows, args.pairs, rss_rows=args.rss_rows, resample_rss_rows=args.resample_rss_rows,
                issue29=not args.no_issue29, issue24=not args.no_issue24)
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        Path(args.out).write_text(text)


if __name__ == "__main__":
    main()
