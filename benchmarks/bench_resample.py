"""Resampling speed: 1e6 output samples over 1e5 keys.

rotcli (OpenCL, double, warm: context and program built, the call itself timed end to
end through ``rotcli.resample``: validation, key alignment, squad control points, kernel)
against scipy's Slerp (method slerp) and numpy-quaternion's squad (method squad), in the
same run.  Prints the median of several repeats and the ratios.

    python benchmarks/bench_resample.py [--keys 100000] [--samples 1000000] [--repeat 7]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def median_time(fn, repeat):
    fn()  # warm
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--keys", type=int, default=100_000)
    ap.add_argument("--samples", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--device", default=None, help="as --device (default: the default OpenCL device)")
    args = ap.parse_args(argv)

    import quaternion
    from scipy.spatial.transform import Rotation, Slerp

    import rotcli
    from rotcli.conversion.arrays import Converter
    from rotcli.reference.resample import rotation_angle

    rng = np.random.default_rng(0)
    n, m = args.keys, args.samples
    t = 10.0 + 0.01 * np.arange(n)  # 100 Hz: uniform, so both squads are Shoemake's and agree
    rot = Rotation.from_rotvec(np.cumsum(rng.normal(size=(n, 3)) * 0.05, axis=0))
    q = rot.as_quat(scalar_first=True)
    tn = np.linspace(t[0], t[-1], m)

    conv = Converter(args.device, "double")
    if conv.choice.is_numpy:
        raise SystemExit("no OpenCL device: this benchmark measures the OpenCL path")
    print(f"device: {conv.device_label} ({conv.precision}); {n} keys, {m} output samples (sorted)")

    sl = Slerp(t, rot)
    qq = quaternion.as_quat_array(q)
    rows = []
    for method in ("slerp", "squad"):
        ours = median_time(lambda: rotcli.resample(t, q, tn, method=method, converter=conv), args.repeat)
        if method == "slerp":
            name = "scipy Slerp"
            theirs = median_time(lambda: sl(tn), max(3, args.repeat // 2))
            ref = sl(tn).as_quat(scalar_first=True)
        else:
            name = "numpy-quaternion squad"
            theirs = median_time(lambda: quaternion.squad(qq, t, tn), max(3, args.repeat // 2))
            ref = quaternion.as_float_array(quaternion.squad(qq, t, tn))
        err = rotation_angle(rotcli.resample(t, q, tn, method=method, converter=conv), ref).max()
        rows.append((method, ours, name, theirs, err))
    # unsorted output times (full binary search per sample)
    perm = rng.permutation(m)
    shuffled = median_time(lambda: rotcli.resample(t, q, tn[perm], method="squad", converter=conv), args.repeat)

    for method, ours, name, theirs, err in rows:
        print(
            f"{method:6s} rotcli {ours * 1e3:8.1f} ms   {name:24s} {theirs * 1e3:8.1f} ms   "
            f"ratio {theirs / ours:6.1f}x   max angle difference {err:.1e} rad"
        )
    print(f"squad  rotcli, output times shuffled: {shuffled * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
