"""BVH motion capture files read as tables (rotcli/io/bvh.py) and their rotation groups.

The oracle reads the two real files of tests/data (20tab/bvh-python, MIT) by hand: a small
token parser of HIERARCHY (joints, offsets, channels) and MOTION.  rotcli's quaternions are
compared with scipy's from_euler(ORDER, degrees=True), ORDER the channel order (intrinsic);
forward kinematics with rotcli's quaternions keeps the feet on the floor, which the other
(extrinsic) reading does not, so the convention itself is checked, not only self-consistency.
"""

from __future__ import annotations

import csv
import json
import os
from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from clirun import run
from rotcli.io import ReadOptions, describe_groups, discover_groups, open_table

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")
MOCAPBANK = os.path.join(DATA, "bvh_mocapbank_20tab_test.bvh")
MIXAMO = os.path.join(DATA, "bvh_mixamo_20tab_test_freebvh.bvh")
TOL = 1e-12  # rad


class Oracle:
    """The file read by hand: joints (name, parent, offset, channels), frames as raw tokens."""

    def __init__(self, path):
        text = open(path, "rb").read().decode()
        lines = text.replace("\r\n", "\n").split("\n")
        self.joints = []  # dicts: name, parent (index or None), offset, channels, end
        stack, pending = [], None
        i = 0
        while True:
            tok = lines[i].split()
            i += 1
            if not tok:
                continue
            if tok[0] in ("ROOT", "JOINT"):
                pending = {"name": tok[1], "end": False}
            elif tok[0] == "End":
                pending = {"name": self.joints[stack[-1]]["name"] + "/end", "end": True}
            elif tok[0] == "{":
                pending.update(parent=stack[-1] if stack else None, channels=[])
                self.joints.append(pending)
                stack.append(len(self.joints) - 1)
            elif tok[0] == "}":
                stack.pop()
            elif tok[0] == "OFFSET":
                self.joints[stack[-1]]["offset"] = np.array([float(v) for v in tok[1:4]])
            elif tok[0] == "CHANNELS":
                self.joints[stack[-1]]["channels"] = tok[2:]
            elif tok[0] == "MOTION":
                break
        self.nframes = int(lines[i].split(":")[1])
        self.frame_time = lines[i + 1].split(":")[1].strip()
        self.data_line = i + 3  # 1-based line of the first frame
        self.rows = [ln.split() for ln in lines[i + 2:] if ln.strip()]
        self.names = [f"{j['name']}_{c}" for j in self.joints for c in j["channels"]]
        self.values = np.array(self.rows, dtype=float)

    def rot_joints(self):
        """(joint index, ORDER, column indices in channel order) of joints with 3 rotations."""
        out, k = [], 0
        for n, j in enumerate(self.joints):
            rot = [(c[0], k + m) for m, c in enumerate(j["channels"]) if c.endswith("rotation")]
            if len(rot) == 3:
                out.append((n, "".join(a for a, _ in rot), [m for _, m in rot]))
            k += len(j["channels"])
        return out


@pytest.fixture(scope="module", params=[MOCAPBANK, MIXAMO], ids=["mocapbank", "mixamo"])
def bvh(request):
    return request.param, Oracle(request.param)


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def test_oracle_sees_the_files_as_the_readme_says():
    m, x = Oracle(MOCAPBANK), Oracle(MIXAMO)
    assert (m.nframes, len(m.rows), m.frame_time) == (455, 455, "0.033333")
    assert (x.nframes, len(x.rows), len(x.rot_joints())) == (69, 69, 55)
    assert {o for _, o, _ in m.rot_joints()} == {"ZXY"} and {o for _, o, _ in x.rot_joints()} == {"ZYX"}
    assert open(MOCAPBANK, "rb").read().count(b"\r\n") > 500  # CRLF kept in the copy
    assert b"Frames:\t455" in open(MOCAPBANK, "rb").read()


def test_columns_values_and_times(bvh):
    path, o = bvh
    with open_table(path, ReadOptions(chunk_rows=100)) as src:
        assert src.format == "bvh"
        assert src.columns == ["time", "frame"] + o.names
        t = src.read_all()
    assert t.num_rows == o.nframes
    for k, name in enumerate(o.names):  # raw text, exactly as in the file
        assert t.column(name).to_pylist() == [r[k] for r in o.rows], name
    assert t.column("frame").to_pylist() == list(range(o.nframes))
    ft = Fraction(o.frame_time)
    assert t.column("time").to_pylist() == [float(k * ft) for k in range(o.nframes)]


