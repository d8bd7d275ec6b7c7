"""`rotcli compare REF EST` end to end (issue 25): every error kind against scipy computed
here, constant offsets applied with `rotcli convert --pre/--post` recovered by --align and
the printed options reproducing the aligned errors, the per-row table, --json, --plot, and
the bad inputs (one error line, exit 1 or 2).  evo and the real-data offset: in
tests/test_compare_cli_evo.py."""

from __future__ import annotations

import json

import numpy as np
import pyarrow.csv as pacsv
import pytest
from scipy.spatial.transform import Rotation as R
from scipy.spatial.transform import Slerp

from clirun import run

N = 3000  # above the 1,024-row chunk floor: read in chunks of 1,024 (--chunk-rows)
STEP = 0.01


def _write(path, t, q_wxyz, p=None, time_name="t", fmt="%.17g"):
    cols = [t[:, None], q_wxyz]
    names = [time_name, "qw", "qx", "qy", "qz"]
    if p is not None:
        cols.append(p)
        names += ["px", "py", "pz"]
    np.savetxt(path, np.hstack(cols), delimiter=",", header=",".join(names), comments="", fmt=fmt)
    return str(path)


def _smooth_track(t, seed):
    rng = np.random.default_rng(seed)
    w = rng.normal(size=(4, 3))
    rv = np.stack([np.sin(w[0, k] * t + w[1, k]) * (1.0 + 0.5 * k) for k in range(3)], axis=1)
    return R.from_rotvec(rv) * R.from_rotvec(w[2])


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """REF on a 100 Hz grid; EST a different smooth track on a grid 0.37 of a step later
    (so every REF time needs slerp), both with positions."""
    d = tmp_path_factory.mktemp("cmp")
    tr = np.arange(N) * STEP
    te = (np.arange(N) + 0.37) * STEP
    rr, re = _smooth_track(tr, 1), _smooth_track(te, 1) * R.from_rotvec(
        np.random.default_rng(2).normal(scale=0.02, size=(N, 3)))
    pr = np.stack([np.sin(tr), np.cos(0.7 * tr), 0.1 * tr], axis=1)
    pe = np.stack([np.sin(te), np.cos(0.7 * te), 0.1 * te], axis=1) + np.random.default_rng(3).normal(
        scale=0.01, size=(N, 3))
    ref = _write(d / "ref.csv", tr, rr.as_quat(scalar_first=True), pr)
    est = _write(d / "est.csv", te, re.as_quat(scalar_first=True), pe)
    return d, ref, est, (tr, rr, pr), (te, re, pe)


def _rows(path):
    t = pacsv.read_csv(path)
    return {c: t.column(c).to_numpy() for c in t.column_names}


def _json(res):
    assert res.code == 0, res.err
    return json.loads(res.text)["groups"][0]


def test_every_error_kind_against_scipy(pair):
    """angle (body, world), ZYX Euler errors, trans, rel_angle and rel_trans over 1 s and 10f,
    against scipy's Slerp and Rotation here.  Planted: EST taken at the key after each REF time
    (nearest-key association, no slerp) -> angle off, caught; the world frame given REF^-1 EST
    -> the Euler errors off, caught."""
    d, ref, est, (tr, rr, pr), (te, re, pe) = pair
    inside = (tr >= te[0]) & (tr <= te[-1])
    rows = np.flatnonzero(inside)
    rr_u = rr[rows]
    re_i = Slerp(te, re)(tr[rows])
    pe_i = np.stack([np.interp(tr[rows], te, pe[:, k]) for k in range(3)], axis=1)
    for frame in ("body", "world"):
        out = d / f"rows_{frame}.csv"
        res = run(["compare", ref, est, "--ref-position", "px,py,pz", "--est-position", "px,py,pz",
                   "--unit", "rad", "--error-frame", frame, "--axes-error", "ZYX", "--delta", "10f",
                   "-o", out, "--overwrite", "--chunk-rows", "1024", "--json"])
        g = _json(res)
        assert g["rows_used"] == rows.shape[0] and g["left_out"]["outside"] == N - rows.shape[0]
        got = _rows(out)
        np.testing.assert_array_equal(got["t"], tr[rows])
        err = rr_u.inv() * re_i if frame == "body" else re_i * rr_u.inv()
        np.testing.assert_allclose(got["angle"], err.magnitude(), rtol=0, atol=1e-12)
        e = err.as_euler("ZYX")
        for k, c in enumerate(("rot_z", "rot_y", "rot_x")):
            np.testing.assert_allclose(got[c], e[:, k], rtol=0, atol=1e-12, err_msg=c)
        np.testing.assert_allclose(got["trans"], np.linalg.norm(pr[rows] - pe_i, axis=1), rtol=0, atol=1e-12)
        i = np.arange(rows.shape[0] - 10)
        rel = ((rr_u[i].inv() * rr_u[i + 10]).inv() * (re_i[i].inv() * re_i[i + 10])).magnitude()
        np.testing.assert_allclose(got["rel_angle"][i], rel, rtol=0, atol=1e-12)
        assert np.isnan(got["rel_angle"][-10:]).all()
        loc_e = re_i[i].inv().apply(pe_i[i + 10] - pe_i[i])
        loc_r = rr_u[i].inv().apply(pr[rows][i + 10] - pr[rows][i])
        np.testing.assert_allclose(got["rel_trans"][i], np.linalg.norm(loc_e - loc_r, axis=1), rtol=0, atol=1e-12)
        st = g["stats"]["angle"]
        a = err.magnitude()
        np.testing.assert_allclose([st["rmse"], st["mean"], st["max"], st["p95"]],
                                   [np.sqrt(np.mean(a * a)), a.mean(), a.max(), np.percentile(a, 95)],
                                   rtol=1e-12, atol=0)


