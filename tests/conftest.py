"""Shared fixtures: one Converter per (backend, precision) for the whole session.

The OpenCL backend uses ``ROTCLI_DEVICE`` when it names an OpenCL device, else the
default device; its tests skip when the machine has no OpenCL device (the NumPy
reference tests still run).
"""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # for `import oracle`
# Bytecode caches for the suite's own processes, even where the environment turns them off
# (PYTHONDONTWRITEBYTECODE=1, as on this project's machines): each of the hundreds of CLI
# processes the tests start compiled every rotcli module from source (0.49 s a process,
# against 0.25 s with rotcli/__pycache__), and pytest rewrote every test module's asserts on
# every run (13 s a worker).  The caches go to the checkout's __pycache__ folders (ignored by git).
os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
sys.dont_write_bytecode = False
# The processes the tests start (the CLI, its spawned and Dask workers) import tests/hooks's
# sitecustomize: the ROTCLI_TEST_CRASH hook of tests/test_datasets_*.py, out of the package.
_HOOKS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "hooks")
os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (_HOOKS, os.environ.get("PYTHONPATH")) if p)

# The CLI converts small inputs with the NumPy reference unless a device is named
# (rotcli.conversion.arrays.SMALL_JOB_ROWS).  The suite's CLI tests use small files to test
# the default device's path, so they keep it; tests/test_small_jobs.py tests the rule itself.
os.environ["ROTCLI_SMALL_JOB_ROWS"] = "0"


def _test_cache_dir() -> str:
    """The kernel cache of the test suite (issue 12): never the user's ~/.cache/rotcli.

    One folder below the system temporary folder, shared by every test of a session and
    by the processes the tests start (they inherit ROTCLI_CACHE_DIR), and kept between
    sessions so that a second run of the suite does not compile every kernel again (a
    cold cache costs about 2-5 s a program here).  ROTCLI_TEST_CACHE_DIR chooses another."""
    import tempfile

    path = os.environ.get("ROTCLI_TEST_CACHE_DIR") or os.path.join(
        tempfile.gettempdir(), f"rotcli-test-cache-{os.getuid() if hasattr(os, 'getuid') else 'user'}")
    os.makedirs(path, mode=0o700, exist_ok=True)
    return path


# before anything imports rotcli.engine: the caches are settled once per process
os.environ["ROTCLI_CACHE_DIR"] = _SESSION_CACHE = _test_cache_dir()
os.environ.pop("POCL_CACHE_DIR", None)  # rotcli's own, checked PoCL cache below it

# Angular error allowed against scipy (float64), SPEC section 3.
TOL = {"double": 1e-12, "single": 1e-5}
DTYPE = {"double": np.float64, "single": np.float32}

BACKENDS = ("opencl", "numpy")
PRECISIONS = ("double", "single")
COMBOS = [(b, p) for b in BACKENDS for p in PRECISIONS]
COMBO_IDS = [f"{b}-{p}" for b, p in COMBOS]

_converters: dict = {}


def _opencl_device_wanted():
    from rotcli.engine.device import list_devices

    devices = list_devices()
    if not devices:
        return None
    env = os.environ.get("ROTCLI_DEVICE", "").strip()
    if env and env.lower() != "numpy":
        return env
    return next((d.index for d in devices if d.default), None)  # None: only simulators


def get_converter(backend: str, precision: str):
    """A cached Converter, or pytest.skip when the backend/precision is not available."""
    key = (backend, precision)
    if key not in _converters:
        from rotcli.conversion.arrays import Converter

        if backend == "numpy":
            conv = Converter("numpy", precision)
        else:
            dev = _opencl_device_wanted()
            if dev is None:
                _converters[key] = "no OpenCL device on this machine"
                pytest.skip(_converters[key])
            conv = Converter(dev, precision)
            if conv.precision != precision:
                _converters[key] = f"{conv.device_label} has no {precision} precision"
                pytest.skip(_converters[key])
        _converters[key] = conv
    conv = _converters[key]
    if isinstance(conv, str):
        pytest.skip(conv)
    return conv


@pytest.fixture(params=COMBOS, ids=COMBO_IDS)
def conv(request):
    """Every available (backend, precision) Converter in turn."""
    return get_converter(*request.param)


@pytest.fixture(params=BACKENDS)
def conv64(request):
    """Every available backend in double precision."""
    return get_converter(request.param, "double")


@pytest.fixture
def opencl():
    """The default OpenCL device's DeviceInfo, or a skip when the machine has none."""
    from rotcli.engine.device import list_devices

    devs = list_devices()
    default = next((d for d in devs if d.default), None)
    if default is None:  # none, or only simulators
        pytest.skip("no OpenCL device on this machine")
    return default


