"""Where the jobs of a run execute.

- :class:`InProcess`: ``--jobs 1`` -- one after another in this process (Dask not imported).
- :class:`DaskRunner`: ``--scheduler ADDRESS`` -- an existing cluster; or ``--jobs N`` with
  ``ROTCLI_LOCAL_WORKERS=dask`` -- a dask.distributed ``LocalCluster`` of N worker processes
  with one thread each (Dask's workers are spawned, never forked, which OpenCL needs).  A worker that dies is replaced
  and its task rescheduled by Dask (``distributed.scheduler.allowed-failures``, default 3
  times) before the file is reported failed.
- :class:`SpawnPool`: ``--jobs N`` (the default; ``ROTCLI_LOCAL_WORKERS=processes`` says so
  explicitly) -- N worker processes, started once per run and fed one task at a time,
  so a process that dies costs exactly its own task: retried once on a fresh process,
  then reported failed.  They fork from a forkserver that imported numpy, pyarrow, pyopencl
  and rotcli's verbs once (:data:`PRELOAD`; no OpenCL context is made there, so the forked
  workers make their own), so a worker starts in milliseconds; where there is no forkserver
  (or ``ROTCLI_START_METHOD=spawn``) they are spawned.

Local pools and Dask hand out the files largest first (:func:`hand_out_order`): the last file
to finish is then a small one, not a large one started late.

Each ``run(fn, tasks)`` yields ``(index, result)`` as tasks finish; ``fn(task)`` returns a
dict and never raises, so an exception here is a lost worker.  ``stop()`` (for
``--fail-fast``) drops the tasks not yet started.
"""

from __future__ import annotations

import os
import uuid

from ..errors import RotcliError, RotcliUsageError
from ..io.textpieces import usable_cores
from .jobs import describe_error

DASK_HINT = 'pip install "rotcli[dask]"  (dask and distributed)'


def _connect_timeout() -> float:
    """Seconds to wait for --scheduler (ROTCLI_CONNECT_TIMEOUT, default 20)."""
    try:
        return max(float(os.environ.get("ROTCLI_CONNECT_TIMEOUT", "20")), 0.5)
    except ValueError:
        return 20.0


# imported once in the forkserver, before any worker forks from it (never an OpenCL context)
PRELOAD = ("numpy", "pyarrow", "pyarrow.csv", "pyarrow.compute", "pyarrow.parquet", "pyopencl",
           "rotcli.datasets.jobs", "rotcli.datasets.shuffle")


def _task_size(task) -> int:
    """Bytes of a task's input file (0: not a file, or not known)."""
    path = task.get("input") if isinstance(task, dict) else None
    try:
        return os.path.getsize(path) if isinstance(path, str) and os.path.isfile(path) else 0
    except OSError:
        return 0


def hand_out_order(tasks) -> list[int]:
    """Task indices, largest input file first (ties and unknown sizes in their own order)."""
    sizes = [_task_size(t) for t in tasks]
    return sorted(range(len(tasks)), key=lambda i: -sizes[i])


def start_context():
    """The multiprocessing context of local workers: a forkserver with :data:`PRELOAD`, else spawn."""
    import multiprocessing as mp

    how = os.environ.get("ROTCLI_START_METHOD", "").strip().lower()
    if how != "spawn" and "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(list(PRELOAD))
        return ctx
    return mp.get_context("spawn")


def _lost(what: str) -> dict:
    return {"ok": False, "error": what, "notes": [], "seconds": 0.0}


class InProcess:
    kind = "in-process"

    def __init__(self):
        self._stopped = False

    def run(self, fn, tasks):
        for i, t in enumerate(tasks):
            if self._stopped:
                return
            yield i, fn(t)

    def stop(self):
        self._stopped = True

    def close(self):
        pass


def _worker_main(conn, share: int = 0):
    """A local worker: take a (fn, task) at a time, send its result back.  ``share``: the cores
    it may use (its writer's threads, Arrow's pool), the machine's divided among the workers."""
    if share:
        os.environ["ROTCLI_CORE_SHARE"] = str(share)
        try:
            import pyarrow

            pyarrow.set_cpu_count(share)
        except ImportError:  # pragma: no cover - pyarrow is a dependency
            pass
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        fn, task = msg
        conn.send(fn(task))


