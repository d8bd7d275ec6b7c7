"""rotcli.plot_file (rotcli/plot/files.py): a file to a figure from Python, byte-identical to
``rotcli plot`` with the same options, and what it draws read back from the SVG (svgread.py:
xml.etree alone) against scipy: 3,000 rows (read in chunks of 1,024) turning 2.5 times about z,
drawn as unwrapped ZYX yaw and angular speed.

Planted bugs caught: plot_file dropping ``job.view`` (``shown=None``: the file's quaternion
drawn instead of --as euler:ZYX:deg) fails the yaw curve; cli/plot.py mapping --no-unwrap
the wrong way round (``unwrap=no_unwrap``) fails the byte comparison."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import matplotlib  # noqa: F401  (the test extra: a missing one is an error, not a skip)

import rotcli
from clirun import run
from rotcli.errors import RotcliUsageError
from rotcli.io import ReadOptions
from svgread import check_curve, svg_panels

N = 3000


@pytest.fixture(scope="module")
def track(tmp_path_factory):
    """(path, t, quaternions xyzw): 30 s at 100 Hz, 900 degrees about z (the yaw wraps)."""
    t = np.arange(N) / 100.0
    a = np.radians(30.0) * t
    q = np.column_stack([0 * a, 0 * a, np.sin(a / 2), np.cos(a / 2)])
    path = tmp_path_factory.mktemp("plot") / "turn.csv"
    with open(path, "w") as f:
        f.write("t,qw,qx,qy,qz\n")
        for i in range(N):
            f.write(f"{t[i]:.2f}," + ",".join(repr(float(v)) for v in q[i, [3, 0, 1, 2]]) + "\n")
    return path, t, q


def test_plot_file_draws_what_the_cli_draws(track, tmp_path):
    path, t, q = track
    cli_out, api_out = tmp_path / "cli.svg", tmp_path / "api.svg"
    res = run(["plot", path, "--time", "t", "--as", "euler:ZYX:deg", "--chunk-rows", "1024", "-o", cli_out])
    assert res.code == 0, res.err
    job = rotcli.PlotJob(time="t", shown="euler:ZYX:deg", read=ReadOptions(chunk_rows=1024))
    result = rotcli.plot_file(str(path), str(api_out), job)
    assert api_out.read_bytes() == cli_out.read_bytes()
    # the notes are the CLI's stderr lines, its own output path aside
    assert [n.replace(str(api_out), str(cli_out)) for n in result.notes] == res.err.splitlines()
    assert result.rows == N and result.groups == ("group 1",)
    comp, speed = svg_panels(api_out)[:2]
    want = np.unwrap(Rotation.from_quat(q).as_euler("ZYX", degrees=True), period=360, axis=0)
    assert want[-1, 0] - want[0, 0] == pytest.approx(899.7, abs=1e-6)  # the oracle unwraps: 2.5 turns
    check_curve(comp, comp.lines[comp.colour("Z1_deg")], t, want[:, 0])
    mid = 0.5 * (t[1:] + t[:-1])
    deg_s = np.degrees((Rotation.from_quat(q[:-1]).inv() * Rotation.from_quat(q[1:])).magnitude() / np.diff(t))
    np.testing.assert_allclose(deg_s, 30.0, rtol=0, atol=1e-6)
    check_curve(speed, speed.lines["#333333"], mid, deg_s)


def test_plot_file_png_and_quiet_as_the_cli(tmp_path):
    """A PNG of the sample file, and ``quiet``: no notes at all (the CLI's -q: empty stderr)."""
    cli_out, api_out = tmp_path / "cli.png", tmp_path / "api.png"
    res = run(["plot", "sample_data/imu.csv", "--as", "speed", "-q", "-o", cli_out])
    assert res.code == 0 and res.err == ""
    result = rotcli.plot_file("sample_data/imu.csv", str(api_out), rotcli.PlotJob(shown="speed", quiet=True))
    assert api_out.read_bytes() == cli_out.read_bytes() and result.notes == ()
    from PIL import Image

    with Image.open(api_out) as img:  # a real PNG of the figure's size
        assert img.format == "PNG" and img.size[0] > 300 and img.size[1] > 100


def test_plot_job_is_checked_once_and_pickles(tmp_path):
    job = rotcli.PlotJob(from_spec="quat:xyzw", columns=["qx,qy,qz,qw"], compare="b.csv", shown="rates:world")
    assert job.columns == (("qx", "qy", "qz", "qw"),) and job.compare == ("b.csv",)
    again = pickle.loads(pickle.dumps(job))
    assert again == job and again.view == job.view
    with pytest.raises(RotcliUsageError, match="-c/--columns needs --from") as err:
        rotcli.PlotJob(columns=["a,b,c,d"])
    assert err.value.option == "--from"
    with pytest.raises(RotcliUsageError, match="--as 'rates:sideways'"):
        rotcli.PlotJob(shown="rates:sideways")
    with pytest.raises(RotcliUsageError, match="give a file name ending in .png, .svg or .pdf"):
        rotcli.plot_file("sample_data/imu.csv", str(tmp_path / "x.txt"), rotcli.PlotJob())
    (tmp_path / "there.svg").write_text("keep")
    with pytest.raises(RotcliUsageError, match="exists; pass --overwrite") as err:
        rotcli.plot_file("sample_data/imu.csv", str(tmp_path / "there.svg"), rotcli.PlotJob())
    assert err.value.option == "--overwrite" and (tmp_path / "there.svg").read_text() == "keep"
