"""The kernel families of tests/test_oclgrind.py, run by a Converter on any device.

``python tests/oclgrind_jobs.py OUT_FOLDER`` runs the PASSES on the Oclgrind device, one
process for all of them (the test starts it with OCL_ICD_VENDORS and the OCLGRIND_* checks
set), and saves each pass's outputs to OUT_FOLDER/ls{LOCAL_SIZE}.npz; before each pass it
writes PASS_MARK with the work-group size on stderr, so that Oclgrind's reports (stderr)
belong to a pass.  The test runs the same jobs on the NumPy reference path.
Inputs are a few hundred rows (the simulator checks every access of every work-item), a
row count that is no multiple of the work-group sizes, with invalid rows (NaN, zero,
huge) among them.  The rates kernels (kernels/rates.cl) run on a smooth coning track with
uneven steps, NaN rows and a gap; integrate's on SCAN_ROWS rows, enough that the block
scan recurses on its block totals at every work-group size run.
"""

from __future__ import annotations

import functools
import os
import sys
from typing import NamedTuple

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

N_ROWS = 299  # not a multiple of 16, 64 or 256 (the work-group sizes run)
LOCAL_SIZES = (16, 64)  # the work-group sizes tests/test_oclgrind.py runs

# One job for each kernel (its entry point) at the second work-group size, beside the
# first size's every job: the variants of a kernel (the other conversion pairs, the
# unsorted and extrapolated resampling, the streamed and NaN-window means, the second
# guess family, integrate's third method, the squad curves) differ inside the kernel, not
# in how the work-items past the last row or a work-group's share of the work fall, and
# Oclgrind takes about 2 ms a row of squad.  The work-group size matters in the scan
# (local memory, recursing on its block totals: both frames here) and in the sorted
# resampling's per-work-group search bounds (slerp and squad).
SECOND_SIZE_JOBS = (  # the start of each job's name
    "convert matrixcol-euler", "--relative-to with a frame", "slerp sorted", "squad sorted",
    "angular_acceleration world", "angular_velocity slerp new_times body", "integrate zoh body",
    "integrate midpoint world", "forward kinematics", "moving_mean mean:6", "compare sync and errors, body frame",
    "guess quat:xyzw family",
)
# (work-group size, rows per double-buffered piece, the jobs run: None for all, else the
# start of each one's name)
PASSES = ((LOCAL_SIZES[0], 128, None), (LOCAL_SIZES[1], 1 << 18, SECOND_SIZE_JOBS))
PASS_MARK = "== oclgrind_jobs pass, work-group size "


def pass_jobs(names):
    """The (name, job, spec) of jobs() that a pass with ``names`` (None: all; else the start
    of each job's name, each matching one job) runs."""
    every = jobs()
    if names is None:
        return every
    picked = [[j for j in every if j[0].startswith(start)] for start in names]
    assert all(len(p) == 1 for p in picked), [(n, len(p)) for n, p in zip(names, picked) if len(p) != 1]
    return [j for j in every if any(j is p[0] for p in picked)]


def scan_rows() -> int:
    """Rows of the integrate jobs: more steps than one scan block (ITEMS steps a
    work-item) at the largest work-group size, so the block totals are scanned too, and
    no multiple of a work-group size or a block."""
    from rotcli.engine.rates import ITEMS

    return ITEMS * max(LOCAL_SIZES) + 43  # 554 steps

# (name, src, dst, positive): a sample of the conversion pairs, every kind in and out
PAIRS = [
    ("quat-euler", "quat", "euler:ZYX:deg", False),
    ("quat-matrix", "quat", "matrix", False),
    ("quatxyzw-rotvec", "quat:xyzw", "rotvec", False),
    ("quat-6d", "quat", "6d", False),
    ("quat-positive", "quat", "quat:xyzw", True),
    ("matrix-quat", "matrix", "quat", False),
    ("matrixcol-euler", "matrix:col", "euler:xyz", False),
    ("euler-quat", "euler:zxz:deg", "quat", False),
    ("euler-matrix", "euler:XYZ", "matrix", False),
    ("rotvec-matrix", "rotvec", "matrix", False),
    ("6d-euler", "6d", "euler:ZXY:deg", False),
    ("axisangle-mrp", "axisangle", "mrp", False),
    ("mrp-gibbs", "mrp", "gibbs", False),
    ("gibbs-axisangle", "gibbs", "axisangle:deg", False),
]


