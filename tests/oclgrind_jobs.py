"""The kernel families of tests/test_oclgrind.py, run by a Converter on any device.

``python tests/oclgrind_jobs.py OUT.npz LOCAL_SIZE TRANSFER_ROWS`` runs every job on the
Oclgrind device (the test starts it with OCL_ICD_VENDORS and the OCLGRIND_* checks set)
and saves each job's output; the test runs the same jobs on the NumPy reference path.
Inputs are a few hundred rows (the simulator checks every access of every work-item), a
row count that is no multiple of the work-group sizes, with invalid rows (NaN, zero,
huge) among them.
"""

from __future__ import annotations

import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

N_ROWS = 299  # not a multiple of 16, 64 or 256 (the work-group sizes run)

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


def jobs():
    """[(name, callable(converter) -> ndarray)], the same on every device."""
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
    return out


def main(path: str, local_size: int, transfer_rows: int) -> None:
    from rotcli.conversion.arrays import Converter

    conv = Converter("oclgrind", "double")
    ctx = conv._ctx
    if ctx is None or not ctx.choice.info.simulator:
        raise SystemExit(f"no Oclgrind context: {conv.device_label} {conv.notes}")
    ctx.local_size = local_size
    ctx.transfer_rows = transfer_rows  # several pieces: both queues of the Pipeline
    results = {}
    for name, job, _spec in jobs():
        results[name] = job(conv)
    results["(device)"] = np.array([ctx.unified, ctx.vector_width, ctx.convert_vector_width, ctx.local_size])
    np.savez(path, **results)


if __name__ == "__main__":
    sys.path.insert(0, ROOT)
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