def test_delta_in_seconds_matches_pairs_by_time(pair):
    """--delta 1s pairs each row with the row 1 s later (100 rows here), not by index count
    alone.  Planted: "1s" read as 1 sample -> rel_angle off, caught."""
    d, ref, est, (tr, rr, pr), (te, re, pe) = pair
    out = d / "rows_1s.csv"
    g = _json(run(["compare", ref, est, "--delta", "1s", "--unit", "deg", "-o", out, "--overwrite", "--json"]))
    rows = np.flatnonzero((tr >= te[0]) & (tr <= te[-1]))
    re_i = Slerp(te, re)(tr[rows])
    i = np.arange(rows.shape[0] - 100)
    rel = np.degrees(((rr[rows][i].inv() * rr[rows][i + 100]).inv() * (re_i[i].inv() * re_i[i + 100])).magnitude())
    np.testing.assert_allclose(_rows(out)["rel_angle"][i], rel, rtol=0, atol=1e-10)
    assert g["stats"]["rel_angle"]["count"] == i.shape[0]


@pytest.fixture(scope="module")
def offset_pair(tmp_path_factory):
    """REF (600 rows) and EST = A0 . REF . B0 written by `rotcli convert --pre/--post`."""
    d = tmp_path_factory.mktemp("off")
    t = np.arange(600) * STEP
    ref = _write(d / "ref.csv", t, _smooth_track(t, 7).as_quat(scalar_first=True))
    a0, b0 = "euler:ZYX:deg=30,-12,5", "rotvec=0.2,-0.1,0.4"
    est = str(d / "est.csv")
    res = run(["convert", ref, "-o", est, "--from", "quat", "-c", "qw,qx,qy,qz", "--to", "quat",
               "--pre", a0, "--post", b0, "--device", "numpy"])
    assert res.code == 0, res.err
    return d, ref, est, R.from_euler("ZYX", [30, -12, 5], degrees=True), R.from_rotvec([0.2, -0.1, 0.4])


@pytest.mark.parametrize("method", ["world", "body", "both", "yaw"])
def test_align_recovers_convert_pre_post(offset_pair, method, tmp_path):
    """A constant A0 (and B0) applied with `rotcli convert --pre/--post` is recovered to 1e-10 rad;
    `rotcli convert EST` with the printed options then compares with --align none to the same
    errors (~0).  Planted: the printed --pre written as A^-1 (its conjugate) -> caught."""
    d, ref, _, a0, b0 = offset_pair
    est = str(d / f"est_{method}.csv")
    pre = ["--pre", "euler:ZYX:deg=30,0,0"] if method == "yaw" else ["--pre", "euler:ZYX:deg=30,-12,5"]
    post = ["--post", "rotvec=0.2,-0.1,0.4"] if method in ("body", "both") else []
    if method == "body":
        pre = []
    assert run(["convert", ref, "-o", est, "--from", "quat", "-c", "qw,qx,qy,qz", "--to", "quat", *pre, *post,
                "--device", "numpy", "--overwrite"]).code == 0
    g = _json(run(["compare", ref, est, "--align", method, "--unit", "rad", "--json"]))
    a = g["alignment"]
    want_a = {"world": a0, "both": a0, "yaw": R.from_euler("Z", 30, degrees=True), "body": R.identity()}[method]
    want_b = b0 if method in ("body", "both") else R.identity()
    got_a = R.from_quat([float(v) for v in a["pre"][0].split("=")[1].split(",")], scalar_first=True) \
        if a["pre"] else R.identity()
    got_b = R.from_quat([float(v) for v in a["post"][0].split("=")[1].split(",")], scalar_first=True) \
        if a["post"] else R.identity()
    # REF = A0^-1 . EST . B0^-1: the solution undoes the offsets
    assert (got_a * want_a).magnitude() < 1e-10 and (want_b * got_b).magnitude() < 1e-10, a
    assert g["stats"]["angle"]["max"] < 1e-10
    aligned = str(tmp_path / "aligned.csv")
    res = run(["convert", est, "-o", aligned, "--from", "quat", "-c", "qw,qx,qy,qz", "--to", "quat",
               *a["options"].split(), "--device", "numpy"])
    assert res.code == 0, res.err
    again = _json(run(["compare", ref, aligned, "--unit", "rad", "--json"]))
    assert again["stats"]["angle"]["max"] < 1e-12


