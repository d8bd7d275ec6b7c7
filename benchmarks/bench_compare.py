"""compare speed (issue 25): `rotcli compare --align-positions se3 --delta 1s` on a TUM pair
against evo_ape (-a) plus evo_rpe (-a, 1 s as 100 frames: evo has no delta in seconds) on
the same files, each a whole process, in alternating rounds (a machine that slows down
mid-run slows both sides), reported as medians and their ratio.

    python benchmarks/bench_compare.py [--rows 1000000] [--rounds 3] [--device DEV] [--keep DIR]

The pair: REF a smooth 100 Hz track with positions, EST REF with a rotation error of about
1 degree and a position error of 1 cm, timestamps the same (evo associates by timestamp),
written in TUM's layout with repr floats.  rotcli's pairs are all rows 1 s apart (its
default), evo's its default consecutive pairs: rotcli does the larger relative-error job.
Run it on a quiet machine only; docs/benchmarks.md says where the figures came from.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def write_pair(d: Path, rows: int, seed: int = 25) -> tuple[Path, Path]:
    from scipy.spatial.transform import Rotation as R

    rng = np.random.default_rng(seed)
    t = 1.6e9 + np.arange(rows) * 0.01
    s = np.arange(rows) * 0.01
    rr = R.from_rotvec(np.stack([0.8 * np.sin(0.3 * s), 0.5 * np.cos(0.21 * s), 0.3 * np.sin(0.05 * s)], 1))
    p = np.stack([np.sin(0.1 * s), np.cos(0.07 * s), 0.01 * s], 1)
    re = rr * R.from_rotvec(rng.normal(scale=np.radians(0.6), size=(rows, 3)))
    pe = p + rng.normal(scale=0.01, size=p.shape)
    paths = []
    for name, pos, rot in (("ref.txt", p, rr), ("est.txt", pe, re)):
        q = rot.as_quat()  # x, y, z, w: TUM's order
        a = np.hstack([t[:, None], pos, q])
        path = d / name
        np.savetxt(path, a, fmt=["%.4f"] + ["%.17g"] * 7, delimiter=" ")
        paths.append(path)
    return paths[0], paths[1]


def _evo(tool: str) -> str | None:
    return shutil.which(tool, path=os.path.dirname(sys.executable)) or shutil.which(tool)


def _time(cmd, env) -> float:
    t0 = time.perf_counter()
    subprocess.run([str(c) for c in cmd], check=True, capture_output=True, env=env, cwd=ROOT)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=1_000_000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--device", default=None, help="rotcli's --device (default: its default)")
    ap.add_argument("--keep", default=None, help="write the pair into this folder and keep it")
    args = ap.parse_args(argv)
    ape, rpe = _evo("evo_ape"), _evo("evo_rpe")
    tmp = None if args.keep else tempfile.TemporaryDirectory()
    d = Path(args.keep or tmp.name)
    d.mkdir(parents=True, exist_ok=True)
    ref, est = write_pair(d, args.rows)
    env = dict(os.environ, HOME=str(d), MPLBACKEND="Agg")
    ours = [sys.executable, "-m", "rotcli", "compare", f"{ref}:tum", f"{est}:tum", "--align-positions", "se3",
            "--delta", "1s", "-q"] + (["--device", args.device] if args.device else [])
    theirs = [] if ape is None else [
        [ape, "tum", ref, est, "-a", "--no_warnings"],
        [rpe, "tum", ref, est, "-a", "--delta", "100", "--delta_unit", "f", "--no_warnings"],
    ]
    t_ours, t_theirs = [], []
    for _ in range(args.rounds):
        t_ours.append(_time(ours, env))
        if theirs:
            t_theirs.append(sum(_time(c, env) for c in theirs))
    mo = statistics.median(t_ours)
    print(f"{args.rows:,} rows, {args.rounds} rounds (medians; load average {os.getloadavg()[0]:.2f} at the end)")
    print(f"rotcli compare --align-positions se3 --delta 1s : {mo:.2f} s")
    if t_theirs:
        mt = statistics.median(t_theirs)
        print(f"evo_ape -a + evo_rpe -a --delta 100 f          : {mt:.2f} s")
        print(f"ratio                                          : {mt / mo:.1f}x")
    else:
        print("evo is not installed: pip install evo (the test extra)")
    if tmp is not None:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
