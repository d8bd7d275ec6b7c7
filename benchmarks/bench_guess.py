"""guess against convert (issue 26): `rotcli guess FILE -c ... --gyro ...` against `rotcli
convert FILE --from ... --to quat` on the same CSV of N rows (quaternions scalar last, a
body-frame gyro), each as a process, in alternating pairs; prints the medians and the ratio
(the issue asks for at most 3x; run on a quiet machine only).  `--euler` writes the track
as ZYX Euler angles in degrees instead (50 distinct candidates instead of 4).

    python benchmarks/bench_guess.py [--rows 1000000] [--pairs 3] [--euler] [--estimate-offset]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def write_file(path: str, n: int, euler: bool) -> list:
    import pandas as pd
    from scipy.spatial.transform import Rotation

    t = np.arange(n) * 0.01
    rv = np.stack([np.sin(1.3 * t), np.sin(0.7 * t + 1), 0.8 * np.sin(1.9 * t + 2)], axis=1)
    r = Rotation.from_rotvec(rv)
    w = (r[:-1].inv() * r[1:]).as_rotvec() / 0.01
    g = np.vstack([w, w[-1:]]) + np.random.default_rng(0).normal(0, 0.01, (n, 3))
    cols = {"time": t, "gx": g[:, 0], "gy": g[:, 1], "gz": g[:, 2]}
    if euler:
        e = r.as_euler("ZYX", degrees=True)
        cols.update(yaw=e[:, 0], pitch=e[:, 1], roll=e[:, 2])
        rot = ["yaw", "pitch", "roll"]
    else:
        q = r.as_quat()
        cols.update(qx=q[:, 0], qy=q[:, 1], qz=q[:, 2], qw=q[:, 3])
        rot = ["qx", "qy", "qz", "qw"]
    pd.DataFrame(cols).to_csv(path, index=False)
    return rot


def timed(cmd) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
    return time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=1_000_000)
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--euler", action="store_true")
    ap.add_argument("--estimate-offset", action="store_true")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "imu.csv")
        rot = write_file(path, args.rows, args.euler)
        spec = "euler:ZYX:deg" if args.euler else "quat:xyzw"
        py = [sys.executable, "-m", "rotcli"]
        guess = py + ["guess", path, "-c", ",".join(rot), "--gyro", "gx,gy,gz", "-q"] + \
            (["--estimate-offset"] if args.estimate_offset else [])
        convert = py + ["convert", path, "-c", ",".join(rot), "--from", spec, "--to", "quat", "-q",
                        "-o", os.path.join(tmp, "out.csv")]
        g, c = [], []
        for _ in range(args.pairs):
            c.append(timed(convert + ["--overwrite"]))
            g.append(timed(guess))
        gm, cm = float(np.median(g)), float(np.median(c))
        print(f"{args.rows} rows, {spec}: guess {gm:.2f} s, convert {cm:.2f} s, ratio {gm / cm:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
