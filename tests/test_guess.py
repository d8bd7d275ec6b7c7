"""rotcli guess (issue 26): synthetic tracks written in each convention by scipy with a gyro
from the closed-form angular velocity (tests/guess_util.py) in a known frame and unit, plus
noise, bias and offset; a still track; the decision never wrong; real MicroStrain logs whose
answer is checked by hand (and again here with scipy); the values-only report; errors.

Planted bugs these tests caught (each put in, run, taken out):
- the world rate taken as R^T w_b instead of R w_b (rotcli/guessing/gyro.py rates): the four
  world-frame cases of test_synthetic_conventions failed.
- the offset applied with the wrong sign in fit_candidate (gyro.seconds - offset):
  test_offset_and_bias_found failed (offset 1.3 ms from the true 0.03 s).
"""

from __future__ import annotations

import json
import os

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from clirun import ROOT, run
from guess_util import body_rate, columns_for, expected_options, gyro, rotation, written
from rotcli.guessing.gyro import make_gyro
from rotcli.guessing.ranking import MIN_MARGIN, rank_gyro

DATA = os.path.join(ROOT, "tests", "data")
SHARED = os.path.join(os.path.dirname(ROOT), "shared", "realdata")  # ../shared/realdata, as the other tests

N = 400
T = np.arange(N) * 0.01


def _rank(convention, frame, unit, *, bias=(0.0, 0.0, 0.0), offset=0.0, noise=0.01, amp=1.0, t=T, seed=0, **kw):
    vals = written(rotation(t, amp), convention)
    cols = columns_for(convention)
    g = gyro(t, frame, unit, bias, offset, noise, amp, seed)
    return rank_gyro(t, {c: vals[:, i] for i, c in enumerate(cols)}, cols, make_gyro(t, g, "test"), **kw), cols


def test_closed_form_rate_is_the_derivative():
    """The oracle itself: body_rate against central differences of the scipy rotations."""
    t = np.linspace(0.0, 3.0, 50)
    h = 1e-6
    r = rotation(t)
    fd = ((r.inv() * rotation(t + h)).as_rotvec() - (r.inv() * rotation(t - h)).as_rotvec()) / (2 * h)
    np.testing.assert_allclose(body_rate(t), fd, rtol=0, atol=1e-8)


FAST = [("quat:wxyz", "body", "rad/s"), ("quat:xyzw", "world", "deg/s"), ("quat:wxyz --invert", "body", "deg/s"),
        ("quat:xyzw --invert", "world", "rad/s"), ("matrix:row", "world", "rad/s"), ("matrix:col", "body", "deg/s"),
        ("rotvec:deg", "body", "rad/s"), ("euler:ZYX:deg", "world", "deg/s"), ("euler:xzx", "body", "rad/s")]


@pytest.mark.parametrize("convention,frame,unit", FAST, ids=["-".join(c) for c in FAST])
def test_synthetic_conventions(convention, frame, unit):
    """Each convention written by scipy is found, with its frame, unit and bias (0.02 rad/s
    noise: the bias to 5 sigma of its mean over 400 samples)."""
    s = 1.0 if unit == "rad/s" else 180 / np.pi
    bias = np.array([0.03, -0.05, 0.02]) * s
    rk, cols = _rank(convention, frame, unit, bias=bias, noise=0.02 * s)
    best = rk.winner
    assert rk.decided, rk.reason
    assert best.options == expected_options(convention, cols)
    assert (best.frame, best.unit) == (frame, unit)
    np.testing.assert_allclose(best.bias, bias, rtol=0, atol=5 * 0.02 * s / np.sqrt(N))
    assert best.offset == 0.0
    assert rk.margin >= MIN_MARGIN


def test_equivalent_euler_candidates_are_one_answer():
    """extrinsic xyz on X,Y,Z is intrinsic ZYX on Z,Y,X: one entry, the other listed as the same."""
    rk, cols = _rank("euler:xyz", "body", "rad/s")
    assert rk.decided and rk.winner.options == ["-c", "r0,r1,r2", "--from", "euler:xyz"]
    assert ["-c", "r2,r1,r0", "--from", "euler:ZYX"] in [c.options for c in rk.winner.candidates[1:]]
    labels = [(tuple(e.options), e.frame, e.unit) for e in rk.entries]
    assert len(labels) == len(set(labels)) == 50 * 4  # 24 sequences x 2 units + 2 rotvec, x 2 frames x 2 units