class SpawnPool:
    """N worker processes (forked from a preloaded forkserver, or spawned); tasks go one at a
    time, largest first, to whichever is free."""

    retries = 1

    def __init__(self, n: int):
        self.n = n
        self._ctx = start_context()
        how = self._ctx.get_start_method()
        self.kind = "spawned processes" if how == "spawn" else f"worker processes ({how}, preloaded)"
        self._workers: list = []  # [proc, conn, task index or None]
        self._stopped = False

    def _start(self):
        parent, child = self._ctx.Pipe()

        share = max(1, usable_cores() // max(1, self.n))
        proc = self._ctx.Process(target=_worker_main, args=(child, share), daemon=True)
        proc.start()
        child.close()
        w = [proc, parent, None]
        self._workers.append(w)
        return w

    def run(self, fn, tasks):
        from multiprocessing.connection import wait

        todo = hand_out_order(tasks)[::-1]
        tries = [0] * len(tasks)
        while len(self._workers) < min(self.n, len(tasks)):
            self._start()

        def feed(w):
            if todo and not self._stopped:
                i = todo.pop()
                w[2] = i
                w[1].send((fn, tasks[i]))

        for w in self._workers:
            feed(w)
        while any(w[2] is not None for w in self._workers):
            busy = [w for w in self._workers if w[2] is not None]
            ready = wait([w[1] for w in busy] + [w[0].sentinel for w in busy])
            for w in busy:
                proc, conn, i = w
                if conn in ready or proc.sentinel in ready:
                    try:
                        res = conn.recv() if conn.poll() else None
                    except (EOFError, OSError):
                        res = None
                    if res is not None:
                        w[2] = None
                        yield i, res
                        feed(w)
                        continue
                    if proc.is_alive():
                        continue
                    # the process died holding task i
                    self._workers.remove(w)
                    conn.close()
                    tries[i] += 1
                    if tries[i] <= self.retries and not self._stopped:
                        todo.append(i)
                    else:
                        yield i, _lost(f"a worker process died while writing it (exit code {proc.exitcode}); "
                                       "nothing was written")
                    if todo and not self._stopped:
                        feed(self._start())

    def stop(self):
        self._stopped = True

    def close(self):
        for proc, conn, _ in self._workers:
            try:
                conn.send(None)
            except (OSError, ValueError):
                pass
        for proc, conn, _ in self._workers:
            proc.join(timeout=5)
            if proc.is_alive():
                proc.kill()
                proc.join(timeout=5)
            conn.close()
        self._workers = []


def _import_distributed(option: str):
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise RotcliUsageError(f"{option} needs dask.distributed, which is not installed: {DASK_HINT}",
                               option=option) from None
    return distributed


class DaskRunner:
    """Tasks as futures on a Dask cluster: a LocalCluster of our own, or an existing scheduler."""

    def __init__(self, jobs: int | None = None, scheduler: str | None = None):
        import logging

        self._cluster = None
        self._futures: list = []
        self._stopped = False
        if scheduler:
            distributed = _import_distributed("--scheduler")
            self.kind = f"Dask scheduler {scheduler}"
            try:
                self.client = distributed.Client(scheduler, timeout=_connect_timeout(),
                                                 set_as_default=True)
            except (OSError, TimeoutError) as exc:
                raise RotcliError(
                    f"--scheduler {scheduler}: cannot reach the Dask scheduler ({' '.join(str(exc).split())[:200]})"
                ) from None
            except ValueError as exc:
                raise RotcliUsageError(f"--scheduler {scheduler}: {exc}", option="--scheduler") from None
        else:
            distributed = _import_distributed("--jobs")
            self.kind = f"Dask LocalCluster ({jobs} processes x 1 thread)"
            import dask

            # one file per worker thread at a time: a worker that dies takes only its own
            # file's task with it (the other files wait at the scheduler, not in its queue)
            with dask.config.set({"distributed.scheduler.worker-saturation": 1.0}):
                self._cluster = distributed.LocalCluster(
                    n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=None,
                    silence_logs=logging.ERROR,
                )
            self.client = distributed.Client(self._cluster, set_as_default=True)

    def run(self, fn, tasks):
        from distributed import as_completed

        token = uuid.uuid4().hex[:8]
        rank = {i: r for r, i in enumerate(hand_out_order(tasks))}  # Dask runs higher priorities first
        futs = [self.client.submit(fn, t, key=f"rotcli-{token}-{i}", pure=False, priority=len(tasks) - rank[i])
                for i, t in enumerate(tasks)]
        self._futures = futs
        index = {f.key: i for i, f in enumerate(futs)}
        for fut in as_completed(futs):
            i = index[fut.key]
            if fut.cancelled():
                continue
            try:
                res = fut.result()
            except Exception as exc:  # noqa: BLE001 - KilledWorker and the like: the worker, not the file

                if type(exc).__name__ == "KilledWorker":
                    res = _lost("its worker died every time it was tried (Dask KilledWorker); nothing was written")
                else:
                    res = _lost(f"the cluster could not run it ({describe_error(exc)})")
            # Let go of the result at once: while a future holds a key, the scheduler recomputes
            # it when the worker that holds the result dies, and that rerun wrote the file again
            # (and its temporary file) after this run had ended and cleaned up.
            fut.release()
            yield i, res
            if self._stopped:
                return

    def stop(self):
        self._stopped = True
        for f in self._futures:
            if not f.done():
                f.cancel()

    def close(self):
        try:
            self.client.close(timeout=10)
        finally:
            if self._cluster is not None:
                self._cluster.close(timeout=10)


def make_runner(jobs: int, scheduler: str | None):
    """The runner for ``--jobs`` / ``--scheduler`` (see the module's docstring)."""
    if scheduler:
        return DaskRunner(scheduler=scheduler)
    if jobs <= 1:
        return InProcess()
    choice = os.environ.get("ROTCLI_LOCAL_WORKERS", "").strip().lower()
    if choice not in ("", "dask", "processes"):
        raise RotcliUsageError(f"ROTCLI_LOCAL_WORKERS={choice!r}: use dask or processes", option="--jobs")
    if choice == "dask":
        # Measured on 2 cores (docs/scale.md): 8 files of 3e5 rows took 1.05x of --jobs 1 on
        # a LocalCluster (2-4 s to start and close, ~3 CPU s of its own) and 1.47x on spawned
        # processes, so those are the default and the LocalCluster is asked for by name
        _import_distributed("ROTCLI_LOCAL_WORKERS=dask")
        return DaskRunner(jobs=jobs)
    return SpawnPool(jobs)
