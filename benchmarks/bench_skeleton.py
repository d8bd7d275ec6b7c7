"""Skeletons (issue 28, docs/skeleton.md): ``convert --global --positions --to quat`` of a
100-joint BVH against a plain ``convert --to quat`` of the same file (the issue's bound: at
most 3x), both through ``rotcli.convert_file`` into CSV, in-process.

    python -m benchmarks.bench_skeleton                 # 100 joints, 1e5 frames
    python -m benchmarks.bench_skeleton --quick         # 10 joints, 300 frames (smoke test)
    python -m benchmarks.bench_skeleton --device numpy  # the NumPy reference instead of the kernel

The two runs alternate, so a slow minute of a shared machine hits both alike; each figure is
the median of its repeats, the ratio that of the medians.  Measure on a quiet machine only.
"""

from __future__ import annotations

import argparse
import os
import tempfile

import numpy as np

from benchmarks.timing import alternate


def make_bvh(path: str, joints: int = 100, frames: int = 100_000, seed: int = 28) -> str:
    """A tree of ``joints`` joints (joint k's parent is (k - 1) // 3; ZXY channels, the root's
    three positions too) with an End Site on every leaf, random smooth angles."""
    rng = np.random.default_rng(seed)
    children = {k: [] for k in range(joints)}
    for k in range(1, joints):
        children[(k - 1) // 3].append(k)
    lines = ["HIERARCHY"]

    def node(k, depth):
        pad = "  " * depth
        lines.append(f"{pad}{'ROOT' if k == 0 else 'JOINT'} J{k}")
        lines.append(pad + "{")
        lines.append(f"{pad}  OFFSET {rng.uniform(-5, 5):.4f} {rng.uniform(2, 12):.4f} {rng.uniform(-5, 5):.4f}")
        chans = "6 Xposition Yposition Zposition" if k == 0 else "3"
        lines.append(f"{pad}  CHANNELS {chans} Zrotation Xrotation Yrotation")
        for c in children[k]:
            node(c, depth + 1)
        if not children[k]:
            lines.extend([f"{pad}  End Site", f"{pad}  {{", f"{pad}    OFFSET 0.0 3.0 0.0", f"{pad}  }}"])
        lines.append(pad + "}")

    node(0, 0)
    nch = 3 + 3 * joints
    with open(path, "w") as f:
        f.write("\n".join(lines) + f"\nMOTION\nFrames: {frames}\nFrame Time: 0.008333\n")
        step = 10_000
        start = rng.uniform(-90, 90, size=nch)
        for s in range(0, frames, step):
            m = min(step, frames - s)
            vals = start + np.cumsum(rng.normal(0, 0.5, size=(m, nch)), axis=0)
            start = vals[-1]
            np.savetxt(f, vals, fmt="%.4f")
    return path


def bench(joints, frames, device=None, repeat=3, log=print):
    import rotcli
    from rotcli.io import WriteOptions
    from rotcli.skeleton.options import SkeletonOptions

    with tempfile.TemporaryDirectory(prefix="rotcli-bench-skel-") as d:
        bvh = make_bvh(os.path.join(d, "big.bvh"), joints, frames)
        plain = rotcli.ConvertJob(to_spec="quat", device=device, quiet=True,
                                  write=WriteOptions(overwrite=True))
        world = rotcli.ConvertJob(to_spec="quat", device=device, quiet=True,
                                  write=WriteOptions(overwrite=True),
                                  skeleton=SkeletonOptions(world=True, positions=True))
        out = os.path.join(d, "out.csv")
        t_plain, t_world = alternate([lambda: rotcli.convert_file(bvh, out, plain),
                                         lambda: rotcli.convert_file(bvh, out, world)], repeat)
    row = {"joints": joints, "frames": frames, "plain": t_plain, "world": t_world}
    log(f"skeleton {joints} joints x {frames:,d} frames: plain convert {t_plain:.2f} s, --global --positions "
        f"{t_world:.2f} s, x{t_world / t_plain:.2f} (bound: 3x)")
    return row


def markdown(device, row):
    return ["## Skeletons (--global --positions)", "",
            f"`python -m benchmarks.bench_skeleton` on {device}: `convert --global --positions --to quat` of a "
            f"{row['joints']}-joint BVH of {row['frames']:,d} frames into CSV against a plain `convert --to quat` "
            "of the same file (calls alternated, medians).", "",
            "| joints | frames | plain (s) | --global --positions (s) | ratio |", "|---:|---:|---:|---:|---:|",
            f"| {row['joints']} | {row['frames']:,d} | {row['plain']:.2f} | {row['world']:.2f} | "
            f"{row['world'] / row['plain']:.2f}x |", ""]


def run(quick=False, device=None, log=print):
    row = bench(10, 300, device, 1, log) if quick else bench(100, 100_000, device, 3, log)
    return markdown(device or "the default device", row)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--device", default=None)
    args = ap.parse_args(argv)
    print("\n".join(run(args.quick, args.device)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
