"""Every kernel family on Oclgrind, a second OpenCL implementation that checks every
memory access of every work-item (issue 34).

Runs by default where Oclgrind is installed (Debian: ``apt-get install oclgrind``; .ci/run
installs it), and skips with the reason where it is not.  The package registers no ICD:
the tests write an ``.icd`` file naming ``liboclgrind-rt-icd.so`` into a folder and point
``OCL_ICD_VENDORS`` at it in the processes they start (pyopencl's wheel adds its own PoCL
ICD on top, so PoCL stays visible there too).  Those processes run with
``OCLGRIND_CHECK_API=1 OCLGRIND_DATA_RACES=1 OCLGRIND_UNINITIALIZED=1``; Oclgrind reports
on stderr, which must stay empty.  Buffers on Oclgrind are device buffers of exactly the
rows of a call (it reports host memory as not unified, like a discrete GPU), so a
work-item past the last row that read or wrote would be an "Invalid read/write" report.

Oclgrind 21.10's own faults, shown with minimal kernels below:
* the ``!`` of a vector comparison (LLVM ``xor <N x i1>``) gives 1 and -2 instead of -1
  and 0, and crashes its uninitialised-value check: the garbage of issue 34 came from
  this, with the resampling kernel at 8 rows per work-item.  rotcli runs one row per
  work-item on every device but PoCL's CPU one (rotcli/engine/context.py), so these tests
  cover the one-row kernels; PoCL's 8-row kernels stay covered by the rest of the suite.
* a built-in that writes through a private pointer (``sincos``) stops the
  uninitialised-value check ("Work item needed to access private memory!"); the kernels
  call ``sin`` and ``cos`` instead (kernels/rotmath.h).
* the uninitialised-value check keeps the shadow memory of a released buffer: a later,
  larger buffer that takes its index reads as uninitialised past the old size, though
  every element was written (integrate's scan after the one-row conversion of its
  initial rotation); tests/oclgrind_jobs.py keeps every buffer of its runs alive.

The rates kernels (kernels/rates.cl: derive, curve, scan_block, add_prefix) run on a
coning track with uneven steps, NaN rows and a gap (tests/oclgrind_jobs.py, rate_jobs);
integrate's scan on enough steps that it recurses on its block totals at both sizes.
Forward kinematics (kernels/fk.cl) runs on 299 frames of a skeleton with hinges, position
channels on a non-root joint and End Sites, in dispatches of 100; the moving chordal mean's
window sums (kernels/clean.cl) box and gaussian, whole and streamed, with NaN rows; guess's
fits (kernels/guess.cl) of the quaternion family with an --axes preset and of nine Euler
sequences and a rotation vector, over two work-items, a zero row, the gyro between the rows.

Every job runs at work-group size 16 in pieces of 128 rows; at 64, in one piece, one job of
each kernel (tests/oclgrind_jobs.py, SECOND_SIZE_JOBS: the variants of a kernel differ
inside it, not in where its work-items past the last row fall), both frames of the scan
and both sorted resampling methods (their work-group's share of the work), in the same
process.
"""

from __future__ import annotations

import glob
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import oclgrind_jobs
import oracle

# one xdist worker runs the module: its Oclgrind run (a module fixture, one process for
# both work-group sizes, ~12 s) happens once
pytestmark = [pytest.mark.oclgrind, pytest.mark.xdist_group("oclgrind")]

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_CANDIDATES = ("/usr/lib/oclgrind/liboclgrind-rt-icd.so", "/usr/lib/*/oclgrind/liboclgrind-rt-icd.so",
               "/usr/local/lib/liboclgrind-rt-icd.so", "/usr/local/lib/oclgrind/liboclgrind-rt-icd.so")


def _library():
    given = os.environ.get("ROTCLI_OCLGRIND_ICD")
    if given:
        return given if os.path.isfile(given) else None
    for pattern in _CANDIDATES:
        hits = sorted(glob.glob(pattern))
        if hits:
            return hits[0]
    return None


LIB = _library()
if LIB is None:
    pytest.skip("Oclgrind is not installed (apt-get install oclgrind; .ci/run installs it where "
                "apt-get is available): the Oclgrind tier is skipped", allow_module_level=True)

