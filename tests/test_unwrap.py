"""--unwrap (rotcli/reference/unwrap.py): each row the equivalent value closest to the previous row's.

The oracle is a plain row-by-row search written here: for every row, every candidate the
issue names (Euler: both solutions, each angle shifted by whole turns; axis-angle: both signs,
whole turns; rotation vector: whole turns along the axis), the one nearest to the previous
output row.  scipy checks that every output row is still its rotation to 1e-12 rad.
"""

from __future__ import annotations

import csv
import io
import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from clirun import run
from rotcli.errors import RotcliUsageError
from rotcli.reference.unwrap import Unwrapper, unwrap
from rotcli.specs import EULER_SEQUENCES, parse_spec

TOL = 1e-12


def _euler(rot, seq, deg):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gimbal lock on purpose in some tracks
        return rot.as_euler(seq, degrees=deg)


def _wander(n, seed, turns=3.0):
    """A smooth track that turns several times and passes every Euler sequence's singularity."""
    t = np.linspace(0, 1, n)
    rng = np.random.default_rng(seed)
    w = rng.normal(size=(3, 3))
    angles = np.column_stack([turns * 2 * np.pi * t * (1 + 0.3 * w[0, 0]),
                              np.pi * 1.3 * np.sin(2 * np.pi * t * (1 + abs(w[1, 1]))),
                              -turns * 2 * np.pi * t + 0.4 * np.sin(9 * t)])
    return Rotation.from_euler("ZYX", angles)


def ref_euler(vals, seq, deg):
    """Row by row: of A, the second solution B, each angle shifted by whole turns, the nearest."""
    p = 360.0 if deg else 2 * np.pi
    proper = seq[0].lower() == seq[2].lower()
    out = [vals[0]]
    for a in vals[1:]:
        b = np.array([a[0] + p / 2, -a[1] if proper else p / 2 - a[1], a[2] + p / 2])
        # the distance is a sum over the angles, so each angle's nearest shift is its own
        cands = [c + p * np.round((out[-1] - c) / p) for c in (a, b)]
        dist = [float(np.sum((c - out[-1]) ** 2)) for c in cands]
        out.append(cands[1] if dist[1] < dist[0] - 1e-9 else cands[0])
    return np.array(out)


def ref_rotvec(vals):
    out = [vals[0]]
    for r in vals[1:]:
        u = r / np.linalg.norm(r)
        ks = np.arange(-50, 51)
        cands = r[None, :] + 2 * np.pi * ks[:, None] * u[None, :]
        out.append(cands[np.argmin(np.sum((cands - out[-1]) ** 2, axis=1))])
    return np.array(out)


def ref_axisangle(vals):
    out = [vals[0]]
    ks = 2 * np.pi * np.arange(-50, 51)
    for v in vals[1:]:
        cands = np.concatenate([np.column_stack([np.tile(s * v[:3], (len(ks), 1)), s * v[3] + ks]) for s in (1, -1)])
        out.append(cands[np.argmin(np.sum((cands - out[-1]) ** 2, axis=1))])
    return np.array(out)


def test_three_turns_about_z_are_yaw_0_to_1080_degrees():
    t = np.linspace(0, 3 * 360.0, 721)
    rot = Rotation.from_euler("z", t[:, None], degrees=True)
    raw = rot.as_euler("ZYX", degrees=True)
    assert np.abs(raw[:, 0]).max() <= 180  # scipy's ranges: the yaw wraps
    got = unwrap(raw, parse_spec("euler:ZYX:deg"))
    assert np.abs(got[:, 0] - t).max() < 1e-9
    assert got[0, 0] == 0 and got[-1, 0] == 1080
    assert np.abs(got[:, 1:]).max() < 1e-9
    rv = unwrap(rot.as_rotvec(), parse_spec("rotvec"))
    assert np.abs(rv[:, 2] - np.radians(t)).max() < 1e-12
    r = rot.as_rotvec()
    angle = np.linalg.norm(r, axis=1)
    axis = np.where(angle[:, None] > 0, r / np.where(angle > 0, angle, 1)[:, None], [0, 0, 1.0])
    ua = unwrap(np.column_stack([axis, angle]), parse_spec("axisangle"))
    assert np.abs(ua[:, 3] * ua[:, 2] - np.radians(t)).max() < 1e-12
    assert np.abs(ua[:, 3] - np.radians(t)).max() < 1e-12  # the axis stays +z, the angle grows


