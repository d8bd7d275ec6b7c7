"""convert/resample --angvel/--angacc, rotcli integrate and plot --as rates (issue 24; docs/rates.md).

Oracles are written here: closed-form constant-rate and coning tracks (tests/rates_oracle.py,
scipy only), scipy's rotvec of the relative rotation for slerp segments, and central
differences of resample's own output for squad.
"""

from __future__ import annotations

import io
import os

import numpy as np
import pyarrow.csv as pacsv
import pytest
from scipy.spatial.transform import Rotation

from clirun import run
from rates_oracle import angle_between, coning, constant_track, uneven_times

W_CONST = np.array([0.7, -1.9, 0.45])  # rad/s


def _engines():
    from rotcli.engine.device import list_devices

    return ["numpy"] + (["cpu"] if any(d.default for d in list_devices()) else [])


ENGINES = _engines()


def write_csv(path, t, q, extra=None, names=("qw", "qx", "qy", "qz"), tname="t"):
    cols = {tname: t}
    if extra:
        cols.update(extra)
    for j, n in enumerate(names):
        cols[n] = q[:, j]
    keys = list(cols)
    with open(path, "w") as f:
        f.write(",".join(keys) + "\n")
        for i in range(len(t)):
            f.write(",".join(repr(float(cols[k][i])) if not isinstance(cols[k][i], str) else cols[k][i]
                             for k in keys) + "\n")
    return str(path)


def read(out: bytes):
    return pacsv.read_csv(io.BytesIO(out))


def cols(table, names):
    return np.column_stack([table.column(n).to_numpy() for n in names]).astype(np.float64)


@pytest.fixture(scope="module")
def const_file(tmp_path_factory):
    """1,500 rows (above the 1,024-row chunk floor), uneven steps, random quaternion signs."""
    t = uneven_times(1500, 0.01, t0=3.0, seed=5)
    q, rot = constant_track(t, W_CONST, flip_seed=2)
    path = write_csv(tmp_path_factory.mktemp("rates") / "const.csv", t, q)
    return path, t, rot


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("frame", ["body", "world"])
def test_convert_constant_rate_exact(const_file, engine, frame):
    """Constant rate on uneven steps, streamed in chunks of 1,024: exact to 1e-12 relative in
    both frames.  Planted bug (caught): ConvertRates._feed wrote each rate one row early (at - 1)."""
    path, t, rot = const_file
    r = run(["convert", path, "--to", "quat", "--angvel", frame, "--angacc", frame, "--chunk-rows", "1024",
             "--device", engine, "-q"])
    assert r.code == 0, r.err
    tab = read(r.out)
    assert tab.column_names == ["t", "qw", "qx", "qy", "qz", "wx", "wy", "wz", "ax", "ay", "az"]
    w = cols(tab, ["wx", "wy", "wz"])
    want = np.tile(W_CONST, (len(t), 1)) if frame == "body" else rot.apply(W_CONST)
    np.testing.assert_allclose(w, want, rtol=0, atol=1e-12 * np.linalg.norm(W_CONST))
    np.testing.assert_allclose(cols(tab, ["ax", "ay", "az"]), 0.0, rtol=0, atol=2e-9)


