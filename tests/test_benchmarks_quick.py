"""Smoke test of the benchmark command (benchmarks/run.py) with tiny sizes: it runs every
family and peer, and writes a report with a row per family; no timing assertions."""

import os
import sys

import pytest
import scipy  # noqa: F401  (the test extra: a missing one is an error, not a skip)

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # the repo root

from benchmarks import run
from benchmarks.families import families


@pytest.mark.slow  # 6 s: the benchmarks are opt-in (the suite's 3-minute budget); --runslow runs it
def test_quick_benchmark_writes_report(tmp_path, capsys):
    out = tmp_path / "bench.md"
    assert run.main(["--quick", "--sizes", "300", "--no-e2e", "--no-resample", "--no-plot", "--out", str(out)]) == 0
    assert "## Frames" in out.read_text()
    text = out.read_text()
    assert "# rotcli benchmarks" in text and "Device:" in text and "## N = 300" in text
    for fam in families():
        assert f"| {fam.name} |" in text, fam.name
    if "numpy (no OpenCL device)" not in text:
        printed = capsys.readouterr().out
        for method in ("OpenCL copy_v", "OpenCL copy_blk", "numpy copyto"):
            assert method in printed and method in text, method


def test_bars_flag_misses():
    from benchmarks.report import bars

    row = {"n": 10**6, "in_cols": 4, "out_cols": 9, "kind": "memory", "scipy": 0.044, "rotcli double": 0.030}
    ok2, ok5, _ = bars(row, bw=20e9)  # 1.5x scipy; 3.5 GB/s of 20
    assert ok2 is False and ok5 is False
    row["rotcli double"] = 0.005  # 8.8x; 21 GB/s
    ok2, ok5, _ = bars(row, bw=20e9)
    assert ok2 and ok5
    row.update(kind="transcendental", scipy=0.1, **{"rotcli double": 0.02})  # 5x
    assert bars(row, bw=20e9)[1] is False