def rotations(n: int = N_ROWS, seed: int = 34):
    from scipy.spatial.transform import Rotation

    r = Rotation.random(n, random_state=seed)
    q = r.as_quat(scalar_first=True)
    q[5] = q[0]  # an exact repeat
    q[7] = [1.0, 0.0, 0.0, 0.0]  # identity
    q[11] = [0.0, 1.0, 0.0, 0.0]  # 180 degrees (w = 0)
    q[13, 1] = 0.0  # a zero component
    return Rotation.from_quat(q, scalar_first=True)


def _values(spec_text: str, r, bad: bool = True) -> np.ndarray:
    sys.path.insert(0, os.path.join(ROOT, "tests"))
    import oracle
    from rotcli.specs import parse_spec

    a = np.array(oracle.to_values(parse_spec(spec_text), r), dtype=np.float64)
    if bad:
        a[3] = np.nan  # not a rotation
        a[17] = 0.0  # zero rows: invalid for quaternions and matrices
        a[-1] = 1e200  # huge
    return a


@functools.lru_cache(maxsize=None)
def jobs():
    """[(name, callable(converter) -> ndarray, spec)], the same on every device (made once
    a process: the test's collection, its reference and the passes read the one list)."""
    from rotcli.frames import Frame
    from rotcli.resampling.arrays import resample
    from rotcli.specs import parse_spec

    r = rotations()
    out = []
    for name, src, dst, positive in PAIRS:
        a = _values(src, r)

        def conv_job(c, a=a, src=src, dst=dst, positive=positive):
            res = c.convert_array(a, parse_spec(src), parse_spec(dst), positive=positive)
            return np.column_stack([res.values, res.status.astype(np.float64)])

        out.append((f"convert {name}", conv_job, dst))
    q = _values("quat", r, bad=False)
    frame = Frame.build(axes="-y,x,z", pre=["quat=0.9,0.1,-0.3,0.2"], post=["euler:XYZ:deg=10,-20,30"])
    out.append(("frames --axes --pre --post", lambda c: c.convert_array(
        q, parse_spec("quat"), parse_spec("euler:ZYX"), frame=frame).values, "euler:ZYX"))
    ref_q = _values("quat", rotations(seed=7), bad=False)
    out.append(("--relative-to", lambda c: c.convert_array(
        q, parse_spec("quat"), parse_spec("rotvec"), ref_quats=ref_q).values, "rotvec"))
    out.append(("--relative-to with a frame", lambda c: c.convert_array(
        q, parse_spec("quat"), parse_spec("matrix"), ref_quats=ref_q, frame=frame).values, "matrix"))
    t = np.cumsum(np.random.default_rng(3).uniform(0.002, 0.02, N_ROWS))
    t_new = np.arange(t[0], t[-1], 1 / 230.0)  # as `resample --rate 230`
    t_odd = np.random.default_rng(4).uniform(t[0] - 0.05, t[-1] + 0.05, 257)  # unsorted, outside
    for method in ("slerp", "squad"):
        out.append((f"{method} sorted", lambda c, m=method: resample(
            t, q, t_new, method=m, converter=c), "quat"))
        out.append((f"{method} unsorted, --extrapolate nan, --max-gap", lambda c, m=method: resample(
            t, q, t_odd, method=m, extrapolate="nan", max_gap=0.015, converter=c), "quat"))
    return out + rate_jobs() + fk_jobs() + clean_jobs() + compare_jobs() + guess_jobs()


def compare_jobs():
    """compare's sync and per-row errors (kernels/compare.cl): EST keys on uneven steps,
    REF times between them and on them, with A and B; the output is EST at REF's times
    then the error rotations, (2 n, 4) quaternions."""
    from rotcli.reference.compare import sync_errors
    from rotcli.reference.resample import align_keys

    rng = np.random.default_rng(25)
    kt = np.cumsum(rng.uniform(0.002, 0.02, N_ROWS))
    kq = align_keys(_values("quat", rotations(seed=25), bad=False))
    tau = np.sort(np.concatenate([rng.uniform(kt[0], kt[-1], 200), kt[::7]]))
    rq = _values("quat", rotations(n=tau.size, seed=26), bad=False)
    rq /= np.linalg.norm(rq, axis=1)[:, None]
    a, b = np.array([0.9, 0.1, -0.3, 0.2]), np.array([0.6, -0.2, 0.7, 0.1])
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    out = []
    for world in (False, True):
        def job(c, world=world):
            if c._ctx is None:
                est, err, _ = sync_errors(kt, kq, tau, rq, world, a, b)
            else:
                from rotcli.engine.compare import sync_errors_cl

                est, err, _ = sync_errors_cl(c._ctx, kt, kq, tau, rq, world, a, b)
            return np.concatenate([est, err])

        out.append((f"compare sync and errors, {'world' if world else 'body'} frame, A and B", job, "quat"))
    return out