def test_convert_epoch_decimal_times_exact(tmp_path):
    """Epoch seconds with nine decimals (TUM's form): the steps are exact differences of ns, so
    a constant rate stays exact to 1e-12 relative (a double of 1.4e9 s is off by up to 1.2e-7 s:
    2e-5 of a 5 ms step); integrate reads them so too.  Planted bug (caught): exact_text always
    False (the double path)."""
    rng = np.random.default_rng(21)
    ns = 1403715524_907143168 + np.concatenate([[0], np.cumsum(rng.integers(2_000_000, 8_000_000, 1499))])
    rel = (ns - ns[0]).astype(np.float64) / 1e9
    q, _ = constant_track(rel, W_CONST)
    with open(tmp_path / "tum.csv", "w") as f:
        f.write("timestamp,qw,qx,qy,qz\n")
        for k in range(len(ns)):
            f.write(f"{ns[k] // 10**9}.{ns[k] % 10**9:09d}," + ",".join(repr(float(v)) for v in q[k]) + "\n")
    outs = set()
    for chunk in ("1024", "262144"):
        r = run(["convert", tmp_path / "tum.csv", "--to", "quat", "--angvel", "body", "-q", "--chunk-rows", chunk])
        assert r.code == 0, r.err
        outs.add(r.out)
        w = cols(read(r.out), ["wx", "wy", "wz"])
        np.testing.assert_allclose(w, np.tile(W_CONST, (len(ns), 1)), rtol=0, atol=1e-12 * np.linalg.norm(W_CONST))
    assert len(outs) == 1
    (tmp_path / "gyro.csv").write_bytes(outs.pop())
    r = run(["integrate", tmp_path / "gyro.csv", "-c", "wx,wy,wz", "--to", "quat", "-q", "--out-columns",
             "iw,ix,iy,iz", "--initial", "quat=" + ",".join(repr(float(v)) for v in q[0])])
    assert r.code == 0, r.err
    assert angle_between(cols(read(r.out), ["iw", "ix", "iy", "iz"]), q).max() < 1e-12


@pytest.mark.parametrize("engine", ENGINES)
def test_convert_single_precision(tmp_path, engine):
    """--precision single: within 1e-5 relative at 0.04 rad a step (docs/rates.md: float32
    quaternions resolve about 6e-8 rad, so finer steps need double)."""
    t = np.arange(1200) * 0.02
    q, rot = constant_track(t, W_CONST)
    path = write_csv(tmp_path / "s.csv", t, q)
    r = run(["convert", path, "--to", "quat", "--angvel", "world", "--precision", "single", "--device", engine, "-q"])
    assert r.code == 0, r.err
    w = cols(read(r.out), ["wx", "wy", "wz"])
    assert np.abs(w - rot.apply(W_CONST)).max() < 1e-5 * np.linalg.norm(W_CONST)


def test_convert_deg_and_out_columns(const_file):
    """:deg gives deg/s; --out-columns names the rate columns after the group's own."""
    path, t, _ = const_file
    r = run(["convert", path, "--to", "euler:ZYX:deg", "--angvel", "body:deg", "-q",
             "--out-columns", "yaw,pitch,roll,gx,gy,gz"])
    assert r.code == 0, r.err
    tab = read(r.out)
    assert tab.column_names == ["t", "yaw", "pitch", "roll", "gx", "gy", "gz"]
    np.testing.assert_allclose(cols(tab, ["gx", "gy", "gz"]), np.degrees(np.tile(W_CONST, (len(t), 1))),
                               rtol=0, atol=1e-10)


def test_convert_coning_second_order(tmp_path):
    """Coning motion, closed-form w_b and a_w: velocity errors (all rows) shrink by about 4 when
    the step halves; acceleration (interior rows: the 4-row end windows' error depends on the
    last random steps) by more than 3.6 (third order on uneven steps, docs/rates.md)."""
    errs = []
    for h in (0.02, 0.01):
        t = uneven_times(int(3.0 / h), h, seed=3)
        q, _, w_b, _, _, a_w = coning(t)
        path = write_csv(tmp_path / f"c{h}.csv", t, q)
        r = run(["convert", path, "--to", "quat", "--angvel", "body", "--angacc", "world", "-q"])
        assert r.code == 0, r.err
        tab = read(r.out)
        ev = np.abs(cols(tab, ["wx", "wy", "wz"]) - w_b).max()
        ea = np.abs(cols(tab, ["ax", "ay", "az"]) - a_w)[5:-5].max()
        errs.append((ev, ea))
    (v1, a1), (v2, a2) = errs
    assert v1 < 1e-3 and v2 < 3e-4, errs
    assert 3.5 < v1 / v2 < 4.5, errs
    assert a2 < a1 / 3.6, errs


