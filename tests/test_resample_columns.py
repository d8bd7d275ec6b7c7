"""resample's other columns and BVH channels (issue 32; #33's key text): positions, integer
columns, angle units, joints with one or two rotation channels, gimbal lock, BVH text.

Every oracle is numpy/scipy written here; inputs are above the 1,024-row chunk floor and are
read in chunks of 256 rows (the BVH files of tests/data in 64)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from clirun import run
from test_bvh_write import MOCAPBANK, Bvh

N = 1200
CHUNK = ["--chunk-rows", "256"]


def _csv(path, cols: dict):
    names = list(cols)
    rows = zip(*[cols[c] for c in names])
    path.write_text(",".join(names) + "\n" + "".join(",".join(map(str, r)) + "\n" for r in rows))
    return path


def _table(data: bytes, sep=","):
    lines = [ln for ln in data.decode().splitlines() if ln]
    head = lines[0].lstrip("#").split(sep)
    cells = [ln.split(sep) for ln in lines[1:]]
    return head, {h: [r[i] for r in cells] for i, h in enumerate(head)}


def _quats(n, seed=3):
    return Rotation.from_rotvec(np.cumsum(np.random.default_rng(seed).normal(0, 0.05, (n, 3)), axis=0))


def _bvh(path, joints, frames, frame_time="0.1"):
    """joints: [(name, channels)], the first the ROOT, each next one a child of the one before."""
    lines = ["HIERARCHY"]
    for i, (name, chans) in enumerate(joints):
        pad = "  " * i
        lines += [f"{pad}{'ROOT' if i == 0 else 'JOINT'} {name}", f"{pad}{{", f"{pad}  OFFSET 0 {-10 * i} 0",
                  f"{pad}  CHANNELS {len(chans)} {' '.join(chans)}"]
    pad = "  " * len(joints)
    lines += [f"{pad}End Site", f"{pad}{{", f"{pad}  OFFSET 0 -1 0", f"{pad}}}"]
    lines += ["  " * i + "}" for i in reversed(range(len(joints)))]
    lines += ["MOTION", f"Frames: {len(frames)}", f"Frame Time: {frame_time}"]
    lines += [" ".join(f) for f in frames]
    path.write_text("\n".join(lines) + "\n")
    return path


# ---------------------------------------------------------------- positions are positions


def test_bvh_position_channels_of_whole_numbers_are_linear_floats(tmp_path):
    """Planted bug: position channels inferred as int64 (held: X 0,0,0,10; counter: Z 0,1,2,2,3)."""
    k = np.arange(N)
    x = 10 * ((k // 3) % 2)  # holds, then jumps: was written as a staircase
    z = np.cumsum(np.where(k % 4 == 3, 0, 1)) - 1  # 0 1 2 2 3 ...: was rounded as a counter
    rot = _quats(N).as_euler("ZXY", degrees=True)
    frames = [[str(x[i]), "0", str(z[i])] + [repr(float(a)) for a in rot[i]] for i in k]
    src = _bvh(tmp_path / "p.bvh", [("Hips", ["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation",
                                              "Yrotation"])], frames)
    out = tmp_path / "p40.bvh"
    r = run(["resample", str(src), "--rate", "40", "-o", str(out), "-q", *CHUNK, "--method", "slerp"])
    assert r.code == 0, r.err
    got = Bvh(out.read_bytes())
    j = np.arange(got.frames)  # output frame j is at input frame j / 4 (exactly, in integers)
    assert np.abs(got.values[:, 0] - np.interp(j, 4 * k, x)).max() <= 1e-12
    assert np.abs(got.values[:, 2] - np.interp(j, 4 * k, z)).max() <= 1e-12
    assert got.values[1, 2] == 0.25 and "0.25" in out.read_text().split("MOTION")[1]  # written as a float


def test_integer_positions_to_tum_are_linear(tmp_path):
    """Planted bug: --position columns holding integers held or rounded as counters."""
    t = np.arange(N) * 0.1
    q = _quats(N).as_quat()
    x = 10 * ((np.arange(N) // 3) % 2)
    y = np.cumsum(np.arange(N) % 4 != 3)
    z = -np.arange(N) * 3
    src = _csv(tmp_path / "i.csv", {"t": t.round(1), "px": x, "py": y, "pz": z, "qx": q[:, 0], "qy": q[:, 1],
                                    "qz": q[:, 2], "qw": q[:, 3]})
    r = run(["resample", str(src), "--time", "t", "--rate", "40", "--output-format", "tum", "--position",
             "px,py,pz", "-q", *CHUNK])
    assert r.code == 0, r.err
    v = np.array([ln.split() for ln in r.text.splitlines() if not ln.startswith("#")], dtype=float)
    for j, want in enumerate((x, y, z)):
        assert np.abs(v[:, 1 + j] - np.interp(v[:, 0], t, want)).max() <= 1e-9, j


# ---------------------------------------------------------------- integer columns


def test_integer_columns_are_counters_only_when_they_are_counters(tmp_path):
    """Planted bug: every non-decreasing integer column interpolated as a counter (mode 0,1,3,5;
    trial 10..30 and trial_id invented) and whole degrees rounded to 360."""
    k = np.arange(N)
    rng = np.random.default_rng(5)
    t = k * 0.1
    q = _quats(N).as_quat()
    cols = {
        "t": t.round(1), "qw": q[:, 3], "qx": q[:, 0], "qy": q[:, 1], "qz": q[:, 2],
        "mode": np.where(k < 600, 0, 5),  # a state code: steps once
        "trial": 10 * (1 + k // 400),  # 10, 20, 30
        "trial_id": k + 1,  # a constant step, but an id
        "heading": (k * 7 + 355) % 360,  # whole degrees, 0..359
        "n": 2 * k,  # a constant step: a counter whatever its name
        "seq": np.cumsum(rng.integers(1, 4, N)),  # rises unevenly: a counter by name
        "PacketCounter": (k * 3) % 1000,  # a counter by name that wraps around
    }
    src = _csv(tmp_path / "c.csv", cols)
    r = run(["resample", str(src), "--time", "t", "--rate", "30", "-q", *CHUNK])
    assert r.code == 0, r.err
    _, out = _table(r.out)
    j = np.arange(len(out["t"]))  # output row j is at input row j / 3: exact in integers
    assert all("." not in s for c in cols if c not in ("t", "qw", "qx", "qy", "qz") for s in out[c])
    got = {c: np.array(out[c], dtype=np.int64) for c in cols if c not in ("t", "qw", "qx", "qy", "qz")}
    for c in ("mode", "trial", "trial_id"):
        assert np.array_equal(got[c], np.asarray(cols[c])[j // 3]), c
    assert set(got["mode"]) == {0, 5} and set(got["trial"]) == {10, 20, 30}
    i = np.minimum(j // 3, N - 2)
    f = (j - 3 * i) / 3

    def count(v):
        v = np.asarray(v)
        a, b = v[i], v[i + 1]
        r = np.where(b < a, a, np.floor(a + f * (b - a) + 0.5 + 1e-6)).astype(np.int64)
        return np.where(f == 1, b, r)

    for c in ("n", "seq", "PacketCounter"):
        assert np.array_equal(got[c], count(cols[c])), c
    h = cols["heading"].astype(float)
    a, b = h[i], h[i + 1]
    want = np.mod(np.floor(a + f * (np.mod(b - a + 180, 360) - 180) + 0.5), 360)
    assert np.array_equal(got["heading"], want.astype(np.int64))
    assert got["heading"].min() >= 0 and got["heading"].max() <= 359


# ---------------------------------------------------------------- angle units


def _mot(path, cols: dict, header):
    names = list(cols)
    body = "".join("\t".join(map(str, r)) + "\n" for r in zip(*[cols[c] for c in names]))
    path.write_text("\n".join(header) + "\nendheader\n" + "\t".join(names) + "\n" + body)
    return path


def test_angle_units_come_from_names_the_file_and_the_option_before_the_range(tmp_path):
    """Planted bug: the unit from the range alone (values within +-pi reaching 0.9 pi: radians),
    no --angle-unit, no unit from the .mot header or a 'headingrad' suffix."""
    k = np.arange(N)
    t = k * 0.01
    q = _quats(N).as_quat()
    alt = np.where(k % 2 == 0, -3.0, 3.1)  # degrees; as radians every step would be a wrap
    cols = {"time": t.round(2), "qw": q[:, 3], "qx": q[:, 0], "qy": q[:, 1], "qz": q[:, 2],
            "knee_angle_r": alt, "roll": alt, "headingrad": np.where(k % 2 == 0, 3.1, -3.1),
            "tilt": np.where(k % 2 == 0, 0.5, 6.0)}
    mot = _mot(tmp_path / "a.mot", cols, ["Coordinates", "version=1", f"nRows={N}", "inDegrees=yes"])
    sto = _mot(tmp_path / "a.sto", cols, ["Coordinates", "version=1", f"nRows={N}"])  # no declared unit
    mid = (t[:-1] + t[1:]) / 2

    def halfway(path, *extra):
        r = run(["resample", str(path), "--time", "time", "--step", "0.005", *CHUNK, *extra])
        assert r.code == 0, r.err
        _, out = _table(r.out)
        return {c: np.array(out[c], float)[1::2] for c in cols if c not in ("time", "qw", "qx", "qy", "qz")}, r.err

    lin = (alt[:-1] + alt[1:]) / 2  # 0.05 between -3.0 and 3.1 degrees
    got, err = halfway(mot)
    assert np.abs(got["knee_angle_r"] - lin).max() <= 1e-12 and np.abs(got["roll"] - lin).max() <= 1e-12
    assert np.abs(np.abs(got["headingrad"]) - np.pi).max() <= 1e-12  # radians by its name: across +-pi
    assert np.abs(got["tilt"] - 3.25).max() <= 1e-12  # degrees as the file says
    got, err = halfway(sto)  # no unit anywhere: radians assumed, and said once per column
    for c in ("knee_angle_r", "roll", "tilt"):
        assert err.count(f"column {c!r}") == 1 and f"--angle-unit {c}=deg" in err, err
    a, b = alt[:-1], alt[1:]
    want = a + (np.mod(b - a + np.pi, 2 * np.pi) - np.pi) / 2
    want = np.mod(want + np.pi, 2 * np.pi) - np.pi
    assert np.abs(got["roll"] - want).max() <= 1e-12
    got, err = halfway(sto, "--angle-unit", "roll=deg", "--angle-unit", "tilt=deg", "--angle-unit", "deg")
    assert "--angle-unit" not in err
    assert np.abs(got["roll"] - lin).max() <= 1e-12 and np.abs(got["knee_angle_r"] - lin).max() <= 1e-12
    assert np.abs(got["tilt"] - 3.25).max() <= 1e-12
    assert np.abs(np.abs(got["headingrad"]) - np.pi).max() <= 1e-12  # its name's unit wins over --angle-unit deg
    _, err = halfway(sto, "-q")
    assert "note" not in err  # -q hides the note
    import rotcli
    import pyarrow as pa

    table = pa.table({c: np.asarray(v, float) for c, v in cols.items()})
    with pytest.warns(UserWarning) as caught:  # the API says it too, once per column
        rotcli.resample_table(table, "time", step=0.005, device="numpy")
    said = [str(w.message) for w in caught]
    for c in ("knee_angle_r", "roll", "tilt"):
        assert sum(f"column {c!r}" in m for m in said) == 1 and any(f"--angle-unit {c}=deg" in m for m in said), said
    bad = run(["resample", str(sto), "--time", "time", "--step", "0.005", "--angle-unit", "grad"])
    assert bad.code == 2 and "--angle-unit" in bad.err


# ---------------------------------------------------------------- BVH hinge joints


def _hinge_file(tmp_path):
    k = np.arange(N)
    steps = np.where(k % 2 == 0, 8.0, 5.0)
    knee = 170.5 + np.concatenate([[0], np.cumsum(steps[:-1])])  # 170.5 178.5 183.5 (-176.5) ...
    elbow = (np.arange(N) * 10) % 360 - 180  # whole numbers
    ax = 20 * np.sin(k / 15.0)
    az = 30 * np.cos(k / 11.0) + 40
    wrap = lambda v: np.mod(v + 180, 360) - 180  # noqa: E731
    root = _quats(N).as_euler("ZXY", degrees=True)
    frames = [["0", "0", "0"] + [repr(float(a)) for a in root[i]]
              + [repr(float(wrap(knee[i]))), str(int(elbow[i])), repr(float(ax[i])), repr(float(az[i]))] for i in k]
    path = _bvh(tmp_path / "h.bvh", [("Hips", ["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation",
                                               "Yrotation"]), ("Knee", ["Zrotation"]), ("Elbow", ["Xrotation"]),
                                     ("Ankle", ["Xrotation", "Zrotation"])], frames)
    return path, k * 0.1, knee, elbow, ax, az


def test_bvh_joints_with_one_or_two_rotation_channels_are_rotations(tmp_path):
    """Planted bug: 1- and 2-channel joints left to the other columns (Knee through 0, Elbow held
    as whole numbers, Ankle each channel linear)."""
    src, t, knee, elbow, ax, az = _hinge_file(tmp_path)
    out = tmp_path / "h40.bvh"
    r = run(["resample", str(src), "--rate", "40", "--method", "slerp", "-o", str(out), *CHUNK])
    assert r.code == 0, r.err
    got, given = Bvh(out.read_bytes()), Bvh(src.read_bytes())
    assert got.hierarchy == given.hierarchy and got.values.shape[1] == len(given.channels) == 10
    tn = np.arange(got.frames) * 0.025
    # one channel: the short arc, continuous (unwrapped from the first frame: 181, not 1 or -179)
    assert np.abs(got.values[:, 6] - np.interp(tn, t, knee)).max() <= 1e-9
    assert got.values[6, 6] == 181.0 and np.abs(np.diff(got.values[:, 6])).max() < 10
    cont = np.cumsum(np.concatenate([[elbow[0]], np.mod(np.diff(elbow) + 180, 360) - 180]))
    assert np.abs(got.values[:, 7] - np.interp(tn, t, cont)).max() <= 1e-9  # not held at whole numbers
    # two channels: scipy's slerp of Rx(a) Rz(b), in the joint's own two channels
    rot = Slerp(t, Rotation.from_euler("XZY", np.column_stack([ax, az, 0 * ax]), degrees=True))(tn)
    want = rot.as_euler("XZY", degrees=True)
    assert np.abs(got.values[:, 8:10] - want[:, :2]).max() <= 1e-9
    assert np.abs(want[:, 2]).max() < 0.015  # the angle about the absent axis, dropped: second order (0.012)


def test_bvh_resample_unwraps_through_gimbal_lock(tmp_path):
    """Planted bugs: the lock row keeps the conversion's (Z + Y, 90, 0), a 40 degree jump in Z and
    Y; a lock row the input gives with its own split moved to the nearest member."""
    k = np.arange(N)
    x = 90 + 5.0 * np.where(k % 2 == 0, -1, 1)  # every midpoint is X = 90 exactly
    x[::10] = 90  # and every tenth frame is at lock with a split of its own (Z + Y = 70): kept as given
    frames = [["0", "0", "0"] + (["30", repr(float(x[i])), "40"] if x[i] != 90 else ["35", "90", "35"]) for i in k]
    src = _bvh(tmp_path / "g.bvh", [("Hips", ["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation",
                                              "Yrotation"])], frames)
    out = tmp_path / "g20.bvh"
    r = run(["resample", str(src), "--rate", "20", "--method", "slerp", "-o", str(out), *CHUNK])
    assert r.code == 0, r.err
    got = Bvh(out.read_bytes())
    t, tn = k * 0.1, np.arange(got.frames) * 0.05
    want = Slerp(t, Rotation.from_euler("ZXY", np.column_stack([0 * x + 30, x, 0 * x + 40]), degrees=True))(tn)
    err = (Rotation.from_euler("ZXY", got.values[:, 3:6], degrees=True).inv() * want).magnitude()
    assert err.max() <= 1e-12
    mid = (x[:-1] + x[1:]) / 2  # Z and Y constant: the midpoints' X is the mean, mostly 90 (lock)
    assert np.abs(got.values[1::2, 4] - mid).max() <= 1e-9 and (mid == 90).sum() > N // 2
    other = np.arange(got.frames) % 20 != 0
    assert np.abs(got.values[other, 3] - 30).max() <= 1e-6 and np.abs(got.values[other, 5] - 40).max() <= 1e-6
    keys = _tokens(out.read_bytes())[::20]  # the frames at lock in the input: their own split and text
    assert all(row[3:] == ["35", "90", "35"] for row in keys)
    c = run(["convert", str(src), "-o", str(tmp_path / "gc.bvh"), "-q", *CHUNK])
    assert c.code == 0, c.err
    assert _tokens((tmp_path / "gc.bvh").read_bytes()) == _tokens(src.read_bytes())  # nothing to unwrap


# ---------------------------------------------------------------- BVH text


def _tokens(data: bytes):
    return [ln.split() for ln in data.decode().split("MOTION", 1)[1].splitlines()[3:] if ln.strip()]


def test_bvh_convert_keeps_the_text_of_values_that_pass_through(tmp_path):
    """Planted bug: unchanged angles rewritten as the shortest float text (1.3570 -> 1.357)."""
    out = tmp_path / "c.bvh"
    r = run(["convert", str(MOCAPBANK), "-o", str(out), "-q", "--chunk-rows", "64"])
    assert r.code == 0, r.err
    src, got = _tokens(MOCAPBANK.read_bytes()), _tokens(out.read_bytes())
    assert len(src) == len(got) == 455
    a, b = np.array(src, dtype=object), np.array(got, dtype=object)
    same = np.array(a, float) == np.array(b, float)
    assert (a[same] == b[same]).all()  # every value that did not change: its own text
    assert sum(s.endswith("0") and "." in s for s in a[same]) > 1000  # such as 1.3570
    assert 0 < (~same).sum() < same.sum() // 10  # the rest: unwrapped (test_bvh_write checks them)


def test_bvh_resample_writes_the_keys_own_text_at_key_times(tmp_path):
    """Planted bug (#33): angles at key times recomputed (-7.98 -> -7.9799999999999995)."""
    out = tmp_path / "r.bvh"
    r = run(["resample", str(MOCAPBANK), "--step", "0.0166665", "-o", str(out), "-q", "--chunk-rows", "64"])
    assert r.code == 0, r.err
    src, got = _tokens(MOCAPBANK.read_bytes()), _tokens(out.read_bytes())
    assert len(got) == 2 * len(src) - 1
    a, b = np.array(src, dtype=object), np.array(got[::2], dtype=object)
    same = np.array(a, float) == np.array(b, float)
    assert (a[same] == b[same]).all() and same.mean() > 0.9  # the rest: unwrapped (test_bvh_write)
    assert "-7.98" in a[same] and "-7.9799999999999995" not in out.read_text()
    # scipy's ranges (--no-unwrap): the keys whose angles are in them keep their text too
    r = run(["resample", str(MOCAPBANK), "--step", "0.0166665", "-o", str(out), "-q", "--no-unwrap",
             "--overwrite", "--chunk-rows", "64"])
    assert r.code == 0, r.err
    b = np.array(_tokens(out.read_bytes())[::2], dtype=object)
    same = np.array(a, float) == np.array(b, float)
    assert (a[same] == b[same]).all() and "-7.98" in b and "-7.9799999999999995" not in out.read_text()
