"""Integration speed (issue 24): rotcli.integrate against numpy-quaternion's
integrate_angular_velocity on the same 1e6 gyro samples, and angular_velocity's cost;
``--processes``: ``rotcli convert --angvel body`` against the plain convert of the same
1e6-row CSV, and ``rotcli integrate`` of a 1e6-row gyro CSV, as whole processes in
alternating pairs (:func:`issue24_cases`, also run by benchmarks/process.py).

rotcli (warm: context and program built; the call timed end to end through
``rotcli.integrate``: validation, step vectors, the block-scan kernel) against
numpy-quaternion (which integrates its spline of the samples with scipy's ODE solver:
slow, so it is timed once, on the same input).  Prints medians, the ratio, and the angle
between the two results (the issue asks for at least 20x; run on a quiet machine only).

    python benchmarks/bench_rates.py [--samples 1000000] [--device 0:0] [--method midpoint]
    python benchmarks/bench_rates.py --processes [--rows 1000000] [--pairs 5]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from benchmarks.timing import median_time  # noqa: E402


def issue24_cases(d, csv, n_pairs: int, log=print) -> list[str]:
    """Issue 24's process rows: ``convert --angvel body`` / plain convert of ``csv`` (t, qw..qz;
    the issue asks for at most 1.2x), and ``rotcli integrate`` of its rates (written first)."""
    from benchmarks.process import PY, pairs

    base = [PY, "-m", "rotcli", "convert", csv, "--from", "quat", "-c", "qw,qx,qy,qz", "--to", "matrix", "-q",
            "--overwrite"]
    plain = base + ["-o", d / "plain.csv"]
    rates = base + ["-o", d / "rates.csv", "--angvel", "body", "--time", "t"]
    a, b, r = pairs(rates, plain, n_pairs)
    log(f"convert --angvel body: {a:.3f} s, plain convert {b:.3f} s, ratio {r:.2f}")
    gyro = d / "gyro.csv"
    import subprocess

    subprocess.run([PY, "-m", "rotcli", "convert", csv, "--from", "quat", "-c", "qw,qx,qy,qz", "--to", "quat",
                    "-q", "--overwrite", "--angvel", "body", "--time", "t", "--out-columns",
                    "qw,qx,qy,qz,gx,gy,gz", "-o", gyro], check=True)
    integ = [PY, "-m", "rotcli", "integrate", gyro, "-c", "gx,gy,gz", "--to", "quat", "--out-columns",
             "iw,ix,iy,iz", "-q", "--overwrite", "-o", d / "integrated.csv"]
    c, e, r2 = pairs(integ, plain, n_pairs)
    log(f"integrate: {c:.3f} s, plain convert {e:.3f} s, ratio {r2:.2f}")
    return ["", "| issue 24 case | rotcli (s) | against (s) | ratio | against |", "|---|---:|---:|---:|---|",
            f"| convert --angvel body | {a:.3f} | {b:.3f} | {r:.2f}x | the plain convert (target <= 1.2x) |",
            f"| integrate -c gx,gy,gz --to quat | {c:.3f} | {e:.3f} | {r2:.2f}x | the plain convert |", ""]


def processes(argv) -> int:
    import tempfile
    from pathlib import Path

    from benchmarks.process import write_inputs

    ap = argparse.ArgumentParser()
    ap.add_argument("--rows", type=int, default=1_000_000)
    ap.add_argument("--pairs", type=int, default=5)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="rotcli-rates-") as d:
        csv, _ = write_inputs(Path(d), args.rows, rate=200.0)
        print("\n".join(issue24_cases(Path(d), csv, args.pairs)))
    return 0


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if "--processes" in argv:
        return processes([a for a in argv if a != "--processes"])
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1_000_000)
    ap.add_argument("--device", default=None, help="as --device (default: the default OpenCL device)")
    ap.add_argument("--method", default="midpoint", choices=("zoh", "midpoint", "magnus4"))
    ap.add_argument("--skip-peer", action="store_true", help="do not run numpy-quaternion (minutes at 1e6)")
    args = ap.parse_args(argv)

    import rotcli
    from rotcli.conversion.arrays import Converter

    n = args.samples
    t = np.arange(n) * 0.005  # 200 Hz
    a, b = 0.9, 2.3  # the coning motion of tests/rates_oracle.py: closed-form body rate
    w = np.c_[b + 0 * t, a * np.sin(b * t), a * np.cos(b * t)]
    conv = Converter(args.device, "double")
    print(f"device: {conv.device_label}; {n} samples; method {args.method}")

    def run():
        return rotcli.integrate(t, w, method=args.method, converter=conv)

    q = run()
    t_rotcli = median_time(run, budget_s=2.0)
    print(f"rotcli.integrate: {t_rotcli * 1e3:.1f} ms")
    t_vel = median_time(lambda: rotcli.angular_velocity(t, q, converter=conv), budget_s=2.0)
    print(f"rotcli.angular_velocity of the result: {t_vel * 1e3:.1f} ms")
    if args.skip_peer:
        return 0
    import quaternion

    # the same samples, as numpy-quaternion's (t, v) form (its omega is the world-frame
    # rate, 2 q' q^-1): the world rate of rotcli's result, which it integrates back
    w_world = rotcli.angular_velocity(t, q, frame="world", converter=conv)
    t0 = time.perf_counter()
    _, r = quaternion.integrate_angular_velocity((t, w_world), t[0], t[-1], R0=quaternion.one)
    t_nq = time.perf_counter() - t0
    print(f"numpy-quaternion integrate_angular_velocity: {t_nq * 1e3:.1f} ms; ratio {t_nq / t_rotcli:.1f}x")
    last = quaternion.as_float_array(r[-1])
    d = min(1.0, abs(float(np.dot(last, q[-1]))))
    print(f"angle between the two final orientations: {2 * np.arccos(d):.2e} rad (for the record)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
