"""`plot --compare FILE[:FORMAT]` (issues 30, 32): each compared file is read by its own layout
and its time column found by its own rules, in its own unit.  The data drawn is checked against
an oracle written here (numpy/scipy on the files' own numbers), and the figure is rendered.

Planted bugs these caught: --compare read every file with the default options (the ':tum'
suffix was part of the file name: "no such file"); a compared file needed INPUT's exact time
column name ("no time column 'timestamp [ns]'", as before the fix); decimal TUM times drawn
from a double (2.4e-7 s off, where the ns text is exact).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from clirun import run

pytest.importorskip("matplotlib")

EUROC_HEAD = "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []"
SVG = "{http://www.w3.org/2000/svg}"


def _euroc(path, n=1500, seed=2):
    rng = np.random.default_rng(seed)
    ns = 1403715524907143168 + np.cumsum(np.r_[0, 5_000_000 + rng.integers(-999, 1000, n - 1)])
    rot = Rotation.from_rotvec(np.cumsum(rng.normal(scale=0.03, size=(n, 3)), axis=0))
    q = rot.as_quat(scalar_first=True)
    lines = [EUROC_HEAD] + [",".join([str(int(ns[i])), "0.5", "1.5", "0.25"] + [repr(float(v)) for v in q[i]])
                            for i in range(n)]
    path.write_text("\n".join(lines) + "\n")
    return ns, q


def _prepare(main, **kw):
    from rotcli import Converter
    from rotcli.io import ReadOptions
    from rotcli.plot.data import prepare

    return prepare(str(main), ReadOptions(format=kw.pop("fmt", None)), Converter("numpy"), **kw)


def test_a_tum_file_overlaid_on_euroc_by_its_own_layout(tmp_path):
    gt = tmp_path / "gt.csv"
    ns, q = _euroc(gt)
    est = tmp_path / "est.txt"  # TUM lines in a .txt: only ':tum' says how to read them
    r = run(["resample", str(gt), "--input-format", "euroc", "--rate", "20", "--output-format", "tum",
             "-o", str(est), "-q"])
    assert r.code == 0, r.err
    rows = np.array([ln.split() for ln in est.read_text().splitlines() if not ln.startswith("#")])
    t_ns = np.array([int(s.replace(".", "")) for s in rows[:, 0]])  # 9 decimals: exact ns
    q_est = rows[:, 4:8].astype(float)  # qx qy qz qw

    data = _prepare(gt, fmt="euroc", compare=[f"{est}:tum"])
    (gp,) = data.groups
    (other,) = gp.others
    assert other is not None and other.source == str(est)
    # the x axis: seconds after INPUT's first time, from exact ns (TUM's decimal text included)
    np.testing.assert_array_equal(gp.main.x, (ns - ns[0]) * 1e-9)
    np.testing.assert_array_equal(other.x, (t_ns - ns[0]) * 1e-9)
    assert other.x[0] == 0.0 and np.all(np.diff(other.x) == pytest.approx(0.05, abs=1e-12))
    # the values: INPUT's representation (quat wxyz) of the TUM rows, as written
    want = np.column_stack([q_est[:, 3], q_est[:, :3]])
    np.testing.assert_allclose(other.values, want, rtol=0, atol=1e-15)
    # and the figure is drawn, with both files in the legend
    out = tmp_path / "overlay.svg"
    r = run(["plot", str(gt), "--input-format", "euroc", "--compare", f"{est}:tum", "-o", str(out)])
    assert r.code == 0, r.err
    texts = ["".join(t.itertext()) for t in ET.parse(out).getroot().iter(SVG + "text")]
    assert any(s.endswith("est.txt (dots)") for s in texts) and any(s.endswith("gt.csv (line)") for s in texts)


def test_a_compared_time_column_of_another_name_is_found_by_its_own_rules(tmp_path):
    """INPUT's time is 'time' in seconds; the other file's 'stamp_ms' is in ms by its name."""
    n = 1200
    t = np.arange(n) * 0.01
    a = 0.25 * t  # up to 172 degrees: inside rotvec's range
    main = tmp_path / "main.csv"
    main.write_text("time,qw,qx,qy,qz\n" + "".join(
        f"{float(t[i])!r},{float(np.cos(a[i] / 2))!r},0,0,{float(np.sin(a[i] / 2))!r}\n" for i in range(n)))
    other = tmp_path / "other.csv"
    ms = np.arange(0, 12000, 40) + 3  # every 40 ms, 3 ms late
    b = 0.25 * ms / 1000
    other.write_text("frame,stamp_ms,qw,qx,qy,qz\n" + "".join(
        f"{i},{int(ms[i])},{float(np.cos(b[i] / 2))!r},0,0,{float(np.sin(b[i] / 2))!r}\n" for i in range(len(ms))))
    from rotcli.plot.data import parse_shown

    data = _prepare(main, compare=[str(other)], shown=parse_shown("rotvec:deg"))
    (gp,) = data.groups
    (o,) = gp.others
    np.testing.assert_allclose(o.x, ms / 1000, rtol=0, atol=1e-12)  # ms -> s, INPUT's axis
    np.testing.assert_allclose(o.values[:, 2], np.degrees(b), rtol=0, atol=1e-9)
    np.testing.assert_allclose(o.values[:, :2], 0, atol=1e-12)
    out = tmp_path / "x.png"
    r = run(["plot", str(main), "--compare", str(other), "-o", str(out), "-q"])
    assert r.code == 0 and out.stat().st_size > 1000, r.err


def test_compare_format_errors(tmp_path):
    gt = tmp_path / "gt.csv"
    _euroc(gt, n=50)
    out = tmp_path / "x.png"
    r = run(["plot", str(gt), "--input-format", "euroc", "--compare", f"{gt}:tumm", "-o", str(out)])
    assert r.code == 2 and len(r.error_lines) == 1 and "unknown format 'tumm'" in r.err, r.err
    r = run(["plot", str(gt), "--input-format", "euroc", "--compare", "-:tum", "-o", str(out)])
    assert r.code == 2 and "stdin can only be INPUT" in r.err
    # a file whose own name ends in ':tum' is that file
    odd = tmp_path / "odd.csv:tum"
    odd.write_text(gt.read_text())
    r = run(["plot", str(gt), "--input-format", "euroc", "--compare", f"{odd}:euroc", "-o", str(out), "-q"])
    assert r.code == 0, r.err
    assert not (tmp_path / "x.png.tmp").exists()
