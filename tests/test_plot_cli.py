"""`rotcli plot` end to end: PNG, SVG and PDF files read back by independent parsers (Pillow,
xml.etree, zlib), lines where the data is, marks, --compare, the point budget of long files,
and the errors (one line, no partial file)."""

from __future__ import annotations

import os
import re
import sys
import xml.etree.ElementTree as ET
import zlib

import numpy as np
import pytest

import matplotlib  # noqa: F401  (the test extra: a missing one is an error, not a skip)
from PIL import Image  # noqa: E402 - matplotlib depends on Pillow

from clirun import SAMPLE_CSV, run, run_process  # noqa: E402
from svgread import check_curve, pdf_panels, svg_panels  # noqa: E402

SVG = "{http://www.w3.org/2000/svg}"
BODIES = ("Hips", "Chest", "Head", "RightHand")


def svg_texts(path) -> list[str]:
    root = ET.parse(path).getroot()
    assert root.tag == SVG + "svg"
    return ["".join(t.itertext()) for t in root.iter(SVG + "text")]


def write_csv(path, header, rows):
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join("" if (isinstance(v, float) and np.isnan(v)) else repr(float(v)) for v in r) + "\n")


def turning_track(path, n=500, seconds=10.0):
    """qw falls 1 -> 0 and qz rises 0 -> 1: a turn about z from 0 to 180 degrees."""
    t = np.linspace(0.0, seconds, n)
    a = np.pi * t / seconds
    q = np.column_stack([np.cos(a / 2), 0 * a, 0 * a, np.sin(a / 2)])
    write_csv(path, ["t", "qw", "qx", "qy", "qz"], np.column_stack([t, q]))
    return t, q


def sample_columns():
    """The sample file's time and its groups' quaternions (x, y, z, w), read with numpy."""
    head = open(SAMPLE_CSV).readline().strip().split(",")
    d = np.loadtxt(SAMPLE_CSV, delimiter=",", skiprows=1)
    return d[:, head.index("time")], {b: d[:, [head.index(f"{b}_q{c}") for c in "xyzw"]] for b in BODIES}


def scipy_euler(quat_xyzw, seq="ZYX"):
    """scipy's Euler angles in degrees, each column unwrapped by whole turns (np.unwrap)."""
    from scipy.spatial.transform import Rotation

    return np.unwrap(Rotation.from_quat(quat_xyzw).as_euler(seq, degrees=True), period=360, axis=0)


def scipy_speed(t, quat_xyzw):
    """(midpoints, deg/s): the angle between consecutive rows (scipy) over their time step."""
    from scipy.spatial.transform import Rotation

    r = Rotation.from_quat(quat_xyzw)
    return 0.5 * (t[1:] + t[:-1]), np.degrees((r[:-1].inv() * r[1:]).magnitude() / np.diff(t))


