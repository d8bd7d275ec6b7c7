"""Trajectory output (issue 30): samples inside --max-gap gaps are left out of TUM, KITTI and
EuRoC lines (KITTI's times file to match), and Qualisys positions are found by name."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from clirun import run

HERE = Path(__file__).resolve().parent
REAL = Path(os.environ.get("ROTCLI_REALDATA", HERE.parents[1] / "shared" / "realdata"))


def _gap_tum(tmp_path):
    """Keys at 100 Hz over 0..10 s and 12..20 s (a 2 s gap), decimal seconds."""
    t = np.r_[np.arange(0, 1000), np.arange(1200, 2000)]  # hundredths of a second
    rot = Rotation.from_rotvec(np.cumsum(np.random.default_rng(9).normal(scale=0.02, size=(len(t), 3)), axis=0))
    q = rot.as_quat()  # x y z w
    pos = np.column_stack([t * 0.001, t * 0.002, np.ones(len(t))])
    lines = ["# timestamp tx ty tz qx qy qz qw"]
    lines += [f"{ti / 100:.2f} " + " ".join(repr(float(v)) for v in (*p, *qi))
              for ti, p, qi in zip(t.tolist(), pos, q)]
    f = tmp_path / "gap.tum.txt"
    f.write_text("\n".join(lines) + "\n")
    return f, t / 100, rot


@pytest.mark.parametrize("layout", ["tum", "kitti", "euroc"])
def test_samples_inside_gaps_are_left_out_of_pose_lines(tmp_path, layout):
    """Planted bug: without PosePlan.drop_gaps, 20 'nan' lines were written (evo cannot read them)."""
    f, keys, rot = _gap_tum(tmp_path)
    out = tmp_path / f"o.{layout}"
    times = tmp_path / "times.txt"
    extra = ["--times-output", times] if layout == "kitti" else []
    r = run(["resample", f, "--input-format", "tum", "--rate", "10", "--max-gap", "0.5", "--method", "slerp",
             "-o", out, *extra])
    assert r.code == 0, r.err
    assert "nan" not in out.read_text().lower()
    # the oracle: the 10 Hz grid from 0 to 19.9 s, without the samples strictly inside (9.99, 12.00)
    grid = np.arange(200) / 10
    keep = ~((grid > 9.99) & (grid < 12.0))
    assert keep.sum() == 180
    notes = [ln for ln in r.err.splitlines() if "inside --max-gap gaps" in ln]
    assert len(notes) == 1 and "20 sample(s)" in notes[0], r.err
    lines = [ln for ln in out.read_text().splitlines() if not ln.startswith("#")]
    assert len(lines) == 180
    want = Slerp(keys, rot)(grid[keep])
    if layout == "tum":
        m = np.array([[float(v) for v in ln.split()] for ln in lines])
        np.testing.assert_allclose(m[:, 0], grid[keep], rtol=0, atol=1e-12)
        got = Rotation.from_quat(m[:, 4:8])
    elif layout == "euroc":
        m = np.array([[float(v) for v in ln.split(",")] for ln in lines])
        assert [int(v) for v in (ln.split(",")[0] for ln in lines)] == [int(round(g * 1e9)) for g in grid[keep]]
        got = Rotation.from_quat(m[:, 4:8], scalar_first=True)
    else:
        m = np.array([[float(v) for v in ln.split()] for ln in lines])
        got = Rotation.from_matrix(m[:, [0, 1, 2, 4, 5, 6, 8, 9, 10]].reshape(-1, 3, 3))
        tt = np.array([float(v) for v in times.read_text().split()])
        assert len(tt) == 180  # the times file matches the poses line for line
        np.testing.assert_allclose(tt, grid[keep], rtol=0, atol=1e-12)
    assert (got.inv() * want).magnitude().max() <= 1e-12


def test_a_plain_table_keeps_the_gap_rows_as_nan(tmp_path):
    f, _, _ = _gap_tum(tmp_path)
    r = run(["resample", f, "--input-format", "tum", "--rate", "10", "--max-gap", "0.5", "-q", "--output-format", "csv"])
    assert r.code == 0, r.err
    rows = r.out.decode().splitlines()[1:]
    assert len(rows) == 200 and sum("nan" in ln.lower() for ln in rows) == 20


QUALISYS_HEAD = ("NO_OF_FRAMES\t{n}\nNO_OF_CAMERAS\t4\nNO_OF_BODIES\t1\nFREQUENCY\t100\nNO_OF_ANALOG\t0\n"
                 "ANALOG_FREQUENCY\t0\nDESCRIPTION\t--\nTIME_STAMP\t2020-01-22, 17:47:17\t22107.99179716\n"
                 "DATA_INCLUDED\t6D\nBODY_NAMES\tPSVH\n"
                 "Frame\tTime\tPSVH X\tY\tZ\tRoll\tPitch\tYaw\tResidual\t"
                 + "".join(f"Rot[{k}]\t" for k in range(9)) + "\n")


def test_qualisys_positions_are_found_by_name(tmp_path):
    """Planted bug: without the 'BODY X', Y, Z rule of find_positions, TUM output was an error
    asking for --position."""
    n = 1500
    rng = np.random.default_rng(12)
    rot = Rotation.random(n, random_state=3)
    m = rot.as_matrix()
    pos = rng.normal(scale=300, size=(n, 3))
    rows = []
    for i in range(n):
        flat = m[i].T.reshape(9)  # Qualisys Rot[0..8] is column-major
        rows.append("\t".join([str(3001 + i), f"{30 + i / 100:.5f}", *(repr(float(v)) for v in pos[i]),
                               "0", "0", "0", "1.5", *(repr(float(v)) for v in flat)]) + "\t")
    f = tmp_path / "q.tsv"
    f.write_text(QUALISYS_HEAD.format(n=n) + "\n".join(rows) + "\n")
    r = run(["convert", f, "--output-format", "tum", "-q"])
    assert r.code == 0, r.err
    got = np.array([[float(v) for v in ln.split()] for ln in r.out.decode().splitlines()[1:]])
    np.testing.assert_array_equal(got[:, 1:4], pos / 1000.0)  # QTM's mm as TUM's metres (test_position_units)
    assert (Rotation.from_quat(got[:, 4:8]).inv() * rot).magnitude().max() <= 1e-12
    r = run(["convert", f, "--output-format", "tum", "-q", "--position-unit", "mm:mm"])
    got = np.array([[float(v) for v in ln.split()] for ln in r.out.decode().splitlines()[1:]])
    np.testing.assert_array_equal(got[:, 1:4], pos)


@pytest.mark.skipif(not (REAL / "qualisys_6D_PSVH_frames3001-6000.tsv").is_file(), reason="realdata absent")
def test_the_real_qualisys_export_writes_tum(tmp_path):
    r = run(["convert", REAL / "qualisys_6D_PSVH_frames3001-6000.tsv", "--output-format", "tum", "-q"])
    assert r.code == 0, r.err
    first = r.out.decode().splitlines()[1].split()
    assert first[0] == "30.00000"  # the time's text kept; the millimetres as metres
    assert [float(v) for v in first[1:4]] == [-299.05098 / 1000, 19.90209 / 1000, -8.67370 / 1000]