@pytest.fixture(scope="module")
def tracks_file(tmp_path_factory):
    """Two interleaved tracks (every third row is 'a') at different constant rates, 3,000 rows,
    a NaN row in 'b' and a 0.5 s gap in 'a' across which its rate changes."""
    n = 3000
    t = uneven_times(n, 0.004, seed=11)
    lab = np.where(np.arange(n) % 3 == 0, "a", "b")
    wa1, wa2, wb = np.array([0.3, 0.2, -1.0]), np.array([-2.0, 0.5, 0.1]), np.array([1.1, -0.4, 0.8])
    t[lab == "a"] += np.where(np.arange(n)[lab == "a"] >= 1500, 0.5, 0.0)  # a's gap
    order = np.argsort(t, kind="stable")
    t, lab = t[order], lab[order]
    q = np.empty((n, 4))
    want = np.empty((n, 3))
    ia, ib = lab == "a", lab == "b"
    ta = t[ia]
    cut = ta[np.argmax(np.diff(ta)) + 1]  # the first row after a's gap
    first = ta < cut
    qa1, r1 = constant_track(ta[first], wa1)
    r2 = r1[-1] * Rotation.from_rotvec(np.outer(ta[~first] - ta[first][-1], wa2))  # new rate across the gap
    qa = np.vstack([qa1, r2.as_quat(scalar_first=True)])
    q[ia] = qa
    want[ia] = np.where(first[:, None], wa1, wa2)
    qb, _ = constant_track(t[ib], wb, flip_seed=4)
    q[ib] = qb
    want[ib] = wb
    nan_row = np.flatnonzero(ib)[700]
    q[nan_row] = np.nan
    path = write_csv(tmp_path_factory.mktemp("tracks") / "tracks.csv", t, q, extra={"body": list(lab)})
    return path, want, nan_row


def test_convert_by_tracks_gap_nan(tracks_file):
    """--by: each track alone; --max-gap: one-sided beside a's gap (exact on both sides of it);
    a NaN row gives NaN and its neighbours stay exact.  Planted bug (caught): the rows of a
    batch fed to the streams in file order, not by track (rows = np.arange(n) for every label)."""
    path, want, nan_row = tracks_file
    r = run(["convert", path, "--to", "quat", "--angvel", "body", "--by", "body", "--max-gap", "0.1",
             "--chunk-rows", "1024", "-q"])
    assert r.code == 0, r.err
    w = cols(read(r.out), ["wx", "wy", "wz"])
    assert np.isnan(w[nan_row]).all()
    ok = np.ones(len(w), dtype=bool)
    ok[nan_row] = False
    np.testing.assert_allclose(w[ok], want[ok], rtol=0, atol=1e-10)
    # without --max-gap the rows beside a's gap mix the two rates
    r2 = run(["convert", path, "--to", "quat", "--angvel", "body", "--by", "body", "-q"])
    w2 = cols(read(r2.out), ["wx", "wy", "wz"])
    assert np.nanmax(np.abs(w2 - want)) > 1e-3


@pytest.mark.parametrize("engine", ENGINES)
def test_convert_chunk_rows_byte_identical(tracks_file, engine):
    """Output bytes are the same for every --chunk-rows (tracks, gap, NaN row, both options).
    Planted bug (caught): RateStream kept 1 row of context between chunks (keep = end - 1)."""
    path, _, _ = tracks_file
    outs = set()
    for chunk in ("1024", "1500", "262144"):
        r = run(["convert", path, "--to", "matrix", "--angvel", "world:deg", "--angacc", "body", "--by", "body",
                 "--max-gap", "0.1", "--chunk-rows", chunk, "--device", engine, "-q"])
        assert r.code == 0, r.err
        outs.add(r.out)
    assert len(outs) == 1


