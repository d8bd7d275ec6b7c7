"""The 2e6-row bound of `rotcli plot` (issue 16): no more than about 4x a convert of the same
file, a few MB of SVG, and no line near one point a row.  Slow (whole processes on a 175 MB
CSV): run with --runslow or ROTCLI_SLOW=1.  benchmarks/bench_plot.py records the figures."""

from __future__ import annotations

import os
import sys
import time

import pytest

import matplotlib  # noqa: F401,E402  (the test extra: a missing one is an error, not a skip)
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # the repo root

from benchmarks import bench_plot  # noqa: E402
from clirun import run_process  # noqa: E402


def _timed(args):
    t0 = time.perf_counter()
    r = run_process(args, timeout=600)
    assert r.code == 0, r.err
    return time.perf_counter() - t0


@pytest.mark.slow
def test_two_million_rows_within_four_converts(tmp_path):
    inp = tmp_path / "track.csv"
    bench_plot.write_track(inp, 2_000_000)
    t_conv = _timed(["convert", inp, "-o", tmp_path / "e.csv", "--from", "quat", "-c", "qw,qx,qy,qz",
                     "--to", "euler:ZYX", "-q"])
    svg = tmp_path / "p.svg"
    t_plot = _timed(["plot", inp, "-o", svg, "--as", "euler:ZYX:deg", "-q"])
    assert t_plot <= 4.0 * t_conv, (t_plot, t_conv)
    assert svg.stat().st_size < 5e6
    assert bench_plot._svg_points(svg) <= 4 * 1200 + 10


def test_bench_section_replaces_its_own_part():
    md = "# rotcli benchmarks\n\n## End-to-end CLI\n\nx\n\n![throughput against N](benchmarks.png)\n"
    once = bench_plot.replace_section(md, ["## Plot", "", "first", ""])
    assert once.index("## Plot") > once.index("## End-to-end CLI") and once.rstrip().endswith("(benchmarks.png)")
    twice = bench_plot.replace_section(once, ["## Plot", "", "second", ""])
    assert "first" not in twice and twice.count("## Plot") == 1 and "second" in twice
    assert twice.rstrip().endswith("(benchmarks.png)")
    assert bench_plot.replace_section("", ["## Plot", "", "x"]).strip() == "## Plot\n\nx"


@pytest.mark.slow
def test_quick_plot_benchmark_writes_its_section():
    lines = bench_plot.run(quick=True, log=lambda msg: None)
    text = "\n".join(lines)
    assert lines[0] == "## Plot" and "20,000-row CSV" in text
    for case in ("PNG, quaternion components", "SVG, Euler ZYX degrees", "PDF, Euler ZYX degrees"):
        assert f"| `rotcli plot`, {case}" in text, case
    assert "SVG a few MB (<= 5): **met**" in text
