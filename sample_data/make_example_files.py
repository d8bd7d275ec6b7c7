"""Generate the small files the README's examples run on (issue 33), next to this script.

Made-up motion, seeded, so the files are the same on every run (covered by rotcli's own
licence)::

    python sample_data/make_example_files.py

- ``poses.csv``: ``t,qx,qy,qz,qw`` (scalar last), 50 Hz from 0 to 5 s.
- ``imu.csv``: ``t,qw,qx,qy,qz,roll,pitch,yaw`` at 50 Hz from 0 to 12 s; roll, pitch, yaw
  are the extrinsic xyz Euler angles (radians) of the same rotation, R = Rz(yaw) Ry(pitch) Rx(roll).
- ``trials.csv``: ``subject,trial,t,qw,qx,qy,qz``: two subjects with two trials each at
  about 100 Hz, trial 2 of subject s02 with a 0.25 s gap (for ``--max-gap``).
- ``euroc.csv``: a EuRoC ground-truth excerpt layout (``#timestamp [ns]``, positions,
  ``q_RS_w..z``), 200 Hz with jitter in integer ns, 1 s.
- ``fleet/robot=rN/run=M/part-0.parquet``: a Hive-partitioned dataset of ``t,qw,qx,qy,qz``,
  four runs of two robots.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from make_sample_data import qmul, quat_from_rotvec

HERE = Path(__file__).resolve().parent


def _track(rng, t, scale=1.0):
    f = rng.uniform(0.2, 0.6, 3)
    phase = rng.uniform(0, 2 * np.pi, 3)
    wob = scale * np.array([0.5, 0.8, 0.3]) * np.sin(2 * np.pi * f * t[:, None] + phase)
    heading = np.column_stack([np.zeros_like(t), np.zeros_like(t), 0.6 * t])
    q = qmul(quat_from_rotvec(heading), quat_from_rotvec(wob))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _axis_quat(axis, angle):
    v = np.zeros((angle.shape[0], 3))
    v[:, axis] = angle
    return quat_from_rotvec(v)


def _write_csv(path, header, cols, fmt):
    lines = [",".join(header)]
    for row in zip(*cols):
        lines.append(",".join(f(v) for f, v in zip(fmt, row)))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _g(digits):
    return lambda v: f"{v:.{digits}f}"


def poses(rng):
    t = np.round(np.arange(251) / 50.0, 6)
    q = _track(rng, t)
    _write_csv(HERE / "poses.csv", ["t", "qx", "qy", "qz", "qw"], [t, *q[:, [1, 2, 3, 0]].T],
               [_g(2)] + [_g(9)] * 4)


def imu(rng):
    t = np.round(np.arange(601) / 50.0, 6)
    roll = 0.3 * np.sin(2 * np.pi * 0.4 * t)
    pitch = 0.2 * np.sin(2 * np.pi * 0.25 * t + 1.0)
    yaw = np.angle(np.exp(1j * (0.5 * t + 0.2)))  # wraps at +-pi near t = 5.9 s
    roll, pitch, yaw = (np.round(a, 9) for a in (roll, pitch, yaw))
    q = qmul(qmul(_axis_quat(2, yaw), _axis_quat(1, pitch)), _axis_quat(0, roll))
    _write_csv(HERE / "imu.csv", ["t", "qw", "qx", "qy", "qz", "roll", "pitch", "yaw"],
               [t, *q.T, roll, pitch, yaw], [_g(2)] + [_g(12)] * 4 + [_g(9)] * 3)


def trials(rng):
    rows = []
    for subject in ("s01", "s02"):
        for trial in (1, 2):
            n = 150
            t = np.arange(n) / 100.0 + rng.uniform(-2e-4, 2e-4, n)
            t[0] = 0.0
            if (subject, trial) == ("s02", 2):
                t[80:] += 0.25  # the sensor dropped out for a quarter of a second
            q = _track(rng, t, 0.7)
            rows += [(subject, trial, ti, *qi) for ti, qi in zip(t, q)]
    cols = list(zip(*rows))
    _write_csv(HERE / "trials.csv", ["subject", "trial", "t", "qw", "qx", "qy", "qz"], cols,
               [str, str, _g(5)] + [_g(9)] * 4)


def euroc(rng):
    n = 201
    ns = 1403715523912143104 + np.arange(n, dtype=np.int64) * 5_000_000
    ns += rng.integers(-256, 257, n)
    t = (ns - ns[0]) / 1e9
    q = _track(rng, t)
    q[q[:, 0] < 0] *= -1
    p = np.column_stack([0.9 + 0.3 * t, -1.2 + 0.1 * np.sin(t), 1.1 + 0.05 * t])
    header = ["#timestamp [ns]", "p_RS_R_x [m]", "p_RS_R_y [m]", "p_RS_R_z [m]",
              "q_RS_w []", "q_RS_x []", "q_RS_y []", "q_RS_z []"]
    _write_csv(HERE / "euroc.csv", header, [ns, *p.T, *q.T], [str] + [_g(6)] * 3 + [_g(6)] * 4)


def fleet(rng):
    import pyarrow as pa
    import pyarrow.parquet as pq

    for robot in ("r1", "r2"):
        for run in (1, 2):
            t = np.arange(120) / 60.0
            q = _track(rng, t)
            folder = HERE / "fleet" / f"robot={robot}" / f"run={run}"
            folder.mkdir(parents=True, exist_ok=True)
            table = pa.table({"t": np.round(t, 6), **{f"q{c}": np.round(q[:, i], 9) for i, c in enumerate("wxyz")}})
            pq.write_table(table, folder / "part-0.parquet")


def main():
    rng = np.random.default_rng(33)
    for make in (poses, imu, trials, euroc, fleet):
        make(rng)
    print(f"wrote poses.csv, imu.csv, trials.csv, euroc.csv and fleet/ to {HERE}")


if __name__ == "__main__":
    main()
