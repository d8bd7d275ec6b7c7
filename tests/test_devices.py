"""Device and precision choice (SPEC section 3): --device / ROTCLI_DEVICE, numpy,
bad names, missing fp64 (ROTCLI_FORCE_NO_FP64) and missing OpenCL (ROTCLI_NO_OPENCL)."""

from __future__ import annotations

import numpy as np
import pytest

import oracle
from rotcli.conversion.arrays import Converter
from rotcli.engine.device import resolve_precision
from rotcli.engine.device import choose_device, list_devices
from rotcli.errors import RotcliUsageError
from rotcli.specs import parse_spec


@pytest.fixture(autouse=True)
def _clean_env(monkeypatch):
    for var in ("ROTCLI_DEVICE", "ROTCLI_FORCE_NO_FP64", "ROTCLI_NO_OPENCL"):
        monkeypatch.delenv(var, raising=False)


@pytest.fixture
def devices():
    found = list_devices()
    if not found:
        pytest.skip("no OpenCL device on this machine")
    return found


def _converts_right(conv, tol):
    truth = oracle.random_rotations(50, seed=3)
    res = conv.convert_array(truth.as_quat(scalar_first=True), parse_spec("quat"), parse_spec("euler:zyx"))
    assert oracle.angular_error("euler:zyx", res.values, truth).max() <= tol


@pytest.mark.parametrize("name", ["numpy", "NumPy", " numpy "])
def test_numpy_device(name):
    c = choose_device(name)
    assert c.is_numpy and c.note is None and c.info is None
    assert "numpy" in c.label.lower()
    conv = Converter(name, "auto")
    assert conv.precision == "double" and conv.notes == []
    _converts_right(conv, 1e-12)


def test_rotcli_device_environment_variable(monkeypatch, devices):
    monkeypatch.setenv("ROTCLI_DEVICE", "numpy")
    assert choose_device(None).is_numpy
    assert choose_device("").is_numpy  # an empty --device means: not given
    # --device wins over the environment
    assert not choose_device(devices[0].index).is_numpy
    monkeypatch.setenv("ROTCLI_DEVICE", devices[0].index)
    c = choose_device(None)
    assert c.info.index == devices[0].index
    monkeypatch.setenv("ROTCLI_DEVICE", "no-such-device-xyz")
    with pytest.raises(RotcliUsageError, match=r"^ROTCLI_DEVICE 'no-such-device-xyz' matches no OpenCL device; available: "):
        choose_device(None)


def test_default_device_is_marked(devices):
    defaults = [d for d in devices if d.default]
    assert len(defaults) == 1
    c = choose_device(None)
    assert c.info.index == defaults[0].index and c.note is None
    if any("GPU" in d.type.split("/") for d in devices):
        assert "GPU" in defaults[0].type.split("/")


def test_choose_by_index_type_and_name(devices):
    d = devices[0]
    assert choose_device(d.index).info.index == d.index
    assert choose_device(f" {d.index} ").info.index == d.index
    word = d.name.split()[0].lower()[:5]
    assert word.lower() in choose_device(word.upper()).info.name.lower()
    for t in ("cpu", "gpu"):
        if any(t.upper() in x.type.split("/") for x in devices):
            assert t.upper() in choose_device(t).info.type.split("/")
            assert t.upper() in choose_device(t.upper()).info.type.split("/")


@pytest.mark.parametrize("bad", ["9:9", "nonexistent-gpu-name", "0:99", "accelerator"])
def test_bad_device_names_are_usage_errors(devices, bad):
    if bad == "accelerator" and any("ACCELERATOR" in d.type for d in devices):
        pytest.skip("this machine has an accelerator device")
    with pytest.raises(RotcliUsageError) as info:
        choose_device(bad)
    msg = str(info.value)
    assert msg.startswith(f"--device {bad!r} matches no OpenCL device; available: ")
    assert devices[0].index in msg and "numpy" in msg and "\n" not in msg
    assert info.value.option == "--device" and info.value.exit_code == 2
    with pytest.raises(RotcliUsageError):
        Converter(bad)


