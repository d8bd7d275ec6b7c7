"""Issue 29: the peak memory of a streamed CSV convert does not grow with the rows, and what
streaming keeps alive is bounded (planted: every piece's text kept to the end of the run,
caught by the growth bound)."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pyarrow as pa
import pyarrow.csv as pcsv
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CHUNK = 65536
# one process: rotcli convert in-process, then its own peak RSS.  VmHWM, not ru_maxrss:
# a child's ru_maxrss starts at its parent's (pytest's) peak, carried through fork and exec
PEAK = ("import sys\nfrom rotcli.cli.main import main\n"
        "try:\n    main(sys.argv[1:])\nexcept SystemExit as e:\n    assert not e.code, e.code\n"
        "print([ln for ln in open('/proc/self/status') if ln.startswith('VmHWM')][0].split()[1])\n")


def _input(path, n):
    rng = np.random.default_rng(1)
    q = rng.standard_normal((n, 4))
    t = pa.table({"timestamp_ns": 1702540800000000000 + np.arange(n) * 8333333, "frame": np.arange(n),
                  "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2], "qz": q[:, 3]})
    pcsv.write_csv(t, str(path))


def peak_mb(src, out, *extra) -> float:
    cmd = [sys.executable, "-c", PEAK, "convert", str(src), "-o", str(out), "--from", "quat", "-c",
           "qw,qx,qy,qz", "--to", "matrix", "-q", "--overwrite", "--device", "numpy",
           "--chunk-rows", str(CHUNK), *extra]
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert p.returncode == 0, p.stderr
    return int(p.stdout.split()[-1]) / 1024


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="ru_maxrss in kB: Linux")
def test_peak_rss_of_a_streamed_convert_is_flat_in_the_rows(tmp_path):
    small, few, many = tmp_path / "s.csv", tmp_path / "f.csv", tmp_path / "m.csv"
    _input(small, 100)
    _input(few, 6 * CHUNK)
    _input(many, 24 * CHUNK)
    base = peak_mb(small, tmp_path / "o.csv")
    at_few = peak_mb(few, tmp_path / "o.csv")
    at_many = peak_mb(many, tmp_path / "o.csv")
    print(f"peak RSS: 100 rows {base:.0f} MB, {6 * CHUNK:,} rows {at_few:.0f} MB, {24 * CHUNK:,} rows {at_many:.0f} MB")
    # measured (2026-12-19, loaded 2-core VM): 64, 167 and 192 MB.  The 103 MB over the
    # 100-row job is the big job's own libraries and pools plus a few chunks in flight (a
    # chunk: about 6 MB of CSV in, 13 MB of text out); 4x the rows adds 25 MB (allocator
    # pools filling, not yet explained; the planted bug above adds over 200).  The file
    # itself (40 and 160 MB of CSV) is never held.
    assert at_few - base < 150, (base, at_few, at_many)
    assert at_many - at_few < 60, (base, at_few, at_many)