class Fits(NamedTuple):
    """The "spec" of a guess job: (4 C, 6) fits (residual, bias, scale, rows); residuals and
    biases agree to ``tol`` of the residual, scales to ``tol``, rows exactly."""
    tol: float


GUESS_ROWS = 131  # one work-item of kernels/guess.cl's 128 rows, and a second of three


def guess_jobs():
    """guess's fits on the device (kernels/guess.cl) against rotcli.guessing.gyro.fit_candidate:
    the quaternion family with an --axes preset and nine of the three-column family (Euler
    sequences sharing the half angles, a rotation vector), a zero row (no rotation) in the
    first, the gyro between the rows, 3.7 ms late, some samples outside the track."""
    sys.path.insert(0, os.path.join(ROOT, "tests"))
    from guess_util import columns_for, gyro, rotation, written
    from rotcli.guessing.gyro import fit_candidate, make_gyro
    from rotcli.guessing.ranking import conventions

    t = np.cumsum(np.random.default_rng(26).uniform(0.005, 0.015, GUESS_ROWS))
    tg = np.concatenate([[t[0] - 0.01], t[:-1] + 0.0037, [t[-1] + 0.01]])
    g = make_gyro(tg, gyro(tg, "world", "rad/s", (0.01, -0.02, 0.005), 0.0, 0.01), "oclgrind")
    out = []
    for convention, presets in (("quat:xyzw", ("enu-to-ned",)), ("euler:ZYX:deg", ())):
        cols = columns_for(convention)
        vals = written(rotation(t), convention)
        if convention.startswith("quat"):
            vals[50] = 0.0
        values = {c: vals[:, i] for i, c in enumerate(cols)}

        def job(c, values=values, cols=cols, presets=presets):
            from rotcli.guessing.fused import device_fits

            convs = conventions(values, cols, np.arange(GUESS_ROWS), axes_presets=presets)
            # every sixth of the three-column conventions (both units, intrinsic and
            # extrinsic, proper and Tait-Bryan) and a rotation vector: the simulator's time
            groups = sorted(set(range(0, len(convs), 6 if len(cols) == 3 else 1)) | {len(convs) - 1})
            if c._ctx is None:
                fits = [f for k in groups for f in fit_candidate(k, t, convs[k][1], None, g, 0.002)]
            else:
                fits = device_fits(c, t, values, cols, convs, groups, g, dict.fromkeys(groups, 0.002))
            return np.array([[f.residual, *f.bias, f.scale, f.rows] for f in fits])

        out.append((f"guess {convention} family{' with ' + presets[0] if presets else ''}", job, Fits(1e-10)))
    return out


class Rate(NamedTuple):
    """The "spec" of a job whose output is (n, 3) rates, not rotations: results agree to
    1e-12 relative to max(|rate|, scale) (rad/s or rad/s^2; tests/test_oclgrind.py)."""
    scale: float