def test_chunks_are_chunk_rows_frames_and_identical_to_one_read():
    with open_table(MOCAPBANK, ReadOptions(chunk_rows=7)) as src:
        sizes = [b.num_rows for b in src.batches(numeric=["Hips_Zrotation"])]
    assert sizes == [7] * 65
    with open_table(MOCAPBANK, ReadOptions(chunk_rows=7)) as src:
        small = src.read_all(numeric=["Hips_Zrotation"])
    with open_table(MOCAPBANK) as src:
        whole = src.read_all(numeric=["Hips_Zrotation"])
    assert small.equals(whole)
    assert whole.column("Hips_Zrotation").to_pylist()[:2] == [-7.98, -8.0]


def test_discovered_groups_one_per_joint_in_channel_order(bvh):
    path, o = bvh
    with open_table(path) as src:
        groups = discover_groups(src.columns, source_name=src.name)
    want = [(o.joints[n]["name"] + "_", f"euler:{order}:deg", tuple(o.names[m] for m in cols))
            for n, order, cols in o.rot_joints()]
    assert [(g.prefix, g.spec.text, g.columns) for g in groups] == want
    line = describe_groups(groups, "x.bvh")
    assert line.startswith(f"x.bvh: found {len(want)} rotation groups: {want[0][1]} [{', '.join(want[0][2])}]")
    assert f"more ({want[0][1]} x{len(want) - 3};" in line  # dozens of joints: counted, not all listed


def test_mixed_rotation_orders_keep_each_joints_own(tmp_path):
    p = tmp_path / "mixed.bvh"
    p.write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition "
                 "Zrotation Xrotation Yrotation\n JOINT Arm {\n  OFFSET 1 0 0\n  CHANNELS 3 Yrotation "
                 "Xrotation Zrotation\n  End Site\n  {\n   OFFSET 1 0 0\n  }\n }\n}\nMOTION\nFrames: 2\n"
                 "Frame Time: 0.5\n1 2 3 10 20 30 40 50 60\n1 2 3 11 21 31 41 51 61\n")
    with open_table(str(p)) as src:
        groups = discover_groups(src.columns)
        assert src.read_all().column("time").to_pylist() == [0.0, 0.5]
    assert [(g.spec.text, g.columns) for g in groups] == [
        ("euler:ZXY:deg", ("Hips_Zrotation", "Hips_Xrotation", "Hips_Yrotation")),
        ("euler:YXZ:deg", ("Arm_Yrotation", "Arm_Xrotation", "Arm_Zrotation"))]
    out = tmp_path / "q.csv"
    r = run(["convert", str(p), "--to", "quat", "-o", str(out), "-q"])
    assert r.code == 0, r.err
    head, rows = read_csv(out)
    q = np.array([[float(v) for v in row[head.index("Arm_qw"):head.index("Arm_qz") + 1]] for row in rows])
    ref = Rotation.from_euler("YXZ", [[40, 50, 60], [41, 51, 61]], degrees=True).as_quat(scalar_first=True)
    assert np.abs(np.abs(np.sum(q * ref, axis=1)) - 1).max() < 1e-15


@pytest.fixture(scope="module")
def converted(tmp_path_factory):
    """`rotcli convert FILE --to quat -o out.csv` for both files: (oracle, header, rows)."""
    out = {}
    for path in (MOCAPBANK, MIXAMO):
        dst = tmp_path_factory.mktemp("bvh") / "q.csv"
        r = run(["convert", path, "--to", "quat", "-o", str(dst)])
        assert r.code == 0, r.err
        assert "rotation groups: euler:" in r.err
        out[path] = (Oracle(path), *read_csv(dst), r.err)
    return out


def _quats(o, head, rows):
    """{joint index: (frames, 4) rotcli quaternions (w, x, y, z)}."""
    out = {}
    for n, _, _ in o.rot_joints():
        name = o.joints[n]["name"]
        cols = [head.index(f"{name}_q{c}") for c in "wxyz"]
        out[n] = np.array([[float(r[c]) for c in cols] for r in rows])
    return out


