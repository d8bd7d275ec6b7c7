"""`rotcli compare` on files against evo (the `test` extra) and on a real track shifted in time.

evo: TUM files (freiburg1_xyz ground truth, 3000 rows, against a noisy copy with the same
timestamps, EST's positions moved by a rotation, a translation and the scale 0.7, as in
tests/test_compare_evo.py).  The CLI's --json statistics match evo's (its Python API, whose
definitions are evo_ape's and evo_rpe's) to 1e-9 relative: angle_deg, translation after
SE(3) and Sim(3), and RPE over 10 frames; the evo_ape/evo_rpe processes themselves in one
case here and all of them under the ``slow`` marker.

Offset: REF is the TUM file as it is; EST is REF slerped onto a grid between REF's samples,
its clock 0.137 s late, written as CSV with int64 nanosecond times: --estimate-offset finds
-0.137 s to better than a tenth of a sample period, each file in its own time unit.
Files from ../shared/realdata (ROTCLI_REALDATA chooses another folder); skipped when absent.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import rotcli
from clirun import run

evo_metrics = pytest.importorskip("evo.core.metrics")
from test_compare_evo import RTOL, STATS, _evo_ape, _evo_rpe, _run_evo, _write_tum  # noqa: E402

REAL = Path(os.environ.get("ROTCLI_REALDATA", Path(__file__).resolve().parents[2] / "shared" / "realdata"))
TUM = "tum_freiburg1_xyz-groundtruth.txt"


def _real(name):
    p = REAL / name
    if not p.exists():
        pytest.skip(f"{p} is not here")
    return p


@pytest.fixture(scope="module")
def tum_pair(tmp_path_factory):
    a = np.loadtxt(_real(TUM), comments="#")
    t, p, q = a[:, 0], a[:, 1:4], a[:, [7, 4, 5, 6]] / np.linalg.norm(a[:, 4:8], axis=1)[:, None]
    rng = np.random.default_rng(25)
    noise = Rotation.from_rotvec(rng.normal(scale=np.radians(1.0), size=(len(t), 3)))
    qe = (Rotation.from_quat(q, scalar_first=True) * noise).as_quat(scalar_first=True)
    g = Rotation.from_euler("zyx", [40, -10, 5], degrees=True)
    pe = 0.7 * g.apply(p + rng.normal(scale=0.01, size=p.shape)) + [0.3, -1.2, 2.0]
    d = tmp_path_factory.mktemp("evo")
    _write_tum(d / "ref.txt", t, p, q)
    _write_tum(d / "est.txt", t, pe, qe)
    return d, (t, p, q, pe, qe)


def _cli(d, *args):
    res = run(["compare", f"{d / 'ref.txt'}:tum", f"{d / 'est.txt'}:tum", "--json", "-q", *args])
    assert res.code == 0, res.err
    return json.loads(res.text)["groups"][0]


def _same(ours: dict, theirs: dict):
    for k in STATS:
        np.testing.assert_allclose(ours[k], theirs[k], rtol=RTOL, atol=0, err_msg=k)


@pytest.mark.parametrize("method", ["se3", "sim3"])
def test_cli_statistics_match_evo(tum_pair, method):
    """One CLI run per alignment: angle_deg (APE), translation after SE(3)/Sim(3), and RPE over
    10 frames with evo's consecutive pairs, for the angle and the translation.
    Planted: Sim(3)'s scale left out of the reported translation errors (trans uses s=1) -> caught."""
    d, pair = tum_pair
    g = _cli(d, "--align-positions", method, "--delta", "10f", "--consecutive-pairs")
    rel = evo_metrics.PoseRelation
    _same(g["stats"]["angle"], _evo_ape(pair, rel.rotation_angle_deg)[0])
    _same(g["stats"]["trans"], _evo_ape(pair, rel.translation_part, align=True, scale=method == "sim3")[0])
    _same(g["stats"]["rel_angle"], _evo_rpe(pair, rel.rotation_angle_deg, 10, False)[0])
    _same(g["stats"]["rel_trans"], _evo_rpe(pair, rel.translation_part, 10, False, align=True,
                                            scale=method == "sim3")[0])
    if method == "sim3":
        from evo.core.geometry import umeyama_alignment

        _, _, c = umeyama_alignment(pair[3].T, pair[1].T, with_scale=True)
        np.testing.assert_allclose(g["position_alignment"]["scale"], c, rtol=1e-12, atol=0)


@pytest.mark.slow
def test_cli_matches_evo_ape_process(tum_pair, tmp_path):
    """The evo_ape process, --pose_relation angle_deg, against `rotcli compare` on the same files.
    Planted: the angle of REF . EST^-1 taken as the angle of REF . EST -> caught."""
    d, _ = tum_pair
    stats, _ = _run_evo("evo_ape", tmp_path, d / "ref.txt", d / "est.txt", "--pose_relation", "angle_deg")
    _same(_cli(d)["stats"]["angle"], stats)


CASES = [
    ("evo_ape", ["--pose_relation", "trans_part", "-a"], ["--align-positions", "se3"], "trans"),
    ("evo_ape", ["--pose_relation", "trans_part", "-as"], ["--align-positions", "sim3"], "trans"),
    ("evo_rpe", ["--pose_relation", "angle_deg", "--delta", "10", "--delta_unit", "f", "--all_pairs"],
     ["--delta", "10f"], "rel_angle"),
    ("evo_rpe", ["--pose_relation", "trans_part", "-as", "--delta", "10", "--delta_unit", "f"],
     ["--delta", "10f", "--consecutive-pairs", "--align-positions", "sim3"], "rel_trans"),
]


@pytest.mark.slow
@pytest.mark.parametrize("tool,args,ours,column", CASES, ids=[" ".join([c[0]] + c[1]) for c in CASES])
def test_cli_matches_evo_processes(tum_pair, tmp_path, tool, args, ours, column):
    d, _ = tum_pair
    stats, _ = _run_evo(tool, tmp_path, d / "ref.txt", d / "est.txt", *args)
    _same(_cli(d, *ours)["stats"][column], stats)


@pytest.mark.parametrize("phase", [0.0013, 0.0071])
def test_estimate_offset_on_real_track(tmp_path, phase):
    """TUM (seconds, 100 Hz, a 0.11 s gap) against itself slerped at a sub-sample phase and
    relabelled 0.137 s late, written with int64 ns times.  Planted: EST's ns read in REF's
    unit (seconds) -> no overlap, caught; the offset reported but not used -> the median
    angle stays at ~1.2 deg, caught."""
    src = _real(TUM)
    a = np.loadtxt(src, comments="#")
    t, q = a[:, 0], a[:, [7, 4, 5, 6]]
    step = float(np.median(np.diff(t)))
    grid = np.arange(t[0] + phase, t[-1], step)
    qe = rotcli.resample(t, q, grid, method="slerp")
    ns = np.round((grid + 0.137) * 1e9).astype(np.int64)
    est = tmp_path / "est.csv"
    with open(est, "w") as f:
        f.write("time_ns,qw,qx,qy,qz\n")
        for ti, qi in zip(ns, qe):
            f.write(f"{ti}," + ",".join(repr(float(v)) for v in qi) + "\n")
    res = run(["compare", f"{src}:tum", est, "--est-time-unit", "ns", "--estimate-offset", "--json", "-q"])
    assert res.code == 0, res.err
    g = json.loads(res.text)["groups"][0]
    assert abs(g["time_offset"] + 0.137) < 0.1 * step, (g["time_offset"], (g["time_offset"] + 0.137) / step)
    assert g["offset"]["correlation"] > 0.99 and g["stats"]["angle"]["median"] < 0.05
