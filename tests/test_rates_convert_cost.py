"""What issue 24's speed work on ``convert --angvel`` relies on: no pandas or numpy.ma import
on its path (0.5 s and 30 ms of a process), and the helpers that replaced slower calls give
the same values as the calls they replaced."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_convert_angvel_imports_no_pandas_or_numpy_ma(tmp_path):
    """A 3,000-row convert --angvel body (decimal time text, so the exact-ns path) in a fresh
    process imports neither pandas nor numpy.ma.  Planted bugs: decimal_ns's
    ``to_numpy(zero_copy_only=False)`` back (pyarrow imports pandas) and np.median back in
    unit_from_values (imports numpy.ma) each fail this."""
    csv = tmp_path / "t.csv"
    t = np.arange(3000) * 0.005
    q = np.stack([np.cos(t), np.sin(t), 0 * t, 0 * t], axis=1)
    with open(csv, "w") as f:
        f.write("t,qw,qx,qy,qz\n")
        for ti, row in zip(t, q):
            f.write(f"{ti:.3f}," + ",".join(repr(float(v)) for v in row) + "\n")
    code = ("import sys; from rotcli.cli.main import main\n"
            f"try:\n    main(['convert', {str(csv)!r}, '--from', 'quat', '-c', 'qw,qx,qy,qz', '--to', 'matrix', "
            f"'--angvel', 'body', '--time', 't', '-q', '-o', {str(tmp_path / 'o.csv')!r}, '--chunk-rows', '1024'])\n"
            "except SystemExit as e:\n    assert not e.code, e.code\n"
            "print(sorted({'pandas', 'numpy.ma'} & set(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT,
                         env={**os.environ, "PYTHONPATH": ROOT})
    assert out.stdout.strip().splitlines()[-1] == "[]", out.stderr
    rows = (tmp_path / "o.csv").read_text().splitlines()
    assert len(rows) == 3001 and rows[0].endswith(",wx,wy,wz")
    w = np.array([[float(x) for x in r.split(",")[-3:]] for r in rows[1:]])
    np.testing.assert_allclose(w, np.tile([2.0, 0.0, 0.0], (3000, 1)), rtol=0, atol=1e-9)  # q = (cos t, sin t, 0, 0)


def test_median_of_steps_is_numpys():
    """timecols._median (np.partition) is np.median's value, floats and int64 of any size, odd
    and even counts.  Planted bug: the upper middle alone for even counts fails this."""
    from rotcli.timebase import median as _median

    rng = np.random.default_rng(7)
    for k in range(600):
        n = int(rng.integers(1, 40))
        d = [rng.random(n), rng.integers(1, 10**12, n), rng.integers(1, 4, n).astype(float),
             rng.random(n) * 1e300, rng.integers(2**62, 2**63 - 1, n), rng.integers(1, 4, n)][k % 6]
        assert _median(d) == float(np.median(d)), d


def test_numeric_times_skips_only_an_int_cast_that_must_fail():
    """numeric_times skips the int64 attempt when a cell has a point: integers still come back
    as int64, decimals and blanks as float64 (NaN).  Planted bug: never trying int64 fails
    the integer case."""
    import pyarrow as pa

    from rotcli.io.timecols import numeric_times

    got = numeric_times(pa.array(["0", "5", " 10"]))
    assert got.dtype == np.int64 and got.tolist() == [0, 5, 10]
    got = numeric_times(pa.array(["0", "0.005", "0.01"]))
    assert got.dtype == np.float64 and got.tolist() == [0.0, 0.005, 0.01]
    got = numeric_times(pa.array(["0", None, "7"]))
    assert got.dtype == np.float64 and np.isnan(got[1]) and got[2] == 7.0
    assert numeric_times(pa.array(["0", "x"])) is None


def test_pending_rates_buffer_against_a_plain_model():
    """rates.files._Rows (column-major, moved to the front or doubled as rows come and go)
    against a plain (rows, 3) array model under random adds, puts (runs and scattered rows)
    and takes.  Planted bug: moving the rows to the front without resetting ``start``
    fails this."""
    from rotcli.rates.files import _Rows

    rng = np.random.default_rng(11)
    rows, model = _Rows(np.float64), np.empty((0, 3))
    for _ in range(400):
        k = int(rng.integers(0, 3000))
        rows.add(k)
        model = np.vstack([model, np.full((k, 3), np.nan)])
        if len(model):
            at = np.sort(rng.choice(len(model), int(rng.integers(1, len(model) + 1)), replace=False))
            if rng.random() < 0.5:
                lo = int(rng.integers(0, len(model)))
                at = np.arange(lo, int(rng.integers(lo, len(model))) + 1)
            got = rng.random((at.size, 3))
            rows.put(at, got)
            model[at] = got
        m = int(rng.integers(0, len(model) + 1))
        out = rows.take(m)
        assert out.shape == (3, m) and all(out[j].flags.c_contiguous for j in range(3))
        np.testing.assert_array_equal(out.T, model[:m])
        model = model[m:]
    assert rows.n == len(model)


def test_stream_window_reuse_keeps_results_and_switches_time_type(conv):
    """RateStream keeps its window (carry + chunk), steps and rates in reused arrays: what a
    push returned stays as it was after later pushes, and a chunk of float times (a blank
    cell) after int64 ones turns the window's times into float64, as the concatenation did.
    Oracle: one call on the whole track, its times as float64 (whole numbers below 2**53:
    the int64 and float64 steps are the same doubles); every engine.  Planted bugs: returning
    the rates buffer itself (no copy: the device cases) and writing float times into the
    int64 window each fail this."""
    import rotcli
    from rotcli.rates import RateStream

    rng = np.random.default_rng(3)
    n = 1500
    t = np.cumsum(rng.integers(4_000_000, 6_000_000, n)).astype(np.int64)  # ns
    ang = np.cumsum(rng.uniform(0.01, 0.05, n))
    q = np.stack([np.cos(ang / 2), np.sin(ang / 2) * 0.6, np.sin(ang / 2) * 0.8, 0 * ang], axis=1)
    tf = t.astype(np.float64)
    tf[1100] = np.nan  # the blank cell of a later chunk
    s = RateStream(time_unit="ns", converter=conv)
    parts = [s.push(t[:600], q[:600]), s.push(t[600:1000], q[600:1000]), s.push(tf[1000:], q[1000:]), s.finish()]
    got = np.concatenate(parts)
    want = rotcli.angular_velocity(tf, q, time_unit="ns", converter=conv)
    assert got.shape == want.shape and got.tobytes() == want.tobytes()