def _angle(q, ref):
    """Rotation angle between unit quaternions, row by row (arcsin of the chord: exact near 0)."""
    s = np.where(np.sum(q * ref, axis=1) < 0, -1.0, 1.0)[:, None]
    chord = np.linalg.norm(q - s * ref, axis=1)
    return 4 * np.arcsin(np.clip(chord / 2, 0.0, 1.0))


@pytest.mark.parametrize("path", [MOCAPBANK, MIXAMO], ids=["mocapbank", "mixamo"])
def test_convert_to_quat_matches_scipy_and_passes_the_rest_through(converted, path):
    o, head, rows, err = converted[path]
    assert len(rows) == o.nframes
    q = _quats(o, head, rows)
    worst = 0.0
    for n, order, cols in o.rot_joints():
        ref = Rotation.from_euler(order, o.values[:, cols], degrees=True).as_quat(scalar_first=True)
        worst = max(worst, _angle(q[n], ref).max())
        assert np.abs(np.linalg.norm(q[n], axis=1) - 1).max() < 1e-15
    assert worst < TOL
    k = 0
    for j in o.joints:  # position channels: the file's text, byte for byte
        for c in j["channels"]:
            if c.endswith("position"):
                name = f"{j['name']}_{c}"
                assert [r[head.index(name)] for r in rows] == [r[k] for r in o.rows], name
            k += 1
    assert [r[1] for r in rows] == [str(k) for k in range(o.nframes)]
    # the time column is written as the exact decimal k * Frame Time
    ft = Decimal(o.frame_time)
    assert all(Decimal(r[0]) == k * ft for k, r in enumerate(rows))
    assert head[:2] == ["time", "frame"]


def test_rotations_are_smooth_through_the_euler_wraps(converted):
    o, head, rows, _ = converted[MOCAPBANK]
    jumps = np.abs(np.diff(o.values, axis=0))
    rot_cols = [m for _, _, cols in o.rot_joints() for m in cols]
    assert int((jumps[:, rot_cols] > 180).sum()) == 14  # the angles wrap by ~360 deg 14 times
    q = _quats(o, head, rows)
    step = max(_angle(v[1:], v[:-1]).max() for v in q.values())
    assert np.degrees(step) < 25  # while no joint turns more than ~21 deg between frames
    # the other reading (extrinsic, lowercase) is far from smooth on the same data
    ext = max(np.degrees(_angle(*(lambda r: (r[1:], r[:-1]))(
        Rotation.from_euler(order.lower(), o.values[:, cols], degrees=True).as_quat(scalar_first=True)))).max()
        for _, order, cols in o.rot_joints())
    assert ext > 100


@pytest.mark.parametrize("path", [MOCAPBANK, MIXAMO], ids=["mocapbank", "mixamo"])
def test_forward_kinematics_with_rotcli_quaternions_keeps_feet_on_the_floor(converted, path):
    o, head, rows, _ = converted[path]
    q = _quats(o, head, rows)

    def lowest_end_site(rot):
        world = {}
        for n, j in enumerate(o.joints):
            r = rot.get(n)
            if j["parent"] is None:
                pos = o.values[:, [k for k, c in enumerate(j["channels"]) if c.endswith("position")]]
                world[n] = (r, pos)
                continue
            pr, ppos = world[j["parent"]]
            world[n] = (pr if r is None else pr * r, ppos + pr.apply(j["offset"]))
        return np.min([world[n][1][:, 1] for n, j in enumerate(o.joints) if j["end"]], axis=0)

    ours = lowest_end_site({n: Rotation.from_quat(v, scalar_first=True) for n, v in q.items()})
    ext = lowest_end_site({n: Rotation.from_euler(order.lower(), o.values[:, cols], degrees=True)
                           for n, order, cols in o.rot_joints()})
    assert ours.max() - ours.min() < 3.0  # the lowest point of the body stays at the floor (cm)
    assert ext.max() - ext.min() > 40.0  # extrinsic angles would lift the feet by half a metre


