"""Declared position units into trajectory formats (leftover of issue 33).

TUM, KITTI and EuRoC hold metres.  A Qualisys 6DOF TSV is in millimetres, and its positions
were written to TUM as they were: 1000x too far at exit 0.  Pose output now writes metres
when the exporter declares another unit (Qualisys always, Motive in ``Length Units``), with a
note; ``--position-unit`` takes over when given.  The oracle is the file's own text parsed
here with the csv module.  Planted bug: PoseSink._position ignoring ``position_factor``
fails test_qualisys_to_tum_is_in_metres (and the resample case).
"""

from __future__ import annotations

import csv
import io
import os

import numpy as np
import pytest

from clirun import run

N = 1500
HEAD = ["NO_OF_FRAMES\t{n}", "NO_OF_CAMERAS\t4", "NO_OF_BODIES\t1", "FREQUENCY\t100", "NO_OF_ANALOG\t0",
        "ANALOG_FREQUENCY\t0", "DESCRIPTION\t--", "TIME_STAMP\t2020-01-22, 17:47:17\t22107.99179716",
        "DATA_INCLUDED\t6D", "BODY_NAMES\tBODY"]


def _qualisys(tmp_path):
    """A QTM 6DOF TSV as QTM writes it: tabs, a trailing tab, CRLF, mm and degrees."""
    rng = np.random.default_rng(8)
    from scipy.spatial.transform import Rotation

    rot = Rotation.from_euler("xyz", rng.uniform(-30, 30, size=(N, 3)), degrees=True)
    pos = rng.uniform(-2000, 2000, size=(N, 3)).round(5)
    lines = [h.format(n=N) for h in HEAD]
    lines.append("\t".join(["Frame", "Time", "BODY X", "Y", "Z", "Roll", "Pitch", "Yaw", "Residual"]
                           + [f"Rot[{k}]" for k in range(9)]) + "\t")
    mats = rot.as_matrix()
    for i in range(N):
        rpy = rot[i].as_euler("xyz", degrees=True)
        cells = [str(i + 1), f"{i * 0.01:.5f}", *(f"{v:.5f}" for v in pos[i]), *(f"{v:.5f}" for v in rpy), "1.0"]
        cells += [repr(float(v)) for v in mats[i].T.ravel()]  # column-major, as QTM
        lines.append("\t".join(cells) + "\t")
    f = tmp_path / "body_6D.tsv"
    f.write_bytes(("\r\n".join(lines) + "\r\n").encode())
    return f


def _positions_mm(path):
    text = path.read_text()
    rows = list(csv.reader(io.StringIO(text), delimiter="\t"))
    k = next(i for i, r in enumerate(rows) if r and r[0] == "Frame")
    return np.array([[float(c) for c in r[2:5]] for r in rows[k + 1:] if r])


def _tum_positions(path):
    return np.array([[float(c) for c in ln.split()[1:4]] for ln in path.read_text().splitlines()
                     if ln and not ln.startswith("#")])


@pytest.mark.parametrize("verb", ["convert", "resample"])
def test_qualisys_to_tum_is_in_metres(tmp_path, verb):
    src = _qualisys(tmp_path)
    out = tmp_path / "body.tum"
    extra = ["--rate", "100", "--method", "slerp"] if verb == "resample" else ["--chunk-rows", "1024"]
    r = run([verb, str(src), "-o", str(out), *extra])
    assert r.code == 0, r.err
    assert "positions in mm (the exporter says so) and TUM holds metres" in r.err
    got, want = _tum_positions(out), _positions_mm(src) / 1000.0
    assert got.shape == (N, 3)
    assert np.abs(got - want).max() <= 1e-15 * np.abs(want).max()


def test_the_users_unit_takes_over(tmp_path):
    src = _qualisys(tmp_path)
    mm = _positions_mm(src)
    for unit, want in (("mm:mm", mm), ("m", mm / 1000.0), ("mm:cm", mm / 10.0)):
        out = tmp_path / f"o_{unit.replace(':', '_')}.tum"
        r = run(["convert", str(src), "-o", str(out), "--position-unit", unit])
        assert r.code == 0, (unit, r.err)
        assert "TUM holds metres" not in r.err
        assert np.abs(_tum_positions(out) - want).max() <= 1e-12 * np.abs(want).max(), unit


def test_a_table_keeps_the_files_numbers(tmp_path):
    src = _qualisys(tmp_path)
    out = tmp_path / "o.csv"
    r = run(["convert", str(src), "-o", str(out), "--to", "quat"])
    assert r.code == 0, r.err
    rows = list(csv.reader(out.open()))
    i = rows[0].index("BODY X")
    assert [float(c) for c in rows[1][i:i + 3]] == list(_positions_mm(src)[0])


def test_motive_declares_its_unit():
    from rotcli.io.textscan import _motive_length_unit

    first = "Format Version,1.23,Take Name,t,Rotation Type,Quaternion,Length Units,{},Coordinate Space,Global"
    assert [_motive_length_unit(first.format(u)) for u in ("Meters", "Millimeters", "Centimeters", "Inches")] \
        == ["m", "mm", "cm", "in"]
    assert _motive_length_unit("Format Version,1.1,Take Name,t") is None
    real = os.path.join(os.environ.get("ROTCLI_REALDATA", os.path.join(os.path.dirname(__file__), "..", "..",
                                                                       "shared", "realdata")),
                        "optitrack_motive_pathviewr_example.csv")
    if os.path.exists(real):
        r = run(["info", real, "--json"])
        assert r.code == 0 and _motive_length_unit(open(real).readline()) == "m"
