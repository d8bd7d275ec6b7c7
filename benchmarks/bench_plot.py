"""`rotcli plot` on a 2e6-row file against `rotcli convert` of the same file (whole
processes), the size of what it writes, and the points its longest line takes.

    python -m benchmarks.bench_plot            # 2e6 rows; replaces the "## Plot" section of docs/benchmarks.md
    python -m benchmarks.bench_plot --quick    # 2e4 rows, one run each, prints only

The bar (issue 16): a plot takes no more than about 4x the convert, no line takes anywhere
near one point a row (M4: at most 4 a pixel column), and the SVG stays a few MB.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .timing import wall

ROOT = Path(__file__).resolve().parents[1]
BAR_RATIO = 4.0
BAR_SVG_MB = 5.0


def write_track(path: Path, n: int):
    """A smooth 1 kHz track with sensor noise, 50 NaN rows and a 5 s gap (t, qw, qx, qy, qz)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    rng = np.random.default_rng(1)
    t = np.arange(n) / 1000.0
    t[n // 2:] += 5.0
    w = np.column_stack([np.sin(t * 0.7), np.cos(t * 0.3), 0.5 * np.sin(t * 1.3)])
    w += 0.02 * rng.standard_normal((n, 3))
    ang = np.linalg.norm(w, axis=1)
    q = np.column_stack([np.cos(ang / 2), w / ang[:, None] * np.sin(ang / 2)[:, None]])
    q[rng.integers(0, n, 50)] = np.nan
    table = pa.table({"t": t, "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2], "qz": q[:, 3]})
    pacsv.write_csv(table, path, pacsv.WriteOptions(quoting_style="needed"))


def _svg_points(path: Path) -> int:
    """Vertices of the longest path in an SVG."""
    text = path.read_text()
    return max((len(re.findall(r"[ML]", d)) for d in re.findall(r' d="([^"]*)"', text)), default=0)


def _split(inp: Path, out: Path):
    """(read + compute, draw + write) seconds of one in-process plot."""
    from rotcli import Converter
    from rotcli.io import ReadOptions
    from rotcli.io.atomic import AtomicFile
    from rotcli.plot.data import prepare
    from rotcli.plot.figure import render

    conv = Converter(None, "auto")
    t0 = time.perf_counter()
    data = prepare(str(inp), ReadOptions(), conv)
    t1 = time.perf_counter()
    with AtomicFile(str(out)) as f:
        render(data, f, "png")
    return t1 - t0, time.perf_counter() - t1


def run(quick: bool = False, log=print, rows: int | None = None):
    """Markdown lines of the plot section."""
    n = rows or (20_000 if quick else 2_000_000)
    reps = 1 if quick else 3
    py = sys.executable
    with tempfile.TemporaryDirectory(prefix="rotcli-bench-plot-") as d:
        d = Path(d)
        inp = d / "track.csv"
        write_track(inp, n)
        convert = [py, "-m", "rotcli", "convert", str(inp), "-o", str(d / "e.csv"), "--from", "quat",
                   "-c", "qw,qx,qy,qz", "--to", "euler:ZYX", "--overwrite", "-q"]
        cases = [("PNG, quaternion components", ["-o", str(d / "p.png")]),
                 ("SVG, Euler ZYX degrees (unwrapped)", ["-o", str(d / "p.svg"), "--as", "euler:ZYX:deg"]),
                 ("PDF, Euler ZYX degrees (unwrapped)", ["-o", str(d / "p.pdf"), "--as", "euler:ZYX:deg"])]
        t_conv = wall(convert, reps)
        log(f"plot bench {n} rows: convert {t_conv:.2f} s")
        results = []
        for label, extra in cases:
            cmd = [py, "-m", "rotcli", "plot", str(inp), "--overwrite", "-q"] + extra
            t = wall(cmd, reps)
            out = Path(extra[1])
            results.append((label, t, out.stat().st_size))
            log(f"plot bench {n} rows: {label} {t:.2f} s ({t / t_conv:.1f}x convert), "
                f"{out.stat().st_size / 1e6:.2f} MB")
        points = _svg_points(d / "p.svg")
        prep, draw = _split(inp, d / "split.png")
        log(f"plot bench: longest SVG path {points} points; in-process read + compute {prep:.2f} s, draw {draw:.2f} s")
        mb = results[1][2] / 1e6
    worst = max(t for _, t, _ in results)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    lines = ["## Plot", "",
             f"`rotcli plot` of a {n:,d}-row CSV (t, qw, qx, qy, qz: a smooth 1 kHz track with noise, 50 NaN "
             "rows and a 5 s gap) against `rotcli convert` of the same file to Euler angles (CSV out), whole "
             f"processes, best of {reps} (load average {load:.1f} on {os.cpu_count()} logical cores when it "
             "ended). The figure is 1200 pixel columns wide; each line is reduced to the first, last, lowest "
             "and highest row of each column (M4) before it is drawn.", "",
             "| command | seconds | x convert | output |", "|---|---:|---:|---:|",
             f"| `rotcli convert` quat -> euler:ZYX | {t_conv:.2f} | 1.0x | - |"]
    for label, t, size in results:
        lines.append(f"| `rotcli plot`, {label} | {t:.2f} | {t / t_conv:.1f}x | {size / 1e6:.2f} MB |")
    lines += ["",
              f"- Longest line in the SVG: {points:,d} points for {n:,d} rows (at most 4 x 1200).",
              f"- In-process split of the PNG plot: reading and computing {prep:.2f} s, drawing and writing "
              f"{draw:.2f} s (matplotlib's import included).",
              f"- Bar (issue 16): plot <= {BAR_RATIO:.0f}x convert: "
              f"**{'met' if worst <= BAR_RATIO * t_conv else 'missed'}** (worst {worst / t_conv:.1f}x); "
              f"SVG a few MB (<= {BAR_SVG_MB:.0f}): **{'met' if mb <= BAR_SVG_MB else 'missed'}** ({mb:.2f} MB).",
              ""]
    return lines


def replace_section(md: str, lines: list[str]) -> str:
    """``md`` with its "## Plot" section (up to the next "## " or a closing image line)
    replaced by ``lines``, or with them added before the closing image."""
    block = "\n".join(lines).rstrip() + "\n"
    m = re.search(r"^## Plot\n.*?(?=^## |^!\[|\Z)", md, re.S | re.M)
    if m:
        return md[:m.start()] + block + "\n" + md[m.end():].lstrip("\n")
    img = re.search(r"^!\[", md, re.M)
    if img:
        return md[:img.start()] + block + "\n" + md[img.start():]
    return md.rstrip() + "\n\n" + block


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2e4 rows, one run each, print only")
    ap.add_argument("--rows", type=int, default=None)
    ap.add_argument("--out", default=str(ROOT / "docs" / "benchmarks.md"),
                    help="markdown report whose '## Plot' section is replaced (not with --quick)")
    args = ap.parse_args(argv)
    lines = run(quick=args.quick, rows=args.rows)
    print("\n".join(lines))
    if not args.quick:
        out = Path(args.out)
        out.write_text(replace_section(out.read_text(encoding="utf-8") if out.exists() else "", lines),
                       encoding="utf-8")
        print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