def _rate_track(n: int, seed: int):
    """(t, q, w_b, w_w) of a coning track on uneven steps with a gap of 0.1 s after row
    n // 2, NaN rows 40 and 41, and lone valid rows 61 and 201 (NaN either side)."""
    sys.path.insert(0, os.path.join(ROOT, "tests"))
    import rates_oracle

    steps = np.random.default_rng(seed).uniform(0.002, 0.02, n - 1)
    steps[n // 2] += 0.1
    t = np.concatenate([[0.0], np.cumsum(steps)])
    q, _, w_b, _, w_w, _ = rates_oracle.coning(t)
    for i in (40, 41, 60, 62, 200, 202):
        q[i] = np.nan
        w_b[i] = w_w[i] = np.nan
    return t, q, w_b, w_w


def rate_jobs():
    """The rates kernels: derive (angular_velocity and angular_acceleration of samples),
    curve (of slerp and squad at new_times) and the scan (integrate, every method)."""
    import rotcli

    t, q, w_b, _ = _rate_track(N_ROWS, 24)
    gap = 0.05  # the 0.1 s step is a gap, the others (<= 0.02 s) are not
    # An acceleration is a sum of terms of |w| / h (h: a step) that cancel to |a|: its
    # rounding is relative to that scale (a one-ulp change of the input quaternions
    # moves NumPy's own accelerations by 1.2e-10 of |a| here), a velocity's to |w|.
    steps = np.diff(t)
    scale = {rotcli.angular_velocity: 1.0,
             rotcli.angular_acceleration: float(np.nanmax(np.linalg.norm(w_b, axis=1)) / steps.min())}
    out = []
    # Oclgrind checks every access of every work-item (about 2 ms a row of squad's
    # curve): each kernel, frame and method once, on a few hundred rows
    for fn, frame in ((rotcli.angular_velocity, "body"), (rotcli.angular_acceleration, "world")):
        out.append((f"{fn.__name__} {frame}, uneven, NaN rows, --max-gap",
                    lambda c, fn=fn, frame=frame: fn(t, q, frame=frame, max_gap=gap, converter=c),
                    Rate(scale[fn])))
    t_new = np.arange(t[0], t[-1], 1 / 230.0)  # 771 times, some in the gap (NaN)
    t_odd = np.random.default_rng(5).uniform(t[0] - 0.05, t[-1] + 0.05, 257)  # unsorted, outside
    for method, fn, frame, nt, extra in (
            ("slerp", rotcli.angular_velocity, "body", t_new, "error"),
            ("squad", rotcli.angular_velocity, "world", t_odd, "nan"),
            ("squad", rotcli.angular_acceleration, "body", t_odd[:101], "clamp")):
        out.append((f"{fn.__name__} {method} new_times {frame}, {nt.size} times, --extrapolate {extra}, --max-gap",
                    lambda c, fn=fn, m=method, f=frame, nt=nt, ex=extra: fn(
                        t, q, new_times=nt, method=m, frame=f, extrapolate=ex, max_gap=gap, converter=c),
                    Rate(scale[fn])))
    ts, qs, w_b, w_w = _rate_track(scan_rows(), 25)
    for method, frame in (("zoh", "body"), ("midpoint", "world"), ("magnus4", "body")):
        w = w_b if frame == "body" else w_w
        out.append((f"integrate {method} {frame}, {scan_rows()} rows, NaN rows, --max-gap",
                    lambda c, m=method, f=frame, w=w: _quiet(rotcli.integrate, ts, w, method=m, frame=f,
                                                             initial=qs[0], max_gap=gap, converter=c), "quat"))
    return out


FK_FRAMES = 299  # frames of the forward-kinematics job


class Positions(NamedTuple):
    """The "spec" of a job whose output is (frames, nodes, 7): world quaternions (wxyz)
    then world positions; rotations agree to 1e-12 rad, positions to ``tol`` (absolute)."""
    tol: float


def fk_jobs():
    """Forward kinematics (kernels/fk.cl) of every node (joints and End Sites) on FK_FRAMES
    frames of tests/test_skeleton.py's synthetic skeleton, angles from +-200 degrees."""
    import tempfile

    import rotcli
    from rotcli.skeleton import kinematics

    sys.path.insert(0, os.path.join(ROOT, "tests"))
    from test_skeleton import synthetic_bvh

    with tempfile.TemporaryDirectory() as d:
        bvh = rotcli.read_bvh(synthetic_bvh(os.path.join(d, "hinges.bvh"), frames=FK_FRAMES, seed=34))
    itab, offs = kinematics.node_table(bvh.skeleton)

    def fk_job(c):
        from rotcli.engine.fk import forward_cl

        if c._ctx is None:
            wq, wp = kinematics.forward_numpy(bvh.skeleton, bvh.values)
        else:
            wq, wp = forward_cl(c._ctx, bvh.values, itab, offs, chunk_frames=100)  # 3 dispatches, none a multiple of 16
        return np.concatenate([wq, wp], axis=2)

    return [(f"forward kinematics, {FK_FRAMES} frames x {itab.shape[0]} nodes, 100 a dispatch",
             fk_job, Positions(1e-9))]


class Mean(NamedTuple):
    """The "spec" of a moving-mean job (quaternions): tests/test_clean_means.py's
    tolerances, bitwise NumPy's (box) or within ``tol`` rad (gaussian: the device's exp)."""
    bitwise: bool
    tol: float


def clean_jobs():
    """The moving chordal mean's window sums (kernels/clean.cl) of a wandering track with
    NaN rows (one a whole box window) on uneven times: box and gaussian, whole and
    streamed through MovingMean (each pass a subset of rows of a longer buffer)."""
    import rotcli

    sys.path.insert(0, os.path.join(ROOT, "tests"))
    from clean_util import wander

    rng = np.random.default_rng(27)
    t = np.cumsum(rng.uniform(0.5, 1.5, N_ROWS))
    q = wander(N_ROWS, rng)
    q[rng.choice(N_ROWS, 12, replace=False)] = np.nan
    q[100:104] = np.nan  # a window of mean:3 with no valid row (NaN)
    out = []
    for kind, size, spec in (("mean", 6, Mean(True, 0.0)), ("gaussian", 2.0, Mean(False, 1e-14))):
        out.append((f"moving_mean {kind}:{size}", lambda c, k=kind, s=size: rotcli.moving_mean(
            t, q, k, s, converter=c), spec))

        def streamed(c, k=kind, s=size):
            mm = rotcli.MovingMean(k, s, converter=c)
            return np.concatenate([mm.push(t[a:a + 97], q[a:a + 97]) for a in range(0, N_ROWS, 97)] + [mm.finish()])

        out.append((f"MovingMean {kind}:{size} in pieces of 97 rows", streamed, spec))
    out.append(("moving_mean mean:3, a window of NaN rows", lambda c: rotcli.moving_mean(
        t, q, "mean", 3, converter=c), Mean(True, 0.0)))
    return out


def _quiet(fn, *args, **kw):
    """fn without its warning (integrate's count of held steps, expected here)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return fn(*args, **kw)


def oclgrind_converter(local_size: int, transfer_rows: int, scans: list):
    """A Converter on Oclgrind at ``local_size``, with ``transfer_rows`` rows a piece;
    each scan_block launch appends (elements, blocks, work-group size) to ``scans``."""
    from rotcli.conversion.arrays import Converter
    from rotcli.engine import rates as engine_rates

    conv = Converter("oclgrind", "double")
    ctx = conv._ctx
    if ctx is None or not ctx.choice.info.simulator:
        raise SystemExit(f"no Oclgrind context: {conv.device_label} {conv.notes}")
    ctx.local_size = local_size
    ctx.transfer_rows = transfer_rows  # several pieces: both queues of the Pipeline
    block_scan = engine_rates._scan

    def counted(ctx, b_in, rotvecs, m, world, ls, *more):
        res = block_scan(ctx, b_in, rotvecs, m, world, ls, *more)
        scans.append((m, res[-1], ls))
        return res

    engine_rates._scan = counted
    # Every buffer lives to the end: Oclgrind 21.10's uninitialised-value check keeps a
    # released buffer's shadow (its size and state) for the next buffer that takes its
    # index, so a larger buffer after a small one read as uninitialised past the old
    # size (tests/test_oclgrind.py, test_oclgrind_keeps_the_shadow_of_a_released_buffer);
    # integrate's one-row conversion of the initial rotation did that to its scan.
    held = []

    def holding(make):
        def buffer(*args, **kw):
            held.append(make(*args, **kw))
            return held[-1]
        return buffer

    ctx.in_buffer, ctx.out_buffer = holding(ctx.in_buffer), holding(ctx.out_buffer)
    return conv


def main(folder: str) -> None:
    """Every pass of PASSES in this one process (one Converter: the programs are built once;
    every buffer of every pass stays alive, as oclgrind_converter says)."""
    scans = []
    conv = oclgrind_converter(PASSES[0][0], PASSES[0][1], scans)
    ctx = conv._ctx
    for local_size, transfer_rows, names in PASSES:
        ctx.local_size, ctx.transfer_rows = local_size, transfer_rows
        scans.clear()
        sys.stderr.flush()
        os.write(2, f"{PASS_MARK}{local_size}\n".encode())
        results = {}
        for name, job, _spec in pass_jobs(names):
            results[name] = job(conv)
        results["(scans)"] = np.array(scans, dtype=np.int64).reshape(-1, 3)
        results["(device)"] = np.array([ctx.unified, ctx.vector_width, ctx.convert_vector_width, ctx.local_size])
        np.savez(os.path.join(folder, f"ls{local_size}.npz"), **results)
    sys.stderr.flush()


if __name__ == "__main__":
    sys.path.insert(0, ROOT)
    main(sys.argv[1])