@pytest.fixture
def cl64():
    return get_converter("opencl", "double")


@pytest.fixture
def cl32():
    return get_converter("opencl", "single")


@pytest.fixture
def np64():
    return get_converter("numpy", "double")


@pytest.fixture
def np32():
    return get_converter("numpy", "single")


def tol(conv) -> float:
    return TOL[conv.precision]


# The test extra (pyproject.toml [project.optional-dependencies] test): the suite needs every one
# of them; a missing one stops the run here rather than quietly skipping the real-cluster tests,
# the mpmath oracle or the plot tests (issue 31).  Skipped by design: real data, a GPU, Oclgrind.
TEST_EXTRA = {"scipy": "scipy", "hypothesis": "hypothesis", "quaternion": "numpy-quaternion",
              "mpmath": "mpmath", "matplotlib": "matplotlib", "dask": "dask[dataframe]",
              "distributed": "distributed", "evo": "evo", "xdist": "pytest-xdist", "polars": "polars"}


def missing_test_extra() -> list[str]:
    import importlib.util

    return [pkg for mod, pkg in TEST_EXTRA.items() if importlib.util.find_spec(mod) is None]


def pytest_addoption(parser):
    parser.addoption("--runslow", action="store_true", default=False,
                     help="also run the tests marked slow (or set ROTCLI_SLOW=1)")


def slow_enabled() -> bool:
    """--runslow or ROTCLI_SLOW=1 (pytest_configure passes --runslow on as ROTCLI_SLOW)."""
    return os.environ.get("ROTCLI_SLOW", "") not in ("", "0")


def fuzz_examples(n: int) -> int:
    """A Hypothesis test's max_examples: ``n`` with --runslow or ROTCLI_SLOW=1, else at most
    Hypothesis's default of 100 (the longer fuzz runs are the slow tier's)."""
    return n if slow_enabled() else min(n, 100)


def pytest_configure(config):
    if config.getoption("--runslow"):  # before the test modules (and xdist's workers) read it
        os.environ["ROTCLI_SLOW"] = "1"


def pytest_collection_modifyitems(config, items):
    if config.getoption("--runslow") or os.environ.get("ROTCLI_SLOW", "") not in ("", "0"):
        return
    skip = pytest.mark.skip(reason="slow: run with --runslow or ROTCLI_SLOW=1")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


def pytest_report_header(config):
    """One line on the kernel cache: how many programs a cold run compiles (issue 33)."""
    from cachenote import cache_line

    return cache_line(_test_cache_dir(), _opencl_device_wanted())[0]


def pytest_xdist_auto_num_workers(config):
    """`-n auto` (pyproject's addopts): one worker per core this process may run on (xdist's
    own count is the physical cores, 1 on a 2-vCPU VM), at most 8."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        cores = os.cpu_count() or 1
    return max(1, min(8, cores))


@pytest.hookimpl(trylast=True)
def pytest_sessionstart(session):
    """The test extra must be whole (a missing oracle is an error, not a skip).  With -q
    pytest shows no header: the cache line is written only when there is compiling to wait
    for, and only by the controller of an xdist run (its workers' output is not shown)."""
    missing = missing_test_extra()
    if missing:
        raise pytest.UsageError(f"the test extra is not fully installed (missing: {', '.join(missing)}): "
                                'pip install -e ".[test]"')
    if hasattr(session.config, "workerinput"):  # an xdist worker
        return
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    if reporter is None or reporter.showheader:
        return
    from cachenote import cache_line

    line, todo = cache_line(_test_cache_dir(), _opencl_device_wanted())
    if todo:
        reporter.write_line(line)


def seed_width_verdicts(cache) -> None:
    """Copy the session's vector-width verdicts (rotcli/engine/widths.py: ``programs/width-*.txt``)
    into the fresh kernel cache ``cache``, so that a run there does not probe the device's
    widths again (0.3 s warm, up to 3.5 s cold, in a child process).  For the tests of the
    caches' edges, which are about program binaries and notes, not about the probe
    (tests/test_vector_widths.py tests that); the session's context makes the verdicts first."""
    import shutil
    from pathlib import Path

    get_converter("opencl", "double")
    src, dst = Path(_SESSION_CACHE) / "programs", Path(cache) / "programs"
    if dst.resolve() == src.resolve():
        return
    dst.mkdir(parents=True, exist_ok=True)
    for f in src.glob("width-*.txt"):
        shutil.copy2(f, dst / f.name)