def test_convert_frames_apply_first(const_file):
    """--pre moves the world rate (PRE w_w), --post the body rate (POST^T w_b)."""
    path, t, rot = const_file
    post = Rotation.from_euler("XYZ", [30, -40, 70], degrees=True)
    pre = Rotation.from_euler("ZYX", [10, 20, 30], degrees=True)
    r = run(["convert", path, "--to", "quat", "--angvel", "body", "-q", "--post", "euler:XYZ:deg=30,-40,70"])
    np.testing.assert_allclose(cols(read(r.out), ["wx", "wy", "wz"]), np.tile(post.inv().apply(W_CONST), (len(t), 1)),
                               rtol=0, atol=1e-11)
    r = run(["convert", path, "--to", "quat", "--angvel", "world", "-q", "--pre", "euler:ZYX:deg=10,20,30"])
    np.testing.assert_allclose(cols(read(r.out), ["wx", "wy", "wz"]), pre.apply(rot.apply(W_CONST)), rtol=0, atol=1e-11)


def test_convert_relative_to_joint_rate(tmp_path):
    """--relative-to: the rates of REF^-1 G (a joint); planted bug (caught): group_quats without
    ref_quats, which gives G's own rate.  REF turns at one constant rate and
    G = REF exp(w_j t) Q, so the joint's body rate is Q^T w_j and its world rate w_j."""
    t = uneven_times(300, 0.01, seed=9)
    w_ref, w_j = np.array([1.5, -0.3, 0.2]), np.array([-0.4, 0.9, 0.6])
    q_ref, r_ref = constant_track(t, w_ref)
    post = Rotation.from_euler("XYZ", [20, 30, -50], degrees=True)
    g = r_ref * Rotation.from_rotvec(np.outer(t - t[0], w_j)) * post
    path = write_csv(tmp_path / "two.csv", t, np.c_[q_ref, g.as_quat(scalar_first=True)],
                     names=("pelvis_qw", "pelvis_qx", "pelvis_qy", "pelvis_qz", "thigh_qw", "thigh_qx", "thigh_qy",
                            "thigh_qz"))
    r = run(["convert", path, "--to", "quat", "--relative-to", "pelvis", "--angvel", "body", "-q"])
    assert r.code == 0, r.err
    tab = read(r.out)
    np.testing.assert_allclose(cols(tab, ["thigh_wx", "thigh_wy", "thigh_wz"]),
                               np.tile(post.inv().apply(w_j), (len(t), 1)), rtol=0, atol=1e-11)
    np.testing.assert_allclose(cols(tab, ["pelvis_wx", "pelvis_wy", "pelvis_wz"]), np.tile(w_ref, (len(t), 1)),
                               rtol=0, atol=1e-11)


def test_rate_errors(tmp_path, const_file):
    path, _, _ = const_file
    no_time = tmp_path / "nt.csv"
    no_time.write_text("qw,qx,qy,qz\n1,0,0,0\n0.9,0.1,0,0\n0.8,0.2,0,0\n")
    cases = [
        (["convert", str(no_time), "--to", "quat", "--angvel", "body"], "--time"),
        (["convert", path, "--to", "quat", "--angvel", "bodyx"], "--angvel"),
        (["resample", path, "--rate", "50", "--angacc", "up:deg"], "--angacc"),
        (["convert", path, "--to", "quat", "--by", "t"], "--by"),
        (["convert", path, "--angvel", "body", "--output-format", "tum"], "--angvel"),
        (["convert", path, "--to", "quat", "--angvel", "body", "--out-columns", "a,b,c,d,e,f"], "--out-columns"),
        (["integrate", path, "-c", "qx,qy", "--to", "quat"], "--columns"),
        (["integrate", str(no_time), "-c", "qx,qy,qz", "--to", "rotvec"], "--time"),
        (["integrate", path, "-c", "qx,qy,qz", "--to", "quat", "--bias", "1,2"], "--bias"),
        (["integrate", path, "-c", "qx,qy,qz", "--to", "quat", "--initial", "quat=1,0,0,0", "--initial-from", path],
         "--initial"),
    ]
    for args, option in cases:
        r = run(args)
        assert r.code == 2, (args, r.code, r.err)
        assert len(r.error_lines) == 1 and option in r.err, (args, r.err)
        assert "Traceback" not in r.err and r.out == b""


