"""rotcli.compare against evo (the `test` extra): evo_ape / evo_rpe on TUM pairs with identical
timestamps give the same statistics, to 1e-9 relative.

REF is the TUM freiburg1_xyz ground truth (3000 rows, ../shared/realdata; skipped when absent)
and EST is REF with a random rotation (about 1 degree) and a position error (1 cm) per row,
and, for the alignment cases, a rigid motion and scale of EST's positions.  One case runs the
real ``evo_ape`` as a process (``--save_results`` to a zip); the others use evo's Python API,
whose definitions are the command's (``evo.core.metrics``); all six run as processes under
the ``slow`` marker.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import rotcli

evo_metrics = pytest.importorskip("evo.core.metrics")
from evo.core.trajectory import PoseTrajectory3D  # noqa: E402

REAL = Path(os.environ.get("ROTCLI_REALDATA", Path(__file__).resolve().parents[2] / "shared" / "realdata"))
STATS = ("rmse", "mean", "median", "std", "min", "max")
RTOL = 1e-9


def _tum():
    p = REAL / "tum_freiburg1_xyz-groundtruth.txt"
    if not p.exists():
        pytest.skip(f"{p} is not here")
    a = np.loadtxt(p, comments="#")
    return a[:, 0], a[:, 1:4], a[:, [7, 4, 5, 6]] / np.linalg.norm(a[:, 4:8], axis=1)[:, None]


@pytest.fixture(scope="module")
def pair():
    """(t, REF positions, REF quats wxyz, EST positions, EST quats): EST's positions are
    moved by a rotation, a translation and the scale 0.7 (undone by Sim(3), not by SE(3))."""
    t, p, q = _tum()
    rng = np.random.default_rng(25)
    noise = Rotation.from_rotvec(rng.normal(scale=np.radians(1.0), size=(len(t), 3)))
    q_est = (Rotation.from_quat(q, scalar_first=True) * noise).as_quat(scalar_first=True)
    g = Rotation.from_euler("zyx", [40, -10, 5], degrees=True)
    p_est = 0.7 * g.apply(p + rng.normal(scale=0.01, size=p.shape)) + [0.3, -1.2, 2.0]
    return t, p, q, p_est, q_est


def _traj(t, p, q):
    return PoseTrajectory3D(positions_xyz=p, orientations_quat_wxyz=q, timestamps=t)


def _evo_ape(pair, relation, align=False, scale=False):
    t, p, q, pe, qe = pair
    ref, est = _traj(t, p, q), _traj(t, pe, qe)
    if align:
        est.align(ref, correct_scale=scale)
    ape = evo_metrics.APE(relation)
    ape.process_data((ref, est))
    return ape.get_all_statistics(), ape.error


def _evo_rpe(pair, relation, delta, all_pairs, align=False, scale=False):
    t, p, q, pe, qe = pair
    ref, est = _traj(t, p, q), _traj(t, pe, qe)
    if align:
        est.align(ref, correct_scale=scale)
    rpe = evo_metrics.RPE(relation, delta, evo_metrics.Unit.frames, all_pairs=all_pairs)
    rpe.process_data((ref, est))
    return rpe.get_all_statistics(), rpe.error


def _same(ours: dict, theirs: dict):
    for k in STATS:
        np.testing.assert_allclose(ours[k], theirs[k], rtol=RTOL, atol=0, err_msg=k)


def test_ape_angle_matches_evo_api(pair):
    """Planted: degrees as 57.2958 * rad (1e-7 relative) -> caught."""
    t, p, q, pe, qe = pair
    res = rotcli.compare(t, q, t, qe)
    theirs, err = _evo_ape(pair, evo_metrics.PoseRelation.rotation_angle_deg)
    assert res.stats["angle"]["count"] == len(t) == len(err) and sum(res.left_out.values()) == 0
    np.testing.assert_allclose(res.errors["angle"], err, rtol=RTOL, atol=0)
    _same(res.stats["angle"], theirs)


@pytest.mark.parametrize("method,scale", [("se3", False), ("sim3", True)])
def test_ape_translation_after_alignment_matches_evo(pair, method, scale):
    """The errors, and the solution itself against evo's umeyama_alignment.
    Planted: Umeyama's scale from the REF variance instead of EST's -> sim3 rmse off, caught."""
    t, p, q, pe, qe = pair
    res = rotcli.compare(t, q, t, qe, ref_positions=p, est_positions=pe, align_positions=method)
    theirs, err = _evo_ape(pair, evo_metrics.PoseRelation.translation_part, align=True, scale=scale)
    np.testing.assert_allclose(res.errors["trans"], err, rtol=RTOL, atol=0)
    _same(res.stats["trans"], theirs)
    from evo.core.geometry import umeyama_alignment

    r, tr, c = umeyama_alignment(pe.T, p.T, with_scale=scale)  # the solution itself, as reported
    np.testing.assert_allclose(res.position_alignment.scale, c, rtol=1e-12, atol=0)
    np.testing.assert_allclose(res.position_alignment.rotation, r, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.position_alignment.translation, tr, rtol=0, atol=1e-12)


@pytest.mark.parametrize("all_pairs", [False, True])
def test_rpe_angle_matches_evo(pair, all_pairs):
    """Planted: consecutive pairs started at index 1 (np.arange(1, ...)) -> counts differ, caught."""
    t, p, q, pe, qe = pair
    res = rotcli.compare(t, q, t, qe, delta="10f", pairs="all" if all_pairs else "consecutive")
    theirs, err = _evo_rpe(pair, evo_metrics.PoseRelation.rotation_angle_deg, 10, all_pairs)
    np.testing.assert_allclose(res.relative["rel_angle"], err, rtol=RTOL, atol=0)
    _same(res.stats["rel_angle"], theirs)


@pytest.mark.parametrize("method,scale", [("se3", False), ("sim3", True)])
def test_rpe_translation_matches_evo(pair, method, scale):
    """Planted: the relative translation in the world frame (no EST_i^T) -> rmse off, caught;
    Sim(3) scale left out of the relative translation -> caught (sim3)."""
    t, p, q, pe, qe = pair
    res = rotcli.compare(t, q, t, qe, ref_positions=p, est_positions=pe, align_positions=method,
                         delta="10f", pairs="consecutive")
    theirs, err = _evo_rpe(pair, evo_metrics.PoseRelation.translation_part, 10, False, align=True, scale=scale)
    np.testing.assert_allclose(res.relative["rel_trans"], err, rtol=RTOL, atol=0)
    _same(res.stats["rel_trans"], theirs)


# --------------------------------------------------------------------------- evo's commands


def _write_tum(path, t, p, q):
    with open(path, "w") as f:
        for ti, pi, qi in zip(t, p, q):
            f.write(" ".join([repr(float(ti))] + [repr(float(v)) for v in pi] +
                             [repr(float(v)) for v in qi[[1, 2, 3, 0]]]) + "\n")


def _run_evo(tool, tmp_path, ref, est, *args):
    exe = shutil.which(tool, path=os.path.dirname(sys.executable)) or shutil.which(tool)
    if exe is None:
        pytest.skip(f"{tool} is not installed")
    out = tmp_path / f"{tool}.zip"
    env = dict(os.environ, HOME=str(tmp_path), MPLBACKEND="Agg")
    subprocess.run([exe, "tum", str(ref), str(est), *args, "--save_results", str(out), "--no_warnings"],
                   check=True, capture_output=True, env=env, cwd=tmp_path, timeout=300)
    with zipfile.ZipFile(out) as z:
        stats = json.loads(z.read("stats.json"))
        with z.open("error_array.npy") as f:
            err = np.load(f)
    return stats, err


@pytest.fixture
def files(pair, tmp_path):
    t, p, q, pe, qe = pair
    _write_tum(tmp_path / "ref.txt", t, p, q)
    _write_tum(tmp_path / "est.txt", t, pe, qe)
    return tmp_path / "ref.txt", tmp_path / "est.txt"


def test_evo_ape_command_angle_deg(pair, files, tmp_path):
    """The real evo_ape process, --pose_relation angle_deg.  Planted: std with ddof=1 -> caught."""
    t, p, q, pe, qe = pair
    stats, err = _run_evo("evo_ape", tmp_path, *files, "--pose_relation", "angle_deg")
    res = rotcli.compare(t, q, t, qe)
    np.testing.assert_allclose(res.errors["angle"], err, rtol=RTOL, atol=0)
    _same(res.stats["angle"], stats)


CASES = [
    ("evo_ape", ["--pose_relation", "trans_part", "-a"], dict(align_positions="se3"), "trans"),
    ("evo_ape", ["--pose_relation", "trans_part", "-as"], dict(align_positions="sim3"), "trans"),
    ("evo_rpe", ["--pose_relation", "angle_deg", "--delta", "10", "--delta_unit", "f"],
     dict(delta="10f", pairs="consecutive"), "rel_angle"),
    ("evo_rpe", ["--pose_relation", "angle_deg", "--delta", "10", "--delta_unit", "f", "--all_pairs"],
     dict(delta="10f", pairs="all"), "rel_angle"),
    ("evo_rpe", ["--pose_relation", "trans_part", "-a", "--delta", "10", "--delta_unit", "f"],
     dict(delta="10f", pairs="consecutive", align_positions="se3"), "rel_trans"),
    ("evo_rpe", ["--pose_relation", "trans_part", "-as", "--delta", "10", "--delta_unit", "f"],
     dict(delta="10f", pairs="consecutive", align_positions="sim3"), "rel_trans"),
]


@pytest.mark.slow
@pytest.mark.parametrize("tool,args,kw,column", CASES, ids=[" ".join([c[0]] + c[1]) for c in CASES])
def test_evo_commands(pair, files, tmp_path, tool, args, kw, column):
    """evo_ape/evo_rpe processes for translation after SE(3)/Sim(3) and relative errors."""
    t, p, q, pe, qe = pair
    stats, err = _run_evo(tool, tmp_path, *files, *args)
    res = rotcli.compare(t, q, t, qe, ref_positions=p, est_positions=pe, **kw)
    values = res.relative[column] if column.startswith("rel_") else res.errors[column]
    np.testing.assert_allclose(values, err, rtol=RTOL, atol=0)
    _same(res.stats[column], stats)
