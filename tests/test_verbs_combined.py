"""Options of different issues in one run: clean (#27) then rates (#24), in one convert.

The oracle is the same job in two runs: `convert --smooth` writes the cleaned rotations
(shortest round-trip text, so the second run reads the same doubles; it normalises them
again, which moves them by an ulp), and `convert --angvel` of that file differentiates
them.  One run must give the same rotations exactly and the same rates to 1e-12.
Planted bug: the rates taken from the uncleaned rotations (`rate_quats` not passed to
`rates.push` in conversion/files.py) fails test_rates_are_of_the_cleaned_rotations.
"""

from __future__ import annotations

import csv

import numpy as np
import pytest

from clirun import run

N = 1500


@pytest.fixture(scope="module")
def track(tmp_path_factory):
    rng = np.random.default_rng(2724)
    t = np.cumsum(np.full(N, 0.01))
    w = np.array([0.3, -0.2, 0.5])  # rad/s, plus jitter
    from scipy.spatial.transform import Rotation

    rots = Rotation.from_rotvec(np.outer(t, w)) * Rotation.from_rotvec(rng.normal(scale=0.01, size=(N, 3)))
    q = rots.as_quat()[:, [3, 0, 1, 2]]
    f = tmp_path_factory.mktemp("combined") / "track.csv"
    with f.open("w", newline="") as fh:
        wr = csv.writer(fh)
        wr.writerow(["t", "qw", "qx", "qy", "qz", "label"])
        for i in range(N):
            wr.writerow([repr(float(t[i])), *(repr(float(v)) for v in q[i]), f"r{i}"])
    return f


def _columns(path, names):
    rows = list(csv.DictReader(path.open()))
    return np.array([[float(r[n]) for n in names] for r in rows])


def test_rates_are_of_the_cleaned_rotations(track, tmp_path):
    one = tmp_path / "one.csv"
    r = run(["convert", str(track), "--to", "quat", "--smooth", "mean:5", "--angvel", "body", "--mark",
             "-o", str(one), "--chunk-rows", "1024"])
    assert r.code == 0, r.err
    mid, two = tmp_path / "mid.csv", tmp_path / "two.csv"
    assert run(["convert", str(track), "--to", "quat", "--smooth", "mean:5", "-o", str(mid)]).code == 0
    assert run(["convert", str(mid), "--to", "quat", "--angvel", "body", "-o", str(two)]).code == 0
    head = one.read_text().splitlines()[0].split(",")
    assert head == ["t", "qw", "qx", "qy", "qz", "wx", "wy", "wz", "mark", "label"]
    names = ["qw", "qx", "qy", "qz", "wx", "wy", "wz"]
    a, b = _columns(one, names), _columns(two, names)
    assert np.array_equal(a[:, :4], _columns(mid, names[:4]))  # the same cleaned rotations
    assert np.abs(a[:, 4:] - b[:, 4:]).max() <= 1e-12 * np.abs(b[:, 4:]).max()
    assert {r["mark"] for r in csv.DictReader(one.open())} == {"key"}
    # and not the rates of the raw track, which the jitter makes differ a lot
    raw = tmp_path / "raw.csv"
    assert run(["convert", str(track), "--to", "quat", "--angvel", "body", "-o", str(raw)]).code == 0
    assert np.abs(_columns(raw, ["wx", "wy", "wz"]) - a[:, 4:]).max() > 0.1


def test_byte_identical_for_every_chunk_size(track, tmp_path):
    outs = []
    for k, rows in enumerate(("1024", "1100", "5000")):
        out = tmp_path / f"o{k}.csv"
        r = run(["convert", str(track), "--to", "rotvec", "--smooth", "gaussian:0.03", "--angvel", "world:deg",
                 "--angacc", "body", "-o", str(out), "--chunk-rows", rows])
        assert r.code == 0, r.err
        outs.append(out.read_bytes())
    assert outs[0] == outs[1] == outs[2]


def test_one_max_gap_serves_fill_and_rates(track, tmp_path):
    r = run(["convert", str(track), "--to", "quat", "--max-gap", "0.5", "-o", str(tmp_path / "x.csv")])
    assert r.code == 2 and "--max-gap says where the gaps" in r.err
    for extra in (["--fill", "slerp"], ["--angvel", "body"], ["--fill", "squad", "--angvel", "body"]):
        out = tmp_path / "y.csv"
        r = run(["convert", str(track), "--to", "quat", "--max-gap", "0.5", *extra, "-o", str(out), "--overwrite"])
        assert r.code == 0, (extra, r.err)


def test_resample_rates_with_cleaning_are_refused(track, tmp_path):
    r = run(["resample", str(track), "--rate", "50", "--smooth", "mean:3", "--angvel", "body",
             "-o", str(tmp_path / "z.csv")])
    assert r.code == 2 and "resample's rates are its curve's" in r.err
    assert not (tmp_path / "z.csv").exists()
    r = run(["resample", str(track), "--rate", "50", "--mark", "--angvel", "body", "-o", str(tmp_path / "m.csv")])
    assert r.code == 0, r.err  # --mark changes no rotation
