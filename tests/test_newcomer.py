"""What a newcomer noticed (issue 33): column names kept where the output spec is the
input's, the two gap rules of info and plot, a commented header cell's name, plot --as's
errors, and every file's own line in folder mode."""

from __future__ import annotations

import json
import os
import shutil

import numpy as np
import pytest
from clirun import ROOT, SAMPLE_CSV, run

EXPORTS = os.path.join(ROOT, "tests", "data", "exports")
TUMVI = os.path.join(EXPORTS, "tumvi_mocap0_gap.csv")


def _vr_file(path, n=3000, seed=3):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    lines = ["timestamp,head_pos_x,head_rot_x,head_rot_y,head_rot_z,head_rot_w,frame"]
    lines += [f"{i / 90:.6f},0.5,{x!r},{y!r},{z!r},{w!r},{i}" for i, (x, y, z, w) in enumerate(q.tolist())]
    path.write_text("\n".join(lines) + "\n")
    return q  # x y z w


@pytest.mark.parametrize("extra", [["--axes", "unity-to-ros"], ["--sign", "positive"], []])
def test_same_spec_in_and_out_keeps_the_input_names(tmp_path, extra):
    """Planted bug caught: the default names of the output spec (head_qx..head_qw) always."""
    src = tmp_path / "vr.csv"
    q = _vr_file(src)
    out = tmp_path / "out.csv"
    r = run(["convert", src, "-o", out, "--from", "quat:xyzw", "--to", "quat:xyzw", "--chunk-rows", "1024",
             "--device", "numpy", *extra])
    assert r.code == 0, r.err
    header, *rows = out.read_text().splitlines()
    assert header == "timestamp,head_pos_x,head_rot_x,head_rot_y,head_rot_z,head_rot_w,frame"
    got = np.array([[float(v) for v in ln.split(",")[2:6]] for ln in rows])
    x, y, z, w = q.T
    if extra[:1] == ["--axes"]:
        # R' = P R P^T with P = [0 0 1; -1 0 0; 0 1 0] (det -1): (x, y, z, w) -> (-z, x, -y, w)
        want = np.column_stack([-z, x, -y, w])
    elif extra:
        want = np.where((w < 0)[:, None], -q, q)
    else:
        want = q
    assert got.shape == (3000, 4)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)
    # another output spec still takes its own names
    r = run(["convert", src, "-o", tmp_path / "wxyz.csv", "--from", "quat:xyzw", "--to", "quat", "--device", "numpy"])
    assert r.code == 0 and (tmp_path / "wxyz.csv").read_text().startswith(
        "timestamp,head_pos_x,head_qw,head_qx,head_qy,head_qz,frame"), r.err


def test_info_counts_both_gap_rules_and_plot_marks_the_long_ones(tmp_path):
    """info: steps over 1.5 median steps, and those over 10 (what plot marks); the oracle is
    np.diff of the written times.  Planted bug caught: info's long-gap count at 1.5 steps."""
    from rotcli.io.inspect import GAP_STEPS, LONG_GAP_STEPS
    from rotcli.plot.series import GAP_FACTOR, gaps

    assert LONG_GAP_STEPS == GAP_FACTOR and GAP_STEPS == 1.5
    step = 0.01
    t = np.arange(2500) * step
    t[400:] += step         # one dropped frame (2 steps)
    t[900:] += 2 * step     # two dropped (3 steps)
    t[1700:] += 20 * step   # a long gap (21 steps)
    f = tmp_path / "g.csv"
    f.write_text("t,qw,qx,qy,qz\n" + "".join(f"{v:.6f},1,0,0,0\n" for v in t))
    d = np.diff(np.round(t, 6))
    med = np.median(d)
    r = run(["info", f, "--json"])
    assert r.code == 0, r.err
    tj = json.loads(r.out)["time"]
    assert tj["gaps"] == int(np.sum(d > 1.5 * med)) == 3
    assert tj["long_gaps"] == int(np.sum(d > 10 * med)) == 1
    assert list(gaps(np.round(t, 6))) == [1699]
    text = run(["info", f]).text
    assert "gaps (> 1.5 steps): 3; largest 0.21 s before row 1701; over 10 steps (plot's bands, " \
           "resample's warning): 1" in text


def test_info_shows_a_commented_header_cell_and_time_takes_both(tmp_path):
    """Planted bug caught: info listing 'timestamp [ns]' with no word of '#timestamp [ns]'."""
    r = run(["info", TUMVI])
    assert r.code == 0, r.err
    assert "timestamp [ns]  int64    (header '#timestamp [ns]'; --time takes either)" in r.text
    cols = json.loads(run(["info", TUMVI, "--json"]).out)["columns"]
    assert cols[0] == {"name": "timestamp [ns]", "type": "int64", "header": "#timestamp [ns]"}
    assert all("header" not in c for c in cols[1:])
    outs = []
    for name in ("#timestamp [ns]", "timestamp [ns]"):
        o = tmp_path / f"o{len(outs)}.csv"
        r = run(["resample", TUMVI, "--time", name, "--rate", "100", "-o", o, "--device", "numpy"])
        assert r.code == 0, r.err
        outs.append(o.read_bytes())
    assert outs[0] == outs[1] and outs[0].startswith(b"#timestamp [ns],")


def test_plot_as_error_lists_speed(tmp_path):
    """Planted bug caught: the spec forms alone (speed left out)."""
    for bad in ("bogus", "euler:ZZX"):
        r = run(["plot", SAMPLE_CSV, "--as", bad, "-o", tmp_path / "p.png"])
        assert r.code == 2 and len(r.err.strip().splitlines()) == 1, r.err
        assert "valid forms: quat" in r.err and "or speed" in r.err, r.err
    assert not (tmp_path / "p.png").exists()


def test_folder_mode_every_file_gets_its_found_line(tmp_path):
    """Two files alike but for their names (two Xsens DOT exports) each get their own
    "found ... rotation group" line; so does every file of tests/data/exports.  Planted bug
    caught: the second line dropped as a repeat of the first (datasets.common.Notes)."""
    src = tmp_path / "in"
    src.mkdir()
    for name in ("dot_left.csv", "dot_right.csv"):
        shutil.copy(os.path.join(EXPORTS, "xsens_dot_fw1.6.csv"), src / name)
    r = run(["convert", src, "-o", tmp_path / "out", "--to", "rotvec"])
    assert r.code == 0, r.err
    found = [ln for ln in r.err.splitlines() if ": found 1 rotation group" in ln]
    assert [ln.split(": found")[0] for ln in found] == [str(src / "dot_left.csv"), str(src / "dot_right.csv")]
    r = run(["convert", EXPORTS, "-o", tmp_path / "all", "--to", "rotvec"])
    assert r.code == 0, r.err
    csvs = sorted(f for f in os.listdir(EXPORTS) if f.endswith(".csv"))
    found = [ln for ln in r.err.splitlines() if ": found " in ln and "rotation group" in ln]
    assert sorted(os.path.basename(ln.split(": found")[0]) for ln in found) == csvs
