"""rotcli.guess_file (rotcli/guessing/files.py): the convention of a file's rotation group guessed
from Python, its report byte-identical to ``rotcli guess --json``, and the answer against the
track's closed form (tests/guess_util.py: the rotation, its body rate, written with scipy):
2,000 rows at 100 Hz stamped in milliseconds (``--time-unit ms``), quat:xyzw in columns a..d,
a body-frame gyro in rad/s with a bias.

Planted bug caught: guess_file's times ignoring the unit (``scale = 1.0`` in ``_seconds``:
milliseconds taken as seconds) fails the decision, the scale and the bias."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

import rotcli
from clirun import run
from guess_util import gyro, rotation, written

N = 2000
BIAS = [0.02, -0.01, 0.03]  # rad/s


@pytest.fixture(scope="module")
def imu(tmp_path_factory):
    t = np.arange(N) * 0.01
    q = written(rotation(t), "quat:xyzw")
    g = gyro(t, "body", "rad/s", BIAS, 0.0, 0.002, seed=5)
    path = tmp_path_factory.mktemp("guess") / "imu.csv"
    pd.DataFrame({"stamp": np.arange(N) * 10, "a": q[:, 0], "b": q[:, 1], "c": q[:, 2], "d": q[:, 3],
                  "gx": g[:, 0], "gy": g[:, 1], "gz": g[:, 2]}).to_csv(path, index=False)
    return path


def test_guess_file_reports_what_the_cli_reports(imu):
    res = run(["guess", imu, "-c", "a,b,c,d", "--gyro", "gx,gy,gz", "--time", "stamp", "--time-unit", "ms",
               "--json"])
    assert res.code == 0, res.err
    job = rotcli.GuessJob(columns="a,b,c,d", gyro="gx,gy,gz", time="stamp", time_unit="ms")
    result = rotcli.guess_file(str(imu), job)
    assert (json.dumps(result.report, indent=2, allow_nan=False) + "\n").encode() == res.out
    assert list(result.notes) == res.err.splitlines()
    rep = result.report
    # the closed form: the values were written as quat:xyzw of R, the gyro is R's body rate
    assert rep["decided"] and rep["options"] == ["-c", "a,b,c,d", "--from", "quat:xyzw"]
    assert (rep["frame"], rep["gyro_unit"]) == ("body", "rad/s")
    np.testing.assert_allclose(rep["bias"], BIAS, rtol=0, atol=5 * 0.002 / np.sqrt(N))
    assert abs(rep["scale"] - 1.0) < 0.01
