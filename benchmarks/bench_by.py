"""resample --by with many small tracks: the work must be linear in the number of tracks.

Each track has 2 keys 0.1 s apart, resampled at 100 Hz (11 output rows), interleaved
(row i belongs to track i % n), through ``rotcli.resample_table`` on the default device.
Prints the time for each track count and the ratio of the largest to the one 10x smaller
(linear work: about 10x; issue 12 asks for under 10x from 1e4 to 1e5 tracks, which a
fixed cost per call makes possible).

    python -m benchmarks.bench_by [--tracks 10000 100000] [--device numpy]
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def table_of(n_tracks: int):
    import pyarrow as pa

    rng = np.random.default_rng(1)
    n = 2 * n_tracks
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    track = np.tile(np.arange(n_tracks), 2)
    t = np.repeat([0.0, 0.1], n_tracks)
    cols = {"track": pa.array([f"s{k}" for k in track]), "t": t,
            "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2], "qz": q[:, 3], "v": rng.normal(size=n)}
    return pa.table(cols)


def time_one(n_tracks: int, conv) -> float:
    import rotcli

    table = table_of(n_tracks)
    t0 = time.perf_counter()
    out = rotcli.resample_table(table, "t", rate=100, by="track", converter=conv,
                                groups=[(["qw", "qx", "qy", "qz"], "quat")], method="slerp")
    dt = time.perf_counter() - t0
    assert out.num_rows == 11 * n_tracks, out.num_rows
    return dt


def measure(tracks, device=None, log=print) -> dict:
    """{track count: seconds} on one warm Converter, plus the device label under 'device'."""
    from rotcli.conversion.arrays import Converter

    conv = Converter(device, "double")
    time_one(100, conv)  # warm: kernels built
    times = {"device": conv.device_label}
    for n in tracks:
        times[n] = time_one(n, conv)
        log(f"{n:>8} tracks of 2 keys: {times[n]:8.2f} s  ({times[n] / n * 1e6:.0f} us a track)")
    return times


def markdown(times: dict) -> str:
    """The report's section: one row per track count and the ratio to the count 10x smaller."""
    counts = sorted(k for k in times if isinstance(k, int))
    lines = ["", "## resample --by with many tracks", "",
             "`benchmarks/bench_by.py`: tracks of 2 keys 0.1 s apart, interleaved, resampled at 100 Hz "
             f"(11 rows a track, slerp) through `rotcli.resample_table` on {times['device']}. "
             "Linear work gives a ratio of about 10 for 10x the tracks (issue 12: under 10x from 1e4 to 1e5).", "",
             "| tracks | seconds | per track (us) | ratio to 10x fewer |", "|---:|---:|---:|---:|"]
    for n in counts:
        ratio = f"{times[n] / times[n // 10]:.1f}x" if n // 10 in times else "-"
        lines.append(f"| {n:,} | {times[n]:.2f} | {times[n] / n * 1e6:.0f} | {ratio} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tracks", type=int, nargs="+", default=[10_000, 100_000])
    ap.add_argument("--device", default=None)
    args = ap.parse_args(argv)
    times = measure(args.tracks, args.device)
    print(f"device: {times['device']}")
    print(markdown(times))


if __name__ == "__main__":
    main()
