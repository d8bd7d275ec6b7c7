"""rotcli.datasets on a real Dask cluster: a `dask scheduler` and `dask worker --nworkers 2`
started here on 127.0.0.1 (one cluster for the module, stopped at the end even on failure),
and one real LocalCluster run (`--jobs 2`)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

import distributed  # noqa: F401  (the test extra: a missing one is an error, not a skip)

from clirun import ROOT, run, run_process  # noqa: E402
from datasets_util import archive, split_tracks  # noqa: E402
from test_datasets_local import CRASH_EXTRA, CRASH_ROWS, RESAMPLE, check_by_output, files_below, single  # noqa: E402

DASK = os.path.join(os.path.dirname(sys.executable), "dask")
START_TIMEOUT_S = 90


def _stop(procs):
    for p in procs:
        if p.poll() is None:
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
    deadline = time.monotonic() + 10
    for p in procs:
        try:
            p.wait(timeout=max(deadline - time.monotonic(), 0.1))
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=10)


# one xdist worker runs the module: the cluster (a module fixture) starts once
pytestmark = pytest.mark.xdist_group("dask-cluster")

@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """(scheduler address, folder of the crash markers) of a running 2-worker cluster."""
    from distributed import Client

    base = tmp_path_factory.mktemp("cluster")
    sched_file = base / "scheduler.json"
    marks = base / "marks"
    marks.mkdir()
    # One task per worker thread at a time (the rest wait at the scheduler), so that a worker's
    # death counts against the task it ran and no other; a task whose worker died twice fails.
    env = dict(os.environ, DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES="1",
               DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION="1.0")
    env.pop("ROTCLI_SCHEDULER", None)
    # the scheduler unpickles the task graph, which names rotcli's functions: it must import
    # this checkout's rotcli even where rotcli is not installed (it runs in another folder)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (ROOT, env.get("PYTHONPATH")) if p)
    wenv = dict(env, ROTCLI_TEST_CRASH=f"dies_always,dies_once@{marks}")
    procs = []
    log = open(base / "cluster.log", "wb")
    try:
        procs.append(subprocess.Popen(
            [DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(sched_file)],
            env=env, stdout=log, stderr=log, start_new_session=True, cwd=base))
        deadline = time.monotonic() + START_TIMEOUT_S
        while not sched_file.exists() and time.monotonic() < deadline:
            if procs[0].poll() is not None:
                pytest.fail("dask scheduler exited: " + (base / "cluster.log").read_text()[-2000:])
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        procs.append(subprocess.Popen(
            [DASK, "worker", address, "--nworkers", "2", "--nthreads", "1", "--no-dashboard",
             "--host", "127.0.0.1"],
            env=wenv, stdout=log, stderr=log, start_new_session=True, cwd=base))
        with Client(address, timeout=30, set_as_default=False) as c:
            c.wait_for_workers(2, timeout=max(deadline - time.monotonic(), 5))
        yield address, marks
    finally:
        _stop(procs)
        log.close()


def test_convert_on_a_cluster_is_byte_identical_and_survives_dying_workers(tmp_path, cluster):
    address, marks = cluster
    srcs = archive(tmp_path / "in", n_files=4, rows=CRASH_ROWS)  # a worker dies with 1,024 of 2,500 rows written
    os.rename(srcs[1], tmp_path / "in" / "sub" / "dies_once.csv")
    os.rename(srcs[2], tmp_path / "in" / "dies_always.csv")
    (tmp_path / "in" / "bad.csv").write_text("a,b\n1,2\n")
    extra = CRASH_EXTRA
    r = run(["convert", tmp_path / "in", "-o", tmp_path / "out", "--scheduler", address, *extra])
    assert r.code == 1, r.err
    bad, dies = tmp_path / "in" / "bad.csv", tmp_path / "in" / "dies_always.csv"
    assert sorted(ln.split(": ")[1] for ln in r.error_lines[:-1]) == [str(bad), str(dies)], r.err
    assert any("worker died" in ln for ln in r.error_lines), r.err
    assert r.error_lines[-1] == f"Error: 2 of 5 files failed: {bad}, {dies}"
    # the file whose worker died once was run again, whole; nothing half-written anywhere
    assert files_below(tmp_path / "out") == ["sub/dies_once.csv", "sub/take_03.csv", "take_00.csv"]
    assert "dies_once.csv.crashed" in os.listdir(marks)
    for rel in ("sub/dies_once.csv", "take_00.csv"):
        assert (tmp_path / "out" / rel).read_bytes() == single(tmp_path, "convert", tmp_path / "in" / rel,
                                                               "x.csv", extra)


def test_resample_by_on_a_cluster_gathers_split_tracks(tmp_path, cluster):
    address, _ = cluster
    _, all_rows = split_tracks(tmp_path / "ds")
    out = tmp_path / "out"
    r = run(["resample", tmp_path / "ds", "--by", "subject,trial", "-o", out, *RESAMPLE],
            env={"ROTCLI_SCHEDULER": address})
    assert r.code == 0, r.err
    check_by_output(tmp_path, out, all_rows, RESAMPLE)


def test_local_cluster_jobs_2(tmp_path):
    srcs = archive(tmp_path / "in", n_files=3, rows=300)
    r = run_process(["convert", tmp_path / "in", "-o", tmp_path / "out", "--jobs", "2", "--to", "mrp"],
                    env={"ROTCLI_LOCAL_WORKERS": "dask"})
    assert r.code == 0, r.err
    assert "(Dask LocalCluster (2 processes x 1 thread))" in r.err
    for s in srcs:
        rel = os.path.relpath(s, tmp_path / "in")
        assert (tmp_path / "out" / rel).read_bytes() == single(tmp_path, "convert", s, "x.csv", ["--to", "mrp", "-q"])