def test_stdout_table_and_rows_on_stdout(pair):
    """-o - puts the rows on stdout and the table on stderr; without -o the table is on stdout.
    Planted: the table always on stdout -> the CSV on stdout starts with 'compare:', caught."""
    _, ref, est, *_ = pair
    res = run(["compare", ref, est, "-o", "-", "--keep-est", "-q"])
    assert res.code == 0, res.err
    head = res.text.splitlines()[0].split(",")
    assert head == ["t", "angle", "est_qw", "est_qx", "est_qy", "est_qz"]
    assert "rmse" in res.err and "angle" in res.err
    res = run(["compare", ref, est, "-q"])
    assert res.code == 0 and res.text.startswith("compare: REF") and "rmse" in res.text


def test_plot_writes_a_figure(pair, tmp_path):
    """--plot FILE.png writes a PNG (through a temporary file); an existing one needs --overwrite."""
    pytest.importorskip("matplotlib")
    _, ref, est, *_ = pair
    png = tmp_path / "errors.png"
    res = run(["compare", ref, est, "--ref-position", "px,py,pz", "--est-position", "px,py,pz",
               "--axes-error", "ZYX", "--plot", png, "-q"])
    assert res.code == 0, res.err
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    res = run(["compare", ref, est, "--plot", png, "-q"])
    assert res.code == 2 and "--overwrite" in res.err


def test_groups_matched_by_name_and_time_offset(tmp_path):
    """Two groups, in the other order in EST, matched by name; EST's clock 0.25 s late and
    --time-offset -0.25 puts it back (the errors are then EST's own noise, computed here).
    Planted: groups matched in order -> A against B's rotations (tens of degrees), caught."""
    t = np.arange(400) * STEP
    a, b = _smooth_track(t, 11), _smooth_track(t, 12)
    na, nb = (R.from_rotvec(np.random.default_rng(k).normal(scale=0.01, size=(400, 3))) for k in (5, 6))
    head = "t,A_qw,A_qx,A_qy,A_qz,B_qw,B_qx,B_qy,B_qz"
    np.savetxt(tmp_path / "r.csv", np.hstack([t[:, None], a.as_quat(scalar_first=True), b.as_quat(scalar_first=True)]),
               delimiter=",", header=head, comments="", fmt="%.17g")
    np.savetxt(tmp_path / "e.csv", np.hstack([t[:, None] + 0.25, (b * nb).as_quat(scalar_first=True),
                                              (a * na).as_quat(scalar_first=True)]),
               delimiter=",", header="t,B_qw,B_qx,B_qy,B_qz,A_qw,A_qx,A_qy,A_qz", comments="", fmt="%.17g")
    out = tmp_path / "rows.csv"
    res = run(["compare", tmp_path / "r.csv", tmp_path / "e.csv", "--time-offset", "-0.25", "--unit", "rad",
               "-o", out, "--json", "-q"])
    assert res.code == 0, res.err
    groups = {g["name"]: g for g in json.loads(res.text)["groups"]}
    assert set(groups) == {"A", "B"} and groups["A"]["est_columns"][0] == "A_qw"
    got = _rows(out)
    # (t + 0.25) - 0.25 is t to an ulp: a hair of slerp between the keys, far below 1e-12 rad
    np.testing.assert_allclose(got["A_angle"], na.magnitude(), rtol=0, atol=1e-12)
    np.testing.assert_allclose(got["B_angle"], nb.magnitude(), rtol=0, atol=1e-12)


# -- bad input ----------------------------------------------------------------------------

def _one_error(res, code, *words):
    assert res.code == code, (res.code, res.err)
    lines = res.error_lines
    assert len(lines) == 1 and "Traceback" not in res.err, res.err
    for w in words:
        assert w in lines[0], lines[0]