def test_offset_and_bias_found(tmp_path):
    """In a file above the 1,024-row chunk floor, through the CLI's JSON: euler:ZYX:deg on
    yaw,pitch,roll, a world-frame deg/s gyro 0.03 s late (three samples), bias and noise."""
    t = np.arange(1500) * 0.01
    e = written(rotation(t), "euler:ZYX:deg")
    bias = [0.5, -1.0, 0.25]
    g = gyro(t, "world", "deg/s", bias, 0.03, 0.5, seed=3)
    path = tmp_path / "imu.csv"
    pd.DataFrame({"time": t, "yaw": e[:, 0], "pitch": e[:, 1], "roll": e[:, 2],
                  "gx": g[:, 0], "gy": g[:, 1], "gz": g[:, 2]}).to_csv(path, index=False)
    res = run(["guess", str(path), "-c", "yaw,pitch,roll", "--gyro", "gx,gy,gz", "--estimate-offset", "--json"])
    assert res.code == 0, res.err
    rep = json.loads(res.out)
    assert rep["decided"] and rep["options"] == ["-c", "yaw,pitch,roll", "--from", "euler:ZYX:deg"]
    assert (rep["frame"], rep["gyro_unit"]) == ("world", "deg/s")
    assert abs(rep["offset_s"] - 0.03) <= 0.001  # a tenth of a sample
    np.testing.assert_allclose(rep["bias"], bias, rtol=0, atol=5 * 0.5 / np.sqrt(1500))
    assert abs(rep["scale"] - 1.0) < 0.01


def test_blocks_of_a_long_file():
    """More rows than are evaluated: 8 blocks spread over the track (rates within each block,
    the gyro only beside them), the offset still found; the same answer as from every row."""
    t = np.arange(3000) * 0.01
    rk, cols = _rank("quat:wxyz --invert", "world", "rad/s", t=t, offset=-0.05, noise=0.02, estimate_offset=True,
                     max_rows=800)
    assert rk.rows == 800 and rk.decided, rk.reason
    assert rk.winner.options == expected_options("quat:wxyz --invert", cols) and rk.winner.frame == "world"
    assert abs(rk.winner.offset + 0.05) <= 0.001


def test_axes_candidates_find_a_handedness_change():
    """A track recorded in Unity's axes (left-handed, y up) beside a gyro in ROS's: only
    --axes unity-to-ros makes them agree.  The oracle's P is written by hand: x_ros = z_unity,
    y_ros = -x_unity, z_ros = y_unity, so R_unity = P^T R_ros P."""
    p = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    r = rotation(T)
    q = Rotation.from_matrix(p.T @ r.as_matrix() @ p).as_quat()
    cols = ["x", "y", "z", "w"]
    g = gyro(T, "body", "rad/s", (0.0, 0.0, 0.0), 0.0, 0.01)
    rk = rank_gyro(T, {c: q[:, i] for i, c in enumerate(cols)}, cols, make_gyro(T, g, "unity"),
                   axes_presets=("unity-to-ros", "ros-to-unity", "enu-to-ned", "ned-to-enu"))
    assert rk.decided, rk.reason
    assert rk.winner.options == ["-c", "x,y,z,w", "--from", "quat:xyzw", "--axes", "unity-to-ros"]
    # enu-to-ned and ned-to-enu are one map: merged wherever they appear
    assert not [e for e in rk.entries if "ned-to-enu" in e.options]


def test_still_track_is_undecided():
    """A track that does not move: every candidate fits as well, so no name comes out."""
    t = T
    q = np.tile(Rotation.from_euler("xyz", [0.3, -0.2, 1.0]).as_quat(), (N, 1))
    g = np.random.default_rng(1).normal(0, 0.01, (N, 3)) + [0.01, 0.02, -0.01]
    cols = ["qx", "qy", "qz", "qw"]
    rk = rank_gyro(t, {c: q[:, i] for i, c in enumerate(cols)}, cols, make_gyro(t, g, "still"))
    assert not rk.decided
    assert "barely moves" in rk.reason and len(rk.tied) >= 2