CHECKS = {"OCLGRIND_CHECK_API": "1", "OCLGRIND_DATA_RACES": "1", "OCLGRIND_UNINITIALIZED": "1"}
# (work-group size, rows per double-buffered piece, the jobs: None for all)
WORK_GROUPS = oclgrind_jobs.PASSES
TOL = 1e-12  # rad, double precision


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    folder = tmp_path_factory.mktemp("oclgrind-icd")
    (folder / "oclgrind.icd").write_text(LIB + "\n")
    e = {k: v for k, v in os.environ.items() if not k.startswith("OCLGRIND_")}
    e.update(OCL_ICD_VENDORS=str(folder), PYTHONPATH=ROOT + os.pathsep + e.get("PYTHONPATH", ""))
    e.pop("ROTCLI_DEVICE", None)
    p = subprocess.run([sys.executable, "-m", "rotcli", "devices", "--json"], env=e, cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    found = json.loads(p.stdout)["devices"] if p.returncode == 0 else []
    if not any(d["platform"] == "Oclgrind" for d in found):
        pytest.skip(f"Oclgrind is installed ({LIB}) but pyopencl does not list its platform: {p.stderr[-300:]}")
    return e, found


def _run(env, args, checks=True, timeout=300):
    e = dict(env[0], **(CHECKS if checks else {}))
    return subprocess.run([sys.executable, *args], env=e, cwd=ROOT, capture_output=True, timeout=timeout)


@pytest.fixture(scope="module")
def runs(env, tmp_path_factory):
    """{work-group size: (saved outputs, stderr)} of tests/oclgrind_jobs.py on Oclgrind: one
    process runs every pass; its stderr is cut at each pass's mark (what comes before the
    first mark, the device's set-up, belongs to the first pass)."""
    folder = tmp_path_factory.mktemp("oclgrind-out")
    p = _run(env, [os.path.join(ROOT, "tests", "oclgrind_jobs.py"), str(folder)])
    assert p.returncode == 0, p.stderr.decode()[-2000:]
    err, pieces = p.stderr.decode(), []
    for ls, _, _ in WORK_GROUPS:
        mark = f"{oclgrind_jobs.PASS_MARK}{ls}\n"
        assert err.count(mark) == 1, err[-2000:]
        before, err = err.split(mark)
        pieces.append(before)
    pieces.append(err)  # [set-up, first pass, second pass, ...]
    texts = [pieces[0] + pieces[1], *pieces[2:]]
    return {ls: (dict(np.load(folder / f"ls{ls}.npz")), text) for (ls, _, _), text in zip(WORK_GROUPS, texts)}


@pytest.fixture(scope="module")
def reference():
    from rotcli.conversion.arrays import Converter

    conv = Converter("numpy", "double")
    return {name: (job(conv), spec) for name, job, spec in oclgrind_jobs.jobs()}


def test_the_simulator_is_listed_marked_and_not_the_default(env):
    _, found = env
    sim = [d for d in found if d["platform"] == "Oclgrind"]
    assert sim and all(d["simulator"] and not d["default"] for d in sim)
    assert all(not d["default"] for d in found if d["simulator"])


@pytest.mark.parametrize("ls", [ls for ls, _, _ in WORK_GROUPS])
def test_oclgrind_reports_nothing(runs, ls):
    """Planted bugs caught: no `if (base >= m) return;` in the resample kernel ("Invalid read");
    USE_HOST_PTR buffers on Oclgrind ("uninitialized value"); sincos in rsincos ("FATAL");
    no guard of pyopencl's NVIDIA query, `getattr(prog, name)` ("CL_INVALID_VALUE",
    "'_source' not found"); 8 rows per work-item (SIGSEGV in Oclgrind); in rates.cl, no
    barrier before scan_block reads the down-sweep's prefixes ("Read-write data race at
    local memory"; the results stay right, Oclgrind runs work-items in turn), scan_block
    storing without `if (e < m)` and derive without `if (i >= n) return;` ("Invalid
    write" / "Invalid read"); fk.cl without `if (f >= n) return;` and clean.cl's
    window_means without `if (r0 >= m) return;` ("Invalid read"); guess.cl's fit_family without
    `if (it >= items) return;` ("Invalid read")."""
    saved, err = runs[ls]
    assert err.strip() == "", err[:3000]
    unified, vw, cvw, used_ls = saved["(device)"]
    # the device-buffer path, one row per work-item, the work-group size asked for
    assert not unified and vw == 1 and cvw == 1 and used_ls == ls
    assert oclgrind_jobs.N_ROWS % ls


@pytest.mark.parametrize("ls, names", [(ls, names) for ls, _, names in WORK_GROUPS], ids=[str(ls) for ls, _, _ in WORK_GROUPS])
def test_integrate_scans_recurse_on_the_block_totals(runs, ls, names):
    """Each integrate job's scan has more steps than one block (ITEMS steps a work-item
    times the work-group size), so scan_block runs again on the block totals, then
    add_prefix; the steps are no multiple of the work-group size or the block.
    Planted bug: 370 steps (under one block of 512 at 64: that size fails)."""
    from rotcli.engine.rates import ITEMS

    scans = [tuple(r) for r in runs[ls][0]["(scans)"]]
    steps = oclgrind_jobs.scan_rows() - 1
    n_jobs = sum(name.startswith("integrate") for name, _, _ in oclgrind_jobs.pass_jobs(names))
    assert n_jobs >= 2  # a body and a world frame at every size
    blocks = -(-steps // (ls * ITEMS))
    assert blocks > 1 and steps % ls and steps % (ls * ITEMS)
    assert scans == [(steps, blocks, ls), (blocks, 1, ls)] * n_jobs


def _angles(spec_text, got, want):
    from rotcli.specs import parse_spec

    spec = parse_spec(spec_text)
    ok = np.all(np.isfinite(want), axis=1)
    assert np.array_equal(ok, np.all(np.isfinite(got), axis=1)), "NaN rows differ"
    if spec.kind == "matrix":  # a rotation matrix: compare it entry by entry, then as a rotation
        assert np.abs(got[ok] - want[ok]).max() <= 4 * TOL
    return oracle.angle_between(oracle.from_values(spec, got[ok]), oracle.from_values(spec, want[ok]))


@pytest.mark.parametrize("name, ls", [(name, ls) for ls, _, names in WORK_GROUPS
                                      for name, _, _ in oclgrind_jobs.pass_jobs(names)])
def test_results_agree_with_the_numpy_reference(runs, reference, ls, name):
    """Planted bug: 8 rows per work-item on Oclgrind (context.py, the old DEFAULT_VECTOR_WIDTH
    for every device): issue 34's resampling garbage (0 and 4.94e-324); add_prefix taking
    the block totals one block late (integrate off by 3.1 rad at 16); derive's
    acceleration weights off by 1e-9 in their denominator."""
    got = runs[ls][0][name]
    want, spec = reference[name]
    assert got.shape[0] == want.shape[0]
    if isinstance(spec, oclgrind_jobs.Rate):  # (n, 3) rates: relative, NaN rows the same
        # (an acceleration relative to max(|a|, |w| / smallest step): its terms' size,
        # oclgrind_jobs.rate_jobs)
        ok = np.all(np.isfinite(want), axis=1)
        assert np.array_equal(ok, np.all(np.isfinite(got), axis=1)), "NaN rows differ"
        assert ok.sum() > 0.9 * ok.size
        err = np.linalg.norm(got[ok] - want[ok], axis=1)
        assert (err <= TOL * np.maximum(np.linalg.norm(want[ok], axis=1), spec.scale)).all(), err.max()
        return
    if isinstance(spec, oclgrind_jobs.Positions):  # (frames, nodes, 7): world wxyz, then positions
        assert np.all(np.isfinite(got)) and np.all(np.isfinite(want))
        assert oracle.quat_angle(got[..., :4].reshape(-1, 4), want[..., :4].reshape(-1, 4)).max() <= TOL
        assert np.abs(got[..., 4:] - want[..., 4:]).max() <= spec.tol
        return
    if isinstance(spec, oclgrind_jobs.Mean):  # moving means: tests/test_clean_means.py's tolerances
        ok = np.all(np.isfinite(want), axis=1)
        assert np.array_equal(ok, np.all(np.isfinite(got), axis=1)), "NaN rows differ"
        assert ok.sum() > 0.9 * ok.size and ("window of NaN rows" not in name or not ok[101:103].any())
        if spec.bitwise:
            assert got.tobytes() == want.tobytes()
        assert oracle.quat_angle(got[ok], want[ok]).max(initial=0) <= spec.tol
        return
    if isinstance(spec, oclgrind_jobs.Fits):  # guess: (4 C, 6) residual, bias, scale, rows
        assert np.array_equal(got[:, 5], want[:, 5]) and want[:, 5].min() > 100
        assert (np.abs(got[:, :4] - want[:, :4]) <= spec.tol * want[:, :1]).all()
        assert (np.abs(got[:, 4] - want[:, 4]) <= spec.tol).all()
        return
    if name.startswith("convert"):  # values, then the status column
        assert np.array_equal(got[:, -1], want[:, -1]), "status differs"
        got, want = got[:, :-1], want[:, :-1]
    assert _angles(spec, np.asarray(got, dtype=np.float64), np.asarray(want, dtype=np.float64)).max(initial=0) <= TOL


def test_resample_on_oclgrind_from_the_command_line(env, tmp_path):
    """Issue 34 as a user ran it: 300 random quaternions, --rate 230, squad, named device.
    Planted bug: as test_results_agree_with_the_numpy_reference's."""
    from scipy.spatial.transform import Rotation

    import clirun

    r = Rotation.random(300, random_state=1)
    q = r.as_quat(scalar_first=True)
    t = np.sort(np.random.default_rng(1).uniform(0, 3, 300))
    src = tmp_path / "track.csv"
    src.write_text("t,qw,qx,qy,qz\n" + "".join(",".join(repr(float(v)) for v in (ti, *qi)) + "\n"
                                               for ti, qi in zip(t, q)))
    index = next(d["index"] for d in env[1] if d["platform"] == "Oclgrind")
    p = _run(env, ["-m", "rotcli", "resample", str(src), "--time", "t", "--rate", "230",
                   "--device", index, "-o", str(tmp_path / "ocl.csv")])
    assert p.returncode == 0, p.stderr.decode()[-2000:]
    assert "Oclgrind" not in p.stderr.decode() and "uninitialized" not in p.stderr.decode()
    ref = clirun.run(["resample", str(src), "--time", "t", "--rate", "230", "--device", "numpy",
                      "-o", str(tmp_path / "np.csv")])
    assert ref.code == 0, ref.err
    got = np.loadtxt(tmp_path / "ocl.csv", delimiter=",", skiprows=1)
    want = np.loadtxt(tmp_path / "np.csv", delimiter=",", skiprows=1)
    assert got.shape == want.shape and got.shape[0] > 600
    assert np.array_equal(got[:, 0], want[:, 0])
    assert oracle.quat_angle(got[:, 1:], want[:, 1:]).max() <= TOL


# Oclgrind 21.10's own faults (see the module notes), each with a minimal kernel: if one
# of these starts failing, Oclgrind was fixed and the notes (and perhaps the one row per
# work-item rule for it) can go.

_MINIMAL = r'''
import sys, numpy as np, pyopencl as cl
plat = [p for p in cl.get_platforms() if p.name == "Oclgrind"][0]
ctx = cl.Context(plat.get_devices()); queue = cl.CommandQueue(ctx)
src = """#pragma OPENCL EXTENSION cl_khr_fp64 : enable
__kernel void vector_not(__global const double *a, __global double *o) {
    double4 v = vload4(0, a);
    long4 m = v > 2.0, n = !(v > 2.0);  /* OpenCL C: -1 where true, 0 where false */
    vstore4(convert_double4(m), 0, o);
    vstore4(convert_double4(n), 1, o);
}
__kernel void vector_not_branch(__global const double *a, __global double *o) {
    long2 m = !(vload2(0, a) > 1.0);
    if (m.s0 | m.s1) o[3] = 1.0;
}
__kernel void private_pointer(__global const double *a, __global double *o) {
    double c, s = sincos(a[0], &c);
    o[0] = s; o[1] = c;
}"""
prg = cl.Program(ctx, src).build()
a = np.array([0.5, 1.5, 2.5, 3.5]); o = np.zeros(8)
mf = cl.mem_flags
ab = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=a)
ob = cl.Buffer(ctx, mf.READ_WRITE | mf.COPY_HOST_PTR, hostbuf=o)
getattr(prg, sys.argv[1])(queue, (1,), None, ab, ob)
cl.enqueue_copy(queue, o, ob); queue.finish()
print(" ".join(str(v) for v in o), flush=True)
'''


@pytest.fixture
def oclgrind_21_10(env):
    version = next(d["opencl_c_version"] for d in env[1] if d["platform"] == "Oclgrind")
    if "21.10" not in version:
        pytest.skip(f"these document Oclgrind 21.10's faults; this is {version!r}: check whether they remain")
    return env


def test_oclgrind_computes_the_not_of_a_vector_mask_wrongly(oclgrind_21_10):
    env = oclgrind_21_10
    p = _run(env, ["-c", _MINIMAL, "vector_not"], checks=False)
    assert p.returncode == 0, p.stderr.decode()[-1000:]
    got = [float(v) for v in p.stdout.split()]
    assert got[:4] == [0.0, 0.0, -1.0, -1.0]  # v > 2: right
    assert got[4:] == [1.0, 1.0, -2.0, -2.0]  # !(v > 2): right is [-1, -1, 0, 0] (PoCL gives it)


def test_oclgrind_uninitialised_check_crashes_on_the_not_of_a_vector_mask(oclgrind_21_10):
    env = oclgrind_21_10
    p = _run(env, ["-c", _MINIMAL, "vector_not_branch"], checks=True)
    assert p.returncode == -11  # SIGSEGV inside Oclgrind's Uninitialized plugin


def test_oclgrind_uninitialised_check_stops_at_sincos(oclgrind_21_10):
    env = oclgrind_21_10
    p = _run(env, ["-c", _MINIMAL, "private_pointer"], checks=True)
    assert "Work item needed to access private memory" in p.stderr.decode()


_STALE = r'''
import sys, gc, numpy as np, pyopencl as cl
plat = [p for p in cl.get_platforms() if p.name == "Oclgrind"][0]
ctx = cl.Context(plat.get_devices()); queue = cl.CommandQueue(ctx)
prg = cl.Program(ctx, """#pragma OPENCL EXTENSION cl_khr_fp64 : enable
__kernel void fill(__global double *o) { o[get_global_id(0)] = 2.0 * get_global_id(0); }
__kernel void plus1(__global const double *a, __global double *o) {
    o[get_global_id(0)] = a[get_global_id(0)] + 1.0; }""").build()
mf = cl.mem_flags
if sys.argv[1] == "after-a-small-buffer":  # 4 doubles copied in from the host, then released
    small = cl.Buffer(ctx, mf.READ_ONLY, 32)
    cl.enqueue_copy(queue, small, np.ones(4)); queue.finish()
    del small; gc.collect()
a, o = cl.Buffer(ctx, mf.READ_WRITE, 8 * 64), cl.Buffer(ctx, mf.READ_WRITE, 8 * 64)
prg.fill(queue, (64,), None, a)          # every element of a written ...
prg.plus1(queue, (64,), None, a, o)      # ... and read
h = np.empty(64); cl.enqueue_copy(queue, h, o); queue.finish()
print(bool(np.all(h == 2.0 * np.arange(64) + 1.0)), flush=True)
'''


def test_oclgrind_keeps_the_shadow_of_a_released_buffer(oclgrind_21_10):
    """A 64-double buffer whose every element a kernel wrote, read by the next kernel: no
    report when it is the first buffer; "Uninitialized value written" for the 60 elements
    past the 4 of a released buffer whose index it took (Oclgrind's shadow memory of a
    buffer is never freed, and a new buffer at that index keeps the old one's size).
    oclgrind_jobs.py therefore keeps every buffer of its runs alive."""
    env = oclgrind_21_10
    fresh = _run(env, ["-c", _STALE, "first"], checks=True)
    assert fresh.returncode == 0 and fresh.stdout.split() == [b"True"] and b"Uninitialized" not in fresh.stderr
    stale = _run(env, ["-c", _STALE, "after-a-small-buffer"], checks=True)
    assert stale.returncode == 0 and stale.stdout.split() == [b"True"]  # the values are right
    assert stale.stderr.decode().count("Uninitialized value written to global memory") == 60
