"""The markdown report (docs/benchmarks.md) and the throughput plot."""

from __future__ import annotations

from pathlib import Path

PEERS = ("rotcli double", "rotcli single", "rotcli numpy", "scipy", "numpy-quaternion")


def _ms(x):
    return "-" if x is None else (f"{x * 1e3:.2f}" if x < 0.1 else f"{x * 1e3:.0f}")


def gbps(row, peer="rotcli double"):
    itemsize = 4 if peer.endswith("single") else 8
    nbytes = row["n"] * ((row["in_cols"] + row["out_cols"]) * itemsize + 1)
    return nbytes / row[peer] / 1e9


def bars(row, bw):
    """(issue-2 bar met, issue-5 bar met, text) for one row (double, OpenCL)."""
    ours, sc = row.get("rotcli double"), row["scipy"]
    if ours is None:
        return None, None, "no OpenCL"
    ratio = sc / ours
    need2 = 3.0 if sc > 0.020 else 1.0
    ok2 = ratio >= need2
    if row["kind"] == "memory":
        frac = gbps(row) / (bw / 1e9) if bw else 0.0
        ok5 = frac >= 0.5
        t5 = f"{frac:.0%} of copy"
    else:
        ok5 = ratio >= 10
        t5 = f"{ratio:.1f}x scipy (>=10x)"
    return ok2, ok5, t5


def markdown(rows, res, e2e, bw, machine, device, sizes, elapsed, quick=False, copies=None, frames=None):
    L = ["# rotcli benchmarks", ""]
    if quick:
        L += ["*Quick mode (`--quick`): small sizes, numbers not meaningful.*", ""]
    L += [f"- Machine: {machine}", f"- Device: {device}",
          f"- Memory-copy bandwidth (read + write, zero-copy host buffers, the best of "
          f"the copies measured): " + (f"**{bw / 1e9:.1f} GB/s**" if bw else "n/a")
          + (" (" + ", ".join(f"{k} {v / 1e9:.1f}" for k, v in copies.items()) + " GB/s)"
             if copies else ""),
          f"- Whole run: {elapsed:.0f} s.  Command: `python -m benchmarks.run`" + (" --quick" if quick else ""),
          "- What was tuned, measured and left: [performance.md](performance.md).",
          "- Times: median wall-clock milliseconds, in-process, warm (kernels built, output "
          "buffers reused), same input arrays for every peer; for calls under 0.1 s, the "
          "better of two medians taken seconds apart, for every peer alike. 'scipy+np' marks families "
          "scipy lacks, measured as the shortest NumPy glue around scipy. Single precision is "
          "timed on float32 input.",
          "- Bars (double, OpenCL, N >= 1e6): issue 2 = at least 3x scipy where scipy takes over "
          "20 ms, else at least as fast; issue 5 = memory-bound families at >= 50% of the copy "
          "bandwidth (GB/s counts input + output + the 1-byte status per row), Euler/axis-angle "
          "families >= 10x scipy.", ""]
    for n in sizes:
        sel = [r for r in rows if r["n"] == n]
        if not sel:
            continue
        L += [f"## N = {n:,d}", "",
              "| family | rotcli double | rotcli single | NumPy ref | scipy | numpy-quaternion | "
              "scipy / rotcli double | GB/s (double) | issue 2 | issue 5 |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---|---|"]
        for r in sel:
            ours = r.get("rotcli double")
            ratio = f"{r['scipy'] / ours:.1f}x" if ours else "-"
            ok2, ok5, t5 = bars(r, bw)
            show = n >= 10**6 and ours is not None
            b2 = ("met" if ok2 else "**missed**") if show else ""
            b5 = (("met" if ok5 else "**missed**") + f" ({t5})") if show else ""
            sc = _ms(r["scipy"]) + (" (scipy+np)" if r["glue"] else "")
            L.append(f"| {r['family']} | {_ms(ours)} | {_ms(r.get('rotcli single'))} | {_ms(r['rotcli numpy'])} | "
                     f"{sc} | {_ms(r.get('numpy-quaternion'))} | {ratio} | "
                     f"{gbps(r) if ours else 0:.1f} | {b2} | {b5} |")
        L.append("")
    if res:
        L += ["## Resampling (slerp, squad)", "",
              "Through `benchmarks/bench_resample.py`: N output samples (sorted) over N/10 keys.", "",
              "| method | N | keys | rotcli double (ms) | peer | peer (ms) | ratio |", "|---|---:|---:|---:|---|---:|---:|"]
        for r in res:
            L.append(f"| {r['method']} | {r['n']:,d} | {r['keys']:,d} | {_ms(r['rotcli'])} | {r['peer']} | "
                     f"{_ms(r['peer_s'])} | {r['peer_s'] / r['rotcli']:.1f}x |")
        L.append("")
    if frames:
        L += frames
    if e2e:
        L += e2e
    return "\n".join(L) + "\n"


def plot(rows, res, path: Path):
    """Throughput (rotations per second) against N per peer, one panel per family."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    fams = list(dict.fromkeys(r["family"] for r in rows))
    panels = fams + (["slerp", "squad"] if res else [])
    cols = 5
    nrow = -(-len(panels) // cols)
    fig, axes = plt.subplots(nrow, cols, figsize=(3.2 * cols, 2.6 * nrow), squeeze=False)
    for ax, name in zip(axes.flat, panels):
        if name in fams:
            sel = [r for r in rows if r["family"] == name]
            for peer in PEERS:
                pts = [(r["n"], r["n"] / r[peer]) for r in sel if peer in r]
                if pts:
                    ax.loglog(*zip(*pts), marker="o", label=peer)
        else:
            sel = [r for r in res if r["method"] == name]
            if sel:
                ax.loglog([r["n"] for r in sel], [r["n"] / r["rotcli"] for r in sel], marker="o", label="rotcli double")
                ax.loglog([r["n"] for r in sel], [r["n"] / r["peer_s"] for r in sel], marker="o", label=sel[0]["peer"])
        ax.set_title(name, fontsize=9)
        ax.tick_params(labelsize=7)
        ax.grid(True, which="major", alpha=0.3)
    for ax in list(axes.flat)[len(panels):]:
        ax.axis("off")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower right", fontsize=8)
    fig.supxlabel("N (rotations)")
    fig.supylabel("rotations per second")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