def test_no_overlap_in_time(tmp_path):
    t = np.arange(50) * STEP
    q = _smooth_track(t, 4).as_quat(scalar_first=True)
    ref = _write(tmp_path / "r.csv", t, q)
    est = _write(tmp_path / "e.csv", t + 100.0, q)
    _one_error(run(["compare", ref, est]), 1, "no overlap in time")


def test_different_group_counts(tmp_path):
    t = np.arange(50) * STEP
    q = _smooth_track(t, 4).as_quat(scalar_first=True)
    ref = _write(tmp_path / "r.csv", t, q)
    two = tmp_path / "two.csv"
    np.savetxt(two, np.hstack([t[:, None], q, q]), delimiter=",", comments="",
               header="t,A_qw,A_qx,A_qy,A_qz,B_qw,B_qx,B_qy,B_qz")
    _one_error(run(["compare", ref, two]), 2, "1 rotation group", "has 2", "--ref-columns")


def test_fewer_than_two_keys(tmp_path):
    t = np.arange(50) * STEP
    q = _smooth_track(t, 4).as_quat(scalar_first=True)
    ref = _write(tmp_path / "r.csv", t, q)
    one = _write(tmp_path / "one.csv", t[:1], q[:1])
    _one_error(run(["compare", ref, one]), 1, "EST", "at least 2 rows")
    nan = q.copy()
    nan[1:] = np.nan
    bad = _write(tmp_path / "nan.csv", t, nan)
    _one_error(run(["compare", bad, ref]), 1, "REF", "at least 2 rows")


def test_delta_longer_than_track(tmp_path):
    t = np.arange(50) * STEP
    q = _smooth_track(t, 4).as_quat(scalar_first=True)
    ref = _write(tmp_path / "r.csv", t, q)
    _one_error(run(["compare", ref, ref, "--delta", "1s"]), 1, "delta", "longer than")
    _one_error(run(["compare", ref, ref, "--delta", "50f"]), 1, "delta", "longer than")
    _one_error(run(["compare", ref, ref, "--delta", "x"]), 2, "--delta")


def test_alignment_on_fewer_than_three_rows(tmp_path):
    t = np.arange(50) * STEP
    q = _smooth_track(t, 4).as_quat(scalar_first=True)
    ref = _write(tmp_path / "r.csv", t, q)
    _one_error(run(["compare", ref, ref, "--align", "world", "--align-window", "0:0.015"]), 1,
               "at least 3 matched rows", "align window")
    _one_error(run(["compare", ref, ref, "--align", "world", "--align-window", "0-1"]), 2, "--align-window")


def test_kitti_without_times(tmp_path):
    """KITTI poses have no times: the error says to give --times-input (was resample's
    generic 'no time column recognised')."""
    k = tmp_path / "poses.txt"
    np.savetxt(k, np.tile([1, 0, 0, 0.1, 0, 1, 0, 0.2, 0, 0, 1, 0.3], (20, 1)), fmt="%g")
    _one_error(run(["compare", f"{k}:kitti", f"{k}:kitti"]), 2, "KITTI", "--times-input")


def test_plot_draws_the_errors_it_reports(pair, tmp_path):
    """--plot's SVG, read back with tests/svgread.py: the first panel's curve is the per-row
    angle error that -o writes (every vertex a row, every row within a pixel of the line), on
    REF's time from its first row.  Planted bug: the curve drawn with its x shifted by half
    a step puts its vertices off the rows' times."""
    pytest.importorskip("matplotlib")
    import xml.etree.ElementTree as ET

    from svgread import SVG, Panel, _fit, check_curve

    _, ref, est, (tr, *_), _ = pair
    svg, rows = tmp_path / "errors.svg", tmp_path / "rows.csv"
    res = run(["compare", ref, est, "--plot", svg, "-o", rows, "-q"])
    assert res.code == 0, res.err
    table = _rows(rows)
    angle = next(c for c in table if c.startswith("angle"))
    root = ET.parse(svg).getroot()
    top = [Panel(g) for g in root.find(SVG + "g") if (g.get("id") or "").startswith("axes_")][0]
    a, b = _fit(top.xticks)  # its own x axis (the histogram beside it counts rows)
    top.x_data, top.x_svg = (lambda x: a * np.asarray(x) + b), (lambda v: (np.asarray(v) - b) / a)
    colour = dict(top.legend)[next(lbl for lbl, _ in top.legend if lbl.startswith("angle"))]
    t = table[next(iter(table))]  # REF's time column, first
    check_curve(top, top.lines[colour], t - t[0], table[angle])
