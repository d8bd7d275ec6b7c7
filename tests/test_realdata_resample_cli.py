"""`rotcli resample` end to end on the real exports that have a time column.

The oracle is scipy: the file is read by hand (the readers of test_realdata_cli), the valid
rows are the keys, and scipy's Slerp on times relative to the first key (exact for int64 ns)
gives the expected rotation at each output time.  Checked: slerp within 1e-12 rad, keys
reproduced wherever an output time is an input time (slerp and squad), the ns time column
stays integer on the exact grid, and gaps (TUM's dropped frames, OptiTrack's frame jumps and
untracked rows) are NaN with --max-gap and interpolated without it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from clirun import run
from test_realdata_cli import (DATA, REAL, _floats, _parse_csv, raw_csv_after_header, raw_opensim,
                               raw_optitrack, raw_qualisys, raw_sto, raw_whitespace, scipy_rotation)

TOL = 1e-12
KEY_TOL = 1e-15  # a key comes back as itself, up to the last bit or two


@dataclass
class Track:
    file: str
    raw: object
    time: str  # time column name
    tcol: int  # its index in the raw rows
    rate: str
    groups: list  # (raw indices in src order, src spec, output names)
    args: list = field(default_factory=list)
    ns: bool = False
    copy: str | None = None


OPTI = [(list(range(b, b + 4)), "quat:xyzw", [f"device0{d} Rotation {a}" for a in "XYZW"])
        for b, d in ((2, 2), (10, 3), (18, 5))]
IMUS = ["torso", "pelvis", "tibia_r", "femur_r", "tibia_l", "femur_l", "calcn_r", "calcn_l"]

TRACKS = {
    "euroc": Track("euroc_V102_groundtruth_first2000.csv", raw_csv_after_header, "#timestamp", 0, "50",
                   [([4, 5, 6, 7], "quat:wxyz", ["q_RS_w []", "q_RS_x []", "q_RS_y []", "q_RS_z []"])],
                   args=["--time-unit", "ns"], ns=True),
    "tum": Track("tum_freiburg1_xyz-groundtruth.txt", lambda p: raw_whitespace(p, 3), "timestamp", 0, "30",
                 [([4, 5, 6, 7], "quat:xyzw", ["qx", "qy", "qz", "qw"])]),
    "sensorlogger_android": Track("sensorlogger_skiing_Orientation.csv", raw_csv_after_header, "time", 0, "10",
                                  [([4, 3, 2, 5], "quat:xyzw", ["qx", "qy", "qz", "qw"])],
                                  args=["--time-unit", "ns"], ns=True),
    "sensorlogger_ios": Track("sensorlogger_ios_fall_Orientation_first3000.csv", raw_csv_after_header,
                              "seconds_elapsed", 1, "60", [([6, 3, 7, 4], "quat:wxyz", ["qw", "qx", "qy", "qz"])]),
    "optitrack": Track("optitrack_motive_pathviewr_example.csv", raw_optitrack, "Time (Seconds)", 1, "10", OPTI),
    "qualisys": Track("qualisys_6D_PSVH_frames3001-6000.tsv", raw_qualisys, "Time", 1, "50",
                      [(list(range(9, 18)), "matrix:col", [f"Rot[{k}]" for k in range(9)])]),
    "opensim": Track("opensim_subject01_walk1_ik.mot", raw_opensim, "time", 0, "100",
                     [([1, 2, 3], "euler:ZXY:deg", ["pelvis_tilt", "pelvis_list", "pelvis_rotation"])],
                     args=["--from", "euler:ZXY:deg", "-c", "pelvis_tilt,pelvis_list,pelvis_rotation"],
                     copy="opensim_subject01_walk1_ik.mot"),
    "opensense": Track("opensense_xsens_quaternions_RHJCSwinger.sto", raw_sto, "time", 0, "50",
                       [(list(range(1 + 4 * j, 5 + 4 * j)), "quat:wxyz", [f"{m}_imu_q{c}" for c in "wxyz"])
                        for j, m in enumerate(IMUS)],
                       copy="opensense_quaternions_excerpt.sto"),
}

PARAMS = [pytest.param(k, "real", id=f"{k}-real") for k in TRACKS] + \
    [pytest.param(k, "copy", id=f"{k}-copy") for k, t in TRACKS.items() if t.copy]


def _path(track, where):
    p = (DATA / track.copy) if where == "copy" else (REAL / track.file)
    if not p.exists():
        pytest.skip(f"{p} is absent")
    return p


def _resample(track, path, *extra):
    r = run(["resample", path, "--time", track.time, "--rate", track.rate, *track.args, *extra])
    assert r.code == 0, r.err
    assert "Traceback" not in r.err
    if track.time.startswith("#"):  # EuRoC: the header line comes back as the input wrote it
        first = open(_path(track, "real"), "rb").readline().rstrip(b"\r\n")
        assert r.out.split(b"\n", 1)[0] == first
    head, rows = _parse_csv(r.out)
    return [h.strip() for h in head], rows


def _times(rows, col, ns):
    if ns:
        return np.array([int(r[col]) for r in rows], dtype=np.int64)
    return np.array([float(r[col]) for r in rows])


def _rel(t, t0):
    return (t - t0).astype(np.float64)  # int64 ns: exact before the cast


def _oracle(track, raw, out_t, idx, src, max_gap=None):
    """scipy's rotations at out_t (None where NaN is expected), from the valid rows as keys."""
    t = _times(raw, track.tcol, track.ns)
    vals = _floats(raw, idx)
    ok = np.isfinite(vals).all(axis=1)
    tk, rk = t[ok], scipy_rotation(vals[ok], src)
    t0 = tk[0]
    s = Slerp(_rel(tk, t0), rk)
    rel_out = _rel(out_t, t0)
    inside = (rel_out >= 0) & (rel_out <= _rel(tk[-1:], t0)[0])
    want_nan = ~inside
    if max_gap is not None:
        scale = 1e9 if track.ns else 1.0
        j = np.searchsorted(tk, out_t, side="right")  # keys tk[j-1] <= t < tk[j]
        on_key = np.isin(out_t, tk)
        jj = np.clip(j, 1, len(tk) - 1)
        long_gap = (tk[jj] - tk[jj - 1]) / scale > max_gap
        want_nan |= long_gap & ~on_key & inside
    pick = ~want_nan
    return (s(rel_out[pick]) if pick.any() else None), want_nan, tk, vals[ok]


