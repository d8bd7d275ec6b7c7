"""Tare (rotcli/clean/taring.py) against scipy, and its --pre/--post spec through rotcli's frames."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import rotcli
from rotcli.errors import RotcliError, RotcliUsageError
from clean_util import angle_between, wander

RNG = np.random.default_rng(2027)


def _track(n=2500):
    t = np.arange(n) * 0.01
    q = wander(n, RNG, step=0.02)
    return t, q, Rotation.from_quat(q, scalar_first=True)


@pytest.mark.parametrize("mode", ["world", "body"])
def test_world_and_body_against_scipy_and_as_a_frames_option(mode):
    """world R' = M^-1 R and body R' = R M^-1 with M scipy's Rotation.mean over the window, to
    1e-12 rad on 2,500 rows; the printed spec through rotcli.Frame (--pre / --post) and
    rotcli.convert gives the same rotations.  Planted bug caught: body as M^-1 R (0.97 rad)."""
    t, q, r = _track()
    out, option, spec = rotcli.tare(t, q, (4.0, 6.5), mode)
    sel = (t >= 4.0) & (t <= 6.5)
    m = r[sel].mean()
    ref = (m.inv() * r) if mode == "world" else (r * m.inv())
    assert angle_between(ref.as_quat(scalar_first=True), out).max() < 1e-12
    assert option == ("--pre" if mode == "world" else "--post") and spec.startswith("quat=")
    frame = rotcli.Frame.build(pre=[spec]) if option == "--pre" else rotcli.Frame.build(post=[spec])
    again = rotcli.convert(q, "quat", "quat", frame=frame, device="numpy")
    assert angle_between(again, out).max() < 1e-12
    # the window's mean is now the identity
    assert Rotation.from_quat(out[sel], scalar_first=True).mean().magnitude() < 1e-12


@pytest.mark.parametrize("up", ["z", "-y", [1.0, 2.0, 2.0]])
def test_heading_removes_only_the_rotation_about_up(up):
    """heading: H = the twist of M about up, written with scipy (angle 2 atan2(v.u, w) about u);
    R' = H^-1 R to 1e-12 rad; H^-1 M has no rotation about up left; a level M is removed whole."""
    t, q, r = _track()
    u = {"z": np.array([0, 0, 1.0]), "-y": np.array([0, -1.0, 0])}.get(up) if isinstance(up, str) else np.array(up) / 3
    out, option, spec = rotcli.tare(t, q, (0.0, 3.0), "heading", up=up)
    m = r[t <= 3.0].mean().as_quat(scalar_first=True)
    h = Rotation.from_rotvec(2 * np.arctan2(m[1:] @ u, m[0]) * u)
    assert angle_between((h.inv() * r).as_quat(scalar_first=True), out).max() < 1e-12
    rest = (h.inv() * Rotation.from_quat(m, scalar_first=True)).as_quat(scalar_first=True)
    assert abs(rest[1:] @ u) < 1e-15
    assert option == "--pre"
    again = rotcli.convert(q, "quat", "quat", frame=rotcli.Frame.build(pre=[spec]), device="numpy")
    assert angle_between(again, out).max() < 1e-12
    level = Rotation.from_rotvec((0.7 + RNG.normal(0, 0.1, 50))[:, None] * u)  # turns about up only
    lq = level.as_quat(scalar_first=True)
    lout, _, _ = rotcli.tare(np.arange(50.0), lq, (0, 49), "heading", up=up)
    wout, _, _ = rotcli.tare(np.arange(50.0), lq, (0, 49), "world")
    assert angle_between(lout, wout).max() < 1e-15


def test_tare_errors():
    t, q, _ = _track(100)
    with pytest.raises(RotcliError, match=r"has no rows"):
        rotcli.tare(t, q, (0.101, 0.109))
    with pytest.raises(RotcliError, match=r"outside the track: the track spans \[0.0, 0.99\]"):
        rotcli.tare(t, q, (2.0, 3.0))
    with pytest.raises(RotcliUsageError, match="the mode is one of world, body, heading"):
        rotcli.tare(t, q, (0, 1), "up")
    with pytest.raises(RotcliUsageError, match="--up"):
        rotcli.tare(t, q, (0, 1), "heading", up="w")
    nanq = q.copy()
    nanq[:50] = np.nan
    with pytest.raises(RotcliError, match="no row with a valid rotation inside --tare"):  # the option named (#27 CLI)
        rotcli.tare(t, nanq, (0.0, 0.3))


def test_rows_that_are_not_rotations_stay_nan_quietly():
    import warnings

    q = np.array([[1.0, 0, 0, 0], [0, 0, 0, 0], [np.nan] * 4, [np.cos(0.1), 0, 0, np.sin(0.1)]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out, _, _ = rotcli.tare([0.0, 1.0, 2.0, 3.0], q, (0, 3), "body")
    assert np.isnan(out[1:3]).all() and np.isfinite(out[[0, 3]]).all()


def test_every_operation_commutes_with_constant_products():
    """docs/clean.md's order of operations rests on this: despike, fill (slerp, squad), the
    moving means and (tests/test_clean_lowpass.py) the low-pass give G f(q) H for inputs G q H,
    so a tare (or its --pre/--post spec on another file) gives the same rotations wherever
    it stands among them.  2,500 rows, 1e-12 rad; despike's glitch rows identical."""
    t, q, r = _track()
    q = q.copy()
    rows = np.arange(5, 2495, 11)
    q[rows] = (r[rows] * Rotation.from_rotvec([0.0, 1.2, 0.0])).as_quat(scalar_first=True)  # glitches
    q[RNG.choice(2500, 100, replace=False)] = np.nan
    g, h = Rotation.random(2, random_state=11)

    def moved(a):
        ok = np.all(np.isfinite(a), axis=1)
        out = np.full_like(a, np.nan)
        out[ok] = (g * Rotation.from_quat(a[ok], scalar_first=True) * h).as_quat(scalar_first=True)
        return out

    _, m1, c1, _ = rotcli.despike(t, q, 300.0)
    _, m2, c2, _ = rotcli.despike(t, moved(q), 300.0)
    assert c1 == c2 > 200 and np.array_equal(m1, m2)
    for method in ("slerp", "squad"):
        f1, k1 = rotcli.fill(t, q, method, rejected=m1)
        f2, k2 = rotcli.fill(t, moved(q), method, rejected=m1)
        assert np.array_equal(k1, k2)
        ok = np.all(np.isfinite(f1), axis=1)
        assert angle_between(moved(f1)[ok], f2[ok]).max() < 1e-12
    filled = rotcli.fill(t, q, "squad", rejected=m1)[0]
    for kind, size in (("mean", 9), ("gaussian", 0.05)):
        a = rotcli.moving_mean(t, filled, kind, size)
        b = rotcli.moving_mean(t, moved(filled), kind, size)
        ok = np.all(np.isfinite(a), axis=1)
        assert angle_between(moved(a)[ok], b[ok]).max() < 1e-12
