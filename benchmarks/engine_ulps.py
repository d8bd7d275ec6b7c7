"""How far the two engines' outputs differ: OpenCL (default device, double) against the
NumPy reference, for every ordered pair of the 59 specs on random rotations (issue 30).

    python -m benchmarks.engine_ulps              # 2,000 rotations a pair, a table per kind pair
    python -m benchmarks.engine_ulps --csv F      # also every pair's figures into F

Per pair: the share of output values that are bit-identical, and the largest distance in
ulps, counted as the number of float64 values between the two results (so 0.0 against 1e-17
is many ulps: such values are reported apart, as an absolute difference, below ``--tiny``).
No timing: this is about accuracy only.
"""

from __future__ import annotations

import argparse
import csv
import sys

import numpy as np


def ulp_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The number of float64 values between a and b (0 when bit-identical, NaN where either
    is NaN), exact in int64 where a and b have the same sign."""
    def ordered(x):
        i = np.ascontiguousarray(x, dtype=np.float64).view(np.int64)
        return np.where(i < 0, np.int64(-(2**63)) - i, i)  # monotone: -0.0 and 0.0 both 0

    ia, ib = ordered(a), ordered(b)
    same = (ia >= 0) == (ib >= 0)
    d = np.where(same, np.abs(np.where(same, ia - ib, 0)).astype(np.float64),
                 np.abs(ia.astype(np.float64)) + np.abs(ib.astype(np.float64)))
    return np.where(np.isnan(a) | np.isnan(b), np.nan, d)


def family(spec) -> str:
    if spec.kind == "euler":
        return "euler:deg" if spec.degrees else "euler"
    if spec.kind in ("axisangle", "rotvec") and spec.degrees:
        return spec.kind + ":deg"
    return spec.kind if spec.kind in ("quat", "matrix") else spec.kind


def measure(n: int, seed: int, tiny: float):
    from scipy.spatial.transform import Rotation

    from rotcli.conversion.arrays import Converter
    from rotcli.engine.device import list_devices
    from rotcli.specs import all_specs

    sys.path.insert(0, "tests")
    import oracle

    if not list_devices():
        raise SystemExit("no OpenCL device: nothing to compare")
    cl, ref = Converter(None, "double"), Converter("numpy", "double")
    if cl.precision != "double":
        raise SystemExit(f"{cl.device_label} has no fp64")
    rot = Rotation.random(n, random_state=seed)
    specs = all_specs()
    rows = []
    for s in specs:
        a = np.ascontiguousarray(oracle.to_values(s, rot))
        for d in specs:
            x = cl.convert_array(a, s, d).values.astype(np.float64)
            y = ref.convert_array(a, s, d).values.astype(np.float64)
            ok = ~(np.isnan(x) | np.isnan(y))
            big = ok & (np.maximum(np.abs(x), np.abs(y)) >= tiny)
            u = ulp_distance(x[big], y[big])
            rows.append(dict(src=s.text, dst=d.text, sf=family(s), df=family(d), values=int(ok.sum()),
                             identical=int(np.sum(x[ok].view(np.int64) == y[ok].view(np.int64))),
                             max_ulps=float(u.max()) if u.size else 0.0,
                             p99_ulps=float(np.percentile(u, 99)) if u.size else 0.0,
                             max_abs_eps=float(np.max(np.abs(x[ok] - y[ok]), initial=0.0) / np.finfo(float).eps),
                             tiny_abs=float(np.max(np.abs(x[ok & ~big] - y[ok & ~big]), initial=0.0))))
    return cl.device_label, rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("-n", type=int, default=2000)
    p.add_argument("--seed", type=int, default=30)
    p.add_argument("--tiny", type=float, default=1e-3, help="values below this are compared as an absolute difference")
    p.add_argument("--csv", default=None)
    args = p.parse_args(argv)
    label, rows = measure(args.n, args.seed, args.tiny)
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    fams = list(dict.fromkeys(r["sf"] for r in rows))
    print(f"OpenCL {label} (double) against the NumPy reference, {args.n} random rotations a pair\n")
    for title, key in ((f"largest difference in ulps of the value itself (values of magnitude >= {args.tiny:g}), "
                        "and the share of values that are bit-identical", "max_ulps"),
                       ("largest absolute difference in units of 2.2e-16 (the ulp of 1.0)", "max_abs_eps")):
        print(title + ":\n")
        print("| from \\ to | " + " | ".join(fams) + " |")
        print("|---" * (len(fams) + 1) + "|")
        for sf in fams:
            cells = []
            for df in fams:
                sel = [r for r in rows if r["sf"] == sf and r["df"] == df]
                same = sum(r["identical"] for r in sel) / max(1, sum(r["values"] for r in sel))
                cell = f"{max(r[key] for r in sel):.0f}"
                cells.append(cell + (f" ({100 * same:.0f}%)" if key == "max_ulps" else ""))
            print(f"| {sf} | " + " | ".join(cells) + " |")
        print()
    worst = max(rows, key=lambda r: r["max_ulps"])
    print(f"\nworst pair: {worst['src']} -> {worst['dst']}: {worst['max_ulps']:.0f} ulps "
          f"(99th percentile {worst['p99_ulps']:.0f}); identical values overall "
          f"{100 * sum(r['identical'] for r in rows) / sum(r['values'] for r in rows):.1f}%; "
          f"largest absolute difference below {args.tiny:g}: {max(r['tiny_abs'] for r in rows):.3g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
