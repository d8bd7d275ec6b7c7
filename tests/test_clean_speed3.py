"""The third speed pass of issue #27 (docs/benchmarks.md): kernels/clean.cl's window_means
with four rows per work-item that finds its windows itself, the time unit's guess without a
median where the step decides nothing, and the background import of scipy.signal for
--smooth lowpass; each against an independent oracle on inputs above the 1,024-row chunk
floor."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import rotcli
from clean_util import angle_between, wander


def _brute_window(t, q, i, kind, size):
    """scipy's weighted Rotation.mean of row i's window, the window from its definition (the
    box's rows by index, the gaussian's rows with |t_j - t_i| <= 4 SECONDS), or None when
    the window has no valid row."""
    if kind == "mean":
        rows = np.arange(max(i - (size - 1) // 2, 0), min(i + size // 2 + 1, len(t)))
        w = np.ones(rows.size)
    else:
        rows = np.flatnonzero(np.abs(t - t[i]) <= 4 * size)
        w = np.exp(-0.5 * ((t[rows] - t[i]) / size) ** 2)
    ok = np.isfinite(q[rows]).all(axis=1)
    if not ok.any():
        return None
    return Rotation.from_quat(q[rows][ok], scalar_first=True).mean(weights=w[ok]).as_quat(scalar_first=True)


@pytest.mark.parametrize("kind,size", [("mean", 4), ("mean", 7), ("gaussian", 0.5), ("gaussian", 1.25)])
def test_device_means_four_rows_a_work_item_find_their_windows(kind, size):
    """2,053 rows (not a multiple of 4) at integer times with steps of 1 to 3, so that many
    gaussian windows end exactly on a row (|t_j - t_i| == 4 SECONDS, which counts); NaN rows
    and a run of 30 NaN rows wider than every window (rows with no valid row: NaN).  Every
    row against scipy's weighted mean of its window found by its definition (1e-12 rad) and
    against the NumPy path (box: to the bit; gaussian: 1e-14 rad, the device's exp); row
    runs of every length mod 4 at every offset mod 4, and a whole stream in chunks of 1,025,
    byte-identical to the whole track's.
    Planted bugs caught (each fails): the kernel's gaussian scan leaving out a row exactly 4
    SECONDS after (`t[b] < th`: both gaussian cases, rows NaN where NumPy's are not); each
    lane's window one row short in the mask (`j < whi - 1`: all four); the fourth lane given
    the third lane's row (box: 2.5e-3 rad off scipy at row 3; the others as above)."""
    from conftest import get_converter
    from rotcli.clean import means

    conv = get_converter("opencl", "double")
    ctx = means._context(None, conv)
    rng = np.random.default_rng(2703)
    n = 2053
    t = np.cumsum(rng.integers(1, 4, n)).astype(np.float64)
    q = wander(n, rng)
    q[rng.choice(n, 40, replace=False)] = np.nan
    q[900:930] = np.nan
    ref = rotcli.moving_mean(t, q, kind, size)
    got = rotcli.moving_mean(t, q, kind, size, converter=conv)
    empty = ~np.isfinite(got).all(axis=1)
    assert np.array_equal(empty, ~np.isfinite(ref).all(axis=1))
    want_empty = []
    for i in range(n):
        want = _brute_window(t, q, i, kind, size)
        want_empty.append(want is None)
        if want is not None:
            assert angle_between(want[None], got[i:i + 1])[0] < 1e-12, i
    assert np.array_equal(empty, want_empty)  # a NaN row with valid rows in its window has their mean
    assert empty[905:925].all()
    if kind == "mean":
        assert got.tobytes() == ref.tobytes()
    ok = ~empty
    assert angle_between(ref[ok], got[ok]).max() < 1e-14
    qz, valid = means.as_quats(q)
    qz[~valid] = 0.0
    for start in (0, 1, 2, 3, 1001, n - 7):
        for length in (1, 2, 3, 4, 5, 6, 7):
            rows = np.arange(start, min(start + length, n))
            part = means._window_means(t, qz, valid, rows, kind, size, ctx)
            assert part.tobytes() == got[rows].tobytes(), (start, length)
    mm = rotcli.MovingMean(kind, size, converter=conv)
    parts = [mm.push(t[s:s + 1025], q[s:s + 1025]) for s in range(0, n, 1025)] + [mm.finish()]
    assert np.concatenate(parts).tobytes() == got.tobytes()


def _old_unit_from_values(v):
    """rotcli.io.timecols.unit_from_values before the third speed pass (the median first)."""
    from rotcli.io.timecols import SCALE
    from rotcli.timebase import median

    fin = v[np.isfinite(v)] if v.dtype.kind == "f" else v
    if len(fin) == 0:
        return "s", "no values: seconds"
    mag = float(np.abs(fin.astype(np.float64)).max())
    d = np.diff(fin)
    d = d[d > 0]
    step = median(d) if len(d) else None
    for unit, k in (("s", 1), ("ms", 10**3), ("us", 10**6), ("ns", 10**9)):
        if 9.46e8 * k <= mag < 2.21e9 * k and (step is None or step / k <= 2.0):
            return unit, f"epoch {unit} (magnitude {mag:.3g})"
    if v.dtype.kind != "i" or step is None:
        return "s", "seconds (no unit in the name)"
    for unit in ("s", "ms", "us", "ns"):
        if step / SCALE[unit] <= 2.0:
            return unit, f"integer steps of {step:.6g}: {unit}"
    return "ns", f"integer steps of {step:.6g}: ns"


def test_time_unit_guess_without_the_median_where_it_decides_nothing():
    """unit_from_values skips the median step of floats that are no epoch time: the same
    (unit, why) as the old code for floats and integers of every magnitude (just inside and
    outside each epoch range, steps plausible and not), with NaN, one value, none, 2,000
    values.  Planted bug caught: the skip taken for integers too (the first integer case gave
    ('s', 'seconds (no unit in the name)') for ('s', 'integer steps of 2: s'))."""
    from rotcli.io.timecols import unit_from_values

    rng = np.random.default_rng(5)
    cases = []
    for base in (0.0, 1.0, 9.459e8, 9.46e8, 1.7e9, 2.2099e9, 2.21e9, 1.7e12, 2.21e12, 1.7e15, 1.7e18, 2.3e18):
        for step in (0.001, 0.01, 1.0, 3.0, 1e3, 1e7):
            cases.append(base + np.cumsum(rng.uniform(0.5, 1.5, 2000)) * step)
    ints = [np.cumsum(rng.integers(1, 3, 2000)) * s + b for s in (1, 1000, 10**6, 10**9, 10**10)
            for b in (0, 1_700_000_000, 1_700_000_000_000, 1_700_000_000_000_000)]
    with_nan = cases[7].copy()
    with_nan[::3] = np.nan
    cases += [np.asarray(v, dtype=np.int64) for v in ints] + [with_nan, np.array([5.0]), np.array([np.nan]),
                                                              np.array([], dtype=np.float64), np.array([7])]
    seen = set()
    for v in cases:
        want = _old_unit_from_values(v)
        assert unit_from_values(v) == want, (v[:3], want)
        seen.add(want[0])
    assert seen >= {"s", "ms", "us", "ns"}


_CHILD = r"""
import sys, threading
BLOCK = sys.argv[1] == "block"
if BLOCK:  # scipy.signal cannot be imported (as without rotcli[clean])
    class Blocker:
        def find_spec(self, name, path=None, target=None):
            if name == "scipy.signal" or name.startswith("scipy.signal."):
                raise ImportError("No module named 'scipy.signal' (blocked by the test)")
    sys.meta_path.insert(0, Blocker())
started = []
start = threading.Thread.start
def recording(self):
    started.append((self.name, "scipy.signal" in sys.modules))
    start(self)
threading.Thread.start = recording
from rotcli.cli.main import main
from rotcli.clean import common
try:
    main(sys.argv[2:])
except SystemExit as exc:
    code = exc.code
assert ("rotcli: import scipy.signal", False) in started, started
assert not common._PRELOADING  # joined
sys.stderr.write(f"exit {code}\n")
"""


def test_lowpass_imports_scipy_signal_while_the_input_is_read(tmp_path):
    """`convert --smooth lowpass` starts importing scipy.signal on a thread before the input
    is read (a fresh process, where nothing has imported it yet) and joins it where the
    filter is designed: the output is scipy's sosfiltfilt of the angle (1,500 rows at 200 Hz
    about one axis, order 4, 6 Hz; chunks of 1,024) to 1e-12 rad and byte-identical to this
    process's, where scipy.signal is imported already (no thread).  Without scipy.signal
    (the import blocked), the thread's failure is one clear error, exit 1.
    Planted bugs caught: scipy_signal not joining the thread (the child's `not _PRELOADING`
    fails); scipy_signal returning sys.modules['scipy.signal'] after the join (without
    scipy: "internal error (KeyError: 'scipy.signal')", no 'pip install rotcli[clean]')."""
    import subprocess
    import sys
    from pathlib import Path

    import pyarrow as pa
    import pyarrow.csv as pacsv
    from scipy.signal import butter, sosfiltfilt

    from clirun import run

    rng = np.random.default_rng(2704)
    n, rate = 1500, 200.0
    t = np.arange(n) / rate
    axis = np.array([0.36, 0.48, 0.8])
    ang = np.sin(2 * np.pi * 1.3 * t) + 0.05 * rng.standard_normal(n)
    q = Rotation.from_rotvec(ang[:, None] * axis).as_quat(scalar_first=True)
    q[rng.random(n) < 0.3] *= -1
    src = tmp_path / "a.csv"
    pacsv.write_csv(pa.table({"t": t, "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2], "qz": q[:, 3]}), src)
    out = tmp_path / "out.csv"
    args = ["convert", str(src), "-o", str(out), "--to", "quat", "--smooth", "lowpass:6:4", "--chunk-rows", "1024",
            "--device", "numpy", "-q"]
    root = Path(__file__).resolve().parents[1]
    env = {**__import__("os").environ, "PYTHONPATH": str(root)}
    child = subprocess.run([sys.executable, "-c", _CHILD, "ok", *args], capture_output=True, text=True, cwd=root,
                           env=env)
    assert child.returncode == 0 and child.stderr.endswith("exit 0\n"), child.stderr
    tab = pacsv.read_csv(out)
    got = np.column_stack([tab.column(c).to_numpy() for c in ("qw", "qx", "qy", "qz")])
    want = Rotation.from_rotvec(sosfiltfilt(butter(4, 6.0, fs=rate, output="sos"), ang)[:, None] * axis)
    assert angle_between(got, want.as_quat(scalar_first=True)).max() < 1e-12
    here = run(args[:2] + args[4:])  # to stdout
    assert here.code == 0, here.err
    assert here.out == out.read_bytes()
    blocked = subprocess.run([sys.executable, "-c", _CHILD, "block", *args, "--overwrite"], capture_output=True,
                             text=True, cwd=root, env=env)
    lines = [ln for ln in blocked.stderr.splitlines() if ln.strip()]
    assert blocked.returncode == 0 and lines[-1] == "exit 1", blocked.stderr
    assert len(lines) == 2 and "needs scipy" in lines[0] and "pip install rotcli[clean]" in lines[0], lines


def test_despike_and_fill_in_blocks_are_the_whole_tracks(monkeypatch):
    """--despike's glitch test and --fill's key signs (_near_keys) run in blocks of rows
    (glitches.BLOCK, gaps.BLOCK: 65,536) so that their temporaries stay small: with blocks
    of 1,000 on 5,003 rows (glitches planted every 7th row, NaN rows, 30% sign flips), the
    rejected rows are scipy's (the rule row by row, tests/test_clean_speed_paths.py) and the
    output bitwise that of one block; the filled rows bitwise rotcli.resample's from every
    key (slerp: scipy's Slerp to 1e-12 rad).
    Planted bugs caught: the despike blocks overlapping by one row instead of two
    (`rows[s:s + BLOCK + 1]`: a row at a block's end is never tested, the bytes differ from
    one block's); _near_keys' blocks without the key after each (`keys[s:s + BLOCK]`: the
    sign across each block boundary lost, the filled rows' bytes differ)."""
    from scipy.spatial.transform import Slerp

    from conftest import get_converter
    from rotcli.clean import gaps, glitches
    from test_clean_speed_paths import _oracle_glitches

    rng = np.random.default_rng(2705)
    n = 5003
    t = np.cumsum(rng.uniform(0.008, 0.012, n))
    q = wander(n, rng, step=0.004)
    rows = np.arange(3, n - 1, 7)
    bad = Rotation.from_rotvec(rng.normal(size=(rows.size, 3)))
    ang = rng.uniform(np.radians(45), np.pi, rows.size)
    bad = Rotation.from_rotvec(bad.as_rotvec() / np.linalg.norm(bad.as_rotvec(), axis=1)[:, None] * ang[:, None])
    q[rows] = (Rotation.from_quat(q[rows], scalar_first=True) * bad).as_quat(scalar_first=True)
    q[rows[::13] + 1] = np.nan
    whole = rotcli.despike(t, q, 500.0)
    monkeypatch.setattr(glitches, "BLOCK", 1000)
    part = rotcli.despike(t, q, 500.0)
    assert part[0].tobytes() == whole[0].tobytes() and np.array_equal(part[1], whole[1])
    assert np.array_equal(part[1], _oracle_glitches(t, q, 500.0)) and part[2] > 600

    conv = get_converter("opencl", "double")
    smooth = wander(n, rng, step=0.3) * rng.uniform(0.5, 2.0, n)[:, None]
    missing = rng.random(n) < 0.01
    q_in = smooth.copy()
    q_in[missing] = np.nan
    key = ~missing
    todo = np.flatnonzero(missing)
    for method in ("squad", "slerp"):
        ref = rotcli.resample(t[key], smooth[key], t[todo], method=method, extrapolate="nan", converter=conv)
        monkeypatch.setattr(gaps, "BLOCK", 65536)
        one = rotcli.fill(t, q_in, method, converter=conv)[0]
        monkeypatch.setattr(gaps, "BLOCK", 1000)
        got = rotcli.fill(t, q_in, method, converter=conv)[0]
        assert got.tobytes() == one.tobytes(), method
        assert got[todo].tobytes() == ref.tobytes(), method
    inner = np.isfinite(got[todo, 0])
    ss = Slerp(t[key], Rotation.from_quat(smooth[key], scalar_first=True))
    assert angle_between(ss(t[todo][inner]).as_quat(scalar_first=True), got[todo][inner]).max() < 1e-12
