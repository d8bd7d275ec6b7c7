"""rotcli.resample / rotcli.resample_table / time_base: specs, times, errors (SPEC 2)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest
from conftest import get_converter
from oracle import quat_angle as rotation_angle  # independent of the code under test
from scipy.spatial.transform import Rotation, Slerp

import rotcli
from rotcli.errors import RotcliError, RotcliUsageError
from rotcli.timebase import TimeError, order_track, time_base

BACKENDS = ["numpy", "opencl"]


def track(n=120, seed=0):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.005, 0.015, n))
    rot = Rotation.from_rotvec(np.cumsum(rng.normal(size=(n, 3)) * 0.1, axis=0))
    return rng, t, rot


@pytest.fixture(params=BACKENDS)
def conv(request):
    return get_converter(request.param, "double")


def test_package_exports_the_functions():
    from rotcli.resampling import arrays as mod
    from rotcli.resampling.tables import resample_table

    assert rotcli.resample is mod.resample
    assert rotcli.resample_table is resample_table
    assert {"convert", "convert_table", "resample", "resample_table", "Converter"} <= set(dir(rotcli))
    _, t, rot = track(10)
    q = rot.as_quat(scalar_first=True)
    assert np.array_equal(rotcli.resample(t, q, t[:3], device="numpy"), mod.resample(t, q, t[:3], device="numpy"))


@pytest.mark.parametrize("src,dst", [("quat:xyzw", None), ("euler:ZYX:deg", "quat"), ("matrix", "rotvec"), ("6d", "euler:xyz")])
def test_any_representation_in_and_out(conv, src, dst):
    import oracle

    rng, t, rot = track()
    tn = np.sort(rng.uniform(t[0], t[-1], 500))
    vals = oracle.to_values(src, rot)
    out = rotcli.resample(t, vals, tn, method="slerp", from_=src, to=dst, converter=conv)
    ref = Slerp(t, rot)(tn)
    got = oracle.from_values(dst or src, out)
    assert rotation_angle(got.as_quat(scalar_first=True), ref.as_quat(scalar_first=True)).max() <= 1e-12


def test_integer_nanoseconds_are_exact(conv):
    """Offsets come from exact int64 differences, not float64 seconds (ulp there: 256 ns)."""
    rng, _, rot = track(50)
    t0 = 1_403_715_273_262_142_976
    t = t0 + np.cumsum(rng.integers(4_999_680, 5_000_192, 50)).astype(np.int64)
    q = rot.as_quat(scalar_first=True)
    # a sample 1 ns after a key: float64 seconds since the epoch cannot even tell them apart
    tn = np.array([t[3], t[3] + 1, t[10] + 2_500_000, t[-1]], dtype=np.int64)
    out = rotcli.resample(t, q, tn, method="slerp", converter=conv)
    rel = (t - t[0]).astype(float) * 1e-9
    ref = Slerp(rel, rot)((tn - t[0]).astype(float) * 1e-9).as_quat(scalar_first=True)
    assert rotation_angle(out, ref).max() <= 1e-12
    assert np.array_equal(out[0], q[3]) or np.array_equal(out[0], -q[3])
    assert rotation_angle(out[1:2], q[3:4])[0] > 0  # 1 ns later is not the key


def test_nan_rotation_rows_are_not_keys(conv):
    rng, t, rot = track(40)
    q = rot.as_quat(scalar_first=True)
    q2 = q.copy()
    q2[[5, 6, 20]] = np.nan
    q2[7] = 0.0
    keep = np.setdiff1d(np.arange(40), [5, 6, 7, 20])
    tn = np.linspace(t[0], t[-1], 300)
    got = rotcli.resample(t, q2, tn, converter=conv)
    ref = rotcli.resample(t[keep], q[keep], tn, converter=conv)
    assert rotation_angle(got, ref).max() <= 1e-14
    # --max-gap: the 4-row hole becomes NaN, the rest does not
    g = rotcli.resample(t, q2, tn, max_gap=0.03, converter=conv)
    hole = (tn > t[4]) & (tn < t[8])
    assert np.isnan(g[hole]).all() and np.isfinite(g[~hole]).all()



@pytest.mark.parametrize("layout", ["quat", "quat:xyzw"])
def test_quaternion_keys_of_any_size_are_keys(conv, layout):
    # |q|^2 overflows above ~1e154 and underflows below ~1e-154; `convert` normalises such
    # quaternions, and resampling used to drop them as invalid (too few keys)
    rng, t, rot = track(50)
    q = rot.as_quat(scalar_first=(layout == "quat"))
    sizes = rng.choice([1e-310, 1e-200, 1e-20, 1.0, 7.0, 1e20, 1e200, 1e300], size=50)
    tn = np.linspace(t[0], t[-1], 333)
    for method in ("slerp", "squad"):
        want = rotcli.resample(t, q, tn, method=method, from_=layout, converter=conv)
        got = rotcli.resample(t, q * sizes[:, None], tn, method=method, from_=layout, converter=conv)
        assert rotation_angle(got, want).max() <= 1e-13

def test_sign_flips_in_input_do_not_matter(conv):
    rng, t, rot = track(60)
    q = rot.as_quat(scalar_first=True)
    flipped = q * np.where(rng.random(60) < 0.5, -1, 1)[:, None]
    tn = np.linspace(t[0], t[-1], 400)
    for method in ("slerp", "squad"):
        a = rotcli.resample(t, q, tn, method=method, converter=conv)
        b = rotcli.resample(t, flipped, tn, method=method, converter=conv)
        assert rotation_angle(a, b).max() <= 1e-13


def test_extrapolate_modes(conv):
    _, t, rot = track(20)
    q = rot.as_quat(scalar_first=True)
    tn = np.array([t[0] - 1, t[0], t[-1], t[-1] + 1])
    with pytest.raises(TimeError, match=r"sample 1 .* outside the input time range .*--extrapolate"):
        rotcli.resample(t, q, tn, converter=conv)
    with pytest.raises(TimeError, match=r"sample 3 at"):
        rotcli.resample(t, q, tn[1:], converter=conv)
    c = rotcli.resample(t, q, tn, extrapolate="clamp", converter=conv)
    assert rotation_angle(c[[0, 3]], q[[0, -1]]).max() <= 1e-15
    nn = rotcli.resample(t, q, tn, extrapolate="nan", converter=conv)
    assert np.isnan(nn[[0, 3]]).all() and np.isfinite(nn[[1, 2]]).all()


def test_unsorted_output_times_keep_their_order(conv):
    rng, t, rot = track(80)
    q = rot.as_quat(scalar_first=True)
    tn = rng.uniform(t[0], t[-1], 1000)
    a = rotcli.resample(t, q, tn, converter=conv)
    o = np.argsort(tn)
    b = rotcli.resample(t, q, tn[o], converter=conv)
    assert rotation_angle(a[o], b).max() <= 1e-15


# --------------------------------------------------------------------------- bad input


def test_bad_times_name_the_row():
    q = Rotation.random(5, random_state=1).as_quat(scalar_first=True)
    with pytest.raises(TimeError, match=r"row 4 \(1\.5\) comes before row 3 \(2\.0\).*--sort") as e:
        rotcli.resample([0, 1, 2.0, 1.5, 3], q, [0.5], device="numpy")
    assert e.value.index == 3 and e.value.exit_code == 1
    with pytest.raises(TimeError, match=r"row 3 repeats the time 1\.0 of row 2.*--dedupe"):
        rotcli.resample([0, 1.0, 1.0, 2, 3], q, [0.5], device="numpy")
    with pytest.raises(TimeError, match=r"row 2 has time nan"):
        rotcli.resample([0, np.nan, 1.0, 2, 3], q, [0.5], device="numpy")
    with pytest.raises(TimeError, match=r"not numeric"):
        rotcli.resample(np.array(["a", "b", "c", "d", "e"]), q, [0.5], device="numpy")
    with pytest.raises(TimeError, match=r"not numeric \(row 2: 'x'\)"):
        rotcli.resample(np.array([0, "x", 2, 3, 4], dtype=object), q, [0.5], device="numpy")
    with pytest.raises(TimeError, match=r"sample 2 has time nan"):
        rotcli.resample([0, 1, 2, 3, 4.0], q, [0.5, np.nan], device="numpy")


def test_sort_and_dedupe():
    _, t, rot = track(30)
    q = rot.as_quat(scalar_first=True)
    tn = np.linspace(t[0], t[-1], 50)
    ref = rotcli.resample(t, q, tn, device="numpy")
    p = np.random.default_rng(1).permutation(30)
    assert rotation_angle(rotcli.resample(t[p], q[p], tn, sort=True, device="numpy"), ref).max() == 0
    # a duplicated row with a different rotation: first keeps the original, last the copy
    t2 = np.insert(t, 10, t[10])
    other = Rotation.random(random_state=3).as_quat(scalar_first=True)
    q2 = np.insert(q, 11, other, axis=0)
    first = rotcli.resample(t2, q2, tn, dedupe="first", device="numpy")
    assert rotation_angle(first, ref).max() == 0
    last = rotcli.resample(t2, q2, [t[10]], dedupe="last", device="numpy")
    assert rotation_angle(last, other[None])[0] <= 1e-15
    assert order_track(np.array([3, 1, 1, 2]), sort=True, dedupe="last").tolist() == [2, 3, 0]


def test_too_few_keys():
    q = Rotation.random(3, random_state=1).as_quat(scalar_first=True)
    with pytest.raises(RotcliError, match=r"at least 2 keys .*got 1 \(2 row\(s\) have no valid rotation"):
        rotcli.resample([0, 1, 2], np.vstack([q[:1], np.full((2, 4), np.nan)]), [0.5], device="numpy")
    with pytest.raises(RotcliError, match=r"at least 2 keys"):
        rotcli.resample([0.0], q[:1], [0.0], device="numpy")


def test_bad_options():
    q = Rotation.random(3, random_state=1).as_quat(scalar_first=True)
    with pytest.raises(RotcliUsageError, match="--method 'cubic'"):
        rotcli.resample([0, 1, 2], q, [0.5], method="cubic", device="numpy")
    with pytest.raises(RotcliUsageError, match="--extrapolate"):
        rotcli.resample([0, 1, 2], q, [0.5], extrapolate="hold", device="numpy")
    with pytest.raises(RotcliUsageError, match=r"shape \(n, 3\)"):
        rotcli.resample([0, 1, 2], q, [0.5], from_="rotvec", device="numpy")
    with pytest.raises(RotcliUsageError, match="3 values but rotations has 2 rows"):
        rotcli.resample([0, 1, 2], q[:2], [0.5], device="numpy")
    with pytest.raises(RotcliUsageError, match="--max-gap"):
        rotcli.resample([0, 1, 2], q, [0.5], max_gap=-1, device="numpy")


# --------------------------------------------------------------------------- time bases


def test_time_base_float_and_int():
    np.testing.assert_allclose(time_base(1.0, 2.0, rate=10), np.linspace(1, 2, 11), rtol=0, atol=1e-15)
    assert len(time_base(0.0, 1.0, step=0.1)) == 11  # the end is on the grid despite 0.1's rounding
    assert time_base(0.0, 1000.0, step=0.00025, time_unit="ms", start=10, end=11).tolist() == [10.0, 10.25, 10.5, 10.75, 11.0]
    t0 = 1_403_715_273_262_142_976
    tb = time_base(t0, t0 + 10**9, rate=3, time_unit="ns", dtype=np.int64)
    assert tb.dtype == np.int64
    assert (tb - t0).tolist() == [0, 333_333_333, 666_666_667, 1_000_000_000]
    tb = time_base(t0, t0 + 10**8, step=0.005, time_unit="ns", dtype=np.int64)
    assert np.all(np.diff(tb) == 5_000_000) and tb[-1] == t0 + 10**8
    # 59.94 Hz: 16683350.0167 ns per step, each sample rounded exactly, no drift
    tb = time_base(0, 10**10, rate=59.94, time_unit="ns", dtype=np.int64)
    assert tb[:3].tolist() == [0, 16_683_350, 33_366_700] and tb[-1] == 9_993_326_660
    assert len(tb) == 600


def test_time_base_errors():
    with pytest.raises(RotcliUsageError, match="exactly one of --rate or --step"):
        time_base(0, 1)
    with pytest.raises(RotcliUsageError, match="finer than the resolution"):
        time_base(0, 10, step=0.1, time_unit="s", dtype=np.int64)
    with pytest.raises(RotcliUsageError, match="--time-unit 'min'"):
        time_base(0, 10, step=1, time_unit="min")
    with pytest.raises(RotcliUsageError, match="--end .* before --start"):
        time_base(0.0, 10.0, step=1, start=5, end=4)
    with pytest.raises(RotcliUsageError, match="--rate"):
        time_base(0.0, 10.0, rate=0)


# --------------------------------------------------------------------------- tables


def test_table_ns_time_other_columns_and_by(conv):
    rng = np.random.default_rng(0)
    n = 60
    t0 = 1_600_000_000_000_000_000
    rows = []
    for subject, off in (("a", 0), ("b", 3_000_000)):
        t = t0 + off + np.cumsum(rng.integers(9_000_000, 11_000_000, n)).astype(np.int64)
        rot = Rotation.from_rotvec(np.cumsum(rng.normal(size=(n, 3)) * 0.1, axis=0))
        q = rot.as_quat()  # x y z w
        rows.append(pd.DataFrame({
            "subject": subject, "time": t, "qx": q[:, 0], "qy": q[:, 1], "qz": q[:, 2], "qw": q[:, 3],
            "px": np.linspace(0, 1, n), "frame": np.arange(n, dtype=np.int64), "label": [f"f{i}" for i in range(n)],
        }))
    df = pd.concat(rows, ignore_index=True)
    out = rotcli.resample_table(
        df, time="time", rate=50, time_unit="ns", by="subject",
        groups=[(["qx", "qy", "qz", "qw"], "quat:xyzw")], converter=conv,
    )
    assert list(out.columns) == list(df.columns)
    assert out["time"].dtype == np.int64 and out["frame"].dtype == np.int64
    for subject in ("a", "b"):
        src = df[df.subject == subject]
        o = out[out.subject == subject]
        assert o["time"].iloc[0] == src["time"].iloc[0]
        assert np.all(np.diff(o["time"].to_numpy()) == 20_000_000)
        assert o["time"].iloc[-1] <= src["time"].iloc[-1]
        ts, tt = src["time"].to_numpy(), o["time"].to_numpy()
        k = np.searchsorted(ts, tt, side="right") - 1
        # the frame counter is interpolated and rounded (half up), text is held
        fr = src["frame"].to_numpy()
        kk = np.minimum(k, len(ts) - 2)
        frac = (tt - ts[kk]).astype(float) / (ts[kk + 1] - ts[kk]).astype(float)
        assert np.array_equal(o["frame"].to_numpy(), fr[kk] + np.floor(frac * (fr[kk + 1] - fr[kk]) + 0.5 + 1e-6))
        assert np.array_equal(o["label"].to_numpy().astype(str), src["label"].to_numpy()[k].astype(str))
        rel = (ts - ts[0]).astype(float)
        np.testing.assert_allclose(o["px"], np.interp((tt - ts[0]).astype(float), rel, src["px"]), rtol=0, atol=1e-15)
        q = rotcli.resample(ts, src[["qx", "qy", "qz", "qw"]].to_numpy(), tt, from_="quat:xyzw", converter=conv)
        assert np.array_equal(o[["qx", "qy", "qz", "qw"]].to_numpy(), q)


def test_table_to_spec_arrow_and_new_times(conv):
    _, t, rot = track(40)
    q = rot.as_quat(scalar_first=True)
    tbl = pa.table({"t": t, "Hips_qw": q[:, 0], "Hips_qx": q[:, 1], "Hips_qy": q[:, 2], "Hips_qz": q[:, 3], "v": t * 2})
    tn = np.linspace(t[0], t[-1], 77)
    out = rotcli.resample_table(tbl, time="t", new_times=tn, groups=[(["Hips_qw", "Hips_qx", "Hips_qy", "Hips_qz"], "quat")],
                                to="euler:ZYX:deg", converter=conv)
    assert isinstance(out, pa.Table)
    assert out.column_names == ["t", "Hips_Z1_deg", "Hips_Y2_deg", "Hips_X3_deg", "v"]
    e = np.column_stack([out.column(c).to_numpy() for c in out.column_names[1:4]])
    ref = Rotation.from_quat(rotcli.resample(t, q, tn, converter=conv), scalar_first=True)
    assert rotation_angle(Rotation.from_euler("ZYX", e, degrees=True).as_quat(scalar_first=True),
                          ref.as_quat(scalar_first=True)).max() <= 1e-12
    np.testing.assert_allclose(out.column("v").to_numpy(), 2 * tn, rtol=1e-14)


def test_table_errors_name_rows():
    df = pd.DataFrame({"t": [0.0, 1.0, 0.5, 2.0], "qw": 1.0, "qx": 0.0, "qy": 0.0, "qz": 0.0})
    g = [(["qw", "qx", "qy", "qz"], "quat")]
    with pytest.raises(TimeError, match=r"time column 't': times must increase, but row 3"):
        rotcli.resample_table(df, time="t", rate=10, groups=g, device="numpy")
    out = rotcli.resample_table(df, time="t", rate=10, groups=g, sort=True, device="numpy")
    assert len(out) == 21
    with pytest.raises(TimeError, match="not numeric"):
        rotcli.resample_table(df.assign(t=["a", "b", "c", "d"]), time="t", rate=10, groups=g, device="numpy")
    with pytest.raises(RotcliUsageError, match="--time 'time' is not a column.*time-like columns: t"):
        rotcli.resample_table(df, time="time", rate=10, groups=g, device="numpy")
    with pytest.raises(RotcliUsageError, match="--rate, --step or --times"):
        rotcli.resample_table(df, time="t", groups=g, device="numpy")
    with pytest.raises(RotcliUsageError, match="not whole numbers"):
        rotcli.resample_table(df.assign(t=[0, 1, 2, 3]), time="t", new_times=[0.5], groups=g, device="numpy")


def test_table_groups_found_from_column_names():
    _, t, rot = track(30)
    q = rot.as_quat(scalar_first=True)
    df = pd.DataFrame({"t": t, "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2], "qz": q[:, 3]})
    out = rotcli.resample_table(df, time="t", step=0.01, device="numpy")
    assert list(out.columns) == ["t", "qw", "qx", "qy", "qz"]
    ref = rotcli.resample(t, q, out["t"].to_numpy(), device="numpy")
    assert np.array_equal(out[["qw", "qx", "qy", "qz"]].to_numpy(), ref)