@pytest.mark.parametrize("seq", EULER_SEQUENCES + tuple(s.upper() for s in EULER_SEQUENCES))
def test_every_sequence_is_continuous_exact_and_the_nearest_equivalent(seq):
    rot = _wander(200, seed=len(seq) + ord(seq[0]) + (seq.isupper()))
    for deg in (False, True):
        spec = parse_spec(f"euler:{seq}" + (":deg" if deg else ""))
        raw = _euler(rot, seq, deg)
        got = unwrap(raw, spec)
        err = (Rotation.from_euler(seq, got, degrees=deg).inv() * rot).magnitude()
        assert err.max() < TOL
        assert np.abs(got - ref_euler(raw, seq, deg)).max() < 1e-9
        half = 180.0 if deg else np.pi
        assert np.abs(np.diff(got, axis=0)).max() < half  # no step of half a turn or more
        assert np.abs(np.diff(raw, axis=0)).max() > half  # while the plain output wraps


def test_tait_bryan_takes_the_second_solution_through_the_middle_singularity():
    pitch = np.linspace(0, 170, 341)  # pitch beyond 90: scipy folds it back with yaw and roll + 180
    rot = Rotation.from_euler("ZYX", np.column_stack([np.full_like(pitch, 10), pitch, np.full_like(pitch, 20)]),
                              degrees=True)
    raw = _euler(rot, "ZYX", True)
    assert raw[:, 1].max() <= 90
    got = unwrap(raw, parse_spec("euler:ZYX:deg"))
    lock = pitch == 90  # at the singularity scipy sets the third angle to 0 and the first takes their sum
    assert lock.sum() == 1 and np.abs(raw[lock] - [10 - 20, 90, 0]).max() < 1e-9
    # unwrapped, the lock row is the member of its family nearest to the previous row (#32)
    assert np.abs(got[lock] - [10, 90, 20]).max() < 1e-9
    assert np.abs(got[:, 1] - pitch).max() < 1e-6
    assert np.abs(got[:, 0] - 10).max() < 1e-6 and np.abs(got[:, 2] - 20).max() < 1e-6
    assert (Rotation.from_euler("ZYX", got, degrees=True).inv() * rot).magnitude().max() < TOL


@pytest.mark.parametrize("spec", ["rotvec", "rotvec:deg", "axisangle", "euler:zxz", "euler:XYZ:deg"])
def test_random_rows_follow_the_rule_and_chunks_change_nothing(spec):
    s = parse_spec(spec)
    rot = Rotation.random(600, random_state=7)
    if s.kind == "rotvec":
        vals = rot.as_rotvec(degrees=s.degrees)
    elif s.kind == "axisangle":
        rv = rot.as_rotvec()
        vals = np.column_stack([rv / np.linalg.norm(rv, axis=1, keepdims=True), np.linalg.norm(rv, axis=1)])
    else:
        vals = _euler(rot, s.layout, s.degrees)
    whole = unwrap(vals, s)
    if s.kind == "rotvec":
        f = np.pi / 180 if s.degrees else 1.0
        assert np.abs(whole * f - ref_rotvec(vals * f)).max() < 1e-9
        assert (Rotation.from_rotvec(whole, degrees=s.degrees).inv() * rot).magnitude().max() < TOL
    elif s.kind == "axisangle":
        assert np.abs(whole - ref_axisangle(vals)).max() < 1e-9
        back = Rotation.from_rotvec(whole[:, :3] * whole[:, 3:])
        assert (back.inv() * rot).magnitude().max() < TOL
    else:
        assert np.abs(whole - ref_euler(vals, s.layout, s.degrees)).max() < 1e-9
    w = Unwrapper(s)
    for n in (1, 2, 3, 50, 97, 1000):
        w.reset()
        parts = [w(vals[i:i + n]) for i in range(0, len(vals), n)]
        assert np.array_equal(np.concatenate(parts), whole), n


