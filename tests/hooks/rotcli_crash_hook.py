"""The ROTCLI_TEST_CRASH hook of the tests, installed by tests/hooks/sitecustomize.py in the
processes the tests start (tests/conftest.py puts that folder on PYTHONPATH) when it is set.

ROTCLI_TEST_CRASH=TEXT makes a worker process (a spawned one, or a Dask worker) exit abruptly
after writing the first batch of any input whose path contains TEXT; TEXT@FOLDER does so once
per input (a marker file in FOLDER remembers it); several such specs may be given, separated
by commas.  tests/test_datasets_*.py use it to check that a dying worker leaves no
half-written file.  It wraps rotcli.datasets.jobs.call_verb once that module is imported, so
rotcli itself ships no test hook (issue 23).
"""

import os
import sys

CRASH_ENV = "ROTCLI_TEST_CRASH"


def _in_a_worker() -> bool:
    import multiprocessing

    if multiprocessing.parent_process() is not None:  # a spawned worker (SpawnPool, LocalCluster)
        return True
    try:
        from distributed import get_worker

        get_worker()
        return True
    except (ImportError, ValueError):
        return False


def _arm_crash(path: str) -> None:
    for spec in os.environ.get(CRASH_ENV, "").split(","):
        text, _, marker_dir = spec.partition("@")
        if not text or text not in path or not _in_a_worker():
            continue
        if marker_dir:
            marker = os.path.join(marker_dir, os.path.basename(path) + ".crashed")
            if os.path.exists(marker):
                continue
            open(marker, "w").close()
        _crash_after_first_write()
        return


def _crash_after_first_write() -> None:
    from rotcli.io import writer

    original = writer.TableSink.write

    def write_then_die(self, table):
        original(self, table)
        if self._out is not None:
            self._out.flush()
        os._exit(70)

    writer.TableSink.write = write_then_die


def wrapped(original):
    """rotcli.datasets.jobs.call_verb, arming the crash first."""

    def call_verb(verb, job, src, out, **kw):
        _arm_crash(src)
        return original(verb, job, src, out, **kw)

    return call_verb


def _wrap(jobs) -> None:
    jobs.call_verb = wrapped(jobs.call_verb)


class _AfterImport:
    """A meta-path finder that wraps rotcli.datasets.jobs right after it is imported."""

    name = "rotcli.datasets.jobs"

    def find_spec(self, fullname, path=None, target=None):
        if fullname != self.name:
            return None
        sys.meta_path.remove(self)
        import importlib.util

        spec = importlib.util.find_spec(fullname)
        if spec is None or spec.loader is None:
            return spec
        exec_module = spec.loader.exec_module

        def exec_then_wrap(module):
            exec_module(module)
            _wrap(module)

        spec.loader.exec_module = exec_then_wrap
        return spec


def install() -> None:
    if "rotcli.datasets.jobs" in sys.modules:
        _wrap(sys.modules["rotcli.datasets.jobs"])
    else:
        sys.meta_path.insert(0, _AfterImport())
