"""Tables from any Arrow library (issue 23): polars, PyCapsule objects, RecordBatches.

The oracle is scipy on the same numbers, and the pyarrow path (whose bytes the rest of the
suite checks).  Planted bug: `arrow_table` returning `_same` for polars (an Arrow table
comes back) fails test_polars_in_polars_out.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest
from scipy.spatial.transform import Rotation

import rotcli
from rotcli.errors import RotcliUsageError

import polars as pl  # the test extra
N = 1500


class Capsule:
    """Only the Arrow PyCapsule stream interface, as DuckDB or nanoarrow objects offer it."""

    def __init__(self, table):
        self._t = table

    def __arrow_c_stream__(self, requested_schema=None):
        return self._t.__arrow_c_stream__(requested_schema)


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(23)
    q = rng.normal(size=(N, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    t = np.arange(N) * 0.01
    table = pa.table({"t": t, "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2], "qz": q[:, 3],
                      "label": [f"r{i}" for i in range(N)]})
    return table, t, q


def _want_rotvec(q):
    return Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_rotvec()


def _rv(table):
    return np.column_stack([np.asarray(table.column(c)) for c in ("rvx", "rvy", "rvz")])


def test_polars_in_polars_out(data):
    table, _, q = data
    df = pl.from_arrow(table)
    out = rotcli.convert_table(df, to="rotvec", device="numpy")
    assert isinstance(out, pl.DataFrame)
    assert out.columns == ["t", "rvx", "rvy", "rvz", "label"]
    got = out.select(["rvx", "rvy", "rvz"]).to_numpy()
    assert np.abs(got - _want_rotvec(q)).max() < 1e-12
    assert out["label"].to_list() == table.column("label").to_pylist()
    ref = rotcli.convert_table(table, to="rotvec", device="numpy")
    assert pl.from_arrow(ref).equals(out)  # the same as the pyarrow path, exactly


def test_a_pycapsule_object_gives_an_arrow_table(data):
    table, _, q = data
    out = rotcli.convert_table(Capsule(table), to="rotvec", device="numpy")
    assert isinstance(out, pa.Table)
    assert np.abs(_rv(out) - _want_rotvec(q)).max() < 1e-12
    batch = table.to_batches(max_chunksize=N)[0]
    assert rotcli.convert_table(batch, to="rotvec", device="numpy").equals(out)


def test_convert_of_a_polars_frame_of_rotation_columns(data):
    table, _, q = data
    df = pl.from_arrow(table.select(["qw", "qx", "qy", "qz"]))
    out = rotcli.convert(df, "quat", "rotvec", device="numpy")
    assert isinstance(out, pl.DataFrame) and out.columns == ["rvx", "rvy", "rvz"]
    assert np.abs(out.to_numpy() - _want_rotvec(q)).max() < 1e-12


def test_resample_table_of_a_polars_frame(data):
    table, t, q = data
    df = pl.from_arrow(table.drop(["label"]))
    out = rotcli.resample_table(df, time="t", rate=250, method="slerp", device="numpy")
    ref = rotcli.resample_table(table.drop(["label"]), time="t", rate=250, method="slerp", device="numpy")
    assert isinstance(out, pl.DataFrame) and pl.from_arrow(ref).equals(out)
    # slerp between the keys, independently: scipy's Slerp on the same keys
    from scipy.spatial.transform import Slerp

    tt = out["t"].to_numpy()
    want = Slerp(t, Rotation.from_quat(q[:, [1, 2, 3, 0]]))(tt)
    got = Rotation.from_quat(out.select(["qx", "qy", "qz", "qw"]).to_numpy())
    assert np.abs((want.inv() * got).magnitude()).max() < 1e-12


def test_anything_else_is_one_usage_error():
    with pytest.raises(RotcliUsageError, match="PyCapsule stream interface"):
        rotcli.convert_table({"qw": [1.0]}, to="rotvec")