def _got_rotation(out, head, names, src):  # noqa: ARG001 - src documents the layout
    return _floats(out, [head.index(n) for n in names])


@pytest.mark.parametrize("key,where", PARAMS)
def test_slerp_matches_scipy_and_reproduces_keys(key, where):
    track = TRACKS[key]
    path = _path(track, where)
    raw = track.raw(path)
    head, out = _resample(track, path, "--method", "slerp")
    assert head[track.tcol] == track.time  # the time column stays where it was
    out_t = _times(out, head.index(track.time), track.ns)
    t_in = _times(raw, track.tcol, track.ns)
    assert out_t[0] == t_in[0] and out_t[-1] <= t_in[-1]
    assert np.all(np.diff(out_t) > 0)
    hits_total = 0
    for idx, src, names in track.groups:
        got = _got_rotation(out, head, names, src)
        want, want_nan, tk, kvals = _oracle(track, raw, out_t, idx, src)
        assert not want_nan.any()
        g = scipy_rotation(got, src)
        err = (g.inv() * want).magnitude()
        assert err.max() < TOL, f"{names[0]}: slerp differs from scipy by {err.max():.3g} rad"
        # keys: an output time that is an input time gives that row's rotation back
        hit = np.flatnonzero(np.isin(out_t, tk))
        hits_total += hit.size
        if hit.size:
            k = np.searchsorted(tk, out_t[hit])
            e = (scipy_rotation(got[hit], src).inv() * scipy_rotation(kvals[k], src)).magnitude()
            assert e.max() <= 8 * KEY_TOL, f"{names[0]}: a key comes back {e.max():.3g} rad off"
    assert hits_total >= 1  # at least the first sample is a key


@pytest.mark.parametrize("key", ["qualisys", "optitrack", "opensense"])
def test_squad_also_passes_through_the_keys(key):
    track = TRACKS[key]
    path = _path(track, "real")
    raw = track.raw(path)
    head, out = _resample(track, path, "--method", "squad")
    out_t = _times(out, head.index(track.time), track.ns)
    t = _times(raw, track.tcol, track.ns)
    for idx, src, names in track.groups[:3]:
        vals = _floats(raw, idx)
        ok = np.isfinite(vals).all(axis=1)
        tk = t[ok]
        hit = np.flatnonzero(np.isin(out_t, tk))
        assert hit.size > 10
        got = _got_rotation(out, head, names, src)[hit]
        k = np.searchsorted(tk, out_t[hit])
        e = (scipy_rotation(got, src).inv() * scipy_rotation(vals[ok][k], src)).magnitude()
        assert e.max() <= 8 * KEY_TOL