@pytest.mark.parametrize("amp,noise", [(0.002, 0.05), (0.3, 0.05)])
def test_decision_never_wrong_fast(amp, noise):
    """The two ends of the sweep: a motion below the noise is undecided; above, right."""
    rk, cols = _rank("quat:xyzw", "body", "rad/s", amp=amp, noise=noise)
    if amp < noise:
        assert not rk.decided
    else:
        assert rk.decided and rk.winner.options == expected_options("quat:xyzw", cols)


def test_consistency_check_of_a_given_convention(tmp_path):
    """--from: the report of one convention; right: consistent; wrong order: not."""
    q = written(rotation(T), "quat:xyzw")
    g = gyro(T, "body", "rad/s", (0.01, 0.0, 0.0), 0.0, 0.01)
    path = tmp_path / "q.csv"
    pd.DataFrame({"t": T, "a": q[:, 0], "b": q[:, 1], "c": q[:, 2], "d": q[:, 3],
                  "gx": g[:, 0], "gy": g[:, 1], "gz": g[:, 2]}).to_csv(path, index=False)
    base = ["guess", str(path), "-c", "a,b,c,d", "--gyro", "gx,gy,gz", "--json", "-q"]
    good = json.loads(run(base + ["--from", "quat:xyzw"]).out)
    bad = json.loads(run(base + ["--from", "quat:wxyz"]).out)
    assert good["consistent"] and good["decided"] and good["frame"] == "body"
    assert {tuple(c["options"]) for c in good["candidates"]} == {("-c", "a,b,c,d", "--from", "quat:xyzw")}
    assert not bad["consistent"] and not bad["decided"]
    text = run(base[:-2] + ["-q"])  # every candidate, the table
    assert text.code == 0 and text.text.splitlines()[-1] == "options: -c a,b,c,d --from quat:xyzw", text.text


def test_ref_ranks_against_a_reference(tmp_path):
    """--ref: matrices written column-major against a reference in another world frame."""
    r = rotation(T)
    a = Rotation.from_euler("z", 70, degrees=True)
    ref = (a * r).as_quat(scalar_first=True)
    m = written(r, "matrix:col")
    est = pd.DataFrame({"time": T, **{f"m{i}": m[:, i] for i in range(9)}})
    est.to_csv(tmp_path / "est.csv", index=False)
    pd.DataFrame({"time": T, "qw": ref[:, 0], "qx": ref[:, 1], "qy": ref[:, 2], "qz": ref[:, 3]}).to_csv(
        tmp_path / "ref.csv", index=False)
    cols = ",".join(f"m{i}" for i in range(9))
    res = run(["guess", str(tmp_path / "est.csv"), "-c", cols, "--ref", str(tmp_path / "ref.csv"), "--json", "-q"])
    assert res.code == 0, res.err
    rep = json.loads(res.out)
    assert rep["decided"] and rep["options"] == ["-c", cols, "--from", "matrix:col"]
    assert rep["residual"] < 1e-9 and rep["mode"] == "ref"


def test_ref_with_an_offset(tmp_path):
    """--ref --estimate-offset: a reference stamped 0.05 s late, in its own time unit (epoch ns
    against the file's epoch seconds); offset_s is what the file's times need added."""
    r = rotation(T)
    q = written(r, "quat:wxyz --invert")
    ref = r.as_quat()
    ns = np.round((T + 0.05) * 1e9).astype(np.int64) + 1_700_000_000 * 10**9
    pd.DataFrame({"time_ns": ns, "qx": ref[:, 0], "qy": ref[:, 1], "qz": ref[:, 2], "qw": ref[:, 3]}).to_csv(
        tmp_path / "r.csv", index=False)
    pd.DataFrame({"time": T + 1_700_000_000.0, "a": q[:, 0], "b": q[:, 1], "c": q[:, 2], "d": q[:, 3]}).to_csv(
        tmp_path / "e.csv", index=False)
    res = run(["guess", str(tmp_path / "e.csv"), "-c", "a,b,c,d", "--ref", str(tmp_path / "r.csv"),
               "--estimate-offset", "--json", "-q"])
    assert res.code == 0, res.err
    rep = json.loads(res.out)
    assert rep["decided"] and rep["options"] == ["-c", "a,b,c,d", "--from", "quat:wxyz", "--invert"]
    assert abs(rep["offset_s"] - 0.05) < 0.001


