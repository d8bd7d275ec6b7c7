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
    seed_width_verdicts(tmp_path / "cache")
    # quat -> quat is the cheapest program to build cold
    args = ["convert", f, "--from", "quat", "-c", "qw,qx,qy,qz", "--to", "quat:xyzw"]
    first = run_process(args, env=env)
    assert first.code == 0, first.err
    notes = [ln for ln in first.err.splitlines() if "building the OpenCL kernel" in ln]
    assert len(notes) == 1 and "quat->quat" in notes[0] and "first use" in notes[0], first.err
    again = run_process(args, env=env)
    assert again.code == 0 and "building the OpenCL kernel" not in again.err, again.err
    assert again.out == first.out


def test_devices_build_builds_every_program_it_lists(tmp_path, opencl, monkeypatch):
    from rotcli.conversion.arrays import Converter
    from rotcli.engine import prebuild
    from rotcli.specs import KIND_CODES

    conv = Converter(opencl.index, "double")
    jobs = prebuild.program_jobs(conv._ctx)
    # pairs, --relative-to, resampling, rates, fk, compare, guess, clean (double)
    assert len(jobs) == len(KIND_CODES) ** 2 + len(KIND_CODES) + 6
    # three of them, in-process (the whole list is the slow test below)
    every = prebuild.program_jobs
    monkeypatch.setattr(prebuild, "program_jobs", lambda ctx: every(ctx)[:3])
    res = run(["devices", "--build", "--device", opencl.index, "--precision", "double"])
    assert res.code == 0, res.err
    assert f"built 3 OpenCL programs for {opencl.index}" in res.out.decode()
    res = run(["devices", "--build", "--device", "numpy"])
    assert res.code == 1 and "NumPy reference path needs no kernels" in res.err


@pytest.mark.slow
def test_devices_build_all_in_a_fresh_process(opencl):
    from rotcli.specs import KIND_CODES

    res = run_process(["devices", "--build", "--device", opencl.index, "--precision", "double"], timeout=1800)
    assert res.code == 0, res.err
    assert f"built {len(KIND_CODES) ** 2 + len(KIND_CODES) + 6} OpenCL programs for {opencl.index}" in res.out.decode()


# --- the compute-free paths of a small job: exactly what pyarrow.compute would give ----

from hypothesis import given, settings  # noqa: E402

from conftest import fuzz_examples, seed_width_verdicts  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_number_text = st.one_of(
    st.floats(allow_nan=False).map(repr),
    st.floats(allow_nan=False, allow_infinity=False).map(lambda v: f"{v:.17e}"),
    st.floats(allow_nan=False, allow_infinity=False).map(lambda v: f"{v:.3f}"),
    st.from_regex(r"\A[-+]?[0-9]{0,25}\.?[0-9]{0,25}([eE][-+]?[0-9]{1,4})?\Z"),
    st.sampled_from(["", "0", "-0", "00012", ".5", "1.", "+1", "1e400", "-1e400", "1e-400", "4.9e-324",
                     "2.2250738585072011e-308", "1_0", " 1", "nan", "inf", "NA", "1,5", "0x10"]),
)


@settings(max_examples=fuzz_examples(300), deadline=None)
@given(st.lists(_number_text, min_size=1, max_size=20))
def test_small_chunks_parse_exactly_as_arrow(cells):
    import pyarrow as pa

    from rotcli.errors import RotcliError
    from rotcli.io import numeric

    arr = pa.array(cells, type=pa.string())
    fast = numeric._parse_simple(arr)
    if fast is None:
        return  # Arrow's own path (tested elsewhere) reads it
    # every cell the fast path took is a plain number Arrow reads too, to the same bits
    want = np.array([np.nan if c == "" else float(c) for c in cells])
    import pyarrow.compute as pc

    cleaned = pc.if_else(pc.equal(arr, ""), pa.scalar(None, pa.string()), arr)
    arrow = pc.fill_null(pc.cast(cleaned, pa.float64()), float("nan")).to_numpy()
    got = fast.to_numpy()
    assert np.array_equal(got.view(np.int64), arrow.view(np.int64)) or \
        np.array_equal(got, arrow, equal_nan=True), (cells, got, arrow)
    assert np.array_equal(got, want, equal_nan=True)
    try:
        full = numeric.parse_float_column(arr, "c", "src").to_numpy()
    except RotcliError:  # pragma: no cover - the fast path only takes numbers
        raise AssertionError(cells)
    assert np.array_equal(full, got, equal_nan=True)


@settings(max_examples=fuzz_examples(200), deadline=None)
@given(st.lists(st.one_of(st.none(), st.text(alphabet=st.sampled_from('ab,;\t"\r\n é€'), max_size=6)),
                min_size=1, max_size=12), st.integers(0, 5), st.sampled_from([",", "\t", " ", ";"]))
def test_the_quoting_check_sees_exactly_the_cells_that_need_quotes(cells, cut, delim):
    import re

    import pyarrow as pa

    from rotcli.io.writer import _needs_quoting

    arr = pa.array(cells, type=pa.string())
    for part in (arr, arr.slice(min(cut, len(arr))), pa.chunked_array([arr.slice(0, cut), arr.slice(cut)])):
        vals = part.to_pylist()
        want = any(v is not None and re.search("[" + re.escape(delim) + '"\r\n]', v) for v in vals)
        assert _needs_quoting(part, (delim + '"\r\n').encode()) == bool(want), (vals, delim)


def test_a_small_job_imports_neither_pyopencl_nor_pyarrow_compute(tmp_path):
    f = tmp_path / "small.csv"
    f.write_bytes(_csv(100).replace(b"\n1,", b"\n1,,", 0))
    probe = PROBE.replace("'pyopencl' in sys.modules", "sorted({'pyopencl', 'pyarrow.compute', 'pandas'} & set(sys.modules))")
    env = {k: v for k, v in os.environ.items() if k not in ("ROTCLI_DEVICE", "ROTCLI_SMALL_JOB_ROWS")}
    p = subprocess.run([sys.executable, "-c", probe, "convert", str(f), *ARGS, "-o", str(tmp_path / "o.csv")],
                       capture_output=True, env=env, cwd=ROOT, timeout=120)
    assert p.returncode == 0, p.stderr.decode()
    assert "PYOPENCL=[]" in p.stderr.decode(), p.stderr.decode()


def test_a_small_resample_does_not_start_opencl(tmp_path, opencl):
    """resample of a small input (a 455-frame BVH, a 100-row CSV) waited for OpenCL and up to
    three kernel builds (about 9 s cold here); it now uses the NumPy reference like convert."""
    f = tmp_path / "small.csv"
    n = 100
    t = np.arange(n) / 50.0
    a = 0.5 * t
    rows = ["t,qw,qx,qy,qz"] + [f"{float(t[i])!r},{float(np.cos(a[i]))!r},0,0,{float(np.sin(a[i]))!r}" for i in range(n)]
    f.write_text("\n".join(rows) + "\n")
    out = tmp_path / "o.csv"
    args = ["resample", f, "--time", "t", "--rate", "30", "--to", "euler:ZYX", "-q"]
    assert not _probe([*args, "-o", out], {}, tmp_path)
    want = run([*args, "--device", "numpy"])
    assert want.code == 0 and out.read_bytes() == want.out
    # at the threshold, or with a device named, the device does the work
    assert _probe([*args, "-o", out, "--overwrite"], {"ROTCLI_SMALL_JOB_ROWS": str(n)}, tmp_path)
    assert _probe([*args, "-o", out, "--overwrite", "--device", opencl.index], {}, tmp_path)
