"""Small datasets for the tests of rotcli.datasets (many files, partitions, split tracks)."""

from __future__ import annotations

import os

import numpy as np


def quats(n: int, rng) -> np.ndarray:
    """A smooth random track of n unit quaternions (w, x, y, z)."""
    steps = rng.normal(scale=0.05, size=(n, 4))
    q = np.cumsum(steps, axis=0) + np.array([1.0, 0.2, -0.3, 0.1])
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def track_rows(n: int, seed: int, t0: float = 0.0, extra: dict | None = None) -> list[list[str]]:
    rng = np.random.default_rng(seed)
    t = t0 + np.cumsum(rng.uniform(0.008, 0.012, size=n))
    q = quats(n, rng)
    frame = np.arange(n) + int(t0 * 1000)
    rows = []
    for i in range(n):
        row = [repr(float(t[i])), str(int(frame[i]))] + [repr(float(v)) for v in q[i]]
        rows.append(row)
    return rows


HEADER = ["t", "frame", "qw", "qx", "qy", "qz"]


def write_csv(path, header, rows) -> str:
    os.makedirs(os.path.dirname(str(path)) or ".", exist_ok=True)
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join(r) + "\n")
    return str(path)


def archive(root, n_files: int = 3, rows: int = 200) -> list[str]:
    """root/take_00.csv, root/sub/take_01.csv, ...: a small capture archive of CSV files."""
    paths = []
    for i in range(n_files):
        sub = "" if i % 2 == 0 else "sub"
        paths.append(write_csv(os.path.join(str(root), sub, f"take_{i:02d}.csv"), HEADER,
                               track_rows(rows, seed=i)))
    return paths


def split_tracks(root, subjects=("S1", "S2"), trials=(1, 2), rows: int = 120):
    """A hive dataset root/subject=S*/part-{0,1}.csv whose (subject, trial) tracks are each cut
    in two, one half in each file, with the trials interleaved.  Returns (paths, all_rows):
    all_rows = the rows of every file in file order, with the subject column last."""
    paths, all_rows = [], []
    for si, s in enumerate(subjects):
        halves = {tr: track_rows(rows, seed=10 * si + tr) for tr in trials}
        for part in (0, 1):
            file_rows = []
            for i in range(rows // 2):
                for tr in trials:
                    r = halves[tr][part * (rows // 2) + i]
                    file_rows.append([r[0], str(tr)] + r[1:])
            p = write_csv(os.path.join(str(root), f"subject={s}", f"part-{part}.csv"),
                          ["t", "trial"] + HEADER[1:], file_rows)
            paths.append(p)
            all_rows += [r + [s] for r in file_rows]
    return paths, all_rows