def test_resample_at_60_hz_matches_scipy_slerp_and_reproduces_keys(tmp_path):
    o = Oracle(MOCAPBANK)
    times = np.array([float(k * Fraction(o.frame_time)) for k in range(o.nframes)])
    keys = {n: Rotation.from_euler(order, o.values[:, cols], degrees=True) for n, order, cols in o.rot_joints()}
    out = tmp_path / "r60.csv"
    r = run(["resample", MOCAPBANK, "--time", "time", "--rate", "60", "--method", "slerp", "--to", "quat",
             "-o", str(out), "-q"])
    assert r.code == 0, r.err
    head, rows = read_csv(out)
    t = np.array([float(row[0]) for row in rows])
    assert len(t) == 908 and t[0] == 0 and t[-1] <= times[-1] and t[-1] + 1 / 60 > times[-1]
    assert np.allclose(np.diff(t), 1 / 60, rtol=0, atol=1e-12)
    q = _quats(o, head, rows)
    worst = max(_angle(q[n], Slerp(times, keys[n])(t).as_quat(scalar_first=True)).max() for n in keys)
    assert worst < TOL
    x = head.index("Hips_Xposition")
    assert np.allclose([float(row[x]) for row in rows], np.interp(t, times, o.values[:, 0]), rtol=0, atol=1e-9)

    # on the file's own step every output time is a key: the rotations and positions come back
    out2 = tmp_path / "keys.csv"
    r = run(["resample", MOCAPBANK, "--time", "time", "--step", o.frame_time, "--to", "quat", "-o", str(out2),
             "-q"])
    assert r.code == 0, r.err
    head, rows = read_csv(out2)
    assert [float(row[0]) for row in rows] == list(times)
    q = _quats(o, head, rows)
    worst = max(_angle(q[n], keys[n].as_quat(scalar_first=True)).max() for n in keys)
    assert worst < 1e-14
    assert [float(row[head.index("Hips_Yposition")]) for row in rows] == list(o.values[:, 1])


def test_info_shows_the_groups_and_the_time_base():
    r = run(["info", MOCAPBANK])
    assert r.code == 0, r.err
    assert "BVH" in r.text and "rows: 455" in r.text
    assert "euler:ZXY:deg: Hips_Zrotation, Hips_Xrotation, Hips_Yrotation" in r.text
    assert "rotation groups (19):" in r.text
    r = run(["info", MIXAMO, "--json"])
    rep = json.loads(r.text)
    assert rep["format"] == "bvh" and rep["rows"] == 69 and len(rep["groups"]) == 55
    assert rep["groups"][0]["spec"] == "euler:ZYX:deg"
    assert rep["groups"][0]["columns"] == ["mixamorig:Hips_Zrotation", "mixamorig:Hips_Yrotation",
                                           "mixamorig:Hips_Xrotation"]
    assert rep["time"]["column"] == "time" and abs(rep["time"]["median_rate_hz"] - 30) < 1e-3


def test_stdin_and_gzip(tmp_path):
    raw = open(MIXAMO, "rb").read()
    r = run(["convert", "-", "--input-format", "bvh", "--to", "quat", "-q"], stdin=raw)
    assert r.code == 0, r.err
    r2 = run(["convert", MIXAMO, "--to", "quat", "-q"])
    assert r.out == r2.out and r.out.count(b"\n") == 70
    import gzip

    gz = tmp_path / "m.bvh.gz"
    gz.write_bytes(gzip.compress(raw))
    r3 = run(["convert", str(gz), "--to", "quat", "-q"])
    assert r3.code == 0 and r3.out == r2.out


def _lines(path):
    return open(path, "rb").read().split(b"\n")


@pytest.mark.parametrize("chunk", ["262144", "64"])
def test_truncated_motion_is_a_one_line_error_naming_the_line(tmp_path, chunk, monkeypatch):
    monkeypatch.setattr("rotcli.cli.io_options.MIN_CHUNK_ROWS", 1)  # chunks of 64 frames, as asked
    lines = _lines(MOCAPBANK)
    o = Oracle(MOCAPBANK)
    cut = o.data_line - 1 + 250  # 0-based index of frame 250's line (file line cut + 1)
    p = tmp_path / "cut.bvh"
    p.write_bytes(b"\n".join(lines[:cut]) + b"\n" + lines[cut][:40])  # the file stops mid-line
    out = tmp_path / "o.csv"
    r = run(["convert", str(p), "--to", "quat", "-o", str(out), "-q", "--chunk-rows", chunk])
    assert r.code == 1
    assert r.err.strip().count("\n") == 0 and "Traceback" not in r.err
    assert f"line {cut + 1}:" in r.err and "60 channels" in r.err
    assert not out.exists()

    p.write_bytes(b"\n".join(lines[:cut]) + b"\n")  # whole lines, but fewer frames than announced
    r = run(["convert", str(p), "--to", "quat", "-o", str(out), "-q", "--chunk-rows", chunk])
    assert r.code == 1 and r.err.strip().count("\n") == 0
    assert "after 250 of the 455 frames" in r.err and "truncated" in r.err
    assert not out.exists()

    p.write_bytes(b"\n".join(lines[:-1] + [lines[o.data_line + 3], b""]))  # one frame too many
    r = run(["convert", str(p), "--to", "quat", "-o", str(out), "-q", "--chunk-rows", chunk])
    assert r.code == 1 and r.err.strip().count("\n") == 0
    assert f"line {o.data_line + 455}: more frame lines than the 455" in r.err


