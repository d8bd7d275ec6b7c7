"""Frames end to end: `rotcli convert/resample --axes/--pre/--post/--invert/--relative-to`,
output read back with the csv module and checked against scipy; joint angles from a real
OpenSense IMU export; usage errors."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import rotcli
from clirun import run
from rotcli.frames import Frame
from test_frames import PRE, POST, expected
from test_realdata_cli import raw_sto

DATA = Path(__file__).parent / "data"
STO = DATA / "opensense_quaternions_excerpt.sto"
IMUS = ["torso", "pelvis", "tibia_r", "femur_r", "tibia_l", "femur_l", "calcn_r", "calcn_l"]
DEVICES = ["numpy", None]  # None: the default (OpenCL) device


def _csv(data: bytes):
    rows = list(csv.reader(io.StringIO(data.decode("utf-8"))))
    return rows[0], np.array(rows[1:], dtype=float)


def _cols(header, table, names):
    return table[:, [header.index(n) for n in names]]


def _dev(device):
    return ["--device", device] if device else []


def _sto_imus():
    rows = np.array(raw_sto(STO), dtype=float)
    return rows[:, 0], {imu: Rotation.from_quat(rows[:, 1 + 4 * j:5 + 4 * j], scalar_first=True)
                        for j, imu in enumerate(IMUS)}


def _angle(a: Rotation, b: Rotation):
    return (a.inv() * b).magnitude()


@pytest.mark.parametrize("device", DEVICES)
def test_knee_and_hip_angles_from_a_real_imu_file(tmp_path, device):
    """Joint angles (parent^-1 . child) of an OpenSense/Xsens export: right knee = femur_r^-1
    tibia_r, hip = pelvis^-1 femur_r, named by prefix and by first column; the other
    groups pass as they were, time byte for byte."""
    out = tmp_path / "knee.csv"
    r = run(["convert", STO, "-o", out, "--to", "quat", "--relative-to", "femur_r_imu", *_dev(device)])
    assert r.code == 0, r.err
    header, t = _csv(out.read_bytes())
    times, imu = _sto_imus()
    assert np.array_equal(t[:, 0], times)
    knee = Rotation.from_quat(_cols(header, t, [f"tibia_r_imu_q{c}" for c in "wxyz"]), scalar_first=True)
    truth = imu["femur_r"].inv() * imu["tibia_r"]
    assert _angle(knee, truth).max() <= 1e-12
    femur = Rotation.from_quat(_cols(header, t, [f"femur_r_imu_q{c}" for c in "wxyz"]), scalar_first=True)
    assert _angle(femur, imu["femur_r"]).max() <= 1e-12  # the reference as it was
    # a realistic knee: the tibia turns against the thigh by some tens of degrees, not 180
    assert 0.05 < truth.magnitude().max() < np.radians(120)

    out2 = tmp_path / "hip.csv"
    r = run(["convert", STO, "-o", out2, "--to", "euler:ZXY:deg", "--relative-to", "pelvis_imu_qw",
             "--drop-reference", *_dev(device)])
    assert r.code == 0, r.err
    header, t = _csv(out2.read_bytes())
    assert not any(h.startswith("pelvis_imu") for h in header)
    hip = Rotation.from_euler("ZXY", _cols(header, t, [f"femur_r_imu_{s}" for s in ("Z1_deg", "X2_deg", "Y3_deg")]),
                              degrees=True)
    assert _angle(hip, imu["pelvis"].inv() * imu["femur_r"]).max() <= 1e-12


@pytest.mark.parametrize("device", DEVICES)
def test_convert_every_option_against_scipy(tmp_path, device):
    out = tmp_path / "f.csv"
    args = ["--axes", "unity-to-ros", "--invert"] + [x for p in PRE for x in ("--pre", p)] + \
        [x for p in POST for x in ("--post", p)]
    r = run(["convert", STO, "-o", out, "--to", "matrix:col", *args, *_dev(device), "-q"])
    assert r.code == 0, r.err
    header, t = _csv(out.read_bytes())
    _, imu = _sto_imus()
    names = [f"calcn_l_imu_{s}" for s in ("r11", "r21", "r31", "r12", "r22", "r32", "r13", "r23", "r33")]
    got = Rotation.from_matrix(_cols(header, t, names).reshape(-1, 3, 3).transpose(0, 2, 1))
    want = expected(imu["calcn_l"], axes="unity-to-ros", pre=PRE, post=POST, invert=True)
    assert _angle(got, want).max() <= 1e-12


def test_handedness_change_twice_through_files(tmp_path):
    once, twice = tmp_path / "once.csv", tmp_path / "twice.csv"
    assert run(["convert", STO, "-o", once, "--to", "quat", "--axes", "x,z,y", "-q"]).code == 0
    assert run(["convert", once, "-o", twice, "--to", "quat", "--axes", "x,z,y", "-q"]).code == 0
    header, t = _csv(twice.read_bytes())
    _, imu = _sto_imus()
    for name in IMUS:
        got = Rotation.from_quat(_cols(header, t, [f"{name}_imu_q{c}" for c in "wxyz"]), scalar_first=True)
        assert _angle(got, imu[name]).max() <= 1e-12


# ------------------------------------------------------------------ resample
def _track(n=40, seed=3):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.005, 0.03, n))  # uneven steps
    rv = np.cumsum(rng.normal(0, 0.25, (n, 3)), axis=0)
    return t, Rotation.from_rotvec(rv)


@pytest.mark.parametrize("method", ["slerp", "squad"])
def test_resample_frame_commutes_with_interpolation(conv64, method):
    """Axes, pre/post and invert on the resampled output (what rotcli does) equal the same
    operations on the keys before resampling: both against scipy, to 1e-12."""
    t, r = _track()
    nt = np.linspace(t[0], t[-1], 157)
    kw = dict(axes="ros-to-unity", pre=PRE, post=POST, invert=True)
    q = r.as_quat(scalar_first=True)
    got = rotcli.resample(t, q, nt, method=method, converter=conv64, frame=Frame.build(**kw))
    got_r = Rotation.from_quat(got, scalar_first=True)
    plain = rotcli.resample(t, q, nt, method=method, converter=conv64)
    assert _angle(got_r, expected(Rotation.from_quat(plain, scalar_first=True), **kw)).max() <= 1e-12
    keys = expected(r, **kw).as_quat(scalar_first=True)
    of_keys = rotcli.resample(t, keys, nt, method=method, converter=conv64)
    assert _angle(got_r, Rotation.from_quat(of_keys, scalar_first=True)).max() <= 1e-12


@pytest.mark.parametrize("device", DEVICES)
def test_resample_cli_relative_and_frames(tmp_path, device):
    """`rotcli resample --relative-to` is REF^-1 . G of the resampled groups (after the
    frame), as `resample` followed by scipy; errors name the option."""
    plain, rel = tmp_path / "plain.csv", tmp_path / "rel.csv"
    base = ["resample", STO, "--time", "time", "--rate", "230", "--method", "squad", "-q", *_dev(device)]
    assert run(base + ["-o", plain]).code == 0
    r = run(base + ["-o", rel, "--relative-to", "pelvis_imu", "--axes", "enu-to-ned", "--post", POST[0],
                    "--invert", "--to", "rotvec"])
    assert r.code == 0, r.err
    hp, tp = _csv(plain.read_bytes())
    hr, tr = _csv(rel.read_bytes())
    assert np.array_equal(tp[:, 0], tr[:, 0]) and len(tp) > 200

    def grp(h, t, name):
        return Rotation.from_quat(_cols(h, t, [f"{name}_imu_q{c}" for c in "wxyz"]), scalar_first=True)

    kw = dict(axes="enu-to-ned", post=POST[:1])
    ref = expected(grp(hp, tp, "pelvis"), **kw)
    for name in ("pelvis", "tibia_l"):
        g = expected(grp(hp, tp, name), **kw)
        want = (ref if name == "pelvis" else ref.inv() * g).inv()
        got = Rotation.from_rotvec(_cols(hr, tr, [f"{name}_imu_{s}" for s in ("rvx", "rvy", "rvz")]))
        assert _angle(got, want).max() <= 1e-12, name


# ------------------------------------------------------------------ bad input
BAD = [
    (["--axes", "x,x,z"], "--axes 'x,x,z': axis x appears twice and y is missing"),
    (["--axes", "x,y,q"], "--axes 'x,y,q': 'q' is not an axis"),
    (["--axes", "y,z"], "--axes 'y,z': give three axes"),
    (["--pre", "euler:XYZ:deg=90,0"], "--pre 'euler:XYZ:deg=90,0': euler:XYZ:deg takes 3 values"),
    (["--post", "quat=1,0,0,0,0"], "--post 'quat=1,0,0,0,0': quat:wxyz takes 4 values"),
    (["--pre", "rotvec"], "--pre 'rotvec': give SPEC=VALUES"),
    (["--relative-to", "knee"], "--relative-to knee: no rotation group is called that"),
    (["--drop-reference"], "--drop-reference needs --relative-to"),
]


@pytest.mark.parametrize("command", ["convert", "resample"])
@pytest.mark.parametrize("args,needle", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_frame_options_are_usage_errors(tmp_path, command, args, needle):
    out = tmp_path / "out.csv"
    extra = ["--to", "quat"] if command == "convert" else ["--time", "time", "--rate", "50"]
    r = run([command, STO, "-o", out, *extra, *args, "--device", "numpy", "-q"])
    assert r.code == 2, r.err
    assert r.error_lines == [r.err.strip()] and needle in r.err, r.err
    assert "Traceback" not in r.err and not out.exists()