def test_convert_missing_time_cell(tmp_path):
    """A row without a time gets NaN rates and a warning with the count; its neighbours stay
    exact (one-sided); a time that is not a number is a data error (exit 1) naming the column."""
    t = np.arange(40) * 0.05
    q, _ = constant_track(t, W_CONST)
    lines = ["t,qw,qx,qy,qz"] + [",".join([repr(float(t[i]))] + [repr(float(v)) for v in q[i]]) for i in range(40)]
    lines[11] = "," + lines[11].split(",", 1)[1]  # row 10 has no time
    (tmp_path / "gap.csv").write_text("\n".join(lines) + "\n")
    r = run(["convert", tmp_path / "gap.csv", "--to", "quat", "--angvel", "body", "--time", "t"])
    assert r.code == 0, r.err
    assert "1 row(s) have no time in 't'" in r.err
    w = cols(read(r.out), ["wx", "wy", "wz"])
    assert np.isnan(w[10]).all()
    np.testing.assert_allclose(np.delete(w, 10, axis=0), np.tile(W_CONST, (39, 1)), rtol=0, atol=1e-12)
    lines[11] = "noon" + lines[11]
    (tmp_path / "bad.csv").write_text("\n".join(lines) + "\n")
    r = run(["convert", tmp_path / "bad.csv", "--to", "quat", "--angvel", "body", "--time", "t"])
    assert r.code == 1 and "time column 't'" in r.err and r.out == b"", r.err


@pytest.fixture(scope="module")
def keys_file(tmp_path_factory):
    t = uneven_times(160, 0.05, seed=8)
    q, rot, *_ = coning(t)
    q[::3] *= -1
    return write_csv(tmp_path_factory.mktemp("keys") / "keys.csv", t, q), t, rot


@pytest.mark.parametrize("engine", ENGINES)
def test_resample_slerp_segment_rates(keys_file, engine):
    """slerp: inside segment k the body rate is rotvec(q_k^-1 q_k+1) / D (scipy), the world rate
    R(q_k) of it; at a key, the next segment's."""
    path, t, rot = keys_file
    r = run(["resample", path, "--rate", "37", "--method", "slerp", "--angvel", "body", "-q", "--device", engine])
    assert r.code == 0, r.err
    tab = read(r.out)
    nt = tab.column("t").to_numpy()
    k = np.clip(np.searchsorted(t, nt, side="right") - 1, 0, len(t) - 2)
    want = (rot[k].inv() * rot[k + 1]).as_rotvec() / (t[k + 1] - t[k])[:, None]
    np.testing.assert_allclose(cols(tab, ["wx", "wy", "wz"]), want, rtol=0, atol=1e-10)
    r = run(["resample", path, "--rate", "37", "--method", "slerp", "--angvel", "world", "-q", "--device", engine])
    np.testing.assert_allclose(cols(read(r.out), ["wx", "wy", "wz"]), rot[k].apply(want), rtol=0, atol=1e-10)


def test_resample_squad_against_its_own_output(keys_file, tmp_path):
    """squad with --post: the analytic body rate at output times equals the central difference
    of resample's own output at t +- 1e-5 s (rotvec of R(t-h)^-1 R(t+h) / 2h), to 1e-6 of the
    largest rate.  Planted bug (caught): the keys taken before the frame in CurveRates.track
    (frame=None), which gives the body rate without POST^T."""
    path, t, _ = keys_file
    nt = np.linspace(t[0] + 0.013, t[-1] - 0.02, 97)
    h = 1e-5
    times = tmp_path / "times.csv"
    times.write_text("t\n" + "".join(f"{float(x)!r}\n" for x in np.concatenate([nt - h, nt + h])))
    post = ["--post", "rotvec=0.3,-0.2,1.1"]
    r = run(["resample", path, "--times", str(times), "--to", "quat", "-q"] + post)
    assert r.code == 0, r.err
    qq = cols(read(r.out), ["qw", "qx", "qy", "qz"])
    ra, rb = Rotation.from_quat(qq[:97], scalar_first=True), Rotation.from_quat(qq[97:], scalar_first=True)
    fd = (ra.inv() * rb).as_rotvec() / (2 * h)
    times.write_text("t\n" + "".join(f"{float(x)!r}\n" for x in nt))
    r = run(["resample", path, "--times", str(times), "--angvel", "body", "--angacc", "world", "-q"] + post)
    w = cols(read(r.out), ["wx", "wy", "wz"])
    scale = np.abs(w).max()
    assert np.abs(w - fd).max() < 1e-6 * scale, np.abs(w - fd).max() / scale