# ----------------------------------------------------------------------------- real exports


def _scipy_residuals(df, qcols, gcols, tscale=1e-9):
    """Hand check, independent of rotcli: the body/world rate log(R_i^-1 R_i+1)/dt (scipy) of each
    order and conjugate against the mean of the two gyro samples at the quaternion rows'
    neighbours (interpolated), after a mean bias; RMS.  ``tscale``: seconds per timestamp unit."""
    t = (df["timestamp"].to_numpy(np.int64) - int(df["timestamp"].iloc[0])) * tscale
    q = df[qcols].to_numpy()
    ok = np.isfinite(q).all(axis=1)
    g = df[gcols].to_numpy()
    gok = np.isfinite(g).all(axis=1)
    tq = t[ok]
    gi = np.stack([np.interp(tq, t[gok], g[gok][:, k]) for k in range(3)], axis=1)
    gm = 0.5 * (gi[:-1] + gi[1:])
    out = {}
    for order, qq in (("wxyz", q[ok]), ("xyzw", q[ok][:, [3, 0, 1, 2]])):
        for inv in (False, True):
            r = Rotation.from_quat(qq, scalar_first=True)
            r = r.inv() if inv else r
            for frame, w in (("body", (r[:-1].inv() * r[1:]).as_rotvec()), ("world", (r[1:] * r[:-1].inv()).as_rotvec())):
                res = gm - w / np.diff(tq)[:, None]
                res -= res.mean(axis=0)
                out[(order, inv, frame)] = float(np.sqrt(np.mean(np.sum(res * res, axis=1))))
    return out


MS_Q = ["estOrientQuaternionW", "estOrientQuaternionX", "estOrientQuaternionY", "estOrientQuaternionZ"]


def test_real_microstrain_handheld():
    """A hand-held MicroStrain IMU (tests/data, MIT): quaternion rows between gyro rows.  Hand
    checked (and by scipy below): scalar first as named, no --invert, gyro in the body frame in
    rad/s; the scipy residuals put the same answer first by more than 3x."""
    path = os.path.join(DATA, "microstrain_airbrakes_xplus_excerpt.csv.gz")
    hand = _scipy_residuals(pd.read_csv(path), MS_Q, ["scaledGyroX", "scaledGyroY", "scaledGyroZ"])
    ranked = sorted(hand, key=hand.get)
    assert ranked[0] == ("wxyz", False, "body") and hand[ranked[1]] > 3 * hand[ranked[0]]
    res = run(["guess", path, "-c", ",".join(MS_Q), "--gyro", "scaledGyroX,scaledGyroY,scaledGyroZ", "--json", "-q"])
    assert res.code == 0, res.err
    rep = json.loads(res.out)
    assert rep["decided"] and rep["options"] == ["-c", ",".join(MS_Q), "--from", "quat:wxyz"]
    assert (rep["frame"], rep["gyro_unit"]) == ("body", "rad/s") and rep["margin"] > 3
    assert abs(rep["scale"] - 1.0) < 0.05


@pytest.mark.parametrize("gyro_cols", ["gyro_rad[0],gyro_rad[1],gyro_rad[2]", "rollspeed,pitchspeed,yawspeed"])
def test_real_px4_attitude_beside_sensor_combined(gyro_cols):
    """A real PX4 log (tests/data, pyulog's sample.ulg, BSD-3-Clause): vehicle_attitude's q beside
    sensor_combined's raw gyro on the rows between, and beside the attitude's own rates on its
    rows.  Hand checked from PX4's messages (VehicleAttitude.msg: q is the rotation from the FRD
    body frame to the NED earth frame, w first; SensorCombined.msg: gyro_rad in the FRD body frame,
    rad/s), so quat:wxyz, no --invert, body frame, rad/s; the scipy residuals rank it first by 3x."""
    path = os.path.join(DATA, "px4_pyulog_sample_attitude_gyro.csv.gz")
    q = ["q[0]", "q[1]", "q[2]", "q[3]"]
    hand = _scipy_residuals(pd.read_csv(path), q, gyro_cols.split(","), tscale=1e-6)
    ranked = sorted(hand, key=hand.get)
    assert ranked[0] == ("wxyz", False, "body") and hand[ranked[1]] > 3 * hand[ranked[0]]
    res = run(["guess", path, "-c", ",".join(q), "--gyro", gyro_cols, "--time", "timestamp", "--time-unit", "us",
               "--json", "-q"])
    assert res.code == 0, res.err
    rep = json.loads(res.out)
    assert rep["decided"] and rep["options"] == ["-c", ",".join(q), "--from", "quat:wxyz"]
    assert (rep["frame"], rep["gyro_unit"]) == ("body", "rad/s") and rep["margin"] > 3
    assert abs(rep["scale"] - 1.0) < 0.05 and rep["offset_s"] == 0.0


