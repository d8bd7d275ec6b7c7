"""End-to-end CLI cases: `rotcli convert` on a 1e6-row CSV and Parquet file against a
plain pandas + scipy script (whole processes), the CLI's time split into read / convert /
write (a profile of one in-process run, grouped by module), and a 100-row CSV, whole
process, with where its time goes.  Returns markdown lines."""

from __future__ import annotations

import cProfile
import pstats
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .timing import wall

PANDAS_SCRIPT = """
import sys, pandas as pd
from scipy.spatial.transform import Rotation
src, dst = sys.argv[1], sys.argv[2]
df = pd.read_parquet(src) if src.endswith('.parquet') else pd.read_csv(src)
e = Rotation.from_quat(df[['qw', 'qx', 'qy', 'qz']].to_numpy(), scalar_first=True).as_euler('ZYX')
df = df.drop(columns=['qw', 'qx', 'qy', 'qz'])
df[['yaw', 'pitch', 'roll']] = e
df.to_parquet(dst) if dst.endswith('.parquet') else df.to_csv(dst, index=False)
"""

CLI_ARGS = ["convert", "--from", "quat", "--to", "euler:ZYX", "-c", "qw,qx,qy,qz",
            "--out-columns", "yaw,pitch,roll", "--overwrite"]


def write_inputs(folder: Path, n: int, rate: float = 120.0):
    """in{n}.csv and in{n}.parquet: t (at ``rate`` Hz), qw, qx, qy, qz of random rotations."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq
    from scipy.spatial.transform import Rotation

    q = Rotation.random(n, random_state=1).as_quat(scalar_first=True)
    t = np.arange(n) / rate
    table = pa.table({"t": t, "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2], "qz": q[:, 3]})
    csv, parquet = folder / f"in{n}.csv", folder / f"in{n}.parquet"
    pacsv.write_csv(table, csv, pacsv.WriteOptions(quoting_style="needed"))
    pq.write_table(table, parquet)
    return csv, parquet


def _split(inp: Path, out: Path):
    """read / convert / write / other seconds of one in-process CLI run, by module."""
    import rotcli.io.readahead as readahead
    from rotcli.cli.main import main

    # without the read-ahead thread, which cProfile would not see (the whole-process
    # times have it: there reading overlaps converting and writing)
    saved = readahead.read_ahead
    readahead.read_ahead = lambda items, depth=1: iter(items)
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    try:
        main([CLI_ARGS[0], str(inp), "-o", str(out)] + CLI_ARGS[1:])
    except SystemExit:
        pass
    finally:
        prof.disable()
        readahead.read_ahead = saved
    total = time.perf_counter() - t0
    st = pstats.Stats(prof)
    groups = {"read": 0.0, "convert": 0.0, "write": 0.0}
    for (fname, _line, _fn), (_cc, _nc, tt, _ct, _callers) in st.stats.items():
        f = fname.replace("\\", "/")
        if "/rotcli/io/reader" in f or "/rotcli/io/textscan" in f or "/rotcli/io/numeric" in f or "pyarrow/csv" in f:
            groups["read"] += tt
        elif "/rotcli/io/writer" in f or "/rotcli/io/atomic" in f:
            groups["write"] += tt
        elif "/rotcli/engine/" in f or "/rotcli/conversion/" in f or "pyopencl" in f:
            groups["convert"] += tt
    # C functions (numpy, pyarrow, OpenCL calls) are attributed to their Python callers
    for (fname, _line, fn), (_cc, _nc, tt, _ct, callers) in st.stats.items():
        if fname != "~":
            continue
        share = {}
        for (cf, _cl, _cfn), vals in callers.items():
            share[cf] = share.get(cf, 0.0) + vals[2]
        for cf, t in share.items():
            c = cf.replace("\\", "/")
            if "/rotcli/io/reader" in c or "/rotcli/io/textscan" in c or "/rotcli/io/numeric" in c:
                groups["read"] += t
            elif "/rotcli/io/writer" in c or "/rotcli/io/atomic" in c:
                groups["write"] += t
            elif "/rotcli/engine/" in c or "/rotcli/conversion/" in c or "pyopencl" in c:
                groups["convert"] += t
    groups["other"] = max(0.0, total - sum(groups.values()))
    return total, groups


def _compile_bytecode():
    """Byte-compile rotcli as `pip install` does (an editable install, or
    PYTHONDONTWRITEBYTECODE=1, would otherwise recompile ~40 modules in every process)."""
    import compileall

    import rotcli

    compileall.compile_dir(str(Path(rotcli.__file__).parent), quiet=1)


def run(quick: bool = False, log=print):
    n = 2_000 if quick else 1_000_000
    py = sys.executable
    _compile_bytecode()
    lines = ["## End-to-end CLI", ""]
    with tempfile.TemporaryDirectory(prefix="rotcli-bench-") as d:
        d = Path(d)
        csv, parquet = write_inputs(d, n)
        small_csv, _ = write_inputs(d, 100)
        rows = []
        for inp in (csv, parquet):
            ext = inp.suffix
            out = d / f"out{ext}"
            reps = 1 if quick else 3  # best of 3 whole processes each
            ours = wall([py, "-m", "rotcli", CLI_ARGS[0], str(inp), "-o", str(out)] + CLI_ARGS[1:], reps)
            theirs = wall([py, "-c", PANDAS_SCRIPT, str(inp), str(d / f"pd{ext}")], reps)
            total, g = _split(inp, d / f"split{ext}")
            rows.append((ext[1:], ours, theirs, total, g))
            log(f"e2e {ext[1:]} {n} rows: rotcli {ours:.2f} s, pandas+scipy {theirs:.2f} s; in-process "
                f"{total:.2f} s = read {g['read']:.2f} + convert {g['convert']:.2f} + write {g['write']:.2f} "
                f"+ other {g['other']:.2f}")
        lines += [f"`rotcli convert` quat -> euler:ZYX on {n:,d} rows (t, qw, qx, qy, qz), whole process "
                  "(python start included; rotcli byte-compiled as a pip install leaves it), against a "
                  "pandas + scipy script doing the same "
                  "(read_csv/read_parquet, from_quat().as_euler(), to_csv/to_parquet), best of 3 runs "
                  "each. The split is one in-process run of the CLI under cProfile, grouped by module "
                  "(C calls counted for their Python caller; profiling adds some overhead), without "
                  "the read-ahead thread that the whole-process runs use (there the reading of the next "
                  "chunk overlaps the converting and writing of this one).", "",
                  "| format | rotcli (s) | pandas + scipy (s) | ratio | in-process | read | convert | write | other |",
                  "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for fmt, ours, theirs, total, g in rows:
            lines.append(f"| {fmt} | {ours:.2f} | {theirs:.2f} | {theirs / ours:.1f}x | {total:.2f} | "
                         f"{g['read']:.2f} | {g['convert']:.2f} | {g['write']:.2f} | {g['other']:.2f} |")
        lines.append("")
        # a small file: whole process and where the time goes
        rep = 1 if quick else 5
        whole = wall([py, "-m", "rotcli", CLI_ARGS[0], str(small_csv), "-o", str(d / "o100.csv")] + CLI_ARGS[1:], rep)
        start = wall([py, "-c", "pass"], rep)
        imp_cli = wall([py, "-c", "import rotcli.cli.main"], rep)
        imp_np = wall([py, "-c", "import numpy, pyopencl"], rep)
        ctx = wall([py, "-c", "from rotcli.conversion.arrays import Converter; from rotcli.specs import parse_spec as p; "
                     "import numpy as np; c = Converter(None, 'double'); "
                     "c.convert_array(np.ones((100, 4)), p('quat'), p('euler:ZYX'))"], rep)
        log(f"e2e 100-row CSV: whole process {whole:.3f} s (python {start:.3f}, import rotcli.cli {imp_cli:.3f}, "
            f"numpy+pyopencl {imp_np:.3f}, + context + cached build + 100-row conversion {ctx:.3f})")
        lines += ["### 100-row CSV, whole process (best of %d)" % rep, "",
                  "| step (each a fresh process) | seconds |", "|---|---:|",
                  f"| `python -c pass` (interpreter start) | {start:.3f} |",
                  f"| `import numpy, pyopencl` | {imp_np:.3f} |",
                  f"| `import rotcli.cli.main` (click; pandas/pyarrow stay unimported) | {imp_cli:.3f} |",
                  f"| imports + OpenCL context + cached kernel build + one 100-row conversion (no I/O) | {ctx:.3f} |",
                  f"| **`rotcli convert` 100-row CSV -> CSV** | **{whole:.3f}** ({'under' if whole < 0.5 else 'OVER'} the 0.5 s bar) |",
                  "", "The difference between the last two rows is the CLI, file reading/writing (pyarrow import) and output.", ""]
    return lines
