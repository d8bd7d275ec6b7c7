"""Shared inputs of the tests/test_clean_*.py files: random tracks and the real clean tracks."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

HERE = Path(__file__).resolve().parent
REAL = Path(os.environ.get("ROTCLI_REALDATA", HERE.parents[1] / "shared" / "realdata"))


def wander(n, rng, step=0.05, flips=0.3):
    """A random-walk track (n, 4) wxyz with random sign flips."""
    q = Rotation.from_rotvec(np.cumsum(rng.normal(0, step, (n, 3)), axis=0)).as_quat(scalar_first=True)
    q[rng.random(n) < flips] *= -1
    return q


def angle_between(a, b):
    """Rotation angle (rad) between rows of two wxyz arrays, through scipy."""
    return (Rotation.from_quat(a, scalar_first=True).inv() * Rotation.from_quat(b, scalar_first=True)).magnitude()


def opensense_tracks():
    """The in-repo OpenSense excerpt: {imu: (times, (n, 4) wxyz)} (100 Hz, 100 rows, 8 IMUs)."""
    lines = (HERE / "data" / "opensense_quaternions_excerpt.sto").read_text().splitlines()
    i = lines.index("endheader")
    names = lines[i + 1].split("\t")[1:]
    rows = [ln.split("\t") for ln in lines[i + 2:] if ln.strip()]
    t = np.array([float(r[0]) for r in rows])
    return {nm: (t, np.array([[float(v) for v in r[k + 1].split(",")] for r in rows])) for k, nm in enumerate(names)}


def real_tracks():
    """{name: (times s, wxyz, DEG_PER_S limit)} of the clean real tracks of ../shared/realdata
    (skips when it is absent).  The limits are above each track's fastest real step
    (measured: EuRoC 43, TUM 98, iOS fall 876 deg/s)."""
    if not REAL.is_dir():
        pytest.skip(f"{REAL} is absent")
    import pandas as pd

    e = pd.read_csv(REAL / "euroc_V102_groundtruth_first2000.csv")
    tum = np.loadtxt(REAL / "tum_freiburg1_xyz-groundtruth.txt")
    s = pd.read_csv(REAL / "sensorlogger_ios_fall_Orientation_first3000.csv")
    return {
        "euroc": (e.iloc[:, 0].to_numpy() * 1e-9, e.iloc[:, 4:8].to_numpy(), 200.0),
        "tum": (tum[:, 0], tum[:, [7, 4, 5, 6]], 500.0),
        "ios": (s["seconds_elapsed"].to_numpy(), s[["qw", "qx", "qy", "qz"]].to_numpy(), 3000.0),
    }


def export_tracks():
    """{name: (times s, wxyz, DEG_PER_S limit)} of the quaternion exports in tests/data/exports
    (small noisy tracks; the limits are above each one's fastest step: TUM-VI 1,214, ROS 1 IMU
    818, PX4 1,964, iOS CoreMotion 366, ROS 2 158 deg/s)."""
    import pandas as pd

    d = HERE / "data" / "exports"
    tv = pd.read_csv(d / "tumvi_mocap0_gap.csv")
    r1 = pd.read_csv(d / "ros1_rostopic_imu.csv")
    px = pd.read_csv(d / "px4_vehicle_attitude_0.csv")
    io = pd.read_csv(d / "sensorlog_ios_coremotion.csv")
    r2 = pd.read_csv(d / "ros2_imu_sec_nanosec.csv")
    o1 = [f"field.orientation.{c}" for c in "wxyz"]
    return {
        "tumvi": (tv.iloc[:, 0].to_numpy() * 1e-9, tv.iloc[:, 4:8].to_numpy(), 3000.0),
        "ros1_imu": (r1["%time"].to_numpy() * 1e-9, r1[o1].to_numpy(), 3000.0),
        "px4": (px["timestamp"].to_numpy() * 1e-6, px[[f"q[{i}]" for i in range(4)]].to_numpy(), 6000.0),
        "ios_coremotion": (io["motionTimestamp_sinceReboot(s)"].to_numpy(),
                           io[[f"motionQuaternion{c}(R)" for c in "WXYZ"]].to_numpy(), 1500.0),
        "ros2": (r2["header.stamp.sec"].to_numpy() + r2["header.stamp.nanosec"].to_numpy() * 1e-9,
                 r2[[f"orientation.{c}" for c in "wxyz"]].to_numpy(), 600.0),
    }
