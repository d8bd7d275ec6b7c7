"""rotcli guess without --gyro on columns with a few wild rows (found by the fuzz test, seed 2026):
1e200..1e300 entries overflowed in R R^T and in the quaternion norm, so a RuntimeWarning reached
stderr, and the mean squares of every component became inf: "largest mean square: 'qw' (inf ...)"
was reported as decided.  Now the wild rows are counted and named as not rotations, and the
mean squares are of the normalised rows (the oracle: numpy on the clean rows alone).

Planted bug this caught: the mean square over the raw rows (inf for every column).
"""

from __future__ import annotations

import json
import re

import numpy as np
from scipy.spatial.transform import Rotation

from clirun import run


def _write(path, names, rows):
    path.write_text(",".join(names) + "\n" + "\n".join(",".join(repr(float(v)) for v in r) for r in rows) + "\n")


def _guess(path):
    r = run(["guess", str(path), "--json"])
    assert r.code == 0, r.err
    assert "Warning" not in r.err and "warning" not in r.err, r.err
    return json.loads(r.text)


def test_wild_quaternion_rows_are_counted_and_do_not_decide_the_scalar(tmp_path):
    rot = Rotation.from_rotvec(np.outer(np.linspace(0, 1, 1500), [0.2, 0.3, 0.1]))  # near identity: w largest
    q = rot.as_quat(scalar_first=True)
    q[5] = 1e200
    q[6, 1] = -1e300
    _write(tmp_path / "q.csv", ["qw", "qx", "qy", "qz"], q)
    rep = _guess(tmp_path / "q.csv")
    assert rep["findings"][0].endswith("; 2 of 1500 rows are not (norms 2e+200 to 1e+300)")
    clean = np.delete(q, [5, 6], axis=0)
    want = np.mean(clean * clean, axis=0)
    line = next(f for f in rep["findings"] if f.startswith("largest mean square"))
    got = [float(v) for v in re.findall(r"q[wxyz] ([0-9.e+-]+)", line)]
    np.testing.assert_allclose(got, want, rtol=2e-3)  # printed to 3 digits
    assert line.startswith("largest mean square: 'qw'")


def test_wild_matrix_rows_are_not_rotations(tmp_path):
    m = Rotation.random(1200, random_state=3).as_matrix().reshape(-1, 9)
    m[7] = 1e200
    m[9, 3] = -1e300
    _write(tmp_path / "m.csv", [f"r{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3)], m)
    rep = _guess(tmp_path / "m.csv")
    assert any(f.startswith("2 of 1200 rows are not rotation matrices") for f in rep["findings"]), rep["findings"]