def test_smooth_rotation_vector_through_identity_and_many_turns():
    t = np.linspace(0, 30, 6001)
    rot = Rotation.from_rotvec(np.column_stack([3 * np.sin(t), 5 * np.cos(t / 2), 0.7 * t]))
    raw = rot.as_rotvec()
    got = unwrap(raw, parse_spec("rotvec"))
    assert np.abs(got - ref_rotvec(raw)).max() < 1e-9
    assert np.linalg.norm(np.diff(got, axis=0), axis=1).max() < 0.05
    assert np.linalg.norm(np.diff(raw, axis=0), axis=1).max() > 5  # the wraps it removed
    assert (Rotation.from_rotvec(got).inv() * rot).magnitude().max() < TOL


def test_nan_rows_stay_and_the_next_row_follows_the_last_finite_one():
    t = np.linspace(0, 720, 181)
    raw = Rotation.from_euler("z", t[:, None], degrees=True).as_euler("ZYX", degrees=True)
    raw[50:53] = np.nan
    got = unwrap(raw, parse_spec("euler:ZYX:deg"))
    assert np.isnan(got[50:53]).all()
    keep = np.isfinite(got[:, 0])
    assert np.abs(got[keep, 0] - t[keep]).max() < 1e-9


def test_quaternions_and_matrices_are_a_usage_error():
    for spec in ("quat", "matrix", "mrp", "6d"):
        with pytest.raises(RotcliUsageError, match="--unwrap applies to Euler"):
            Unwrapper(parse_spec(spec))


# ------------------------------------------------------------------ through the CLI
def _track_csv(path, n=361):
    t = np.arange(n) / 100.0
    rot = Rotation.from_euler("ZYX", np.column_stack([np.linspace(0, 1080, n), 20 * np.sin(t), np.zeros(n)]),
                              degrees=True)
    q = rot.as_quat(scalar_first=True)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "qw", "qx", "qy", "qz"])
        for ti, row in zip(t, q):
            w.writerow([repr(float(ti))] + [repr(float(v)) for v in row])
    return t, rot


def _read(out: bytes):
    rows = list(csv.reader(io.StringIO(out.decode())))
    return rows[0], np.array(rows[1:], dtype=float)


@pytest.mark.parametrize("verb", ["convert", "resample"])
def test_cli_unwrap_on_and_off(tmp_path, verb, monkeypatch):
    """Planted bug caught: p.unwrap.reset() before each chunk in rotcli/conversion/tables.py."""
    monkeypatch.setattr("rotcli.cli.io_options.MIN_CHUNK_ROWS", 1)  # chunks of 7 rows, as asked
    src = tmp_path / "track.csv"
    t, rot = _track_csv(src)
    args = [verb, str(src), "--to", "euler:ZYX:deg", "-q"]
    if verb == "resample":
        args += ["--time", "t", "--step", "0.01"]
    off = run(args)
    on = run(args + ["--unwrap"])
    small = run(args + ["--unwrap", "--chunk-rows", "7"])
    assert off.code == 0 and on.code == 0 and small.code == 0, off.err + on.err + small.err
    head, a = _read(off.out)
    _, b = _read(on.out)
    cols = [head.index(c) for c in ("Z1_deg", "Y2_deg", "X3_deg")]
    assert np.abs(a[:, cols[0]]).max() <= 180 and np.abs(np.diff(a[:, cols[0]])).max() > 300
    assert np.abs(b[:, cols[0]] - np.linspace(0, 1080, len(t))).max() < 1e-9
    assert np.abs(np.diff(b[:, cols], axis=0)).max() < 180
    _, c = _read(small.out)  # streamed in chunks of 7 rows (52 chunks): the same angles
    assert np.abs(c[:, cols[0]] - np.linspace(0, 1080, len(t))).max() < 1e-9
    for vals in (a, b, c):
        back = Rotation.from_euler("ZYX", vals[:, cols], degrees=True)
        assert (back.inv() * rot).magnitude().max() < TOL
    assert small.out == on.out


