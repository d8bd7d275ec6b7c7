"""Every text file in ../shared/realdata opens, parses and yields the right rotation groups.

Which options each file needs: none -- rotcli recognises the OptiTrack Motive, Qualisys and
OpenSim headers, '#'/'//' comment lines, a commented-out header (TUM, EuRoC) and headerless
numbers (KITTI).  The explicit forms (--skip-rows / --comment / --no-header) give the same
table and are checked too, for people who prefer to spell it out.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from rotcli.errors import RotcliError
from rotcli.io import ReadOptions, discover_groups, open_table
from rotcli.specs import parse_spec

HERE = Path(__file__).parent
REAL = Path(os.environ.get("ROTCLI_REALDATA", HERE.parents[1] / "shared" / "realdata"))
DATA = HERE / "data"

needs_real = pytest.mark.skipif(not REAL.is_dir(), reason="../shared/realdata is absent")

# file -> (rows, ncols, first columns, explicit options giving the same table)
FILES = {
    "euroc_V102_groundtruth_first2000.csv": (2000, 17, ["timestamp", "p_RS_R_x [m]"], {"comment": "#"}),
    "kitti_00_gt_poses.txt": (4541, 12, ["0", "1", "2"], {"no_header": True}),
    "kitti_00_gt_times.txt": (4541, 1, ["0"], {"no_header": True}),
    "opensense_xsens_quaternions_RHJCSwinger.sto": (1401, 33, ["time", "torso_imu_qw", "torso_imu_qx"],
                                                    {"skip_rows": 6}),  # 8 packed "w,x,y,z" columns
    "opensim_subject01_walk1_ik.mot": (211, 24, ["time", "pelvis_tilt"], {"skip_rows": 8}),
    "optitrack_motive_pathviewr_example.csv": (934, 26, ["Frame", "Time (Seconds)", "device02 Rotation X"], None),
    "qualisys_6D_PSVH_frames3001-6000.tsv": (3000, 18, ["Frame", "Time", "PSVH X", "Y"], {"skip_rows": 10}),
    "sensorlogger_ios_fall_Orientation_first3000.csv": (3000, 9, ["time", "seconds_elapsed", "yaw"], {}),
    "sensorlogger_skiing_Orientation.csv": (264, 9, ["time", "seconds_elapsed", "qz"], {}),
    "tum_freiburg1_xyz-groundtruth.txt": (3000, 8, ["timestamp", "tx"], {"comment": "#"}),
    "xsens_mtmanager_rotmatrix_00B421E6.txt": (2432, 26, ["PacketCounter", "SampleTimeFine"], {"comment": "//"}),
}


def test_every_text_file_is_listed():
    if not REAL.is_dir():
        pytest.skip("../shared/realdata is absent")
    text = {p.name for p in REAL.iterdir() if p.suffix in (".csv", ".tsv", ".txt", ".sto", ".mot")} - {"README.txt"}
    assert text == set(FILES)


@needs_real
@pytest.mark.parametrize("name", sorted(FILES))
def test_opens_and_parses(name):
    rows, ncols, first, explicit = FILES[name]
    with open_table(str(REAL / name), ReadOptions(chunk_rows=700)) as src:
        assert src.columns[: len(first)] == first
        assert len(src.columns) == ncols
        numeric = [c for c in src.columns if c not in ("Unnamed: 0",)]
        if name.startswith(("xsens", "opensense")):
            numeric = [c for c in src.columns if c.startswith(("Mat", "Acc", "time")) or "_imu_q" in c]
        chunks = list(src.batches(numeric=numeric))
    assert sum(c.num_rows for c in chunks) == rows
    assert all(c.num_rows == 700 for c in chunks[:-1])
    first_chunk = chunks[0]
    for c in numeric:
        assert str(first_chunk.column(c).type) == "double"
    if explicit is not None:
        with open_table(str(REAL / name), ReadOptions(**explicit)) as src2:
            t2 = src2.read_all()
            assert src2.columns == src.columns
        assert t2.num_rows == rows


@needs_real
def test_optitrack_skip_rows_gives_pandas_style_names():
    with open_table(str(REAL / "optitrack_motive_pathviewr_example.csv"), ReadOptions(skip_rows=6)) as src:
        assert src.columns[:7] == ["Frame", "Time (Seconds)", "X", "Y", "Z", "W", "X.1"]
        assert src.columns[9] == "Unnamed: 9"
        assert src.read_all().num_rows == 934


def _groups(path, from_spec=None, **kw):
    with open_table(str(path), ReadOptions(**kw)) as src:
        return discover_groups(src.columns, parse_spec(from_spec) if from_spec else None), src


@needs_real
def test_discovery_euroc():
    (g,), _ = _groups(REAL / "euroc_V102_groundtruth_first2000.csv")
    assert g.spec.text == "quat:wxyz"
    assert g.columns == ("q_RS_w []", "q_RS_x []", "q_RS_y []", "q_RS_z []")


@needs_real
def test_discovery_optitrack_three_bodies():
    gs, _ = _groups(REAL / "optitrack_motive_pathviewr_example.csv")
    assert [g.spec.text for g in gs] == ["quat:xyzw"] * 3
    assert [g.prefix for g in gs] == ["device02 ", "device03 ", "device05 "]
    assert gs[2].columns == tuple(f"device05 Rotation {a}" for a in "XYZW")


@needs_real
def test_discovery_qualisys_matrix_is_column_major_and_euler_by_request():
    (g,), src = _groups(REAL / "qualisys_6D_PSVH_frames3001-6000.tsv")
    assert g.spec.text == "matrix:col"
    assert g.columns == tuple(f"Rot[{k}]" for k in range(9))
    with open_table(str(REAL / "qualisys_6D_PSVH_frames3001-6000.tsv"), ReadOptions()) as s:
        t = s.read_all(numeric=list(g.columns) + ["Roll", "Pitch", "Yaw"])
    m = np.column_stack([t.column(c).to_numpy() for c in g.columns]).reshape(-1, 3, 3).transpose(0, 2, 1)
    # README: R = Rx(roll) Ry(pitch) Rz(yaw), degrees -> intrinsic XYZ; the names do not say the
    # axes (phones differ), so discovery refuses and -c gives them in sequence order
    with pytest.raises(RotcliError, match="do not say which axis"):
        _groups(REAL / "qualisys_6D_PSVH_frames3001-6000.tsv", "euler:XYZ:deg")
    from scipy.spatial.transform import Rotation

    ang = np.column_stack([t.column(c).to_numpy() for c in ("Roll", "Pitch", "Yaw")])
    r = Rotation.from_euler("XYZ", ang, degrees=True).as_matrix()
    assert np.abs(r - m).max() < 2e-4  # 5 decimals in the file
    # the row-major request maps the same names by position: Rot[k] = R[k % 3, k // 3]
    (gr,), _ = _groups(REAL / "qualisys_6D_PSVH_frames3001-6000.tsv", "matrix:row")
    assert gr.columns[:3] == ("Rot[0]", "Rot[3]", "Rot[6]")


@needs_real
def test_discovery_xsens_mat_and_sensorlogger_shuffled():
    (g,), _ = _groups(REAL / "xsens_mtmanager_rotmatrix_00B421E6.txt")
    assert g.spec.text == "matrix:row"
    assert g.columns[:4] == ("Mat[1][1]", "Mat[1][2]", "Mat[1][3]", "Mat[2][1]")
    (g,), _ = _groups(REAL / "sensorlogger_ios_fall_Orientation_first3000.csv")
    assert g.spec.text == "quat:wxyz" and g.columns == ("qw", "qx", "qy", "qz")
    (g,), _ = _groups(REAL / "sensorlogger_skiing_Orientation.csv")
    assert g.spec.text == "quat:xyzw" and g.columns == ("qx", "qy", "qz", "qw")
    (g,), _ = _groups(REAL / "sensorlogger_skiing_Orientation.csv", "quat")
    assert g.columns == ("qw", "qx", "qy", "qz")


@needs_real
def test_discovery_tum_and_kitti():
    (g,), _ = _groups(REAL / "tum_freiburg1_xyz-groundtruth.txt")
    assert g.spec.text == "quat:xyzw" and g.columns == ("qx", "qy", "qz", "qw")
    (g,), _ = _groups(REAL / "kitti_00_gt_poses.txt", no_header=True)
    assert g.spec.text == "matrix:row"
    assert g.columns == ("0", "1", "2", "4", "5", "6", "8", "9", "10")


def test_copied_files_in_tests_data_open():
    with open_table(str(DATA / "xsens_mtmanager_rotmatrix_excerpt.txt"), ReadOptions()) as src:
        (g,) = discover_groups(src.columns)
        t = src.read_all(numeric=g.columns)
    assert t.num_rows == 200
    assert t.column("PacketCounter")[0].as_py() == "00472"  # zero-padded counter stays text
    assert t.column("SampleTimeFine")[0].as_py() == ""  # empty column kept as is
    m = np.column_stack([t.column(c).to_numpy() for c in g.columns]).reshape(-1, 3, 3)
    assert np.abs(np.linalg.det(m) - 1).max() < 1e-4
    assert t.column("Mat[2][1]")[0].as_py() == 0.344369  # second column in the file: row 2, column 1
    with open_table(str(DATA / "opensense_quaternions_excerpt.sto"), ReadOptions()) as src:
        t = src.read_all(numeric=["time"])
        assert src.header.vendor == "opensim"
    assert t.num_rows == 100 and t.column("time")[0].as_py() == 417.0
    assert t.column("torso_imu_qw")[0].as_py() == "0.5273768413786509"  # packed cell split, text kept
    assert t.column("calcn_l_imu_qz")[0].as_py() == "0.2606039558384838"
    with open_table(str(DATA / "opensim_subject01_walk1_ik.mot"), ReadOptions()) as src:
        t = src.read_all(numeric=["time", "pelvis_tilt"])
    assert t.num_rows == 211
    assert t.column("time")[0].as_py() == 0.5 and t.column("pelvis_tilt")[0].as_py() == 4.49855378
