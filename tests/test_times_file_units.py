"""``resample --times FILE`` reads FILE's times in FILE's own unit and converts them exactly
(issue 30: a EuRoC file's ns onto a TUM file's seconds were read in the input's unit)."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from clirun import run

T0 = 1403715524907143168  # a EuRoC start, int64 ns
N = 2000


def _euroc(tmp_path):
    rng = np.random.default_rng(30)
    t = T0 + np.cumsum(rng.integers(4_000_000, 6_000_000, N)).astype(np.int64)  # ~200 Hz, uneven
    q = Rotation.from_rotvec(np.cumsum(rng.normal(scale=0.05, size=(N, 3)), axis=0)).as_quat(scalar_first=True)
    lines = ["#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []"]
    lines += [f"{ti},0.5,1.5,0.25,{a!r},{b!r},{c!r},{d!r}" for ti, (a, b, c, d) in zip(t.tolist(), q.tolist())]
    f = tmp_path / "gt.csv"
    f.write_text("\n".join(lines) + "\n")
    return f, t, q


def _slerp_oracle(t_keys_ns, q_wxyz, t_out_ns):
    rel = (t_keys_ns - t_keys_ns[0]).astype(np.float64) / 1e9
    s = Slerp(rel, Rotation.from_quat(q_wxyz, scalar_first=True))
    return s((np.asarray(t_out_ns, dtype=np.int64) - t_keys_ns[0]).astype(np.float64) / 1e9)


def test_euroc_input_onto_a_tum_files_decimal_seconds_is_exact_integer_ns(tmp_path):
    """Planted bug: FILE's values read in the input's unit (the old _read_times): exit 2,
    'holds integers but the output times are not whole numbers'."""
    f, t, q = _euroc(tmp_path)
    # decimal seconds with nine digits, inside the input's range: exact ns from the text
    pick = t[100:1900:37]
    want_ns = pick + 1_234_567  # not on a key
    lines = ["# timestamp tx ty tz qx qy qz qw"]
    lines += [f"{v // 10**9}.{v % 10**9:09d} 0 0 0 0 0 0 1" for v in want_ns.tolist()]
    times = tmp_path / "times.txt"
    times.write_text("\n".join(lines) + "\n")
    r = run(["resample", f, "--input-format", "euroc", "--times", times, "--method", "slerp", "-q"])
    assert r.code == 0, r.err
    rows = r.out.decode().splitlines()[1:]
    got_t = np.array([int(ln.split(",")[0]) for ln in rows], dtype=np.int64)
    np.testing.assert_array_equal(got_t, want_ns)
    got_q = np.array([[float(x) for x in ln.split(",")[4:8]] for ln in rows])
    err = (Rotation.from_quat(got_q, scalar_first=True).inv() * _slerp_oracle(t, q, want_ns)).magnitude()
    assert err.max() <= 1e-12


def test_tum_input_onto_a_euroc_files_ns_is_the_nearest_double_second(tmp_path):
    """Planted bug: the EuRoC file's ns read as seconds (1.4e18 s: outside the input, an error)."""
    f, t, q = _euroc(tmp_path)
    # the same track as a TUM file: decimal seconds, exact
    tum = tmp_path / "track.txt"
    lines = ["# timestamp tx ty tz qx qy qz qw"]
    lines += [f"{ti // 10**9}.{ti % 10**9:09d} 0.5 1.5 0.25 {b!r} {c!r} {d!r} {a!r}"
              for ti, (a, b, c, d) in zip(t.tolist(), q.tolist())]
    tum.write_text("\n".join(lines) + "\n")
    want_ns = t[200:1800:53] + 777
    times = tmp_path / "times.csv"
    times.write_text("#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
                     "q_RS_z []\n" + "".join(f"{v},{i * 0.01!r},0.5,0.25,1,0,0,0\n" for i, v in enumerate(want_ns.tolist())))
    r = run(["resample", tum, "--input-format", "tum", "--times", times, "--method", "slerp", "-q",
             "--output-format", "csv"])
    assert r.code == 0, r.err
    rows = r.out.decode().splitlines()[1:]
    got_t = [float(ln.split(",")[0]) for ln in rows]
    assert got_t == [float(Fraction(int(v), 10**9)) for v in want_ns]
    got_q = np.array([[float(x) for x in ln.split(",")[4:8]] for ln in rows])  # qx qy qz qw
    # the input's keys are the doubles of the decimal seconds: the oracle on the same doubles
    keys_s = np.array([float(Fraction(int(v), 10**9)) for v in t])
    s = Slerp(keys_s - keys_s[0], Rotation.from_quat(q, scalar_first=True))
    want = s(np.array(got_t) - keys_s[0])
    assert (Rotation.from_quat(got_q).inv() * want).magnitude().max() <= 1e-9  # float seconds near 1.4e9


def test_a_times_file_in_the_inputs_unit_is_read_as_before(tmp_path):
    """Plain numbers without a unit in the name stay in the input's unit (--time-unit ms)."""
    rng = np.random.default_rng(4)
    q = rng.normal(size=(1500, 4))
    f = tmp_path / "in.csv"
    f.write_text("t,qw,qx,qy,qz\n" + "".join(f"{i * 10},{a!r},{b!r},{c!r},{d!r}\n"
                                             for i, (a, b, c, d) in enumerate(q.tolist())))
    times = tmp_path / "times.csv"
    times.write_text("t\n" + "".join(f"{v}\n" for v in range(5, 14000, 250)))
    r = run(["resample", f, "--time", "t", "--time-unit", "ms", "--times", times, "--method", "slerp", "-q"])
    assert r.code == 0, r.err
    assert [int(ln.split(",")[0]) for ln in r.out.decode().splitlines()[1:]] == list(range(5, 14000, 250))