def test_cli_unwrap_restarts_with_each_by_track(tmp_path):
    n = 121
    rot = Rotation.from_euler("z", np.linspace(0, 720, n)[:, None], degrees=True)
    q = rot.as_quat(scalar_first=True)
    lines = ["id,t,qw,qx,qy,qz"]
    for tr in ("a", "b"):
        lines += [f"{tr},{i / 10!r},{','.join(repr(float(v)) for v in q[i])}" for i in range(n)]
    src = tmp_path / "two.csv"
    src.write_text("\n".join(lines) + "\n")
    r = run(["resample", str(src), "--time", "t", "--step", "0.1", "--by", "id", "--to", "euler:ZYX:deg",
             "--unwrap", "-q"])
    assert r.code == 0, r.err
    rows = list(csv.reader(io.StringIO(r.out.decode())))
    z = [float(row[rows[0].index("Z1_deg")]) for row in rows[1:]]
    assert len(z) == 2 * n
    assert np.abs(np.array(z[:n]) - np.linspace(0, 720, n)).max() < 1e-9
    assert np.abs(np.array(z[n:]) - np.linspace(0, 720, n)).max() < 1e-9  # starts again at 0, not 720


def test_cli_unwrap_on_quaternion_output_is_a_usage_error(tmp_path):
    src = tmp_path / "track.csv"
    _track_csv(src, 10)
    out = tmp_path / "o.csv"
    r = run(["convert", str(src), "--to", "quat", "--unwrap", "-o", str(out)])
    assert r.code == 2 and r.error_lines and "--unwrap applies to Euler" in r.err and not out.exists()


@pytest.mark.parametrize("seq,lock", [("ZXY", 90.0), ("zxy", -90.0), ("XYZ", 90.0), ("ZXZ", 0.0), ("yzy", 180.0)])
def test_rows_at_gimbal_lock_take_the_family_member_nearest_the_previous_row(seq, lock):
    """Planted bug: lock rows keep scipy's third angle 0 (a jump in two channels).  A track sits
    at lock for 2950 of its 3000 rows while its first and third angles turn slowly.  Oracle, row
    by row in plain Python: the family of a lock row is the lines x + s*y = sigma (+ turns) at
    the middle angle ``lock``; the output is the point of those lines nearest the previous row."""
    n = 3000
    k = np.arange(n)
    a, c = 30 + 0.07 * k, 40 + 0.05 * k
    mid = np.full(n, lock)
    mid[:50] = lock + np.linspace(20, 0.5, 50) * (-1 if lock > 0 else 1)
    rot = Rotation.from_euler(seq, np.column_stack([a, mid, c]), degrees=True)
    raw = _euler(rot, seq, True)
    assert np.abs(raw[50:, 2]).max() == 0  # scipy: the third angle 0 at lock
    spec = parse_spec(f"euler:{seq}:deg")
    got = unwrap(raw, spec)
    assert (Rotation.from_euler(seq, got, degrees=True).inv() * rot).magnitude().max() < TOL
    # s: which of x + y, x - y the rotation at lock depends on (scipy decides)
    base = Rotation.from_euler(seq, [[10.0, lock, 20.0]], degrees=True)
    s = 1.0 if (base.inv() * Rotation.from_euler(seq, [[9.0, lock, 21.0]], degrees=True)).magnitude()[0] < 1e-9 else -1.0
    prev = got[49]
    for i in range(50, n):
        sigma = raw[i, 0] + s * raw[i, 2]
        cands = []
        for m in range(-3, 4):
            t = (sigma + 360 * m - (prev[0] + s * prev[2])) / 2
            cands.append((prev[0] + t, prev[2] + s * t))
        best = min(cands, key=lambda q: (q[0] - prev[0]) ** 2 + (q[1] - prev[2]) ** 2)
        assert abs(got[i, 0] - best[0]) < 1e-9 and abs(got[i, 2] - best[1]) < 1e-9, (i, got[i], best)
        prev = got[i]
    assert np.abs(np.diff(got[:, [0, 2]], axis=0)).max() < 1.0  # no jump
    w = Unwrapper(spec)  # chunks change nothing, also inside a run at lock
    assert np.array_equal(np.concatenate([w(part) for part in np.array_split(raw, 7)]), got)