def test_resample_constant_rate_both_methods(const_file):
    """A constant-rate track: slerp and squad draw it exactly, so their rates are exact."""
    path, t, _ = const_file
    for method in ("slerp", "squad"):
        r = run(["resample", path, "--rate", "60", "--method", method, "--angvel", "body", "-q"])
        assert r.code == 0, r.err
        w = cols(read(r.out), ["wx", "wy", "wz"])
        np.testing.assert_allclose(w, np.broadcast_to(W_CONST, w.shape), rtol=0, atol=1e-10)


def test_resample_by_tracks(tracks_file):
    """resample --by: each track's curve alone (two interleaved tracks at different constant
    rates; 'a' changes rate across its gap, so its rows are checked away from the gap)."""
    path, want, _ = tracks_file
    r = run(["resample", path, "--by", "body", "--rate", "50", "--method", "squad", "--angvel", "body", "-q",
             "--max-gap", "0.1"])
    assert r.code == 0, r.err
    tab = read(r.out)
    w = cols(tab, ["wx", "wy", "wz"])
    body, t = np.array(tab.column("body").to_pylist()), tab.column("t").to_numpy()
    np.testing.assert_allclose(w[body == "b"], np.tile([1.1, -0.4, 0.8], ((body == "b").sum(), 1)), rtol=0, atol=1e-9)
    a = w[body == "a"]
    ok = np.isfinite(a).all(axis=1)
    assert (~ok).sum() >= 20  # NaN inside a's 0.5 s gap (--max-gap)
    early = ok & (t[body == "a"] < t[body == "a"][~ok].min() - 0.2)
    np.testing.assert_allclose(a[early], np.tile([0.3, 0.2, -1.0], (early.sum(), 1)), rtol=0, atol=1e-9)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("method", ["zoh", "midpoint", "magnus4"])
def test_integrate_round_trip_constant_rate(const_file, tmp_path, method, engine):
    """integrate(--angvel body of a track) gives the track back to 1e-12 rad for a constant rate."""
    path, t, rot = const_file
    gyro = tmp_path / "gyro.csv"
    r = run(["convert", path, "--to", "quat", "--angvel", "body", "-q", "-o", gyro, "--device", engine])
    assert r.code == 0, r.err
    q0 = rot[0].as_quat(scalar_first=True)
    r = run(["integrate", gyro, "-c", "wx,wy,wz", "--to", "quat", "--method", method, "-q", "--device", engine,
             "--initial", "quat=" + ",".join(repr(float(v)) for v in q0), "--out-columns", "iw,ix,iy,iz"])
    assert r.code == 0, r.err
    got = cols(read(r.out), ["iw", "ix", "iy", "iz"])
    assert angle_between(got, rot.as_quat(scalar_first=True)).max() < 1e-12


def test_round_trip_coning_second_order(tmp_path):
    """integrate(convert --angvel body) of the coning track: second order (both steps are),
    the error divided by about 4 when the step halves (measured 1.86e-3, 4.97e-4: 3.7)."""
    errs = []
    for h in (0.02, 0.01):
        t = uneven_times(int(3.0 / h), h, seed=3)
        q, *_ = coning(t)
        path, gyro = write_csv(tmp_path / f"k{h}.csv", t, q), tmp_path / f"kg{h}.csv"
        assert run(["convert", path, "--to", "quat", "--angvel", "body", "-q", "-o", gyro]).code == 0
        r = run(["integrate", gyro, "-c", "wx,wy,wz", "--to", "quat", "-q", "--out-columns", "iw,ix,iy,iz",
                 "--initial", "quat=" + ",".join(repr(float(v)) for v in q[0])])
        assert r.code == 0, r.err
        errs.append(angle_between(cols(read(r.out), ["iw", "ix", "iy", "iz"]), q).max())
    assert errs[0] < 3e-3 and 3.2 < errs[0] / errs[1] < 4.8, errs


