"""Frames (docs/frames.md): what --pre/--post (and --axes, --invert: the same 4x4 product
in the kernel) and --relative-to cost against plain convert.

    python -m benchmarks.bench_frames            # 1e6 and 1e7 rows
    python -m benchmarks.bench_frames --quick    # tiny sizes (smoke test)

Plain and framed calls alternate, so a slow minute of the (shared) machine hits both
alike; each figure is the median of its repeats, and the ratio is of the two medians.
"""

from __future__ import annotations

import argparse

import numpy as np

from benchmarks.timing import alternate

FAMILIES = [("quat", "quat:xyzw"), ("quat", "matrix"), ("matrix", "quat"), ("rotvec", "quat"),
            ("quat", "euler:ZYX")]
PRE = ["euler:XYZ:deg=90,0,30"]
POST = ["rotvec=0.1,-0.2,0.3"]


def bench(sizes, log=print):
    """Rows: dicts (what, n, plain s, framed s)."""
    import pyarrow as pa
    from scipy.spatial.transform import Rotation

    from rotcli.conversion.arrays import Converter
    from rotcli.engine.convert import alloc_out
    from rotcli.frames import Frame
    from rotcli.reference.convert import from_quat
    from rotcli.specs import parse_spec
    from rotcli.conversion.tables import convert_table

    conv = Converter(None, "double")
    frame = Frame.build(pre=PRE, post=POST)
    rows = []
    for n in sizes:
        q = Rotation.random(n, random_state=0).as_quat(scalar_first=True)
        repeat = 15 if n <= 10**6 else 7
        for s, d in FAMILIES:
            src, dst = parse_spec(s), parse_spec(d)
            a = np.ascontiguousarray(from_quat(q, src)[0])
            out = alloc_out(a, dst.ncols, conv.dtype)
            st = np.empty(n, np.uint8)
            plain, framed = alternate([
                lambda: conv.convert_array(a, src, dst, out=out, status=st),
                lambda: conv.convert_array(a, src, dst, out=out, status=st, frame=frame),
            ], repeat)
            rows.append({"what": f"{s} -> {d}, --pre/--post", "n": n, "plain": plain, "framed": framed})
            log(f"frames {rows[-1]['what']:38s} n={n:>10,d}  plain {plain * 1e3:8.2f} ms  "
                f"framed {framed * 1e3:8.2f} ms  x{framed / plain:.2f}")
            del a, out
        # two groups of a table, the second written relative to the first
        q2 = Rotation.random(n, random_state=1).as_quat(scalar_first=True)
        cols = {f"a_q{c}": q[:, j] for j, c in enumerate("wxyz")}
        cols.update({f"b_q{c}": q2[:, j] for j, c in enumerate("wxyz")})
        table = pa.table(cols)
        plain, framed = alternate([
            lambda: convert_table(table, to="euler:ZYX", converter=conv),
            lambda: convert_table(table, to="euler:ZYX", converter=conv, relative_to="a"),
        ], max(3, repeat // 2))
        rows.append({"what": "table of 2 quat groups -> euler:ZYX, --relative-to", "n": n, "plain": plain,
                     "framed": framed})
        log(f"frames {rows[-1]['what']:38s} n={n:>10,d}  plain {plain * 1e3:8.2f} ms  "
            f"relative {framed * 1e3:8.2f} ms  x{framed / plain:.2f}")
        del table, cols
    return conv.device_label, rows


def markdown(device, rows):
    L = ["## Frames (--pre/--post, --relative-to)", "",
         f"`python -m benchmarks.bench_frames` on {device}, double precision: plain convert against the "
         f"same call with `--pre {PRE[0]} --post {POST[0]}` (one 4x4 product in the same kernel pass; "
         "`--axes` and `--invert` are the same product), calls alternated, medians in ms.  The last row "
         "of each size converts a table of two quaternion groups, plain and with `--relative-to` the "
         "first (pass 1 to quaternions, pass 2 reads both groups' quaternions and does the product and the "
         "output conversion).", "",
         "| conversion | N | plain (ms) | with frame (ms) | ratio |", "|---|---:|---:|---:|---:|"]
    for r in rows:
        L.append(f"| {r['what']} | {r['n']:,d} | {r['plain'] * 1e3:.2f} | {r['framed'] * 1e3:.2f} | "
                 f"{r['framed'] / r['plain']:.2f}x |")
    L.append("")
    return L


def run(quick=False, log=print):
    device, rows = bench((2_000,) if quick else (1_000_000, 10_000_000), log)
    return markdown(device, rows)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    print("\n".join(run(args.quick)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