def marked_track(path):
    """1000 rows at 100 Hz with three NaN rows, a zero quaternion and a 2 s gap."""
    n = 1000
    t = np.arange(n) / 100.0
    t[n // 2:] += 2.0
    a = 0.3 * t * 2 * np.pi
    q = np.column_stack([np.cos(a / 2), 0 * a, 0 * a, np.sin(a / 2)])
    q[250:253] = np.nan
    q[333] = 0.0
    write_csv(path, ["t", "qw", "qx", "qy", "qz"], np.column_stack([t, q]))
    return t


def figure_for(path, raster=True, **kw):
    """The figure rotcli draws for ``path`` and the PNG it renders (rotcli.plot.figure.render,
    as `rotcli plot` does), with its pixels (row 0 = top); ``raster=False``: the figure laid
    out as for the PNG but not rasterised (its axes' transforms only), and no pixels."""
    import io

    from rotcli import Converter
    from rotcli.io import ReadOptions
    from rotcli.plot import figure as F
    from rotcli.plot.data import prepare

    data = prepare(str(path), ReadOptions(), Converter("numpy"), **kw)
    made, build = [], F.build_figure

    def keep(*a, **k):  # the figure render() draws
        fig = build(*a, **k)
        if not raster:
            fig.savefig = lambda *a, **k: fig.draw_without_rendering()
        made.append(fig)
        return fig

    F.build_figure = keep
    try:
        buf = io.BytesIO()
        F.render(data, buf, "png")
    finally:
        F.build_figure = build
    img = np.asarray(Image.open(io.BytesIO(buf.getvalue())).convert("RGB")).astype(int) if raster else None
    return data, made[0], img


def pixel(fig, ax, x, y):
    """(row, column) in the saved PNG of the data point (x, y) on ``ax``."""
    px, py = ax.transData.transform((x, y))
    h = fig.bbox.height
    return int(round(h - py)), int(round(px))


def near_colour(img, row, col, rgb, radius=3, tol=40):
    patch = img[max(0, row - radius):row + radius + 1, max(0, col - radius):col + radius + 1]
    return bool((np.abs(patch - np.array(rgb)).sum(axis=2) < tol).any())


def near_tint(img, row, col, rgb, radius=2, least=0.4):
    """A pixel near (row, col) is ``rgb`` blended over white with at least ``least`` of it
    (an anti-aliased line's edge or the top of a bend)."""
    patch = img[max(0, row - radius):row + radius + 1, max(0, col - radius):col + radius + 1].reshape(-1, 3)
    c = 255.0 - np.array(rgb, float)
    a = (255.0 - patch) @ c / (c @ c)  # the blend's share of rgb, least squares
    off = np.abs(255.0 - a[:, None] * c - patch).max(axis=1)
    return bool(((a >= least) & (off < 16)).any())


# ------------------------------------------------------------------------------ formats


@pytest.fixture(scope="module")
def sample_svg(tmp_path_factory):
    """`rotcli plot SAMPLE_CSV --time time` as SVG (also the tick values of the PDF test's figure)."""
    out = tmp_path_factory.mktemp("svg") / "sample.svg"
    r = run(["plot", SAMPLE_CSV, "-o", out, "--time", "time"])
    assert r.code == 0, r.err
    return out


SAMPLE_LINES = (("qw", 3), ("qx", 0), ("qy", 1), ("qz", 2))  # legend label, column of (x, y, z, w)


def test_png_has_each_groups_euler_angles_at_their_pixels(tmp_path):
    # in-process; a real process plots in test_a_small_plot_never_starts_opencl
    out = tmp_path / "sample.png"
    r = run(["plot", SAMPLE_CSV, "-o", str(out), "--as", "euler:ZYX:deg"])
    assert r.code == 0, r.err
    assert "found 4 rotation groups" in r.err and f"wrote {out}" in r.err
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = Image.open(out)
    img.verify()  # a complete, uncorrupted PNG
    arr = np.asarray(Image.open(out).convert("RGB"))
    assert arr.shape[1] == 1200 and arr.shape[0] > 1000  # 4 groups stacked
    rgb = arr.astype(np.uint32)
    colours = np.unique((rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2])  # 1-d: 4 s faster than axis=0
    assert len(colours) > 200  # lines in several colours, anti-aliased; not a blank page
    ink = (arr.sum(axis=2) < 700).mean()
    assert 0.01 < ink < 0.5
    # where: each group's Euler angles (scipy) at their pixels, through the axes of the figure
    # rotcli lays out for this PNG (not rasterised here)
    from rotcli.plot.data import parse_shown
    from rotcli.plot.figure import COLOURS

    t, quats = sample_columns()
    _, fig, _ = figure_for(SAMPLE_CSV, raster=False, shown=parse_shown("euler:ZYX:deg"))
    assert (round(fig.bbox.height), round(fig.bbox.width)) == arr.shape[:2]
    arr = arr.astype(int)
    ks = np.arange(7, 600, 53)
    for g, body in enumerate(BODIES):
        ax, e = fig.axes[2 * g], scipy_euler(quats[body])
        px = [ax.transData.transform(np.column_stack([t[ks] - t[0], e[ks, j]])) for j in range(3)]
        rows = [np.rint(fig.bbox.height - p[:, 1]).astype(int) for p in px]
        cols = np.rint(px[0][:, 0]).astype(int)
        for j in range(3):
            rgb = tuple(int(COLOURS[j][i:i + 2], 16) for i in (1, 3, 5))
            for n, k in enumerate(ks):
                later = any(abs(rows[i][n] - rows[j][n]) <= 2 for i in range(j + 1, 3))
                assert near_tint(arr, rows[j][n], cols[n], rgb) or later, (body, j, k)  # or drawn over


def test_png_lines_are_where_the_data_is(tmp_path):
    path = tmp_path / "turn.csv"
    t, q = turning_track(path)
    data, fig, img = figure_for(path)
    from rotcli.plot.figure import COLOURS

    ax = fig.axes[0]
    blue = tuple(int(COLOURS[0][i:i + 2], 16) for i in (1, 3, 5))  # qw
    purple = tuple(int(COLOURS[3][i:i + 2], 16) for i in (1, 3, 5))  # qz
    top, bottom = pixel(fig, ax, 0, 1.0)[0], pixel(fig, ax, 0, 0.0)[0]
    for k in range(25, 500, 47):
        row_w, col = pixel(fig, ax, t[k], q[k, 0])
        row_z, _ = pixel(fig, ax, t[k], q[k, 3])
        assert near_colour(img, row_w, col, blue), (k, row_w, col)
        assert near_colour(img, row_z, col, purple), (k, row_z, col)
        # and nowhere else in that pixel column between the values 0 and 1
        column = img[min(top, bottom):max(top, bottom) + 1, col]
        r_, g_, b_ = column.T  # blue or its anti-aliased tints (purple has more red than green)
        hits = np.flatnonzero((b_ - r_ > 50) & (g_ - r_ > 20)) + min(top, bottom)
        assert hits.size and np.all(np.abs(hits - row_w) <= 4), (k, hits, row_w)
    # the speed panel: 180 degrees in 10 s is a flat 18 deg/s
    sp = fig.axes[1]
    for k in (50, 250, 450):
        row, col = pixel(fig, sp, t[k], 18.0)
        assert near_colour(img, row, col, (0x33, 0x33, 0x33)), k
    assert np.allclose(data.groups[0].main.speed, 18.0, rtol=0, atol=1e-9)


def test_svg_holds_group_and_axis_names_as_text(sample_svg):
    out = sample_svg
    texts = svg_texts(out)
    joined = "\n".join(texts)
    for body in BODIES:
        assert any(s.startswith(f"{body}  (quat:wxyz: {body}_qw") for s in texts), body
    for label in ("qw", "qx", "qy", "qz", "time (s)", "quaternion (1)", "angular speed", "(deg/s)",
                  "mocap_track.csv: 600 rows"):
        assert label in texts or label in joined, label
    assert out.stat().st_size < 2_000_000
    # where: every group's qw..qz curves are the file's columns, its speed scipy's, to the pixel
    t, quats = sample_columns()
    panels = svg_panels(out)
    assert len(panels) == 2 * len(BODIES)
    for g, body in enumerate(BODIES):
        comp, speed = panels[2 * g], panels[2 * g + 1]
        for label, col in SAMPLE_LINES:
            check_curve(comp, comp.lines[comp.colour(label)], t - t[0], quats[body][:, col])
        (runs,) = speed.lines.values()
        check_curve(speed, runs, *scipy_speed(t - t[0], quats[body]))


def test_pdf_is_a_pdf_with_drawn_paths(tmp_path, sample_svg):
    out = tmp_path / "sample.pdf"
    r = run(["plot", SAMPLE_CSV, "-o", out, "--time", "time", "-q"])
    assert r.code == 0, r.err
    assert r.err == ""
    raw = out.read_bytes()
    assert raw.startswith(b"%PDF-") and raw.rstrip().endswith(b"%%EOF")
    assert len(re.findall(rb"/Type\s*/Page\b", raw)) == 1
    ops = 0
    for m in re.finditer(rb"/Filter\s*/FlateDecode.*?>>\s*stream\r?\n(.*?)endstream", raw, re.S):
        try:
            body = zlib.decompress(m.group(1))
        except zlib.error:
            continue
        ops += len(re.findall(rb" l\b", body))
    assert ops > 4 * 600  # lineto operators: 4 groups x 4 components + speed, 600 rows each
    # where: each line of the PDF, mapped through its panel's grid lines (at the tick values that
    # the SVG of the same figure labels), is the file's quaternion component or scipy's speed
    svgp = svg_panels(sample_svg)
    panels = pdf_panels(out, svgp)
    t, quats = sample_columns()
    for g, body in enumerate(BODIES):
        comp, speed = panels[2 * g], panels[2 * g + 1]
        for label, col in SAMPLE_LINES:
            check_curve(comp, comp.lines[svgp[2 * g].colour(label)], t - t[0], quats[body][:, col])
        check_curve(speed, speed.lines["#333333"], *scipy_speed(t - t[0], quats[body]))


# ------------------------------------------------------------------------------ marks


def test_marks_for_nan_rows_and_a_gap(tmp_path):
    path = tmp_path / "marks.csv"
    t = marked_track(path)
    out = tmp_path / "marks.svg"
    r = run(["plot", path, "-o", out, "--as", "euler:ZYX:deg"])
    assert r.code == 0, r.err
    texts = svg_texts(out)
    assert "NaN / invalid rows (4)" in texts
    assert "gaps > 10x median step (1)" in texts
    assert "quaternion sign flips (1)" in texts  # across the gap the track's sign changes
    data, fig, img = figure_for(path)
    mk = data.groups[0].marks
    assert mk.nan_rows.tolist() == [250, 251, 252, 333] and mk.gaps.tolist() == [499]
    ax = fig.axes[0]
    lo, hi = ax.get_ylim()
    top, bottom = pixel(fig, ax, 0, hi)[0] + 2, pixel(fig, ax, 0, lo)[0] - 2

    def column(x):
        return img[top:bottom, pixel(fig, ax, x, 0)[1]].T

    for k in (251, 333):  # red bands over the whole height, however narrow
        r_, g_, b_ = column(t[k])
        assert np.mean((r_ - g_ > 30) & (r_ - b_ > 30)) > 0.9, k
    r_, g_, b_ = column(0.5 * (t[499] + t[500]))  # grey inside the gap, and no line across it
    assert np.all((np.abs(r_ - g_) < 8) & (np.abs(g_ - b_) < 8) & (r_ > 150)), (r_.min(), r_.max())
    r_, g_, b_ = column(t[100])  # elsewhere: white background
    assert np.mean((r_ > 250) & (g_ > 250) & (b_ > 250)) > 0.8
    assert np.isnan(data.groups[0].main.speed[499])
    # in the SVG: the bands' x spans map back to the rows' times, the line breaks at each
    comp = svg_panels(out)[0]
    px = comp.x_data(0.72) - comp.x_data(0)  # one pixel in seconds
    (gap,) = comp.band_spans("#7f7f7f")
    assert abs(gap[0] - t[499]) < px and abs(gap[1] - t[500]) < px
    red = comp.band_spans("#d62728")
    nan_t = t[[250, 251, 252, 333]]
    assert all(any(a <= x <= b for a, b in red) for x in nan_t)  # every NaN row inside a band
    assert all(any(a <= x <= b for x in nan_t) and b - a < 6 * px for a, b in red)  # and each band at one
    from scipy.spatial.transform import Rotation

    q = np.column_stack([0 * t, 0 * t, np.sin(0.3 * t * np.pi), np.cos(0.3 * t * np.pi)])  # x, y, z, w
    yaw = np.unwrap(Rotation.from_quat(q).as_euler("ZYX", degrees=True)[:, 0], period=360)
    yaw[[250, 251, 252, 333]] = np.nan
    runs = comp.lines[comp.colour("Z1_deg")]
    for run_ in runs:  # no segment across a NaN row or the gap
        tv = comp.x_data(run_[:, 0])
        assert not ((tv[0] < nan_t) & (nan_t < tv[-1])).any() and not (tv[0] < 5.5 < tv[-1])
    check_curve(comp, runs, t, yaw)


def test_gimbal_lock_rows_are_marked(tmp_path):
    path = tmp_path / "euler.csv"
    n = 200
    yaw = np.linspace(-170, 170, n)
    pitch = 80 * np.sin(np.linspace(0, 3, n))
    pitch[[40, 41, 120]] = [90.0, 90.0, -90.0]
    roll = np.linspace(0, 30, n)
    write_csv(path, ["time", "yaw", "pitch", "roll"], np.column_stack([np.arange(n) / 50.0, yaw, pitch, roll]))
    out = tmp_path / "e.svg"
    r = run(["plot", path, "--from", "euler:ZYX:deg", "-c", "yaw,pitch,roll", "-o", out])
    assert r.code == 0, r.err
    texts = svg_texts(out)
    assert "gimbal lock rows (3)" in texts
    assert any("Euler ZYX intrinsic" in s for s in texts) and "unwrapped (deg)" in texts
    assert "yaw" in texts and "pitch" in texts and "roll" in texts
    comp = svg_panels(out)[0]
    px = comp.x_data(0.72) - comp.x_data(0)
    bands = comp.band_spans("#ffbf00")
    lock_t = np.array([40, 41, 120]) / 50.0
    assert all(any(a <= x <= b for a, b in bands) for x in lock_t)
    assert all(any(a <= x <= b for x in lock_t) and b - a < 6 * px for a, b in bands)


# ------------------------------------------------------------------------------ --compare


def test_compare_overlays_a_resampled_file(tmp_path):
    resampled = tmp_path / "t30.csv"
    r = run(["resample", SAMPLE_CSV, "--time", "time", "--rate", "30", "-o", resampled, "-q"])
    assert r.code == 0, r.err
    out = tmp_path / "cmp.svg"
    r = run(["plot", SAMPLE_CSV, "--time", "time", "--as", "euler:ZYX:deg", "--compare", resampled, "-o", out])
    assert r.code == 0, r.err
    texts = svg_texts(out)
    assert "mocap_track.csv (line)" in texts and "t30.csv (dots)" in texts
    assert any(s.endswith("t30.csv (dots)") for s in texts)
    from rotcli import Converter
    from rotcli.io import ReadOptions
    from rotcli.plot.data import parse_shown, prepare

    data = prepare(SAMPLE_CSV, ReadOptions(), Converter("numpy"), time_col="time",
                   shown=parse_shown("euler:ZYX:deg"), compare=[str(resampled)])
    for gp in data.groups:
        (other,) = gp.others
        assert other is not None and other.values.shape == (151, 3)
        # on the input's time axis: 0 to 5 s at 30 Hz
        assert other.x[0] == gp.main.x[0] and 0 <= gp.main.x[-1] - other.x[-1] < 1 / 30
    # where: each dot is a row of t30.csv, at its time and its Euler angle (scipy), to the pixel
    head = open(resampled).readline().strip().split(",")
    d = np.loadtxt(resampled, delimiter=",", skiprows=1)
    t = d[:, head.index("time")]
    panels = svg_panels(out)
    for g, body in enumerate(BODIES):
        comp = panels[2 * g]
        e = scipy_euler(d[:, [head.index(f"{body}_q{c}") for c in "xyzw"]])
        for j, label in enumerate(("Z1_deg", "Y2_deg", "X3_deg")):
            (dots,) = comp.markers[comp.colour(label)]
            assert len(dots) == len(t) == 151
            tv = comp.x_data(dots[:, 0])
            k = np.abs(tv[:, None] - t[None, :]).argmin(axis=1)
            assert np.abs(tv - t[k]).max() < 1e-6 and len(set(k)) == len(t)
            assert np.abs(comp.y_svg(e[k, j]) - dots[:, 1]).max() < 0.72 / 100, (body, label)


def test_compare_matches_groups_by_name_across_representations(tmp_path):
    euler = tmp_path / "euler.csv"
    r = run(["convert", SAMPLE_CSV, "--to", "euler:ZYX:deg", "-o", euler, "-q"])
    assert r.code == 0, r.err
    from rotcli import Converter
    from rotcli.io import ReadOptions
    from rotcli.plot.data import parse_shown, prepare

    data = prepare(SAMPLE_CSV, ReadOptions(), Converter("numpy"), shown=parse_shown("euler:ZYX:deg"),
                   compare=[str(euler)])
    assert [gp.name for gp in data.groups] == list(BODIES)
    t, quats = sample_columns()
    for gp in data.groups:
        other = gp.others[0]
        # both files drawn as scipy's Euler angles (unwrapped) and angular speed
        want = scipy_euler(quats[gp.name])
        assert np.allclose(gp.main.values, want, rtol=0, atol=1e-9), gp.name
        assert np.allclose(other.values, want, rtol=0, atol=1e-9), gp.name
        sx, sv = scipy_speed(t - t[0], quats[gp.name])
        for tr in (gp.main, other):
            assert np.allclose(tr.speed_x, sx, rtol=0, atol=1e-12)
            assert np.allclose(tr.speed, sv, rtol=0, atol=1e-9), gp.name


def test_compare_without_a_matching_group_is_an_error(tmp_path):
    other = tmp_path / "other.csv"
    write_csv(other, ["time", "a", "b"], [[0, 1, 2], [1, 2, 3]])
    out = tmp_path / "x.png"
    r = run(["plot", SAMPLE_CSV, "--compare", other, "-o", out])
    assert r.code == 1
    assert len(r.error_lines) == 1 and "other.csv" in r.err and "no rotation group matches" in r.err
    assert "Traceback" not in r.err
    assert not out.exists() and os.listdir(tmp_path) == ["other.csv"]
    # a file to compare needs a time of its own (INPUT's column name, else found by its rules)
    write_csv(other, ["t", "Hips_qw", "Hips_qx", "Hips_qy", "Hips_qz"], [[0, 1, 0, 0, 0]])
    r = run(["plot", SAMPLE_CSV, "--compare", other, "-o", out])
    assert r.code == 1 and len(r.error_lines) == 1, r.err
    assert "other.csv: --compare: no time column to put it on " in r.err
    assert "mocap_track.csv's time axis (none found by name, or its times do not increase" in r.err
    assert not out.exists()


def test_compare_draws_the_groups_it_matches_and_says_which_it_does_not(tmp_path):
    other = tmp_path / "head.csv"
    header = open(SAMPLE_CSV).readline().strip().split(",")
    keep = [i for i, c in enumerate(header) if c == "time" or c.startswith("Head_q")]
    with open(SAMPLE_CSV) as f, open(other, "w") as g:
        for line in f:
            cells = line.strip().split(",")
            g.write(",".join(cells[i] for i in keep) + "\n")
    out = tmp_path / "h.svg"
    r = run(["plot", SAMPLE_CSV, "--compare", other, "-o", out])
    assert r.code == 0, r.err
    assert "head.csv: no rotation group matches Hips, Chest, RightHand" in r.err
    assert svg_texts(out).count("head.csv (dots)") == 1  # in the Head group's legend only


# ------------------------------------------------------------------------------ big files


def test_long_file_is_drawn_at_screen_resolution(tmp_path):
    import pyarrow as pa
    import pyarrow.csv as pacsv

    n = 200_000
    t = np.arange(n) / 1000.0
    a = 0.5 * np.sin(t) + 0.01 * np.sin(t * 531.0)
    q = np.column_stack([np.cos(a / 2), np.sin(a / 2), 0 * a, 0 * a])
    path = tmp_path / "long.csv"
    pacsv.write_csv(pa.table({"t": t, "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2], "qz": q[:, 3]}), path)
    out = tmp_path / "long.svg"
    r = run(["plot", path, "-o", out, "-q"])
    assert r.code == 0, r.err
    root = ET.parse(out).getroot()
    counts = [len(re.findall(r"[ML]", p.get("d", ""))) for p in root.iter(SVG + "path")]
    assert max(counts) > 2000  # the lines are drawn in detail ...
    assert max(counts) <= 4 * 1200 + 10  # ... at no more than 4 points a pixel column
    assert out.stat().st_size < 1_500_000


@pytest.mark.parametrize("per_column", [166, 6])
def test_m4_line_covers_the_pixels_of_the_full_line(per_column):
    """A line through the M4 rows covers the same pixels as one through every row (within a
    pixel: Agg places the ends of the vertical strokes a little differently), and they are the
    rows of a plain per-column search.  166 rows a pixel column of a random walk; or 6 rows a
    column, level for 3 columns then a jump, each column's last row neither its first, lowest
    nor highest (without it the jumps are drawn a column off: 5% of the pixels, not 0.02%).
    Planted bug caught: the last row of each column dropped in rotcli/plot/decimate.M4.indices."""
    import io

    from matplotlib.figure import Figure
    from scipy.ndimage import binary_dilation

    from rotcli.plot.decimate import Bins, m4_indices

    rng = np.random.default_rng(0)
    n = 600 * per_column
    if per_column == 6:
        col, i = np.repeat(np.arange(600), 6), np.tile(np.arange(6), 600)
        x = (col + (i + 0.5) / 6) * (10 / 600)
        y = np.where((col // 3) % 2 == 0, 1.0, -1.0) + np.select([i == 1, i == 2], [0.3, -0.3], 0.0)
        y += 0.05 * rng.standard_normal(n)
    else:
        x = np.sort(rng.uniform(0, 10, n))
        y = np.cumsum(rng.standard_normal(n))
    y[n // 20:n // 20 + 3 * per_column] = np.nan

    def ink(xs, ys):
        fig = Figure(figsize=(6, 2), dpi=100)
        ax = fig.add_axes([0, 0, 1, 1])
        ax.set_axis_off()
        ax.set_xlim(0, 10)
        ax.set_ylim(np.nanmin(y), np.nanmax(y))
        ax.plot(xs, ys, lw=1, color="k", antialiased=False)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=100)
        return np.asarray(Image.open(buf).convert("L")) < 128

    keep = m4_indices(x, y, Bins(0, 10, 600))  # 600 pixel columns
    assert keep.size < 5 * 600 and keep.size < 0.7 * n
    cols = np.minimum(np.floor(x / (10 / 600)).astype(int), 599)
    bounds = np.searchsorted(cols, np.arange(601))
    want = set()
    for a, b in zip(bounds[:-1], bounds[1:]):  # per column: first, last, lowest, highest, first NaN
        v = y[a:b]
        want |= {a, b - 1}
        if np.isfinite(v).any():
            want |= {a + int(np.nanargmin(v)), a + int(np.nanargmax(v))}
        if np.isnan(v).any():
            want.add(a + int(np.flatnonzero(np.isnan(v))[0]))
    assert keep.tolist() == sorted(want)
    full, reduced = ink(x, y), ink(x[keep], y[keep])
    assert full.sum() > 5000
    assert not (full & ~binary_dilation(reduced)).any()
    assert not (reduced & ~binary_dilation(full)).any()
    assert (full != reduced).mean() < 0.01


# ------------------------------------------------------------------------------ output and errors


def test_default_output_name_and_overwrite(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    one = ["--from", "quat", "-c", "Head_qw,Head_qx,Head_qy,Head_qz", "-q"]
    r = run(["plot", SAMPLE_CSV, *one, "--as", "speed"])
    assert r.code == 0, r.err
    out = tmp_path / "mocap_track.png"
    first = out.read_bytes()
    assert first[:4] == b"\x89PNG"
    r = run(["plot", SAMPLE_CSV, *one])
    assert r.code == 2 and "exists; pass --overwrite" in r.err and len(r.error_lines) == 1
    assert out.read_bytes() == first
    r = run(["plot", SAMPLE_CSV, *one, "--overwrite"])
    assert r.code == 0 and out.read_bytes() != first
    assert sorted(os.listdir(tmp_path)) == ["mocap_track.png"]  # no temporary file left
    # the file replaced is the whole plot asked for: the bytes of the same plot written afresh
    (tmp_path / "fresh").mkdir()
    fresh = tmp_path / "fresh" / "p.png"
    assert run(["plot", SAMPLE_CSV, *one, "-o", fresh]).code == 0
    assert fresh.read_bytes() == out.read_bytes()


@pytest.mark.parametrize("args, code, words", [
    (["-o", "x.jpg"], 2, "ending in .png, .svg or .pdf"),
    (["--time", "nope"], 2, "--time 'nope' is not a column"),
    (["--as", "euler:XXY"], 2, "invalid rotation spec"),
    (["-c", "Hips_qw,Hips_qx,Hips_qy,Hips_qz"], 2, "needs --from"),
    (["--from", "quat", "-c", "Hips_qw,Hips_qx,Hips_qy,nope"], 2, "no column 'nope'"),
    (["--time", "Hips_qw", "--from", "quat", "-c", "Hips_qw,Hips_qx,Hips_qy,Hips_qz"], 2,
     "is one of the rotation columns"),
])
def test_usage_errors_are_one_line(tmp_path, args, code, words):
    r = run(["plot", SAMPLE_CSV, *args] + ([] if "-o" in args else ["-o", tmp_path / "p.png"]))
    assert r.code == code, r.err
    assert len(r.error_lines) == 1 and words in r.err, r.err
    assert "Traceback" not in r.err and os.listdir(tmp_path) == []


def test_data_errors_name_the_file_and_row(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,qw,qx,qy,qz\n0,1,0,0,0\nsoon,1,0,0,0\n")
    r = run(["plot", bad, "--time", "t", "-o", tmp_path / "b.png"])
    assert r.code == 1 and len(r.error_lines) == 1
    assert "bad.csv: row 2, --time column 't': 'soon' is not a number" in r.err
    empty = tmp_path / "empty.csv"
    empty.write_text("t,qw,qx,qy,qz\n")
    r = run(["plot", empty, "-o", tmp_path / "e.png"])
    assert r.code == 1 and "no data rows to plot" in r.err
    r = run(["plot", "-"], stdin=b"qw,qx,qy,qz\n1,0,0,0\n")
    assert r.code == 2 and "give the output file with -o" in r.err
    assert sorted(os.listdir(tmp_path)) == ["bad.csv", "empty.csv"]


def test_stdin_input_with_output(tmp_path):
    out = tmp_path / "s.png"
    r = run(["plot", "-", "-o", out, "-q"], stdin=b"time,qw,qx,qy,qz\n0,1,0,0,0\n0.1,0.9,0.1,0,0\n0.2,0.8,0.2,0,0\n")
    assert r.code == 0, r.err
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_a_guessed_time_column_that_is_text_falls_back_to_rows(tmp_path):
    path = tmp_path / "dates.csv"
    path.write_text("timestamp,qw,qx,qy,qz\n2024-01-01,1,0,0,0\n2024-01-02,0.9,0.1,0,0\n2024-01-03,0.8,0.2,0,0\n")
    out = tmp_path / "d.svg"
    r = run(["plot", path, "-o", out])
    assert r.code == 0, r.err
    assert "'timestamp' is not usable times" in r.err and "the x axis is the row number" in r.err
    texts = svg_texts(out)
    assert "row" in texts and "(deg/row)" in texts


def test_iso_and_two_part_times_are_seconds_from_the_start(tmp_path):
    """The time column is found as `rotcli info` finds it (rotcli.io.timecols)."""
    rows = "".join(f"2024-01-01T00:00:{s:06.3f}Z,{np.cos(s / 4)},0,0,{np.sin(s / 4)}\n" for s in np.arange(0, 10, 0.5))
    iso = tmp_path / "iso.csv"
    iso.write_text("stamp,qw,qx,qy,qz\n" + rows)
    out = tmp_path / "iso.svg"
    r = run(["plot", iso, "-o", out, "-q"])
    assert r.code == 0, r.err
    assert "stamp (s after 1704067200000000000 ns)" in svg_texts(out)
    from rotcli import Converter
    from rotcli.io import ReadOptions
    from rotcli.plot.data import prepare

    data = prepare(str(iso), ReadOptions(), Converter("numpy"))
    assert np.allclose(data.groups[0].main.x, np.arange(0, 10, 0.5), rtol=0, atol=1e-12)
    assert np.allclose(data.groups[0].main.speed, np.degrees(0.5), rtol=0, atol=1e-9)  # 0.5 rad/s
    ros = tmp_path / "ros.csv"
    ros.write_text("secs,nsecs,qw,qx,qy,qz\n" + "".join(
        f"{1700000000 + k // 4},{(k % 4) * 250_000_000},{np.cos(k / 8)},0,0,{np.sin(k / 8)}\n" for k in range(20)))
    data = prepare(str(ros), ReadOptions(), Converter("numpy"))
    assert data.xlabel == "secs+nsecs (s after 1700000000000000000 ns)"
    assert np.allclose(data.groups[0].main.x, np.arange(20) * 0.25, rtol=0, atol=1e-12)
    assert np.allclose(data.groups[0].main.speed, np.degrees(0.25 / 0.25), rtol=0, atol=1e-9)


def test_too_many_groups_is_a_usage_error(tmp_path):
    header, row = [], []
    for k in range(17):
        header += [f"b{k}_qw", f"b{k}_qx", f"b{k}_qy", f"b{k}_qz"]
        row += [1, 0, 0, 0]
    path = tmp_path / "many.csv"
    write_csv(path, header, [row, row])
    r = run(["plot", path, "-o", tmp_path / "m.png"])
    assert r.code == 2 and "17 rotation groups are too many for one figure" in r.err


def test_without_matplotlib_it_says_what_to_install(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    r = run(["plot", SAMPLE_CSV, "-o", tmp_path / "x.png"])
    assert r.code == 1
    assert r.error_lines == ['Error: rotcli plot needs matplotlib: pip install "rotcli[plot]" '
                             "(or pip install matplotlib)"]
    assert os.listdir(tmp_path) == []


def test_help_lists_plot_without_importing_matplotlib():
    r = run_process(["--help"])
    assert r.code == 0 and "plot" in r.text
    import subprocess

    code = ("import sys; from rotcli.cli.main import main\n"
            "try:\n    main(['plot', '--help'])\nexcept SystemExit:\n    pass\n"
            "assert 'matplotlib' not in sys.modules, 'imported'\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "--compare" in p.stdout and 'pip install "rotcli[plot]"' in p.stdout


def test_a_small_plot_never_starts_opencl(tmp_path):
    import subprocess

    out = tmp_path / "small.png"
    code = ("import sys; from rotcli.cli.main import main\n"
            f"try:\n    main(['plot', {SAMPLE_CSV!r}, '-o', {str(out)!r}, '-q'])\nexcept SystemExit:\n    pass\n"
            "assert 'pyopencl' not in sys.modules, 'pyopencl imported'\n")
    env = {k: v for k, v in os.environ.items() if k not in ("ROTCLI_DEVICE", "ROTCLI_SMALL_JOB_ROWS")}
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_compare_file_with_its_time_in_another_unit(tmp_path):
    """A TUM file (seconds) compared with the CSV (epoch ns) it was made from: the dots lie on
    the line's time axis, each file's times read in its own unit (not INPUT's)."""
    n = 200
    ns = 1403715524907143168 + np.arange(n, dtype=np.int64) * 5_000_000
    a = np.linspace(0.0, 2.0, n)
    lines = ["timestamp,x,y,z,qw,qx,qy,qz"]
    lines += [f"{ns[i]},0,0,0,{float(np.cos(a[i] / 2))!r},0,0,{float(np.sin(a[i] / 2))!r}" for i in range(n)]
    main = tmp_path / "gt.csv"
    main.write_text("\n".join(lines) + "\n")
    tum = tmp_path / "gt.tum.txt"
    r = run(["convert", main, "--output-format", "tum", "-o", tum, "-q"])
    assert r.code == 0, r.err
    assert tum.read_text().splitlines()[1].startswith("1403715524.907143168 ")
    from rotcli import Converter
    from rotcli.io import ReadOptions
    from rotcli.plot.data import prepare

    data = prepare(str(main), ReadOptions(), Converter("numpy"), compare=[str(tum)])
    (gp,) = data.groups
    (other,) = gp.others
    assert other is not None
    assert np.allclose(gp.main.x, (ns - ns[0]) * 1e-9, rtol=0, atol=1e-12)
    assert np.allclose(other.x, gp.main.x, rtol=0, atol=1e-6)  # seconds vs ns: the same instants
    # (a float of epoch seconds holds them to 2.4e-7 s)
    assert abs(data.x_range[0]) < 1e-6 and abs(data.x_range[1] - (n - 1) * 0.005) < 1e-6


def test_plot_finds_groups_as_convert_does(tmp_path):
    """plot refuses a rotation column whose name the header holds twice, in convert's words
    (rotcli.io.find_groups, issue 23).  Planted bug caught: plot/data.py discovering groups
    without the uniqueness check (plotted one of the two 'qw' columns, exit 0)."""
    f = tmp_path / "twice.csv"
    rows = [f"{i * 0.01!r},1,0,0,0,{i}" for i in range(1200)]
    f.write_text("t,qw,qx,qy,qz,qw\n" + "\n".join(rows) + "\n")
    conv = run(["convert", f, "--to", "matrix", "-q"])
    r = run(["plot", f, "-o", tmp_path / "x.png", "-q"])
    assert conv.code == 1 and conv.error_lines, conv.err
    assert r.code == conv.code and r.error_lines == conv.error_lines, r.err
    assert "appears 2 times" in r.error_lines[0]
    assert not (tmp_path / "x.png").exists()