def test_no_opencl_falls_back_to_numpy_with_a_note(monkeypatch):
    monkeypatch.setenv("ROTCLI_NO_OPENCL", "1")
    assert list_devices() == []
    c = choose_device(None)
    assert c.is_numpy
    assert c.note.startswith("note: no OpenCL device found; using the NumPy reference path")
    conv = Converter()
    assert conv.notes == [c.note] and conv.precision == "double"
    assert "\n" not in c.note
    _converts_right(conv, 1e-12)
    # asking for an OpenCL device when there is none is a usage error naming the fix
    with pytest.raises(RotcliUsageError, match=r"--device 'cpu': no OpenCL platform.*--device numpy"):
        choose_device("cpu")
    monkeypatch.setenv("ROTCLI_DEVICE", "gpu")
    with pytest.raises(RotcliUsageError, match=r"^ROTCLI_DEVICE 'gpu': no OpenCL platform"):
        Converter()
    assert Converter("numpy").notes == []


def test_no_fp64_means_single_precision_with_a_warning(monkeypatch, devices):
    monkeypatch.setenv("ROTCLI_FORCE_NO_FP64", "1")
    assert not any(d.fp64 for d in list_devices())
    conv = Converter(devices[0].index, "auto")
    assert conv.precision == "single" and conv.dtype == np.float32
    assert len(conv.notes) == 1 and conv.notes[0].startswith("warning: ")
    assert "single precision" in conv.notes[0] and "\n" not in conv.notes[0]
    _converts_right(conv, 1e-5)
    # asking for double on such a device is a usage error, never single in disguise
    with pytest.raises(RotcliUsageError, match="--precision double: this device has no double precision"):
        Converter(devices[0].index, "double")
    # single asked for: no warning
    assert Converter(devices[0].index, "single").notes == []
    # the NumPy path always has double precision
    assert Converter("numpy", "auto").precision == "double"


def test_precision_choice(devices):
    fp64 = next(d for d in devices if d.default).fp64
    conv = Converter(None, "auto")
    assert conv.precision == ("double" if fp64 else "single")
    assert conv.dtype == (np.float64 if fp64 else np.float32)
    conv = Converter(None, "single")
    assert conv.precision == "single" and conv.notes == []
    _converts_right(conv, 1e-5)
    assert Converter("numpy", "single").dtype == np.float32


@pytest.mark.parametrize("bad", ["float", "half", "quad"])
def test_bad_precision(bad):
    with pytest.raises(RotcliUsageError, match=rf"--precision '{bad}': use auto, double or single"):
        Converter("numpy", bad)


def test_resolve_precision():
    assert resolve_precision("auto", True) == ("double", None)
    assert resolve_precision(None, True) == ("double", None)
    assert resolve_precision("DOUBLE", True) == ("double", None)
    assert resolve_precision("single", True) == ("single", None)
    p, warn = resolve_precision("auto", False)
    assert p == "single" and warn.startswith("warning:")


def test_device_info_fields(devices):
    for d in devices:
        row = d.as_dict()
        assert set(row) >= {"index", "platform", "name", "type", "compute_units", "global_mem_bytes",
                            "max_work_group_size", "fp64", "opencl_c_version", "default"}
        p, _, dd = d.index.partition(":")
        assert p.isdigit() and dd.isdigit()
        assert d.compute_units >= 1 and d.max_work_group_size >= 1 and d.global_mem_bytes > 0
        assert d.opencl_c_version.startswith("OpenCL C")


# POCL_AFFINITY (rotcli/engine/device.py, pin_pocl_threads)

def _all_cpus(monkeypatch, count=4, allowed=None):
    monkeypatch.setattr("os.cpu_count", lambda: count)
    monkeypatch.setattr("os.sched_getaffinity", lambda pid: set(range(count)) if allowed is None else set(allowed),
                        raising=False)