@pytest.mark.parametrize("key", ["euroc", "sensorlogger_android"])
def test_nanosecond_time_column_stays_integer_on_the_exact_grid(key):
    track = TRACKS[key]
    path = _path(track, "real")
    raw = track.raw(path)
    head, out = _resample(track, path, "--method", "slerp")
    cells = [r[head.index(track.time)] for r in out]
    assert all(c.isdigit() and len(c) == 19 for c in cells)  # integer text, no '.0', no exponent
    t0 = int(raw[0][track.tcol])
    step = 10**9 // int(track.rate)
    assert [int(c) for c in cells] == [t0 + k * step for k in range(len(cells))]
    assert int(cells[-1]) <= int(raw[-1][track.tcol]) < int(cells[-1]) + step


def test_euroc_times_file_of_input_timestamps_gives_the_keys_back(tmp_path):
    track = TRACKS["euroc"]
    path = _path(track, "real")
    raw = track.raw(path)
    picked = [r[0] for r in raw[::7]]
    times = tmp_path / "t.csv"
    times.write_text("timestamp\n" + "\n".join(picked) + "\n")
    r = run(["resample", path, "--time", "timestamp", "--time-unit", "ns", "--times", times, "--method", "squad"])
    assert r.code == 0, r.err
    head, out = _parse_csv(r.out)
    assert [row[0] for row in out] == picked
    # every output row is an input row: all columns come back (rotation up to the hemisphere)
    for a, b in zip(raw[::7], out):
        assert [float(x) for x in a[1:4] + a[8:]] == [float(x) for x in b[1:4] + b[8:]]
    q_in = _floats(raw[::7], [4, 5, 6, 7])
    q_in /= np.linalg.norm(q_in, axis=1, keepdims=True)
    q_out = _floats(out, [4, 5, 6, 7])
    sign = np.sign(np.sum(q_in * q_out, axis=1))
    assert np.abs(q_out - sign[:, None] * q_in).max() < 4 * KEY_TOL
    # the two hemisphere flips of the excerpt are gone: keys were aligned before interpolating
    assert (np.sum(q_out[1:] * q_out[:-1], axis=1) > 0).all()


def _gap_check(track, path, max_gap, extra=()):
    raw = track.raw(path)
    head, out = _resample(track, path, "--method", "slerp", "--max-gap", str(max_gap), *extra)
    out_t = _times(out, head.index(track.time), track.ns)
    n_nan = []
    for idx, src, names in track.groups:
        got = _got_rotation(out, head, names, src)
        want, want_nan, _, _ = _oracle(track, raw, out_t, idx, src, max_gap=max_gap)
        is_nan = np.isnan(got).all(axis=1)
        assert np.array_equal(is_nan, want_nan), f"{names[0]}: NaN rows differ from the gaps"
        assert np.isfinite(got[~is_nan]).all()
        err = (scipy_rotation(got[~is_nan], src).inv() * want).magnitude()
        assert err.max() < TOL
        n_nan.append(int(is_nan.sum()))
    return n_nan, head, out


def test_tum_dropped_frames_gap_is_nan_with_max_gap():
    track = TRACKS["tum"]
    path = _path(track, "real")
    (n,), head, out = _gap_check(track, path, 0.05, ("--rate", "100"))
    assert 9 <= n <= 11  # one 0.11 s gap at 100 Hz
    (n,), _, _ = _gap_check(track, path, 0.2, ("--rate", "100"))
    assert n == 0  # a longer allowance interpolates across it


def test_optitrack_frame_jumps_and_untracked_rows_are_nan_with_max_gap():
    track = TRACKS["optitrack"]
    path = _path(track, "real")
    n, head, out = _gap_check(track, path, 0.05)
    # frame jumps of 35.6 + 109.5 + 98.5 + 76.0 s at 10 Hz: about 3196 samples in gaps, for every body
    assert all(3150 < k < 3250 for k in n)
    assert n[2] > n[0]  # device05 is also untracked for 186 rows: those are not keys
    # integer columns take the nearest earlier key's value: Frame at a key time is that frame
    t_in = _times(track.raw(path), 1, False)
    frames = {t: r[0] for t, r in zip(t_in, track.raw(path))}
    ti = head.index("Time (Seconds)")
    hits = [(r[0], frames[float(r[ti])]) for r in out if float(r[ti]) in frames]
    assert len(hits) > 50 and all(a == b for a, b in hits)
