"""Machine faults, forced (issue 6): no OpenCL, no fp64, a kernel that does not build, an
unwritable kernel cache, a device out of memory, a full disk, Ctrl-C, a closed stdout."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import oracle
from test_hostile_cli import PRECIOUS, assert_clean_error, leftovers, read_csv, run_cli, write

from rotcli.conversion.arrays import Converter
from rotcli.engine import context as context_mod
from rotcli.engine import program as program_mod
from rotcli.errors import RotcliError
from rotcli.specs import parse_spec

Q = np.array([[0.9, 0.1, 0.2, 0.3], [0.0, 1.0, 0.0, 0.0], [0.7, -0.3, 0.5, 0.4]])
Q = Q / np.linalg.norm(Q, axis=1, keepdims=True)
CSV = "t,qw,qx,qy,qz\n" + "".join(f"{i},{','.join(repr(float(v)) for v in q)}\n" for i, q in enumerate(Q))
ARGS = ["--from", "quat", "-c", "qw,qx,qy,qz", "--to", "euler:ZYX"]
WANT = Rotation.from_quat(Q, scalar_first=True).as_euler("ZYX")
ENV = ("ROTCLI_DEVICE", "ROTCLI_NO_OPENCL", "ROTCLI_FORCE_NO_FP64")


@pytest.fixture(autouse=True)
def _clean_env(monkeypatch):
    for var in ENV:
        monkeypatch.delenv(var, raising=False)


@pytest.fixture
def fresh_contexts(monkeypatch):
    """No OpenCL context, program or kernel cached from earlier tests."""
    monkeypatch.setattr(context_mod, "_contexts", {})
    monkeypatch.setattr(program_mod, "_programs", {})


def _notes(err):
    return [ln for ln in err.splitlines() if ln.startswith(("note:", "warning:"))]


def _after_build_note(err):
    """The notes after the one that announces a first kernel build (which comes first,
    once); a broken kernel source is never in any cache, so that note is always there."""
    notes = _notes(err)
    assert notes and notes[0].startswith("note: building the OpenCL kernel for "), notes
    assert sum("building the OpenCL kernel" in n for n in notes) == 1, notes
    return notes[1:]


def test_no_opencl_platform_falls_back_to_numpy_with_one_note(tmp_path, monkeypatch):
    f = write(tmp_path, "in.csv", CSV)
    monkeypatch.setenv("ROTCLI_NO_OPENCL", "1")
    res = run_cli("convert", f, *ARGS)
    assert res.code == 0, res.err
    assert _notes(res.err) == [_notes(res.err)[0]] and "NumPy" in _notes(res.err)[0]
    _, got = read_csv(res.out)
    assert np.allclose(got[:, 1:], WANT, rtol=0, atol=1e-12)
    # naming an OpenCL device then is a usage error
    res = run_cli("convert", f, *ARGS, "--device", "0:0", "-o", tmp_path / "o.csv")
    assert_clean_error(res, 2, "--device '0:0'", "no OpenCL platform", "--device numpy")
    assert not (tmp_path / "o.csv").exists()
    monkeypatch.setenv("ROTCLI_DEVICE", "gpu")
    assert_clean_error(run_cli("convert", f, *ARGS), 2, "ROTCLI_DEVICE")
    res = run_cli("devices")
    assert res.code == 0 and "No OpenCL platform" in res.out.decode() and "NumPy" in res.out.decode()


def test_device_without_fp64_computes_in_single_with_a_warning(tmp_path, monkeypatch, opencl, fresh_contexts):
    f = write(tmp_path, "in.csv", CSV)
    monkeypatch.setenv("ROTCLI_FORCE_NO_FP64", "1")
    res = run_cli("convert", f, *ARGS, "--device", opencl.index)
    assert res.code == 0, res.err
    warn = [ln for ln in res.err.splitlines() if ln.startswith("warning:")]
    assert len(warn) == 1 and "single precision" in warn[0] and "fp64" in warn[0]
    _, got = read_csv(res.out)
    err = np.abs(got[:, 1:] - WANT).max()
    assert err < 1e-5 and err > 0  # single precision, really
    assert "fp64  no" in run_cli("devices").out.decode().replace("\t", "  ") or \
        '"fp64": false' in run_cli("devices", "--json").out.decode()


def _broken_kernels(monkeypatch):
    monkeypatch.setattr(program_mod, "kernel_source", lambda name: "kernel void broken( { this is not OpenCL C")


def test_kernel_build_failure_falls_back_to_numpy_with_a_note(tmp_path, monkeypatch, opencl, fresh_contexts):
    f = write(tmp_path, "in.csv", CSV)
    _broken_kernels(monkeypatch)
    res = run_cli("convert", f, *ARGS)
    assert res.code == 0, res.err
    notes = _after_build_note(res.err)
    assert len(notes) == 1 and "building kernels/convert.cl" in notes[0] and "NumPy reference path" in notes[0]
    _, got = read_csv(res.out)
    assert np.allclose(got[:, 1:], WANT, rtol=0, atol=1e-12)


def test_kernel_build_failure_in_resample_falls_back_to_numpy(tmp_path, monkeypatch, opencl, fresh_contexts):
    f = write(tmp_path, "in.csv", CSV)
    want = run_cli("resample", f, "--time", "t", "--step", "2", "--device", "numpy", "-q")
    assert want.code == 0, want.err
    _broken_kernels(monkeypatch)
    res = run_cli("resample", f, "--time", "t", "--step", "2")
    assert res.code == 0, res.err
    notes = _after_build_note(res.err)
    assert len(notes) == 1 and "building kernels/" in notes[0] and "NumPy reference path" in notes[0]
    assert res.out == want.out
    res = run_cli("resample", f, "--time", "t", "--step", "2", "--device", opencl.index)
    assert_clean_error(res, 1, opencl.index, "building kernels/", "--device numpy")


def test_kernel_build_failure_on_a_named_device_is_an_error(tmp_path, monkeypatch, opencl, fresh_contexts):
    f = write(tmp_path, "in.csv", CSV)
    _broken_kernels(monkeypatch)
    out = tmp_path / "o.csv"
    out.write_bytes(PRECIOUS)
    res = run_cli("convert", f, *ARGS, "--device", opencl.index, "-o", out, "--overwrite")
    assert_clean_error(res, 1, opencl.index, "building kernels/convert.cl", "--device numpy")
    assert out.read_bytes() == PRECIOUS and leftovers(tmp_path) == []
    monkeypatch.setenv("ROTCLI_DEVICE", opencl.index)
    with pytest.raises(RotcliError, match="--device numpy"):
        Converter(None).convert_array(Q, parse_spec("quat"), parse_spec("matrix"))


def test_unwritable_kernel_cache_still_works_with_a_note(tmp_path, opencl):
    f = write(tmp_path, "in.csv", CSV)
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    env = {k: v for k, v in os.environ.items() if k not in ENV + ("POCL_CACHE_DIR",)}
    env.update(ROTCLI_CACHE_DIR=str(blocker / "cache"), POCL_CACHE_DIR=str(blocker / "pocl"))
    p = subprocess.run([sys.executable, "-m", "rotcli", "convert", f, *ARGS], env=env,
                       capture_output=True, timeout=120)
    err = p.stderr.decode()
    assert p.returncode == 0, err
    assert "Traceback" not in err
    # one note on the cache (a first build in the fallback cache says so too: issue 18)
    notes = [n for n in _notes(err) if "building the OpenCL kernel" not in n]
    assert len(notes) == 1 and "kernel cache" in notes[0] and "not writable" in notes[0], err
    _, got = read_csv(p.stdout)
    assert np.allclose(got[:, 1:], WANT, rtol=0, atol=1e-12)


def test_device_out_of_memory_halves_the_piece_and_carries_on(monkeypatch, opencl, fresh_contexts):
    import pyopencl as cl

    conv = Converter(opencl.index, "double")
    ctx = conv._ctx
    sizes = []
    real = ctx.in_buffer

    def small_memory(arr, *queue):
        sizes.append(len(arr))
        if len(arr) > 3000:
            raise cl.MemoryError("clCreateBuffer failed: MEM_OBJECT_ALLOCATION_FAILURE")
        return real(arr, *queue)

    monkeypatch.setattr(ctx, "in_buffer", small_memory)
    rng = np.random.default_rng(1)
    q = rng.standard_normal((20000, 4))
    got = conv.convert_array(q, parse_spec("quat"), parse_spec("rotvec")).values
    assert oracle.angular_error("rotvec", got, Rotation.from_quat(q, scalar_first=True)).max() <= 1e-12
    assert sizes[0] == 20000 and max(s for s in sizes if s <= 3000) <= 3000 and sizes[-1] <= 3000
    # memory that never suffices: a clear error, not a loop
    monkeypatch.setattr(ctx, "in_buffer", lambda arr, *queue: (_ for _ in ()).throw(
        cl.MemoryError("clCreateBuffer failed: MEM_OBJECT_ALLOCATION_FAILURE")))
    with pytest.raises(RotcliError, match="OpenCL error.*--device numpy or a smaller --chunk-rows"):
        conv.convert_array(q, parse_spec("quat"), parse_spec("rotvec"))


class _FullDisk:
    """A file whose disk fills up after ``room`` bytes."""

    def __init__(self, f, room):
        self._f, self.room = f, room

    def write(self, b):
        self.room -= len(b)
        if self.room < 0:
            raise OSError(errno.ENOSPC, "No space left on device")
        return self._f.write(b)

    def __getattr__(self, name):
        return getattr(self._f, name)


@pytest.mark.parametrize("ext", [".csv", ".csv.gz", ".parquet"])
@pytest.mark.parametrize("room", [0, 5000])
def test_output_disk_full_leaves_nothing(tmp_path, monkeypatch, ext, room):
    from rotcli.io import atomic

    n = 20000
    f = write(tmp_path, "in.csv", "t,qw,qx,qy,qz\n" + "".join(f"{i},1,0,0,0\n" for i in range(n)))
    real_open = atomic.AtomicFile.open

    def open_on_full_disk(self):
        self.file = _FullDisk(real_open(self), room)
        return self.file

    monkeypatch.setattr(atomic.AtomicFile, "open", open_on_full_disk)
    out = tmp_path / f"out{ext}"
    res = run_cli("convert", f, *ARGS, "-o", out, "--chunk-rows", "1000")
    assert_clean_error(res, 1, "out", "no space left")
    assert not out.exists() and leftovers(tmp_path) == []
    out.write_bytes(PRECIOUS)
    res = run_cli("convert", f, *ARGS, "-o", out, "--overwrite")
    assert_clean_error(res, 1, "no space left")
    assert out.read_bytes() == PRECIOUS and leftovers(tmp_path) == []


def test_disk_full_at_the_final_flush(tmp_path, monkeypatch):
    from rotcli.io import atomic

    f = write(tmp_path, "in.csv", CSV)

    def no_room(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(atomic.os, "fsync", no_room)
    out = tmp_path / "out.csv"
    res = run_cli("convert", f, *ARGS, "-o", out)
    assert_clean_error(res, 1, "no space left")
    assert not out.exists() and leftovers(tmp_path) == []


def _big_input(tmp_path, n=600_000):
    rng = np.random.default_rng(3)
    q = rng.standard_normal((n, 4))
    path = tmp_path / "big.csv"
    with open(path, "w") as fh:
        fh.write("t,qw,qx,qy,qz\n")
        np.savetxt(fh, np.column_stack([np.arange(n), q]), delimiter=",", fmt="%.17g")
    return path


def test_ctrl_c_exits_130_and_leaves_no_file(tmp_path):
    src = _big_input(tmp_path)
    outdir = tmp_path / "out"
    outdir.mkdir()
    out = outdir / "o.csv"
    p = subprocess.Popen([sys.executable, "-m", "rotcli", "convert", str(src), *ARGS, "-o", str(out),
                          "--chunk-rows", "20000", "--device", "numpy"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while not leftovers(outdir) and p.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert p.poll() is None, "finished before it could be interrupted; make the input larger"
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    err = err.decode()
    assert p.returncode == 130, err
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "Error: interrupted"
    assert not out.exists() and os.listdir(outdir) == []


def test_closed_stdout_ends_quietly(tmp_path):
    src = _big_input(tmp_path, 200_000)
    for extra in ([], ["--output-format", "tsv"]):
        with open(src, "rb") as fin:
            p = subprocess.Popen([sys.executable, "-m", "rotcli", "convert", "-", *ARGS, *extra],
                                 stdin=fin, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
            head = subprocess.Popen(["head", "-n", "3"], stdin=p.stdout, stdout=subprocess.PIPE)
            p.stdout.close()
            lines = head.communicate(timeout=60)[0].decode().splitlines()
            err = p.stderr.read().decode()
            p.wait(timeout=60)
        assert p.returncode == 0, err
        assert err == ""
        assert len(lines) == 3 and lines[0].replace("\t", ",") == "t,Z1,Y2,X3"


def test_kernel_build_failure_in_fk_and_compare_falls_back(monkeypatch, opencl, fresh_contexts):
    """Forward kinematics and compare's sync kernel follow every verb's rule (Converter.on_device):
    a kernel that does not build gives the NumPy reference's numbers on the default device and
    an error on a named one.  Planted bug: FK using the converter's context directly (as it
    did) raises the build error instead of falling back."""
    import rotcli

    b = rotcli.read_bvh(os.path.join(os.path.dirname(__file__), "data", "bvh_mocapbank_20tab_test.bvh"))
    want = rotcli.forward_kinematics(b, device="numpy")
    rng = np.random.default_rng(34)
    t = np.arange(1500) * 0.01
    q = Rotation.from_rotvec(np.outer(t, [0.3, -0.2, 0.5])).as_quat(scalar_first=True)
    qe = (Rotation.from_quat(q, scalar_first=True) * Rotation.from_rotvec(rng.normal(scale=0.01, size=(1500, 3)))
          ).as_quat(scalar_first=True)
    stats = rotcli.compare(t, q, t + 0.003, qe, device="numpy").stats["angle"]
    _broken_kernels(monkeypatch)
    got = rotcli.forward_kinematics(b, device=None)
    assert np.abs(got.rotations - want.rotations).max() < 1e-12
    assert np.abs(got.positions - want.positions).max() < 1e-9
    fell = rotcli.compare(t, q, t + 0.003, qe, device=None).stats["angle"]
    assert all(abs(fell[k] - stats[k]) <= 1e-12 * max(1.0, abs(stats[k])) for k in ("rmse", "mean", "max"))
    for call in (lambda: rotcli.forward_kinematics(b, device=opencl.index),
                 lambda: rotcli.compare(t, q, t + 0.003, qe, device=opencl.index)):
        with pytest.raises(RotcliError, match="--device numpy"):
            call()