def test_integrate_coning_order_deg_bias_world(tmp_path):
    """Closed-form coning rates in deg/s with a bias: midpoint is second order (ratio about 4
    halving h) in both frames against scipy's track.  Planted bug (caught): integrate_file
    passed frame="body" whatever --frame said."""
    bias = np.array([0.5, -0.25, 1.0])
    errs = {}
    for frame in ("body", "world"):
        for h in (0.02, 0.01):
            t = uneven_times(int(2.0 / h), h, seed=4)
            q, rot, w_b, _, w_w, _ = coning(t)
            w = np.degrees(w_b if frame == "body" else w_w) + bias
            path = write_csv(tmp_path / f"g{frame}{h}.csv", t, np.c_[w, np.zeros(len(t))],
                             names=("gx", "gy", "gz", "other"))
            r = run(["integrate", path, "-c", "gx,gy,gz", "--unit", "deg", "--frame", frame, "--to", "quat",
                     "--bias", ",".join(map(str, bias)), "--initial", "quat=" + ",".join(map(repr, map(float, q[0]))),
                     "-q"])
            assert r.code == 0, r.err
            tab = read(r.out)
            assert tab.column_names == ["t", "gx", "gy", "gz", "qw", "qx", "qy", "qz", "other"]
            errs[frame, h] = angle_between(cols(tab, ["qw", "qx", "qy", "qz"]), q).max()
    for frame in ("body", "world"):
        assert errs[frame, 0.02] < 1.5e-2 and 3.3 < errs[frame, 0.02] / errs[frame, 0.01] < 4.8, errs


def test_integrate_nan_and_gap_held(tmp_path):
    """A NaN sample: its row NaN, the steps beside it held (no rotation), one warning with the
    counts; the rotation after it is the closed form less the held steps' turn."""
    t = np.arange(300) * 0.01  # under half a turn: rotvec's angle is the turn itself
    w = np.tile([0.0, 0.0, 1.0], (300, 1))
    w[100] = np.nan
    path = write_csv(tmp_path / "g.csv", t, w, names=("gx", "gy", "gz"))
    r = run(["integrate", path, "-c", "gx,gy,gz", "--to", "rotvec"])
    assert r.code == 0, r.err
    assert "2 step(s)" in r.err and "1 row(s)" in r.err
    v = cols(read(r.out), ["rvx", "rvy", "rvz"])
    assert np.isnan(v[100]).all()
    want = np.where(np.arange(300) > 100, t - 0.02, t)  # two held steps of 0.01 s at 1 rad/s
    np.testing.assert_allclose(np.delete(v[:, 2], 100), np.delete(want, 100), rtol=0, atol=1e-12)


def test_plot_rates_values(const_file):
    """plot --as rates draws the body rate (deg/s), from the rows' group differences.
    Planted bug (caught): the frame of rates:world ignored (always body)."""
    from rotcli.conversion.arrays import Converter
    from rotcli.io import ReadOptions
    from rotcli.plot.data import parse_shown, prepare

    path, t, rot = const_file
    for frame, want in (("body", np.tile(W_CONST, (len(t), 1))), ("world", rot.apply(W_CONST))):
        data = prepare(path, ReadOptions(), Converter("numpy"), shown=parse_shown(f"rates:{frame}"))
        gp = data.groups[0]
        assert gp.labels == ["wx", "wy", "wz"]
        np.testing.assert_allclose(gp.main.values, np.degrees(want), rtol=0, atol=1e-9)
    out = os.path.join(os.path.dirname(path), "rates.png")
    r = run(["plot", path, "--as", "rates", "-o", out])
    assert r.code == 0 and os.path.getsize(out) > 1000, r.err
