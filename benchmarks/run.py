"""rotcli's benchmark: every conversion family at 1e4, 1e6 and 1e7 rotations, against
scipy, numpy-quaternion and rotcli's NumPy reference, in one process on the same data;
then resampling (benchmarks/bench_resample.py), the end-to-end CLI cases and `rotcli plot`
against `rotcli convert` (benchmarks/bench_plot.py).

    python -m benchmarks.run            # full run (under 10 minutes on 2 cores)
    python -m benchmarks.run --quick    # small sizes, a few seconds (smoke test)

Prints the table and writes docs/benchmarks.md (and docs/benchmarks.png when matplotlib
is installed: pip install -e .[bench]).  Times are medians of wall-clock repeats,
in-process, warm (programs built, buffers allocated once and reused as the chunked CLI
reuses them).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
import warnings
from pathlib import Path

# OpenBLAS's threads busy-wait after any BLAS call (the inputs are made with one); on 2
# cores they took about 5% of the time from whichever engine ran next (perf).  No peer's
# timed path uses BLAS: scipy's Rotation took the same time with 1 thread or 2.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from .timing import median_time  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FULL_SIZES = (10_000, 1_000_000, 10_000_000)
QUICK_SIZES = (1_000, 20_000)


def machine_line() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numpy
    import scipy

    return (f"{cpu}, {os.cpu_count()} logical cores, {platform.system()} {platform.release()}; "
            f"Python {platform.python_version()}, numpy {numpy.__version__}, scipy {scipy.__version__}")


def _inputs(n: int, seed: int = 0):
    """Random rotations as unit quaternions (wxyz), made once per size."""
    from scipy.spatial.transform import Rotation

    return Rotation.random(n, random_state=seed).as_quat(scalar_first=True)


def bench_conversions(sizes, budget_s, log):
    from rotcli.conversion.arrays import Converter
    from rotcli.engine.convert import alloc_out
    from rotcli.reference.convert import from_quat
    from rotcli.specs import parse_spec

    from .families import families

    fams = families()
    ocl = {}
    for prec in ("double", "single"):
        c = Converter(None, prec)
        if not c.choice.is_numpy and c.precision == prec:
            ocl[prec] = c
    ref = Converter("numpy", "double")
    rows = []  # dicts: family, n, peer -> seconds
    for n in sizes:
        q = _inputs(n)
        cache = {}
        for fam in fams:
            src, dst = parse_spec(fam.src), parse_spec(fam.dst)
            if fam.src not in cache:
                cache[fam.src] = np.ascontiguousarray(from_quat(q, src)[0])
            a = cache[fam.src]
            row = {"family": fam.name, "kind": fam.kind, "n": n, "in_cols": src.ncols, "out_cols": dst.ncols,
                   "glue": fam.scipy_glue}
            timed = []  # (peer, call, median_time keywords)
            for prec, conv in ocl.items():
                ai = a.astype(conv.dtype)  # single: a float32 array, as a float32 file gives
                out = alloc_out(ai, dst.ncols, conv.dtype)  # as the engine allocates its own
                st = np.empty(n, np.uint8)
                conv.convert_array(ai[:1000], src, dst)  # build the kernel outside the timing
                timed.append((f"rotcli {prec}", lambda c=conv, x=ai, o=out, s=st: c.convert_array(
                    x, src, dst, out=o, status=s), {}))
            timed.append(("rotcli numpy", lambda: ref.convert_array(a, src, dst), {"max_repeat": 5}))
            timed.append(("scipy", lambda: fam.scipy(a), {"max_repeat": 9}))
            if fam.npq is not None:
                timed.append(("numpy-quaternion", lambda: fam.npq(a), {"max_repeat": 9}))
            for peer, call, kw in timed:
                row[peer] = median_time(call, budget_s, **kw)
            # A second median, some seconds later, for every call under 0.1 s; the better
            # of the two counts.  Most of the slow stretches it guarded against (the process
            # getting ~1.35 of its 2 cores) were PoCL's two workers woken on one core, which
            # rotcli now prevents by pinning them (engine/device.py); it stays for the
            # machine's neighbours.  Slower calls are medians over long enough a time.
            for peer, call, kw in timed:
                if row[peer] < 0.1:
                    row[peer] = min(row[peer], median_time(call, budget_s, **kw))
            rows.append(row)
            log(_short_row(row))
        del cache
    return rows


def _short_row(row):
    parts = [f"{row['family']:24s} n={row['n']:>9,d}"]
    for k in ("rotcli double", "rotcli single", "rotcli numpy", "scipy", "numpy-quaternion"):
        if k in row:
            parts.append(f"{k} {row[k] * 1e3:8.2f} ms")
    return "  ".join(parts)


def bench_resample(sizes, log):
    """slerp/squad through benchmarks/bench_resample.py (the resample engineer's), if present."""
    try:
        from . import bench_resample
    except ImportError:
        return []
    import contextlib
    import io
    import re

    out = []
    for n in sizes:
        keys = max(10, n // 10)
        buf = io.StringIO()
        try:
            with contextlib.redirect_stdout(buf):
                bench_resample.main(["--keys", str(keys), "--samples", str(n), "--repeat", "3" if n > 10**6 else "5"])
        except SystemExit as exc:  # no OpenCL device
            log(f"resample skipped: {exc}")
            return out
        text = buf.getvalue()
        for m in re.finditer(r"^(slerp|squad)\s+rotcli\s+([\d.]+) ms\s+(.+?)\s+([\d.]+) ms\s+ratio\s+([\d.]+)x", text, re.M):
            out.append({"method": m.group(1), "n": n, "keys": keys, "rotcli": float(m.group(2)) / 1e3,
                        "peer": m.group(3).strip(), "peer_s": float(m.group(4)) / 1e3})
        log(text.strip())
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes, no 1e7 (smoke test)")
    ap.add_argument("--sizes", default=None, help="comma-separated sizes (default 1e4,1e6,1e7)")
    ap.add_argument("--out", default=str(ROOT / "docs" / "benchmarks.md"), help="markdown report path")
    ap.add_argument("--no-e2e", action="store_true", help="skip the end-to-end CLI cases")
    ap.add_argument("--no-resample", action="store_true", help="skip slerp/squad")
    ap.add_argument("--no-plot", action="store_true", help="skip `rotcli plot` against convert")
    ap.add_argument("--no-frames", action="store_true", help="skip --pre/--post and --relative-to")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    sizes = tuple(int(float(s)) for s in args.sizes.split(",")) if args.sizes else (
        QUICK_SIZES if args.quick else FULL_SIZES)
    budget = 0.05 if args.quick else 0.6
    t_start = time.perf_counter()

    def log(msg):
        print(msg, flush=True)

    from rotcli.conversion.arrays import Converter

    from . import copybw, e2e, report

    conv = Converter(None, "double")
    device = conv.device_label if not conv.choice.is_numpy else "numpy (no OpenCL device)"
    if "POCL_AFFINITY" in os.environ:  # set by rotcli (engine/device.py) unless the user did
        device += f"; POCL_AFFINITY={os.environ['POCL_AFFINITY']}"
    machine = machine_line()
    log(f"machine: {machine}")
    log(f"device:  {device} ({conv.precision})")
    bw, copies = None, None

    def measure_copies(when):
        found = copybw.copy_bandwidths(conv._ctx, n_doubles=400_000 if args.quick else 40_000_000,
                                       repeat=5 if args.quick else 20)
        log(f"copy bandwidth (read + write, {when}): "
            + ", ".join(f"{k} {v / 1e9:.1f} GB/s" for k, v in found.items()))
        return found

    if not conv.choice.is_numpy:
        copies = measure_copies("before the conversions")
    rows = bench_conversions(sizes, budget, log)
    if copies is not None:
        # measured again after the conversions, each copy's better figure kept: a run once
        # caught the machine in a slow minute at its start (all copies 25-35% below their
        # usual figures while the conversions ran at theirs), which made every "% of copy"
        # look better than it is
        again = measure_copies("after the conversions")
        copies = {k: max(v, again.get(k, 0.0)) for k, v in copies.items()}
        bw = max(copies.values())
    res = [] if args.no_resample else bench_resample(sizes, log)
    from . import bench_by  # resample --by with many tracks (issue 12)

    by_md = "" if args.no_resample else bench_by.markdown(
        bench_by.measure((100, 1000) if args.quick else (10_000, 100_000), log=log))
    frames_md = None
    if not args.no_frames:
        from . import bench_frames

        frames_md = bench_frames.run(quick=args.quick, log=log)
    e2e_res = None if args.no_e2e else e2e.run(quick=args.quick, log=log)
    plot_res = None
    if not args.no_plot:
        from . import bench_plot

        plot_res = bench_plot.run(quick=args.quick, log=log)
    elapsed = time.perf_counter() - t_start
    md = report.markdown(rows, res, e2e_res, bw, machine, device, sizes, elapsed, quick=args.quick,
                         copies=copies, frames=frames_md)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if plot_res:
        md = md.rstrip() + "\n\n" + "\n".join(plot_res)
    md += by_md
    png = report.plot(rows, res, out.with_suffix(".png"))
    if png:
        md += f"\n![throughput against N]({png.name})\n"
    out.write_text(md, encoding="utf-8")
    print()
    print(md)
    log(f"wrote {out}" + (f" and {png}" if png else " (no plot: matplotlib is not installed)"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
