"""resample_table takes one rotcli.TableResample (issue 23) or its fields as keywords."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest

import rotcli


def _table(n=200):
    t = np.arange(n) / 10.0
    half = 0.5 * (np.pi / 4) * t  # a turn about z at 45 deg/s
    return pa.table({"t": t, "id": np.full(n, 7), "qw": np.cos(half), "qx": np.zeros(n), "qy": np.zeros(n),
                     "qz": np.sin(half)})


def test_options_and_keywords_give_the_same_table():
    """Both forms against the closed form (the angle grows linearly, so slerp is exact).
    Planted bug: TableResample.of dropping ``rate`` from the keywords (step 1/rate ignored) fails this."""
    table = _table()
    kw = dict(rate=25, method="slerp", device="numpy", groups=[(["qw", "qx", "qy", "qz"], "quat")])
    by_keywords = rotcli.resample_table(table, "t", **kw)
    by_options = rotcli.resample_table(table, options=rotcli.TableResample("t", **kw))
    assert by_keywords.equals(by_options)
    t = by_keywords.column("t").to_numpy()
    np.testing.assert_allclose(t, np.arange(len(t)) / 25.0, rtol=0, atol=1e-12)
    assert len(t) == 498  # 0 .. 19.9 s at 25 Hz: floor(19.9 * 25) + 1
    half = 0.5 * (np.pi / 4) * t
    np.testing.assert_allclose(by_keywords.column("qw").to_numpy(), np.cos(half), rtol=0, atol=1e-12)
    np.testing.assert_allclose(by_keywords.column("qz").to_numpy(), np.sin(half), rtol=0, atol=1e-12)
    assert by_keywords.column("id").to_pylist() == [7] * len(t)


def test_options_with_keywords_is_a_type_error():
    opts = rotcli.TableResample("t", rate=25, device="numpy")
    with pytest.raises(TypeError, match="not both .got rate"):
        rotcli.resample_table(_table(), options=opts, rate=10)
    with pytest.raises(TypeError, match="needs the time column"):
        rotcli.resample_table(_table(), rate=10)
    with pytest.raises(TypeError, match="unexpected keyword argument 'rat'"):
        rotcli.resample_table(_table(), "t", rat=10)


def test_the_options_are_frozen_and_picklable():
    import dataclasses
    import pickle

    opts = rotcli.TableResample("t", rate=25, by=("robot",))
    assert pickle.loads(pickle.dumps(opts)) == opts
    with pytest.raises(dataclasses.FrozenInstanceError):
        opts.rate = 3