def test_real_rocket_on_the_pad_is_undecided():
    """A rocket standing on its pad (tests/data, MIT): the IMU does not move, so guess names no
    convention (the raw gyro in deg/s is noise around its bias)."""
    path = os.path.join(DATA, "microstrain_airbrakes_pad_excerpt.csv.gz")
    q = "est_quaternion_w,est_quaternion_x,est_quaternion_y,est_quaternion_z"
    g = "raw_angular_rate_x_deg_per_s,raw_angular_rate_y_deg_per_s,raw_angular_rate_z_deg_per_s"
    res = run(["guess", path, "-c", q, "--gyro", g, "--json", "-q"])
    assert res.code == 0, res.err
    rep = json.loads(res.out)
    assert not rep["decided"] and rep["options"] == [] and len(rep["tied"]) >= 2


def test_values_only_reports():
    """No gyro, no reference: what the values decide, by hand: Sensor Logger's yaw wraps in
    radians (tests/data/exports), Xsens matrices are orthonormal, OpenSim's pelvis angles are
    degrees; never the sequence, the order or the conjugate."""
    sl = json.loads(run(["guess", os.path.join(DATA, "exports", "sensorlogger_android_cutoff.csv"), "-c",
                         "roll,pitch,yaw", "--json", "-q"]).out)
    assert sl["angle_unit"] == "rad" and any("'yaw' (3x)" in f for f in sl["findings"])
    assert not sl["decided"] and sl["options"] == []
    xs = json.loads(run(["guess", os.path.join(DATA, "xsens_mtmanager_rotmatrix_excerpt.txt"), "--json", "-q"]).out)
    assert any(f.startswith("orthonormal matrices, det +1") for f in xs["findings"])
    assert any("row- against column-major" in c for c in xs["cannot_decide"])
    mot = json.loads(run(["guess", os.path.join(DATA, "opensim_subject01_walk1_ik.mot"), "-c",
                          "pelvis_tilt,pelvis_list,pelvis_rotation", "--json", "-q"]).out)
    assert mot["angle_unit"] == "deg"


@pytest.mark.skipif(not os.path.isdir(SHARED), reason="needs ../shared/realdata")
def test_values_only_shared_realdata():
    """Sensor Logger (Android) skiing: roll and yaw wrap in radians and pitch, the one column that
    never wraps, is the Tait-Bryan middle angle (its yaw/pitch/roll are a ZXY-type set)."""
    rep = json.loads(run(["guess", os.path.join(SHARED, "sensorlogger_skiing_Orientation.csv"), "-c",
                          "roll,pitch,yaw", "--json", "-q"]).out)
    assert rep["angle_unit"] == "rad"
    assert any(f.startswith("'pitch' never wraps") and "Tait-Bryan" in f for f in rep["findings"])


def test_quaternion_values_only(tmp_path):
    q = written(rotation(T, 0.5), "quat:xyzw")
    q[q[:, 3] < 0] *= -1
    pd.DataFrame({"a": q[:, 0], "b": q[:, 1], "c": q[:, 2], "d": q[:, 3]}).to_csv(tmp_path / "q.csv", index=False)
    rep = json.loads(run(["guess", str(tmp_path / "q.csv"), "-c", "a,b,c,d", "--json", "-q"]).out)
    assert rep["findings"][0].startswith("unit quaternions")
    assert any(f.startswith("largest mean square: 'd'") for f in rep["findings"])
    assert any(f.startswith("'d' never changes sign") for f in rep["findings"])
    assert any("--invert" in c for c in rep["cannot_decide"])


