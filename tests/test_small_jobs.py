"""Small jobs never start OpenCL, large first uses say they build, and `rotcli devices
--build` builds every program ahead (issue 18)."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from clirun import ROOT, run, run_process

from rotcli.conversion.arrays import SMALL_JOB_ROWS
from rotcli.engine.device import list_devices


def _csv(n: int) -> bytes:
    rng = np.random.default_rng(n)
    q = rng.normal(size=(n, 4))
    lines = ["t,qw,qx,qy,qz"] + [f"{i},{','.join(repr(float(v)) for v in row)}" for i, row in enumerate(q)]
    return ("\n".join(lines) + "\n").encode()


ARGS = ["--from", "quat", "-c", "qw,qx,qy,qz", "--to", "euler:ZYX", "-q"]

# Reports whether pyopencl was imported by a conversion in this process.
PROBE = (
    "import sys; from rotcli.cli.main import main\n"
    "try:\n    main(sys.argv[1:])\nexcept SystemExit as e:\n    code = e.code\n"
    "sys.stderr.write('\\nPYOPENCL=%s\\n' % ('pyopencl' in sys.modules))\nsys.exit(code)\n"
)


def _probe(args, env_extra: dict, tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("ROTCLI_DEVICE", "ROTCLI_SMALL_JOB_ROWS")}
    env.update(env_extra)
    p = subprocess.run([sys.executable, "-c", PROBE, *map(str, args)], capture_output=True, env=env,
                       cwd=ROOT, timeout=120)
    err = p.stderr.decode()
    assert p.returncode == 0, err
    return "PYOPENCL=True" in err


@pytest.fixture
def opencl():
    devs = list_devices()
    if not devs:
        pytest.skip("no OpenCL device on this machine")
    return next(d for d in devs if d.default)


def test_a_small_input_is_converted_without_opencl(tmp_path, opencl):
    f = tmp_path / "small.csv"
    f.write_bytes(_csv(100))
    out = tmp_path / "o.csv"
    assert not _probe(["convert", f, *ARGS, "-o", out], {}, tmp_path)
    want = run(["convert", f, *ARGS, "--device", "numpy"])
    assert want.code == 0 and out.read_bytes() == want.out  # exactly the NumPy reference's result


def test_a_large_input_or_a_named_device_uses_opencl(tmp_path, opencl):
    f = tmp_path / "in.csv"
    f.write_bytes(_csv(300))
    out = tmp_path / "o.csv"
    # at the threshold the device is used (a 300-row file against a threshold of 300)
    assert _probe(["convert", f, *ARGS, "-o", out], {"ROTCLI_SMALL_JOB_ROWS": "300"}, tmp_path)
    want = run(["convert", f, *ARGS, "--device", opencl.index])
    assert want.code == 0 and out.read_bytes() == want.out
    # one row below it, the reference
    assert not _probe(["convert", f, *ARGS, "-o", out, "--overwrite"], {"ROTCLI_SMALL_JOB_ROWS": "301"}, tmp_path)
    # a named device is always used, however small the input
    assert _probe(["convert", f, *ARGS, "-o", out, "--overwrite", "--device", opencl.index], {}, tmp_path)
    assert _probe(["convert", f, *ARGS, "-o", out, "--overwrite"], {"ROTCLI_DEVICE": opencl.index}, tmp_path)


def test_the_default_threshold_is_documented_and_bad_values_are_usage_errors(tmp_path):
    assert SMALL_JOB_ROWS == 20_000
    assert "ROTCLI_SMALL_JOB_ROWS" in open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
    f = tmp_path / "in.csv"
    f.write_bytes(_csv(5))
    res = run(["convert", f, *ARGS], env={"ROTCLI_SMALL_JOB_ROWS": "lots"})
    assert res.code == 2 and res.err.startswith("Error: ROTCLI_SMALL_JOB_ROWS='lots'"), res.err
    assert len(res.err.strip().splitlines()) == 1


def test_a_first_kernel_build_says_so_once(tmp_path, opencl):
    f = tmp_path / "in.csv"
    f.write_bytes(_csv(50))
    env = {"ROTCLI_CACHE_DIR": str(tmp_path / "cache"), "ROTCLI_SMALL_JOB_ROWS": "0"}
    # quat -> quat is the cheapest program to build cold
    args = ["convert", f, "--from", "quat", "-c", "qw,qx,qy,qz", "--to", "quat:xyzw"]
    first = run_process(args, env=env)
    assert first.code == 0, first.err
    notes = [ln for ln in first.err.splitlines() if "building the OpenCL kernel" in ln]
    assert len(notes) == 1 and "quat->quat" in notes[0] and "first use" in notes[0], first.err
    again = run_process(args, env=env)
    assert again.code == 0 and "building the OpenCL kernel" not in again.err, again.err
    assert again.out == first.out


def test_devices_build_builds_every_program(tmp_path, opencl):
    from rotcli.conversion.arrays import Converter
    from rotcli.engine.prebuild import program_jobs
    from rotcli.specs import KIND_CODES

    conv = Converter(opencl.index, "double")
    assert len(program_jobs(conv._ctx)) == len(KIND_CODES) ** 2 + 1  # every pair, and resampling
    res = run_process(["devices", "--build", "--device", opencl.index, "--precision", "double"])
    assert res.code == 0, res.err
    assert f"built {len(KIND_CODES) ** 2 + 1} OpenCL programs for {opencl.index}" in res.out.decode()
    res = run(["devices", "--build", "--device", "numpy"])
    assert res.code == 1 and "NumPy reference path needs no kernels" in res.err
