"""BVH output (rotcli/io/bvh_writer.py): convert and resample BVH to BVH.

Every output is read back by the small parser below (whitespace tokens; no rotcli code): the
HIERARCHY must be the input's token for token, Frames and Frame Time the new ones, each
joint's rotation channels (its own order, degrees, intrinsic) the input's rotations to 1e-12
rad (convert: scipy from the input's angles; resample: scipy's Slerp between the input
frames), positions the input's (convert) or linearly interpolated (resample), and no channel
may jump by more than 180 degrees between frames (the mocapbank file wraps 14 times).
"""

from __future__ import annotations

import gzip
from fractions import Fraction

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from clirun import SAMPLE_CSV, run

from pathlib import Path

DATA = Path(__file__).parent / "data"
MOCAPBANK = DATA / "bvh_mocapbank_20tab_test.bvh"
MIXAMO = DATA / "bvh_mixamo_20tab_test_freebvh.bvh"
FILES = pytest.mark.parametrize("path", [MOCAPBANK, MIXAMO], ids=["mocapbank", "mixamo"])
TOL = 1e-12


class Bvh:
    """A BVH file as tokens: the hierarchy, the channel list, Frames, Frame Time, the values."""

    def __init__(self, data: bytes):
        text = data.decode("utf-8")
        head, motion = text.split("MOTION", 1)
        self.hierarchy = head.split()
        self.channels = []  # (joint, channel)
        tok = self.hierarchy
        joint = None
        for i, t in enumerate(tok):
            if t in ("ROOT", "JOINT"):
                joint = tok[i + 1]
            elif t == "End":
                joint = None
            elif t == "CHANNELS":
                n = int(tok[i + 1])
                self.channels += [(joint, c) for c in tok[i + 2:i + 2 + n]]
        lines = [ln for ln in motion.replace("\r", "").split("\n") if ln.strip()]
        assert lines[0].split()[0] == "Frames:" and lines[1].split()[:2] == ["Frame", "Time:"]
        self.frames = int(lines[0].split()[1])
        self.frame_time = lines[1].split()[2]
        self.values = np.array([ln.split() for ln in lines[2:]], dtype=float).reshape(-1, len(self.channels))

    def rotations(self):
        """{joint: (ORDER, column indices)} for joints with three rotation channels."""
        out = {}
        for j in dict.fromkeys(j for j, _ in self.channels):
            idx = [k for k, (jj, c) in enumerate(self.channels) if jj == j and c.endswith("rotation")]
            if len(idx) == 3:
                out[j] = ("".join(self.channels[k][1][0] for k in idx), idx)
        return out

    def positions(self):
        return [k for k, (_, c) in enumerate(self.channels) if c.endswith("position")]


def _rot(b: Bvh, joint):
    order, idx = b.rotations()[joint]
    return Rotation.from_euler(order, b.values[:, idx], degrees=True)


def _jumps(b: Bvh):
    rot = [k for _, (_, idx) in b.rotations().items() for k in idx]
    return np.abs(np.diff(b.values[:, rot], axis=0))


@pytest.fixture(scope="module")
def inputs():
    return {p: Bvh(p.read_bytes()) for p in (MOCAPBANK, MIXAMO)}


@FILES
def test_convert_keeps_the_hierarchy_and_unwraps_the_angles(tmp_path, inputs, path):
    src = inputs[path]
    out = tmp_path / "out.bvh"
    r = run(["convert", str(path), "-o", str(out)])
    assert r.code == 0, r.err
    got = Bvh(out.read_bytes())
    assert got.hierarchy == src.hierarchy  # token for token: offsets, channel orders, End Sites
    assert (got.frames, got.frame_time) == (src.frames, src.frame_time)
    assert got.values.shape == src.values.shape
    for j in src.rotations():
        assert got.rotations()[j][0] == src.rotations()[j][0]
        assert (_rot(got, j).inv() * _rot(src, j)).magnitude().max() < TOL, j
    pos = src.positions()
    assert np.array_equal(got.values[:, pos], src.values[:, pos])
    assert _jumps(got).max() < 180
    if path == MOCAPBANK:
        assert int((_jumps(src) > 180).sum()) == 14  # the input wraps; the output does not
        changed = np.abs(got.values - src.values).max(axis=1) > 0
        assert 0 < changed.sum() < len(changed)  # frames needing no turn keep their values
    else:
        assert np.array_equal(got.values, src.values)  # nothing to unwrap: the same numbers


def test_convert_without_unwrap_writes_scipy_ranges(tmp_path, inputs):
    out = tmp_path / "raw.bvh"
    r = run(["convert", str(MOCAPBANK), "-o", str(out), "--no-unwrap", "-q"])
    assert r.code == 0, r.err
    got, src = Bvh(out.read_bytes()), inputs[MOCAPBANK]
    assert got.hierarchy == src.hierarchy
    rot = [k for _, (_, idx) in got.rotations().items() for k in idx]
    middle = [idx[1] for _, (_, idx) in got.rotations().items()]
    assert np.abs(got.values[:, rot]).max() <= 180 and np.abs(got.values[:, middle]).max() <= 90
    assert int((_jumps(got) > 180).sum()) >= 14
    for j in src.rotations():
        assert (_rot(got, j).inv() * _rot(src, j)).magnitude().max() < TOL


