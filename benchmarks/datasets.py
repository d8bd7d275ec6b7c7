"""Many files: `rotcli convert DIR -o OUT --jobs 1` against `--jobs 2` (Dask LocalCluster, the
local workers forked from the preloaded forkserver, and the same workers spawned), for 8 and 16
files (``--files 8,16``), the rows/s of one worker for convert and resample, the peak memory of
one job, and the Dask scheduler's overhead per file (a real `dask scheduler` + `dask worker`
on 127.0.0.1).  Whole processes, runs alternated, the machine's load printed with each.

    python -m benchmarks.datasets --files 8,16 --rows 300000 --repeat 3

Prints markdown lines and a JSON line of the figures (used by docs/scale.md).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROTCLI = [sys.executable, "-m", "rotcli"]
DASK = os.path.join(os.path.dirname(sys.executable), "dask")
CONVERT = ["convert", "--to", "euler:ZYX:deg", "-q"]


def load() -> float:
    return os.getloadavg()[0]


def write_files(folder: Path, files: int, rows: int, runs: int = 0, parquet: bool = False) -> None:
    """take_NNN.csv files; with ``runs``, a ``run`` column = file index % runs whose rows lie in
    several files (file i holds run i % runs from time (i // runs) * duration on)."""
    import pyarrow as pa
    import pyarrow.csv as pcsv
    import pyarrow.parquet as pq

    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(7)
    for i in range(files):
        q = rng.normal(size=(rows, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        t = np.arange(rows) / 120.0 + (i // runs) * rows / 120.0 if runs else np.arange(rows) / 120.0
        table = pa.table({
            "t": t, "frame": np.arange(rows), "ts_ns": (1_700_000_000_000_000_000 + (t * 1e9).astype(np.int64)),
            "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2], "qz": q[:, 3],
            "x": rng.normal(size=rows), "y": rng.normal(size=rows), "z": rng.normal(size=rows),
        })
        if runs:
            table = table.append_column("run", pa.array(np.full(rows, i % runs)))
        if parquet:
            pq.write_table(table, folder / f"take_{i:03d}.parquet")
        else:
            pcsv.write_csv(table, folder / f"take_{i:03d}.csv")


CPU: dict = {}  # label -> CPU seconds (user + sys) of each timed run, the workers' included


def _children_cpu() -> float:
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def timed(args, env=None, label=None) -> float:
    c0 = _children_cpu()
    t0 = time.perf_counter()
    p = subprocess.run(ROTCLI + [str(a) for a in args], capture_output=True, text=True,
                       env=dict(os.environ, **(env or {})))
    dt = time.perf_counter() - t0
    if p.returncode != 0:
        raise SystemExit(f"rotcli {' '.join(map(str, args))} failed: {p.stderr}")
    if label:
        CPU.setdefault(label, []).append(_children_cpu() - c0)
    return dt


def peak_rss_mb(args) -> float:
    p = subprocess.run(["/usr/bin/time", "-f", "%M"] + ROTCLI + [str(a) for a in args],
                       capture_output=True, text=True)
    return int(p.stderr.strip().splitlines()[-1]) / 1024


def one_worker_rates(src: Path, rows: int, work: Path, ext: str = ".csv") -> dict:
    """rows/s of one job in a warm process (what a worker does per file, startup excluded)."""
    from rotcli.cli.convert import convert
    from rotcli.cli.resample import resample
    from rotcli.datasets.jobs import call_command

    def params(cmd, argv):  # the parameters as the command line gives them
        return dict(cmd.make_context(cmd.name, ["IN"] + argv).params)

    conv = params(convert, ["--to", "euler:ZYX:deg", "-q", "--overwrite"])
    res = params(resample, ["--time", "t", "--rate", "100", "-q", "--overwrite"])
    out = {}
    for name, params in (("convert", conv), ("resample", res)):
        best = float("inf")
        for _ in range(3):
            r = call_command(f"rotcli.cli.{name}:{name}", params, str(src), str(work / f"one_{name}{ext}"))
            assert r["ok"], r["error"]
            best = min(best, r["seconds"])
        out[name] = rows / best
    return out


def scheduler_overhead(work: Path, n_tiny: int = 40) -> dict:
    """Seconds per file the cluster adds: tiny files through --scheduler against in-process."""
    tiny1, tinyn = work / "tiny1", work / "tinyn"
    write_files(tiny1, 1, 100)
    write_files(tinyn, n_tiny + 1, 100)
    sched_file = work / "sched.json"
    procs = [subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(sched_file)], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)]
    try:
        while not sched_file.exists():
            time.sleep(0.1)
        addr = json.loads(sched_file.read_text())["address"]
        procs.append(subprocess.Popen([DASK, "worker", addr, "--nworkers", "1", "--nthreads", "1",
                                       "--no-dashboard"], stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL, start_new_session=True))
        from distributed import Client

        with Client(addr, timeout=60) as c:
            c.wait_for_workers(1, timeout=120)
        res = {}
        for where, extra in (("cluster", ["--scheduler", addr]), ("in-process", [])):
            best = {}
            for name, src in (("1", tiny1), ("n", tinyn)):
                runs = []
                for _ in range(3):
                    shutil.rmtree(work / "tout", ignore_errors=True)
                    runs.append(timed(CONVERT + [src, "-o", work / "tout"] + extra))
                best[name] = min(runs)
            res[where] = (best["n"] - best["1"]) / n_tiny
        res["overhead"] = res["cluster"] - res["in-process"]
        return res
    finally:
        for p in procs:
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        for p in procs:
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)


def plan(fig: dict, total: float = 1e9, cores: int = 16, machines=(1, 4, 16, 64), part_rows: float = 1e6,
         fs_gb_s: float = 1.0, pq_bytes_per_row: float = 88.0) -> list[str]:
    """The 1e9-row plan, computed from the measured figures (markdown lines).

    Assumed, not measured: ``cores`` worker processes per machine at this machine's per-core
    rates, a shared file system of ``fs_gb_s`` GB/s for all machines together, Parquet input
    of ``pq_bytes_per_row`` (11 float64/int64 columns).
    """
    import math

    rc = fig["one_worker_rows_per_s_parquet"]["convert"]
    rr = fig["one_worker_rows_per_s_parquet"]["resample"]
    ov = max(fig.get("scheduler_overhead_s", {}).get("overhead", 0.0), 0.0)
    n_rows, files = fig["rows"], fig["files"]
    m_small, m_big = fig["peak_rss_mb"]["resample"], fig["peak_rss_mb_resample_4x"]
    per_row_mb = (m_big - m_small) / (3 * n_rows)
    mem_res = m_small + per_row_mb * (part_rows - n_rows)
    shuffle_s_per_row = max(fig["resample_by_shuffle_s"] - fig["resample_per_file_s"], 0.0) / (files * n_rows)
    n_files = math.ceil(total / part_rows)
    io_floor = 2 * total * pq_bytes_per_row / (fs_gb_s * 1e9)  # read the input, write the output
    scratch = 2 * total * pq_bytes_per_row / (fs_gb_s * 1e9)  # the --by pieces: written once, read once
    out = [
        f"Partitions of {part_rows:,.0f} rows: {n_files:,} Parquet files.  Per file: convert "
        f"{part_rows / rc:.2f} s, resample {part_rows / rr:.2f} s on one worker, against {ov * 1e3:.1f} ms of "
        f"scheduler overhead ({100 * ov / (part_rows / rc):.2f}% of a convert).",
        f"Memory per worker: convert {fig['peak_rss_mb']['convert']:.0f} MB whatever the file size (chunked); "
        f"resample {mem_res:.0f} MB for a {part_rows:,.0f}-row file ({per_row_mb * 1e3:.2f} MB per 1,000 rows "
        f"above {m_small:.0f} MB at {n_rows:,}), plus ~30 MB for a Dask worker.",
        f"Shuffle of split tracks (`resample --by`): {shuffle_s_per_row * 1e9:.0f} ns per row of one worker's "
        f"time on top of the resampling, and {scratch:.0f} s of scratch traffic at {fs_gb_s:g} GB/s "
        f"({2 * total * pq_bytes_per_row / 1e9:.0f} GB written and read).",
        "",
        f"| machines x {cores} workers | convert, CPU bound | resample, CPU bound | resample --by (+ shuffle) "
        f"| file-system floor ({fs_gb_s:g} GB/s) |",
        "|---|---|---|---|---|",
    ]
    for n in machines:
        w = n * cores
        waves = math.ceil(n_files / w)
        tc = waves * (part_rows / rc + ov)
        tr = waves * (part_rows / rr + ov)
        tb = tr + total * shuffle_s_per_row / w
        out.append(f"| {n} x {cores} = {w} | {tc:,.0f} s | {tr:,.0f} s | {tb:,.0f} s + {scratch:.0f} s I/O | "
                   f"{io_floor:,.0f} s |")
    return out


MODES = [("--jobs 1", ["--jobs", "1"], {}),
         ("--jobs 2, Dask LocalCluster", ["--jobs", "2"], {"ROTCLI_LOCAL_WORKERS": "dask"}),
         ("--jobs 2, worker processes (forkserver, preloaded)", ["--jobs", "2"], {"ROTCLI_LOCAL_WORKERS": "processes"}),
         ("--jobs 2, worker processes (spawned)", ["--jobs", "2"],
          {"ROTCLI_LOCAL_WORKERS": "processes", "ROTCLI_START_METHOD": "spawn"})]


def jobs_table(work: Path, files: int, rows: int, repeat: int) -> dict:
    """The --jobs table for ``files`` files of ``rows`` rows: printed, and its figures."""
    src = work / f"in{files}"
    write_files(src, files, rows)
    CPU.clear()
    size = sum(f.stat().st_size for f in src.iterdir())
    times: dict = {m[0]: [] for m in MODES}
    loads: dict = {m[0]: [] for m in MODES}
    for _ in range(repeat):
        for label, extra, env in MODES:  # alternated, so a busy spell hits every mode
            shutil.rmtree(work / "out", ignore_errors=True)
            loads[label].append(load())
            times[label].append(timed(CONVERT + [src, "-o", work / "out"] + extra, env, label))
    total_rows = files * rows
    print(f"{files} CSV files x {rows:,} rows ({size / 1e6:.0f} MB), "
          f"`rotcli convert DIR -o OUT --to euler:ZYX:deg`, best and median of {repeat}, whole process:\n")
    print("| run | best | median | rows/s (best) | speed-up (best) | CPU s (min) | load avg at start |")
    print("|---|---|---|---|---|---|---|")
    base = min(times["--jobs 1"])
    figures = {"files": files, "rows": rows, "mb": size / 1e6}
    for label, _, _ in MODES:
        b, med = min(times[label]), float(np.median(times[label]))
        cpu = min(CPU[label])
        figures[label] = {"best": b, "median": med, "runs": times[label], "loads": loads[label], "cpu": CPU[label]}
        print(f"| {label} | {b:.2f} s | {med:.2f} s | {total_rows / b:,.0f} | {base / b:.2f}x | {cpu:.1f} | "
              f"{', '.join(f'{x:.1f}' for x in loads[label])} |")
    print()
    return figures


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--plan", metavar="FIGURES.json", help="print the 1e9-row plan from a run's JSON line")
    ap.add_argument("--files", default="8,16", help="file counts of the --jobs table, e.g. 8,16")
    ap.add_argument("--rows", type=int, default=300_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-overhead", action="store_true")
    ap.add_argument("--jobs-only", action="store_true", help="only the --jobs 1 / --jobs 2 table")
    args = ap.parse_args(argv)
    if args.plan:
        print("\n".join(plan(json.loads(Path(args.plan).read_text()))))
        return
    work = Path(tempfile.mkdtemp(prefix="rotcli-bench-datasets-"))
    counts = [int(c) for c in str(args.files).split(",") if c.strip()]
    try:
        figures = {"rows": args.rows, "files": counts[0]}
        for n_files in counts:
            figures[f"{n_files} files"] = jobs_table(work, n_files, args.rows, args.repeat)
        args.files = counts[0]
        src = work / f"in{counts[0]}"
        figures.update(figures[f"{counts[0]} files"])
        if args.jobs_only:
            print("\n" + json.dumps(figures))
            return
        rates = one_worker_rates(src / "take_000.csv", args.rows, work)
        figures["one_worker_rows_per_s"] = rates
        write_files(work / "pq", 1, args.rows, parquet=True)
        prates = one_worker_rates(work / "pq" / "take_000.parquet", args.rows, work, ".parquet")
        figures["one_worker_rows_per_s_parquet"] = prates
        write_files(work / "big", 1, 4 * args.rows)
        big_res = ["resample", work / "big" / "take_000.csv", "-o", work / "m.csv", "--time", "t", "--rate",
                   "100", "-q", "--overwrite"]
        figures["peak_rss_mb_resample_4x"] = peak_rss_mb(big_res)
        # tracks split across files: resample --by run (2 files per track) against per-file resample
        write_files(work / "split", args.files, args.rows, runs=max(args.files // 2, 1))
        rs = ["resample", work / "split", "--time", "t", "--rate", "100"]
        by_t, per_t = [], []
        for _ in range(2):
            shutil.rmtree(work / "sout", ignore_errors=True)
            per_t.append(timed(rs + ["-o", work / "sout", "-q"]))
            shutil.rmtree(work / "sout", ignore_errors=True)
            by_t.append(timed(rs + ["-o", work / "sout", "--by", "run", "-q"]))
        figures["resample_per_file_s"] = min(per_t)
        figures["resample_by_shuffle_s"] = min(by_t)
        one = ["convert", src / "take_000.csv", "-o", work / "m.csv", "--to", "euler:ZYX:deg", "-q", "--overwrite"]
        res = ["resample", src / "take_000.csv", "-o", work / "m.csv", "--time", "t", "--rate", "100", "-q",
               "--overwrite"]
        figures["peak_rss_mb"] = {"convert": peak_rss_mb(one), "resample": peak_rss_mb(res)}
        print(f"\nOne worker, warm (per file, startup excluded): convert {rates['convert']:,.0f} rows/s, "
              f"resample (squad to 100 Hz) {rates['resample']:,.0f} input rows/s.  Peak RSS of one "
              f"{args.rows:,}-row job: convert {figures['peak_rss_mb']['convert']:.0f} MB, "
              f"resample {figures['peak_rss_mb']['resample']:.0f} MB.")
        print(f"Parquet -> Parquet, one worker: convert {prates['convert']:,.0f} rows/s, resample "
              f"{prates['resample']:,.0f} input rows/s.  Resample of a {4 * args.rows:,}-row file: peak RSS "
              f"{figures['peak_rss_mb_resample_4x']:.0f} MB.")
        print(f"\nresample of the {args.files} files (--jobs 1, whole process): one output per file "
              f"{figures['resample_per_file_s']:.2f} s; `--by run` with every track in 2 files (the gather "
              f"through the scratch folder) {figures['resample_by_shuffle_s']:.2f} s.")
        if not args.skip_overhead:
            ov = scheduler_overhead(work)
            figures["scheduler_overhead_s"] = ov
            print(f"\nPer tiny file (100 rows): in-process {ov['in-process'] * 1e3:.1f} ms, through a Dask "
                  f"scheduler with one worker {ov['cluster'] * 1e3:.1f} ms: overhead {ov['overhead'] * 1e3:.1f} ms "
                  "per file.")
        print("\n" + "\n".join(plan(figures)))
        print("\n" + json.dumps(figures))
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