def test_pocl_threads_pinned_where_the_process_owns_every_cpu(monkeypatch):
    from rotcli.engine.device import pin_pocl_threads

    _all_cpus(monkeypatch)
    env = {}
    assert pin_pocl_threads(env) is True and env == {"POCL_AFFINITY": "1"}


@pytest.mark.parametrize("value", ["0", "1", ""])
def test_pocl_affinity_set_by_the_user_is_kept(monkeypatch, value):
    from rotcli.engine.device import pin_pocl_threads

    _all_cpus(monkeypatch)
    env = {"POCL_AFFINITY": value}
    assert pin_pocl_threads(env) is False and env == {"POCL_AFFINITY": value}


@pytest.mark.parametrize("allowed", [{0}, {1, 2}, {0, 1, 2}, {4, 5, 6, 7}])
def test_pocl_threads_not_pinned_in_a_confined_process(monkeypatch, allowed):
    # PoCL pins worker i to CPU i: that would move threads out of a taskset/cpuset
    from rotcli.engine.device import pin_pocl_threads

    _all_cpus(monkeypatch, count=4 if max(allowed) < 4 else 8, allowed=allowed)
    env = {}
    assert pin_pocl_threads(env) is False and env == {}


def test_pocl_threads_not_pinned_without_sched_getaffinity(monkeypatch):
    from rotcli.engine.device import pin_pocl_threads

    monkeypatch.delattr("os.sched_getaffinity", raising=False)
    env = {}
    assert pin_pocl_threads(env) is False and env == {}


_CHILD = (
    "import json, os, numpy as np; from rotcli.conversion.arrays import Converter; from rotcli.specs import parse_spec as p; "
    "c = Converter(None, 'double'); q = np.array([[0.5, 0.5, 0.5, 0.5], [1.0, 0.0, 0.0, 0.0]]); "
    "r = c.convert_array(q, p('quat'), p('matrix')).values; "
    "print(json.dumps([os.environ.get('POCL_AFFINITY'), c.device_label, r.tolist()]))"
)


@pytest.mark.skipif(not hasattr(__import__("os"), "sched_setaffinity") or (__import__("os").cpu_count() or 1) < 2,
                    reason="needs Linux CPU affinity and two CPUs")