@pytest.mark.parametrize("text, where", [
    ("ROOT Hips\n{\n", "does not start with HIERARCHY"),
    ("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation\n}\nMOTION\n", "line 5: CHANNELS says 3"),
    ("HIERARCHY\nROOT Hips\n{\n CHANNELS 3 Zrotation Xrotation Qrotation\n}\nMOTION\n", "line 4: unknown channel"),
    ("HIERARCHY\nROOT Hips\n{\n CHANNELS 3 Zrotation Xrotation Yrotation\nMOTION\n", "line 5: MOTION before"),
    ("HIERARCHY\nROOT Hips\n{\n CHANNELS 3 Zrotation Xrotation Yrotation\n}\n", "ends inside HIERARCHY"),
    ("HIERARCHY\nROOT Hips\n{\n CHANNELS 3 Zrotation Xrotation Yrotation\n}\nMOTION\nFrames: x\n", "line 7: expected"),
    ("HIERARCHY\nROOT Hips\n{\n CHANNELS 3 Zrotation Xrotation Yrotation\n}\nMOTION\nFrames: 1\n"
     "Frame Time: 0\n0 0 0\n", "line 8: expected 'Frame Time"),
])
def test_damaged_hierarchy_is_a_one_line_error(tmp_path, text, where):
    p = tmp_path / "bad.bvh"
    p.write_text(text)
    r = run(["info", str(p)])
    assert r.code == 1 and where in r.err and r.err.strip().count("\n") == 0, r.err


def test_bvh_output_takes_no_output_spec(tmp_path):
    """BVH output writes each joint in its own channel order (tests/test_bvh_write.py): --to is a
    usage error there, and nothing is written."""
    out = tmp_path / "out.bvh"
    r = run(["convert", MIXAMO, "--to", "quat", "-o", str(out)])
    assert r.code == 2 and "--to does not apply to BVH output" in r.err and not out.exists()
    r = run(["convert", MIXAMO, "--to", "quat", "--output-format", "bvh"])
    assert r.code == 2 and r.out == b""
    r = run(["info", MIXAMO, "--skip-rows", "3"])
    assert r.code == 2 and "--skip-rows does not apply to BVH" in r.err


def test_explicit_from_overrides_the_channel_order():
    with open_table(MOCAPBANK) as src:
        from rotcli.specs import parse_spec

        groups = discover_groups(src.columns, parse_spec("euler:XYZ:deg"))
    assert groups[0].columns == ("Hips_Xrotation", "Hips_Yrotation", "Hips_Zrotation")
    # a CSV with these names but the channels not side by side is not taken for BVH
    cols = ["t", "Hips_Zrotation", "other", "Hips_Xrotation", "Hips_Yrotation"]
    with pytest.raises(Exception, match="sequence and unit are not in"):
        discover_groups(cols)


def test_a_bvh_on_stdin_without_its_format_says_to_name_it(tmp_path):
    """A BVH piped in (or a file without .bvh) was read as a one-column CSV named HIERARCHY:
    `info` reported it so with exit 0, `convert` said no rotation columns."""
    data = open(MIXAMO, "rb").read()
    noext = tmp_path / "take"
    noext.write_bytes(data)
    for args, stdin in ((["info", "-"], data), (["convert", "-", "--to", "quat"], data), (["info", str(noext)], b"")):
        r = run(args, stdin=stdin)
        assert r.code == 1 and len(r.error_lines) == 1 and r.out == b"", (args, r.err)
        assert "BVH" in r.err and "--input-format bvh" in r.err and "Traceback" not in r.err
    r = run(["info", "-", "--input-format", "bvh"], stdin=data)
    assert r.code == 0 and "69 frames" in r.text, r.err
