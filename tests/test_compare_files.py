"""rotcli.compare_files (rotcli/comparison/files.py): two files compared from Python, the per-row
table and the JSON summary byte-identical to ``rotcli compare -o ... --json``, and the errors
against scipy: REF 3,000 rows at 100 Hz (seconds), EST the same closed-form track 2 degrees off
about its body x axis, at 50 Hz, 5 ms later, stamped in milliseconds (``--est-time-unit ms``).

Planted bug caught: compare_files reading EST with REF's side options (``job.ref``: EST's
milliseconds taken as seconds) fails the row count and the angles against scipy."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation, Slerp

import rotcli
from clirun import run
from guess_util import rotation
from rotcli.comparison.reading import SideOptions
from rotcli.comparison.report import json_dict


def _write(path, t, r: Rotation):
    q = r.as_quat(scalar_first=True)
    with open(path, "w") as f:
        f.write("t,qw,qx,qy,qz\n")
        for i in range(len(t)):
            f.write(f"{float(t[i])!r}," + ",".join(repr(float(v)) for v in q[i]) + "\n")


@pytest.fixture(scope="module")
def tracks(tmp_path_factory):
    d = tmp_path_factory.mktemp("compare")
    t = np.arange(3000) / 100.0
    te = 0.005 + np.arange(1500) / 50.0
    ref, est = rotation(t), rotation(te) * Rotation.from_euler("x", 2.0, degrees=True)
    _write(d / "ref.csv", t, ref)
    _write(d / "est.csv", te * 1000.0, est)
    return d, t, te, ref, est


def test_compare_files_writes_what_the_cli_writes(tracks, tmp_path):
    d, t, te, ref, est = tracks
    cli_rows, api_rows = tmp_path / "cli.csv", tmp_path / "api.csv"
    res = run(["compare", d / "ref.csv", d / "est.csv", "--est-time-unit", "ms", "-o", cli_rows, "--json"])
    assert res.code == 0, res.err
    job = rotcli.CompareJob(est=SideOptions(time_unit="ms"))
    result = rotcli.compare_files(str(d / "ref.csv"), str(d / "est.csv"), job, output=str(api_rows))
    assert api_rows.read_bytes() == cli_rows.read_bytes()
    assert (json.dumps(json_dict(result), indent=2) + "\n").encode() == res.out
    assert list(result.notes) == res.err.splitlines()
    # the oracle: scipy's slerp of EST at REF's times inside EST's span, the body-frame angle
    got = pd.read_csv(api_rows)
    inside = (t >= te[0]) & (t <= te[-1])
    assert got["t"].tolist() == t[inside].tolist() and len(got) == 2998
    want = np.degrees((ref[inside].inv() * Slerp(te, est)(t[inside])).magnitude())
    np.testing.assert_allclose(got["angle"].to_numpy(), want, rtol=0, atol=1e-9)
    stats = result.groups[0].result.stats["angle"]
    assert stats["count"] == 2998
    assert stats["rmse"] == pytest.approx(np.sqrt(np.mean(want ** 2)), rel=0, abs=1e-9)
    assert stats["max"] == pytest.approx(want.max(), rel=0, abs=1e-9)
