"""The resample path without pandas, pyarrow.compute or numpy.ma (issue 29: their imports
were about half of a 1e5-key squad resample's 0.87 s), and the helpers it goes through:
rotcli.io.arrays.take_rows / arrow_array, rotcli.timebase.median."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from scipy.spatial.transform import Rotation, Slerp

from rotcli.io.arrays import arrow_array, take_rows
from rotcli.resampling.tables import resample_table
from rotcli.timebase import median

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
N = 1500  # above the 1,024-row chunk floor


def test_median_is_numpys_to_the_bit():
    """Odd and even lengths, ties, integers, tiny and huge steps: float(np.median(v)) exactly.
    Planted bug: the even case returning the upper middle value (p[k]) fails this."""
    rng = np.random.default_rng(29)
    cases = [rng.standard_normal(n) * 10.0 ** rng.integers(-300, 300) for n in (1, 2, 3, 4, 1025, 1026)]
    cases += [rng.integers(0, 5, 1000), rng.integers(-2**62, 2**62, 1001), rng.integers(-2**62, 2**62, 1000),
              np.repeat(np.diff(np.arange(2000) / 120.0), 1), np.array([1e308, 1e308])]
    for v in cases:
        with np.errstate(over="ignore"):
            got = median(v)
            want = float(np.median(v))
        assert got == want or (np.isinf(want) and got == want), (v[:4], got, want)
        assert type(got) is float


def test_take_rows_and_arrow_array():
    """take_rows against numpy fancy indexing (identity, permuted, a subset, several chunks);
    arrow_array keeps float32/int64/bool types and values.
    Planted bug: take_rows returning the column whenever len(rows) == len(col) fails this."""
    rng = np.random.default_rng(3)
    v = rng.standard_normal(N)
    col = pa.chunked_array([v[:700], v[700:]])
    for rows in (np.arange(N), rng.permutation(N), np.sort(rng.choice(N, 900, replace=False)),
                 np.r_[np.arange(N - 1), 0]):
        got = np.concatenate([c.to_numpy() for c in take_rows(col, rows).chunks])
        np.testing.assert_array_equal(got, v[rows])
    assert take_rows(col, None) is col and take_rows(col, np.arange(N)) is col
    for a in (np.arange(5, dtype=np.float32), np.arange(5, dtype=np.int64), np.array([True, False]),
              np.arange(5, dtype=np.int32), np.arange(10.0)[::2]):
        arr = arrow_array(a)
        assert arr.to_pylist() == a.tolist()
        assert arr.type == pa.array(a).type


def test_sorted_track_with_other_columns_against_scipy_and_interp():
    """An unsorted 1,500-row table resampled with sort=True (take_rows permutes): slerp
    against scipy's Slerp (matrices to 1e-12), a float column against np.interp (1e-12),
    the output time column float64.  Planted bug: take_rows ignoring the row order
    (returning the column) fails this."""
    rng = np.random.default_rng(11)
    t = np.arange(N) / 100.0
    rot = Rotation.random(N, random_state=4)
    q = rot.as_quat(scalar_first=True)
    x = np.cumsum(rng.standard_normal(N))
    perm = rng.permutation(N)
    table = pa.table({"t": t[perm], "qw": q[perm, 0], "qx": q[perm, 1], "qy": q[perm, 2], "qz": q[perm, 3],
                      "x": x[perm]})
    out = resample_table(table, "t", rate=333.0, groups=[(["qw", "qx", "qy", "qz"], "quat")], method="slerp",
                         sort=True, device="numpy")
    nt = out.column("t").to_numpy()
    assert out.schema.field("t").type == pa.float64() and len(nt) > 4000
    want = Slerp(t, rot)(nt).as_matrix()
    got = Rotation.from_quat(np.column_stack([out.column(c).to_numpy() for c in ("qw", "qx", "qy", "qz")]),
                             scalar_first=True).as_matrix()
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    np.testing.assert_allclose(out.column("x").to_numpy(), np.interp(nt, t, x), rtol=0, atol=1e-12)


def test_parquet_resample_imports_no_pandas(tmp_path):
    """`rotcli resample` of a Parquet file (float time, one quaternion group, squad) imports
    neither pandas, pyarrow.compute, numpy.ma nor rotcli.rates (no --angvel), and its output
    matches scipy's slerp of the keys at the keys' own times.  Planted bugs: _time_column back
    on ChunkedArray.to_numpy (which imports pandas), or RotationOptions importing
    rotcli.rates.options without --angvel/--angacc (#29), fail this."""
    src = tmp_path / "keys.parquet"
    t = np.arange(N) / 10.0
    q = Rotation.random(N, random_state=8).as_quat(scalar_first=True)
    pq.write_table(pa.table({"t": t, "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2], "qz": q[:, 3]}), src)
    out = tmp_path / "r.parquet"
    code = ("import sys; from rotcli.cli.main import main\n"
            "try:\n"
            f"    main(['resample', {str(src)!r}, '--time', 't', '--step', '0.1', '--method', 'squad', '-q',"
            f" '-o', {str(out)!r}])\n"
            "except SystemExit as e:\n"
            "    assert not e.code, e.code\n"
            "print(sorted({'pandas', 'pyarrow.compute', 'numpy.ma', 'rotcli.rates'} & set(sys.modules)))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         env={**os.environ, "PYTHONPATH": ROOT})
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.strip().splitlines()[-1] == "[]"
    got = pq.read_table(out)
    assert got.schema == pa.schema([(c, pa.float64()) for c in ("t", "qw", "qx", "qy", "qz")])
    np.testing.assert_allclose(got.column("t").to_numpy(), t, rtol=0, atol=1e-12)
    gq = np.column_stack([got.column(c).to_numpy() for c in ("qw", "qx", "qy", "qz")])
    # at the keys themselves squad passes through them (up to the sign of each quaternion)
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", gq, q)), 1.0, rtol=0, atol=1e-12)


def test_float_values_of_integer_columns_as_numpy():
    """The other columns' values as float64, as numpy's astype gives them: int64 beyond
    2**53 rounded (Arrow's cast refuses those), unsigned, nulls as NaN, rows permuted and
    whole.  Planted bug: integers through float_column_to_numpy (Arrow's safe cast) fails
    this with ArrowInvalid."""
    from rotcli.resampling.tables import _float_values

    rng = np.random.default_rng(2)
    big = 2**62 + rng.integers(0, 10**6, N)
    perm = rng.permutation(N)
    cases = [pa.chunked_array([big[:600], big[600:]]), pa.chunked_array([rng.integers(0, 2**63, N, dtype=np.uint64)]),
             pa.chunked_array([rng.integers(-5, 5, N).astype(np.int32)]),
             pa.chunked_array([pa.array([1, None, 3] * 500, pa.int64())])]
    for col in cases:
        want = np.array([np.nan if v is None else float(v) for v in col.to_pylist()])  # correctly rounded
        for rows in (None, np.arange(N), perm):
            got = _float_values(col, rows)
            np.testing.assert_array_equal(got, want if rows is None else want[rows])


if __name__ == "__main__":  # pragma: no cover
    sys.exit(pytest.main([__file__, "-q"]))