def test_streaming_in_small_chunks_gives_the_same_file(tmp_path, inputs, monkeypatch):
    """Planted bug caught: p.unwrap.reset() before each chunk in rotcli/conversion/tables.py."""
    monkeypatch.setattr("rotcli.cli.io_options.MIN_CHUNK_ROWS", 1)  # chunks of 40 frames, as asked
    a, b = tmp_path / "a.bvh", tmp_path / "b.bvh"
    assert run(["convert", str(MOCAPBANK), "-o", str(a), "-q"]).code == 0
    r = run(["convert", str(MOCAPBANK), "-o", str(b), "-q", "--chunk-rows", "40"])
    assert r.code == 0, r.err
    src, got = inputs[MOCAPBANK], Bvh(b.read_bytes())
    assert src.frames > 40 * 10  # many chunks
    assert _jumps(got).max() < 180  # unwrapped across every chunk boundary
    for j in src.rotations():
        assert (_rot(got, j).inv() * _rot(src, j)).magnitude().max() < TOL
    assert a.read_bytes() == b.read_bytes()


@FILES
def test_resample_to_30_fps(tmp_path, inputs, path):
    src = inputs[path]
    out = tmp_path / "r30.bvh"
    r = run(["resample", str(path), "--rate", "30", "--method", "slerp", "-o", str(out), "-q"])
    assert r.code == 0, r.err
    got = Bvh(out.read_bytes())
    assert got.hierarchy == src.hierarchy
    ft = Fraction(src.frame_time)
    last = (src.frames - 1) * ft  # the input's last frame time, exactly
    n = int(last * 30) + 1  # frames from the first input frame, every 1/30 s, not past the last
    assert got.frames == n == len(got.values)
    assert float(got.frame_time) == 1 / 30
    times = np.array([float(k * ft) for k in range(src.frames)])
    t = np.array([float(Fraction(k, 30)) for k in range(n)])
    assert t[-1] <= times[-1] < t[-1] + 1 / 30
    for j in src.rotations():
        want = Slerp(times, _rot(src, j))(t)
        assert (_rot(got, j).inv() * want).magnitude().max() < TOL, j
    pos = src.positions()
    for k in pos:
        assert np.abs(got.values[:, k] - np.interp(t, times, src.values[:, k])).max() < 1e-9
    assert _jumps(got).max() < 180


def test_resample_on_the_files_own_step_gives_the_frames_back(tmp_path, inputs):
    src = inputs[MOCAPBANK]
    out = tmp_path / "same.bvh"
    r = run(["resample", str(MOCAPBANK), "--step", src.frame_time, "-o", str(out), "-q"])
    assert r.code == 0, r.err
    got = Bvh(out.read_bytes())
    assert (got.frames, got.frame_time) == (src.frames, src.frame_time)
    for j in src.rotations():
        assert (_rot(got, j).inv() * _rot(src, j)).magnitude().max() < TOL
    pos = src.positions()
    assert np.array_equal(got.values[:, pos], src.values[:, pos])


def test_gzip_output(tmp_path, inputs):
    out = tmp_path / "out.bvh.gz"
    r = run(["convert", str(MIXAMO), "-o", str(out), "-q"])
    assert r.code == 0, r.err
    got = Bvh(gzip.decompress(out.read_bytes()))
    assert got.hierarchy == inputs[MIXAMO].hierarchy and got.frames == 69


def test_a_table_cannot_be_written_as_bvh(tmp_path):
    out = tmp_path / "x.bvh"
    r = run(["convert", SAMPLE_CSV, "-o", str(out)])
    assert r.code == 2 and not out.exists()
    assert len(r.error_lines) == 1 and "BVH output needs a skeleton" in r.err and "Traceback" not in r.err
    r = run(["resample", SAMPLE_CSV, "--time", "time", "--rate", "30", "--output-format", "bvh"])
    assert r.code == 2 and r.out == b"" and "only a BVH input has" in r.err


@pytest.mark.parametrize("args, msg", [
    (["--times", str(MIXAMO)], "evenly spaced frames"),
    (["--rate", "30", "--by", "frame"], "--by does not apply to BVH output"),
    (["--rate", "30", "--to", "quat"], "--to does not apply to BVH output"),
])
def test_resample_options_bvh_cannot_hold_are_usage_errors(tmp_path, args, msg):
    out = tmp_path / "x.bvh"
    r = run(["resample", str(MIXAMO), *args, "-o", str(out)])
    assert r.code == 2 and msg in r.err and not out.exists()


def test_a_frame_that_is_not_a_rotation_stops_without_a_file(tmp_path):
    text = MIXAMO.read_text()
    head, frames = text.split("Frame Time: 0.0333333\n")
    rows = frames.split("\n")
    vals = rows[5].split()
    vals[3] = "nan"  # the root's first rotation channel
    rows[5] = " ".join(vals)
    bad = tmp_path / "bad.bvh"
    bad.write_text(head + "Frame Time: 0.0333333\n" + "\n".join(rows))
    out = tmp_path / "out.bvh"
    r = run(["convert", str(bad), "-o", str(out), "-q"])
    assert r.code == 1 and not out.exists() and list(tmp_path.iterdir()) == [bad]
    assert len(r.error_lines) == 1 and "frame 5" in r.err and "mixamorig:Hips_Zrotation" in r.err
