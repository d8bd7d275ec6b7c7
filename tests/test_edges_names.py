"""No silent picks (issue 30): a name the header holds twice, and output extensions.

A ROS ``bag2csv`` export has ``x,y,z`` for the position and ``x,y,z,w`` for the orientation;
the reader names the later ones ``x.1, y.1, z.1``.  ``-c x,y,z,w`` used to take the
position's x,y,z with the orientation's w (exit 0, a note only).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from clirun import run

N = 1500


def _bag(tmp_path):
    rng = np.random.default_rng(30)
    p = rng.normal(size=(N, 3))
    q = rng.normal(size=(N, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    lines = ["t,x,y,z,x,y,z,w"]
    lines += [",".join(repr(float(v)) for v in (i * 0.01, *p[i], *q[i])) for i in range(N)]
    f = tmp_path / "bag.csv"
    f.write_text("\n".join(lines) + "\n")
    return f, p, q  # q: x, y, z, w


def _rows(out: bytes, sep=","):
    return np.array([[float(v) for v in ln.split(sep)] for ln in out.decode().splitlines()[1:]])


@pytest.mark.parametrize("args,option", [
    (["--from", "quat:xyzw", "-c", "x,y,z,w", "--to", "euler:ZYX"], "-c/--columns 'x'"),
    (["--from", "quat:xyzw", "-c", "x.1,y.1,z.1,w", "--output-format", "tum", "--position", "x,y,z"],
     "--position 'x'"),
    (["--from", "quat:xyzw", "-c", "x.1,y.1,z.1,w", "--output-format", "tum", "--time", "x"], "--time 'x'"),
])
def test_convert_refuses_a_name_the_header_holds_twice(tmp_path, args, option):
    """Planted bug: without resolve_names, -c x,y,z,w ran at exit 0 on the position's x,y,z."""
    f, _, _ = _bag(tmp_path)
    out = tmp_path / "o.txt"
    r = run(["convert", f, *args, "-o", out, "-q"])
    assert r.code == 2, r.err
    assert len(r.error_lines) == 1 and option in r.err, r.err
    # every occurrence by its unique name, with its neighbours
    assert "x.0 (column 2, next to 't' and 'y')" in r.err and "x.1 (column 5, next to 'z' and 'y.1')" in r.err
    assert not out.exists()


@pytest.mark.parametrize("args,option", [
    (["--time", "x", "--rate", "10"], "--time 'x'"),
    (["--time", "t", "--rate", "10", "--by", "y"], "--by 'y'"),
    (["--time", "t", "--rate", "10", "--from", "quat:xyzw", "-c", "x,y,z,w"], "-c/--columns 'x'"),
])
def test_resample_refuses_a_name_the_header_holds_twice(tmp_path, args, option):
    """Planted bug: without resolve_names, --by y grouped by the position's y (exit 0)."""
    f, _, _ = _bag(tmp_path)
    r = run(["resample", f, *args, "-q"])
    assert r.code == 2 and len(r.error_lines) == 1 and option in r.err, r.err
    assert "y.1" in r.err or "x.1" in r.err


def test_unique_names_pick_the_columns_and_discovery_picks_the_orientation(tmp_path):
    f, p, q = _bag(tmp_path)
    want = Rotation.from_quat(q)  # scipy: x, y, z, w
    for extra in (["--from", "quat:xyzw", "-c", "x.1,y.1,z.1,w"], []):  # named, and found
        r = run(["convert", f, *extra, "--to", "rotvec", "-q"])
        assert r.code == 0, r.err
        got = _rows(r.out)
        err = (Rotation.from_rotvec(got[:, 4:7]).inv() * want).magnitude()
        assert err.max() <= 1e-12
        np.testing.assert_array_equal(got[:, 1:4], p)  # the position passes through exactly
    # x.0 names the first x (the position) for TUM output
    r = run(["convert", f, "--from", "quat:xyzw", "-c", "x.1,y.1,z.1,w", "--output-format", "tum",
             "--position", "x.0,y.0,z.0", "--time", "t", "-q"])
    assert r.code == 0, r.err
    got = _rows(r.out, sep=" ")  # after the "# timestamp tx ..." line
    np.testing.assert_array_equal(got[:, 1:4], p)
    assert (Rotation.from_quat(got[:, 4:8]).inv() * want).magnitude().max() <= 1e-12


@pytest.mark.parametrize("ext,first", [("tum", b"0.0 "), ("kitti", None), ("euroc", b"#timestamp")])
def test_a_layout_extension_chooses_the_layout(tmp_path, ext, first):
    """Planted bug: without the .tum/.kitti/.euroc extensions, -o out.kitti wrote CSV."""
    f, p, q = _bag(tmp_path)
    out = tmp_path / f"o.{ext}"
    extra = ["--times-output", tmp_path / "t.txt"] if ext == "kitti" else []
    r = run(["convert", f, "--from", "quat:xyzw", "-c", "x.1,y.1,z.1,w", "--position", "x.0,y.0,z.0",
             "--time", "t", "-o", out, "-q", *extra])
    assert r.code == 0, r.err
    text = out.read_bytes()
    if first is not None:
        assert text.startswith(first) or text.splitlines()[1].startswith(first), text[:80]
    else:  # KITTI: 12 numbers a line, the translation in columns 4, 8 and 12
        m = np.array([[float(v) for v in ln.split()] for ln in text.decode().splitlines()])
        assert m.shape == (N, 12)
        np.testing.assert_allclose(m[:, [3, 7, 11]], p, rtol=0, atol=0)
        np.testing.assert_allclose(m[:, [0, 1, 2, 4, 5, 6, 8, 9, 10]].reshape(-1, 3, 3),
                                   Rotation.from_quat(q).as_matrix(), rtol=0, atol=1e-12)


def test_an_unknown_extension_says_what_is_written(tmp_path):
    """Planted bug: without unknown_extension_note, -o out.xyz wrote CSV without a word."""
    f, _, _ = _bag(tmp_path)
    for name in ("o.xyz", "o.xyz.gz", "noext"):
        out = tmp_path / name
        r = run(["convert", f, "--to", "quat", "-o", out])
        assert r.code == 0, r.err
        notes = [ln for ln in r.err.splitlines() if "names no format" in ln or "no extension" in ln]
        assert len(notes) == 1 and "writing CSV" in notes[0] and "--output-format" in notes[0], r.err
    r = run(["convert", f, "--to", "quat", "-o", tmp_path / "o.csv"])
    assert "--output-format" not in r.err
    r = run(["convert", f, "--to", "quat", "-o", tmp_path / "o2.xyz", "-q"])
    assert r.err == ""