@pytest.mark.parametrize("confined", [False, True])
def test_engine_pins_only_an_unconfined_process_and_converts_either_way(devices, confined):
    import json
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k not in ("POCL_AFFINITY", "ROTCLI_DEVICE", "ROTCLI_NO_OPENCL")}
    if not confined and os.sched_getaffinity(0) != set(range(os.cpu_count())):
        pytest.skip("this test process is itself confined to some CPUs")
    pre = (lambda: os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})) if confined else None
    out = subprocess.run([sys.executable, "-c", _CHILD], env=env, preexec_fn=pre, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    pinned, label, values = json.loads(out.stdout.strip().splitlines()[-1])
    assert pinned == (None if confined else "1")
    assert not label.startswith("numpy")
    # 120 degrees about (1, 1, 1): x -> y -> z -> x
    want = [[0, 0, 1, 1, 0, 0, 0, 1, 0], [1, 0, 0, 0, 1, 0, 0, 0, 1]]
    assert np.allclose(values, want, rtol=0, atol=1e-12)


# The default device and simulators (issue 34): fake platforms, so that these rules are
# tested on any machine.

class _FakeDevice:
    """A device with the given answers; any other query (or every query, when ``broken``)
    fails as a device answering CL_INVALID_VALUE does."""

    def __init__(self, name, type_bits, fp64=True, broken=()):
        self._answers = {"name": name, "type": type_bits, "max_compute_units": 4,
                         "global_mem_size": 1 << 30, "max_work_group_size": 256,
                         "double_fp_config": 63 if fp64 else 0,
                         "extensions": "cl_khr_fp64" if fp64 else "",
                         "opencl_c_version": "OpenCL C 1.2", "version": "OpenCL 1.2"}
        self._broken = set(broken)

    def __getattr__(self, attr):
        if attr.startswith("_"):
            raise AttributeError(attr)
        if attr in self._broken or "*" in self._broken or attr not in self._answers:
            raise RuntimeError(f"clGetDeviceInfo failed: INVALID_VALUE ({attr})")
        return self._answers[attr]


class _FakePlatform:
    def __init__(self, name, devices):
        self.name, self._devices = name, devices

    def get_devices(self):
        return self._devices


GPU, CPU, ACC = 1 << 2, 1 << 1, 1 << 3


def _with_platforms(monkeypatch, *platforms):
    import rotcli.engine.device as device

    monkeypatch.setattr(device, "_cl", lambda: object())
    monkeypatch.setattr(device, "_platforms", lambda cl: list(platforms))


def _default(monkeypatch, *platforms):
    _with_platforms(monkeypatch, *platforms)
    return next((d.index for d in list_devices() if d.default), None)


OCLGRIND = _FakePlatform("Oclgrind", [_FakeDevice("Oclgrind Simulator", GPU | CPU | ACC)])
POCL = _FakePlatform("Portable Computing Language", [_FakeDevice("pthread-AMD EPYC", CPU)])


def test_a_simulator_is_never_the_default_device(monkeypatch):
    """Planted bug: the old rule (first device whose type lists GPU) made Oclgrind the default."""
    assert _default(monkeypatch, OCLGRIND, POCL) == "1:0"
    fpga = _FakePlatform("Intel(R) FPGA Emulation Platform for OpenCL(TM)",
                         [_FakeDevice("Intel(R) FPGA Emulation Device", ACC | CPU)])
    gpu_sim = _FakePlatform("Some SDK", [_FakeDevice("GPU simulator", GPU)])
    assert _default(monkeypatch, fpga, gpu_sim, POCL) == "2:0"
    # only simulators: the NumPy reference, with a note naming them; asked for, they are used
    _with_platforms(monkeypatch, OCLGRIND)
    c = choose_device(None)
    assert c.is_numpy and "0:0 Oclgrind Simulator" in c.note and "--device" in c.note
    assert choose_device("0:0").info.simulator and choose_device("oclgrind").info.index == "0:0"
    # a type is not a name: --device gpu does not pick a simulator
    with pytest.raises(RotcliUsageError, match=r"\[GPU/CPU/ACCELERATOR, simulator\]"):
        choose_device("gpu")


def test_default_order_gpu_with_fp64_then_gpu_then_cpu(monkeypatch):
    """Planted bug: the default taken as the first GPU, fp64 or not."""
    gpu32 = _FakePlatform("Vendor A", [_FakeDevice("GPU without fp64", GPU, fp64=False)])
    gpu64 = _FakePlatform("Vendor B", [_FakeDevice("GPU with fp64", GPU)])
    assert _default(monkeypatch, POCL, gpu32, gpu64) == "2:0"
    assert _default(monkeypatch, POCL, gpu32) == "1:0"
    assert _default(monkeypatch, OCLGRIND, POCL, gpu32) == "2:0"
    assert _default(monkeypatch, POCL) == "0:0"


def test_a_device_that_answers_queries_with_errors_lacks_those_properties(monkeypatch, capsys):
    """Planted bug: a query that raises (fp64, type, name) ended the listing with a traceback."""
    odd = _FakePlatform("Odd", [_FakeDevice("odd", GPU, broken={"double_fp_config", "extensions",
                                                                 "opencl_c_version"}),
                                _FakeDevice("mute", GPU, broken={"*"})])
    _with_platforms(monkeypatch, odd, POCL)
    found = list_devices()
    assert [d.fp64 for d in found] == [False, False, True]
    assert found[0].opencl_c_version == "OpenCL 1.2" and found[1].type == "DEFAULT"
    assert found[0].default  # a GPU without (a known) fp64 still comes before the CPU
    assert capsys.readouterr().err == ""
