"""rotcli.compare's Python API: the docstring examples run, `import rotcli` stays cheap, and the
alignment's spec strings work with `rotcli convert --pre/--post` (the CLI verb comes with #23).
"""

from __future__ import annotations

import doctest
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from clirun import ROOT, run
from scipy.spatial.transform import Rotation

import rotcli
from rotcli.comparison import align, api, metrics, sync


@pytest.mark.parametrize("module", [api, align, metrics, sync], ids=lambda m: m.__name__)
def test_docstring_examples_run(module):
    """Planted: estimate_time_offset giving shift - found (sign) -> its example gives -1.0, caught."""
    res = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert res.failed == 0


def test_exports_and_cheap_import():
    """Planted: `from .comparison import api` at the top of rotcli/__init__.py -> numpy loaded, caught."""
    for name in ("compare", "estimate_time_offset", "align_rotations", "align_positions", "error_statistics"):
        assert name in rotcli.__all__ and callable(getattr(rotcli, name))
    code = "import sys, rotcli; print(sorted(m for m in sys.modules if m.startswith(('numpy', 'rotcli.'))))"
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def _csv(path, t, q):
    pd.DataFrame({"t": t, "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2], "qz": q[:, 3]}).to_csv(path, index=False)


def _read(path):
    df = pd.read_csv(path)
    return df[["qw", "qx", "qy", "qz"]].to_numpy()


def test_offsets_through_rotcli_convert(tmp_path):
    """EST = A.REF.B written by `rotcli convert --pre A --post B`; compare recovers them to
    1e-10 rad, and `rotcli convert EST` with the printed options gives the errors compare gave.
    Planted: `pre` and `post` swapped in RotationAlignment.options -> errors of degrees, caught."""
    n = 2048
    t = np.arange(n) * 0.01
    q = Rotation.from_rotvec(np.stack([np.sin(0.3 * t), np.cos(0.7 * t), 0.5 * np.sin(1.1 * t)], 1)).as_quat(
        scalar_first=True)
    _csv(tmp_path / "ref.csv", t, q)
    pre, post = "euler:ZYX:deg=30,-12,5", "rotvec=0.2,-0.4,0.1"
    r = run(["convert", tmp_path / "ref.csv", "-o", tmp_path / "est.csv", "--from", "quat", "--to", "quat",
             "-c", "qw,qx,qy,qz", "--pre", pre, "--post", post, "-q"])
    assert r.code == 0, r.err
    est = _read(tmp_path / "est.csv")
    res = rotcli.compare(t, q, t, est, align="both", unit="rad")
    assert res.stats["angle"]["max"] < 1e-10
    a = Rotation.from_euler("ZYX", [30, -12, 5], degrees=True)
    b = Rotation.from_rotvec([0.2, -0.4, 0.1])
    assert (Rotation.from_quat(res.alignment.a, scalar_first=True) * a).magnitude() < 1e-10
    assert (b * Rotation.from_quat(res.alignment.b, scalar_first=True)).magnitude() < 1e-10
    # the aligned track through the CLI: its raw errors are compare's aligned errors
    words = res.alignment.options.split()
    r = run(["convert", tmp_path / "est.csv", "-o", tmp_path / "aligned.csv", "--from", "quat", "--to", "quat",
             "-c", "qw,qx,qy,qz", *words, "-q"])
    assert r.code == 0, r.err
    again = rotcli.compare(t, q, t, _read(tmp_path / "aligned.csv"), unit="rad")
    np.testing.assert_allclose(again.errors["angle"], res.errors["angle"], rtol=0, atol=1e-12)