@pytest.mark.parametrize("args,code,words", [
    (["--gyro", "gx,gy"], 2, "--gyro gx,gy: give the three"),
    (["--gyro", "gx,gy,nope"], 2, "'nope' is not a column"),
    (["--from", "quat"], 2, "--from checks one convention against --gyro"),
    (["--invert"], 2, "--invert and --axes go with --from"),
    (["--estimate-offset"], 2, "--estimate-offset needs --gyro or --ref"),
    (["-c", "a,b"], 2, "guess knows conventions for 3, 4 and 9"),
])
def test_usage_errors(tmp_path, args, code, words):
    gyro = {"gx": 0.0, "gy": 0.0, "gz": 0.0} if "--gyro" in args else {}  # else none to find by name
    pd.DataFrame({"t": T[:5], "a": 1.0, "b": 0.0, "c": 0.0, "d": 0.0, **gyro}).to_csv(tmp_path / "x.csv", index=False)
    cols = [] if "-c" in args else ["-c", "a,b,c,d"]
    res = run(["guess", str(tmp_path / "x.csv")] + cols + args)
    assert res.code == code and len(res.error_lines) == 1 and words in res.err, res.err


def test_gyro_columns_found_by_name():
    """Without --gyro, guess takes the one gyro-like triple of the best rank (issue 26's
    exports name them many ways).  Planted bug: ranking every name alike makes MicroStrain's
    scaledGyro and estAngularRate a tie, and the hand-held file undecided."""
    from rotcli.guessing.gyro_names import find_gyro

    cases = {
        ("t", "gx", "gy", "gz", "qw", "qx", "qy", "qz"): ("gx", "gy", "gz"),
        ("Gyr_X", "Gyr_Y", "Gyr_Z", "Acc_X", "Acc_Y", "Acc_Z"): ("Gyr_X", "Gyr_Y", "Gyr_Z"),
        ("angular_velocity.x", "angular_velocity.y", "angular_velocity.z"):
            ("angular_velocity.x", "angular_velocity.y", "angular_velocity.z"),
        ("w_RS_S_x [rad s^-1]", "w_RS_S_y [rad s^-1]", "w_RS_S_z [rad s^-1]", "a_RS_S_x [m s^-2]"):
            ("w_RS_S_x [rad s^-1]", "w_RS_S_y [rad s^-1]", "w_RS_S_z [rad s^-1]"),
        ("gyro_rad[0]", "gyro_rad[1]", "gyro_rad[2]"): ("gyro_rad[0]", "gyro_rad[1]", "gyro_rad[2]"),
        ("gx", "gy", "gz", "gyro_x_bias", "gyro_y_bias", "gyro_z_bias"): ("gx", "gy", "gz"),  # not the bias
        ("lag_x", "lag_y", "lag_z"): None,  # a bare letter must start the name
        ("x", "y", "z", "qx", "qy", "qz", "qw"): None,
        ("gyro_x", "gyro_y"): None,  # no whole triple
    }
    for cols, want in cases.items():
        assert find_gyro(cols)[0] == want, cols
    path = os.path.join(DATA, "microstrain_airbrakes_xplus_excerpt.csv.gz")
    res = run(["guess", path, "-c", ",".join(MS_Q), "--json"])
    assert res.code == 0, res.err
    assert "gyro columns found by name: scaledGyroX,scaledGyroY,scaledGyroZ (also estAngularRateX" in res.err
    rep = json.loads(res.out)
    assert rep["decided"] and rep["options"] == ["-c", ",".join(MS_Q), "--from", "quat:wxyz"]
    assert (rep["frame"], rep["gyro_unit"]) == ("body", "rad/s")


def test_several_gyro_triples_are_not_chosen_between():
    """Two triples of the same rank (raw and estimated angular rate): guess says so and reports
    what the values decide; --estimate-offset then needs --gyro."""
    path = os.path.join(DATA, "microstrain_airbrakes_pad_excerpt.csv.gz")
    q = "est_quaternion_w,est_quaternion_x,est_quaternion_y,est_quaternion_z"
    res = run(["guess", path, "-c", q, "--json"])
    assert res.code == 0, res.err
    assert "several gyro-like column triples" in res.err and not json.loads(res.out)["decided"]
    res = run(["guess", path, "-c", q, "--estimate-offset"])
    assert res.code == 2 and "no gyro columns found by name; --estimate-offset needs --gyro" in res.err
