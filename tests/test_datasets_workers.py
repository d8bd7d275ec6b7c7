"""Issue 29: local workers start once per run from a preloaded forkserver and take the files
largest first; the outputs stay the single-file command's bytes.

Planted bug caught: hand_out_order sorting smallest first (``key=lambda i: sizes[i]``) fails
both order tests; PRELOAD emptied fails the preload test; the share not passed to the workers fails the share
test on a machine of 2 cores or more.
"""

from __future__ import annotations

import os
import sys

import pytest

from clirun import run
from datasets_util import HEADER, track_rows, write_csv


def probe(task):
    """Run in a worker: which task, in which process, and whether the heavy modules were there
    before this task (this module imports none of them)."""
    preloaded = all(m in sys.modules for m in ("pyarrow.parquet", "rotcli.datasets.jobs"))
    from rotcli.io.textpieces import usable_cores

    return {"n": task["n"], "pid": os.getpid(), "preloaded": preloaded, "cores": usable_cores()}


def test_hand_out_order_is_largest_first(tmp_path):
    from rotcli.datasets.runner import hand_out_order

    sizes = [30, 500, 0, 500, 2000]
    tasks = []
    for i, s in enumerate(sizes):
        p = tmp_path / f"f{i}"
        p.write_bytes(b"x" * s)
        tasks.append({"input": str(p)})
    tasks.append({"input": str(tmp_path / "missing")})  # unknown size: last, in its place
    assert hand_out_order(tasks) == [4, 1, 3, 0, 2, 5]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forkserver: Linux")
def test_one_pool_per_run_preloaded_largest_first(tmp_path):
    """One worker: the order the results come back is the hand-out order; every task ran in the
    same (reused) process, which had the heavy modules before its first task."""
    from rotcli.datasets.runner import SpawnPool

    sizes = [10, 4000, 300, 90000, 20]
    tasks = []
    for i, s in enumerate(sizes):
        p = tmp_path / f"f{i}.csv"
        p.write_bytes(b"x" * s)
        tasks.append({"input": str(p), "n": i})
    pool = SpawnPool(1)
    try:
        got = [res for _, res in pool.run(probe, tasks)]
    finally:
        pool.close()
    assert "forkserver" in pool.kind
    assert [r["n"] for r in got] == [3, 1, 2, 4, 0]
    assert len({r["pid"] for r in got}) == 1
    assert all(r["preloaded"] for r in got)
    from rotcli.io.textpieces import usable_cores

    assert all(r["cores"] == usable_cores() for r in got)  # one worker: every core for its writer


def test_each_worker_writes_on_its_share_of_the_cores():
    """N workers on C cores: each formats text on C // N threads (N^2 threads before)."""
    from rotcli.datasets.runner import SpawnPool
    from rotcli.io.textpieces import usable_cores

    pool = SpawnPool(2)
    try:
        got = [res for _, res in pool.run(probe, [{"n": 0}, {"n": 1}])]
    finally:
        pool.close()
    assert [r["cores"] for r in got] == [max(1, usable_cores() // 2)] * 2


def test_jobs_2_writes_the_same_bytes_as_jobs_1(tmp_path):
    src = tmp_path / "in"
    for i, n in enumerate((60, 400, 150)):
        write_csv(src / f"take_{i}.csv", HEADER, track_rows(n, i))
    outs = {}
    for jobs in ("1", "2"):
        r = run(["resample", src, "-o", tmp_path / f"out{jobs}", "--time", "t", "--rate", "50", "--jobs", jobs])
        assert r.code == 0, r.err
        assert ("worker processes (forkserver, preloaded)" in r.err) == (jobs == "2"), r.err
        outs[jobs] = {f: (tmp_path / f"out{jobs}" / f).read_bytes() for f in sorted(os.listdir(tmp_path / f"out{jobs}"))}
    assert outs["1"] == outs["2"] and len(outs["1"]) == 3
