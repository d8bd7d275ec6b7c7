"""Fuzzing the CLI with mutated real and generated files (issues 6 and 30).

Each input is a seed file (tests/data with its BVH files and exports, the sample track, small
generated CSV/TSV/Parquet, TUM/KITTI/EuRoC poses, a Qualisys-like TSV, a ROS bag2csv header
with x,y,z twice) with a few random mutations: byte flips, truncation, inserted delimiters,
quotes, NUL, BOM, CRLF and CR-only line ends, deleted or duplicated columns, huge and tiny
numbers, text in numeric columns.  Every verb runs on it in-process with random options,
hostile values among them: convert (specs, -c, --sign, --strict, --keep-input, --unwrap, the
frames options, pose and BVH output, --chunk-rows), resample (--rate/--step/--times, methods,
--by, --max-gap, --sort/--dedupe, --start/--end, --extrapolate, --max-samples), info, plot,
devices, datasets folder mode (convert and resample of a folder to a folder), and this
round's options and verbs: --angvel/--angacc, the clean options, --global/--positions/
--bvh-order/--position-unit on BVH, guess, compare, mean and integrate.  The contract:
exit 0, 1 or 2; no traceback and no "internal error"; one Error line on failure; on 0 a
valid output file; otherwise no output file and no temporary file.

Bounded for CI (fixed seed, ROTCLI_FUZZ_N inputs, default 150).  The 10,000-case run is
opt-in (marked slow; docs/bad_input.md has its figures):

    ROTCLI_SLOW=1 /work/venv/bin/python -m pytest -q -n 0 -s tests/test_fuzz_cli.py -k 10000

Failing inputs are kept under the test's tmp_path and listed in the failure message.
"""

from __future__ import annotations

import io
import os
import random
import shutil
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pcsv
import pyarrow.parquet as pq
import pytest

from test_hostile_cli import leftovers, run_cli

ROOT = Path(__file__).resolve().parents[1]
N = int(os.environ.get("ROTCLI_FUZZ_N", "150"))
SEED = int(os.environ.get("ROTCLI_FUZZ_SEED", "6"))


# ----------------------------------------------------------------- seeds
def _generated():
    rng = np.random.default_rng(SEED)
    n = 40
    t = np.cumsum(rng.uniform(0.005, 0.02, n))
    q = rng.standard_normal((n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    m = rng.standard_normal((n, 9))
    e = rng.uniform(-3, 3, (n, 3))
    tables = {
        "quat": pa.table({"t": t, "frame": np.arange(n), "qw": q[:, 0], "qx": q[:, 1], "qy": q[:, 2],
                          "qz": q[:, 3], "label": [f"s{i % 3}" for i in range(n)]}),
        "matrix": pa.table({"time": t, **{f"r{i}{j}": m[:, 3 * (i - 1) + (j - 1)] for i in (1, 2, 3)
                                           for j in (1, 2, 3)}}),
        "euler": pa.table({"t": t, "Z1": e[:, 0], "Y2": e[:, 1], "X3": e[:, 2]}),
        "bodies": pa.table({"t": t, "Hips_qw": q[:, 0], "Hips_qx": q[:, 1], "Hips_qy": q[:, 2],
                            "Hips_qz": q[:, 3], "Head_qw": q[::-1, 0], "Head_qx": q[::-1, 1],
                            "Head_qy": q[::-1, 2], "Head_qz": q[::-1, 3]}),
    }
    seeds = []
    for name, tab in tables.items():
        buf = io.BytesIO()
        pcsv.write_csv(tab, buf)
        text = buf.getvalue().replace(b'"', b"")
        seeds.append((f"{name}.csv", text))
        seeds.append((f"{name}.tsv", text.replace(b",", b"\t")))
        pbuf = io.BytesIO()
        pq.write_table(tab, pbuf)
        seeds.append((f"{name}.parquet", pbuf.getvalue()))
    return seeds


def _seeds():
    seeds = _generated()
    for p in sorted((ROOT / "tests" / "data").iterdir()):
        if p.suffix in (".sto", ".mot", ".txt", ".csv", ".tsv"):
            lines = p.read_bytes().splitlines(keepends=True)[:60]
            seeds.append((p.name, b"".join(lines)))
    sample = ROOT / "sample_data" / "mocap_track.csv"
    if sample.exists():
        seeds.append(("mocap_track.csv", b"".join(sample.read_bytes().splitlines(keepends=True)[:40])))
    for p in sorted((ROOT / "tests" / "data").glob("*.bvh")):  # the hierarchy and a few frames
        text = p.read_bytes()
        head, _, frames = text.partition(b"Frame Time:")
        rest = frames.splitlines(keepends=True)
        seeds.append((p.name, head + b"Frame Time:" + b"".join(rest[:25])))
    for p in sorted((ROOT / "tests" / "data" / "exports").glob("*.csv")):
        seeds.append((p.name, b"".join(p.read_bytes().splitlines(keepends=True)[:50])))
    seeds += _pose_seeds()
    return seeds


def _pose_seeds():
    rng = np.random.default_rng(SEED + 1)
    n = 40
    q = rng.standard_normal((n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    p = rng.normal(size=(n, 3))
    t = 1403715524907143168 + np.arange(n, dtype=np.int64) * 5_000_000
    tum = "# timestamp tx ty tz qx qy qz qw\n" + "".join(
        f"{ti // 10**9}.{ti % 10**9:09d} {a!r} {b!r} {c!r} {x!r} {y!r} {z!r} {w!r}\n"
        for ti, (a, b, c), (w, x, y, z) in zip(t.tolist(), p.tolist(), q.tolist()))
    euroc = "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n"
    euroc += "".join(f"{ti},{a!r},{b!r},{c!r},{w!r},{x!r},{y!r},{z!r}\n"
                     for ti, (a, b, c), (w, x, y, z) in zip(t.tolist(), p.tolist(), q.tolist()))
    from scipy.spatial.transform import Rotation

    m = Rotation.from_quat(q, scalar_first=True).as_matrix()
    kitti = "".join(" ".join(repr(float(v)) for v in np.c_[m[i], p[i]].reshape(12)) + "\n" for i in range(n))
    bag = "t,x,y,z,x,y,z,w\n" + "".join(f"{i * 0.01!r},{a!r},{b!r},{c!r},{x!r},{y!r},{z!r},{w!r}\n"
                                         for i, ((a, b, c), (w, x, y, z)) in enumerate(zip(p.tolist(), q.tolist())))
    qualisys = ("NO_OF_FRAMES\t40\nNO_OF_CAMERAS\t4\nNO_OF_BODIES\t1\nFREQUENCY\t100\nNO_OF_ANALOG\t0\n"
                "ANALOG_FREQUENCY\t0\nDESCRIPTION\t--\nTIME_STAMP\t2020-01-22, 17:47:17\t22107.9\n"
                "DATA_INCLUDED\t6D\nBODY_NAMES\tB\nFrame\tTime\tB X\tY\tZ\tRoll\tPitch\tYaw\tResidual\t"
                + "".join(f"Rot[{k}]\t" for k in range(9)) + "\n")
    qualisys += "".join("\t".join([str(i + 1), f"{i / 100:.5f}", *(repr(float(v)) for v in p[i]), "0", "0", "0", "1",
                                  *(repr(float(v)) for v in m[i].T.reshape(9))]) + "\t\n" for i in range(n))
    return [("poses.tum", tum.encode()), ("gt_euroc.csv", euroc.encode()), ("poses.kitti", kitti.encode()),
            ("bag2csv.csv", bag.encode()), ("qualisys_6d.tsv", qualisys.encode())]


TIME_NAMES = ("t", "time", "timestamp", "Time")


# ----------------------------------------------------------------- mutations
JUNK = [b",", b"\t", b";", b'"', b"'", b"\x00", b"\xef\xbb\xbf", b"\r\n", b"\r", b"\n", b" ", b"#",
        b"nan", b"-inf", b"1e308", b"-1e-320", b"1e999", b"abc", b"\xff\xfe", b"\xc3", b"\\", b"=1+1"]
NUMBERS = [b"1e308", b"-1e308", b"1e-320", b"0", b"-0", b"nan", b"inf", b"1e400", b"abc", b"", b"NA",
           b"0x1p3", b"1,5", b"1.2.3", b"9" * 400, b"+", b"--1"]


def _split_lines(data):
    return data.split(b"\n")


def _delim(data):
    head = data.split(b"\n", 1)[0]
    return b"\t" if head.count(b"\t") > head.count(b",") else b","


def m_flip(rng, data):
    if not data:
        return data
    b = bytearray(data)
    for _ in range(rng.randint(1, 8)):
        i = rng.randrange(len(b))
        b[i] ^= 1 << rng.randrange(8)
    return bytes(b)


def m_truncate(rng, data):
    return data[: rng.randrange(len(data) + 1)] if data else data


def m_insert(rng, data):
    i = rng.randrange(len(data) + 1)
    return data[:i] + rng.choice(JUNK) * rng.randint(1, 3) + data[i:]


def m_delete_bytes(rng, data):
    if not data:
        return data
    i = rng.randrange(len(data))
    return data[:i] + data[i + rng.randint(1, 64):]


def _fields(rng, data, fn):
    d = _delim(data)
    lines = _split_lines(data)
    width = max((ln.count(d) + 1 for ln in lines[:5]), default=1)
    k = rng.randrange(width)
    out = []
    for ln in lines:
        f = ln.split(d)
        if k < len(f) and ln and not ln.startswith((b"#", b"//")):
            f = fn(f, k)
        out.append(d.join(f))
    return b"\n".join(out)


def m_drop_column(rng, data):
    return _fields(rng, data, lambda f, k: f[:k] + f[k + 1:])


def m_dup_column(rng, data):
    return _fields(rng, data, lambda f, k: f[: k + 1] + [f[k]] + f[k + 1:])


def m_cell(rng, data):
    lines = _split_lines(data)
    if len(lines) < 2:
        return data
    d = _delim(data)
    for _ in range(rng.randint(1, 4)):
        r = rng.randrange(1, len(lines))
        f = lines[r].split(d)
        f[rng.randrange(len(f))] = rng.choice(NUMBERS)
        lines[r] = d.join(f)
    return b"\n".join(lines)


def m_crlf(rng, data):
    return data.replace(b"\n", b"\r\n") if rng.random() < 0.5 else data.replace(b"\n", b"\r\n", rng.randint(1, 5))


def m_cr_only(rng, data):
    return data.replace(b"\r\n", b"\n").replace(b"\n", b"\r")


def m_bom(rng, data):
    return b"\xef\xbb\xbf" + data


def m_shuffle_lines(rng, data):
    lines = _split_lines(data)
    body = lines[1:]
    rng.shuffle(body)
    return b"\n".join(lines[:1] + body)


def m_repeat_line(rng, data):
    lines = _split_lines(data)
    i = rng.randrange(len(lines))
    return b"\n".join(lines[: i + 1] + [lines[i]] * rng.randint(1, 3) + lines[i + 1:])


TEXT_MUTATIONS = [m_flip, m_truncate, m_insert, m_delete_bytes, m_drop_column, m_dup_column, m_cell, m_cell,
                  m_crlf, m_cr_only, m_bom, m_shuffle_lines, m_repeat_line]


def m_parquet_table(rng, data):
    """Column-level damage written back as valid Parquet (an earlier byte flip can leave a file that
    pyarrow cannot read here: then it goes to rotcli as it is)."""
    try:
        t = pq.read_table(pa.BufferReader(data))
    except (pa.ArrowException, OSError, ValueError):
        return data
    names = t.column_names
    k = rng.randrange(len(names))
    choice = rng.randrange(5)
    if choice == 0 and len(names) > 1:
        return _pq_bytes(t.remove_column(k))
    if choice == 1:
        return _pq_bytes(t.append_column(names[k], t.column(k)))
    if choice == 2:
        vals = [rng.choice(["abc", "", "1e308", "nan", "1.5"]) for _ in range(t.num_rows)]
        return _pq_bytes(t.set_column(k, names[k], pa.array(vals)))
    if choice == 3:
        col = t.column(k).to_numpy(zero_copy_only=False)
        if col.dtype.kind == "f":
            col = col.copy()
            col[rng.randrange(len(col))] = rng.choice([1e308, -1e308, 5e-324, np.nan, np.inf, 0.0])
            return _pq_bytes(t.set_column(k, names[k], pa.array(col)))
        return _pq_bytes(t.set_column(k, names[k], pa.nulls(t.num_rows, pa.float64())))
    return _pq_bytes(t.slice(0, rng.randrange(t.num_rows + 1)))


def _pq_bytes(t):
    buf = io.BytesIO()
    pq.write_table(t, buf)
    return buf.getvalue()


PARQUET_MUTATIONS = [m_flip, m_truncate, m_parquet_table, m_parquet_table, m_delete_bytes]


def mutate(rng, name, data):
    muts = PARQUET_MUTATIONS if name.endswith(".parquet") else TEXT_MUTATIONS
    done = []
    for _ in range(rng.choice([1, 1, 1, 2, 3])):
        m = rng.choice(muts)
        try:
            data = m(rng, data)
        except (pa.ArrowInvalid, OSError):  # the Parquet was already broken by an earlier mutation
            continue
        done.append(m.__name__)
    return data, done


# ----------------------------------------------------------------- the contract
def _valid_output(path: Path) -> bool:
    if path.is_dir():  # datasets folder mode: every file written is valid
        for f in path.rglob("*"):
            if f.is_file():
                _valid_output(f)
        return True
    suffix = path.suffix.lower()
    data = path.read_bytes()
    if suffix == ".parquet":
        pq.read_table(path)
    elif suffix == ".png":
        assert data.startswith(b"\x89PNG"), "not a PNG"
    elif suffix in (".tum", ".kitti", ".bvh"):
        text = data.decode("utf-8")
        if suffix != ".bvh":
            rows = [ln.split() for ln in text.splitlines() if not ln.startswith("#")]
            assert all(len(r) == (8 if suffix == ".tum" else 12) for r in rows), "a short pose line"
            [float(v) for r in rows for v in r]
        else:
            assert text.startswith("HIERARCHY") and "Frame Time:" in text, "not a BVH file"
    elif data:
        pcsv.read_csv(io.BytesIO(data), parse_options=pcsv.ParseOptions(
            delimiter="\t" if suffix in (".tsv", ".sto", ".mot") else ","))
    return True


SPECS = ["matrix", "quat:xyzw", "euler:ZYX:deg", "euler:xyz", "rotvec", "rotvec:deg", "6d", "mrp", "gibbs",
         "axisangle:deg", "matrix:col", "quat"]
HOSTILE = ["0", "-1", "nan", "inf", "1e400", "1e-400", "abc", "", "1e18", "0x10", "1,5", "9" * 40]
FRAMES = [["--axes", "unity-to-ros"], ["--axes", "x,-z,y"], ["--axes", "bogus"], ["--pre", "euler:XYZ:deg=90,0,30"],
          ["--post", "rotvec=0.1,-0.2,0.3"], ["--pre", "quat=0,0,0,0"], ["--post", "euler:ZYX=nan,0,0"],
          ["--invert"], ["--relative-to", "Hips"], ["--relative-to", "nosuch", "--drop-reference"],
          ["--drop-reference"], ["--pre", "matrix=1,2"]]


def _pick(rng, good, p_hostile=0.15):
    return rng.choice(HOSTILE) if rng.random() < p_hostile else rng.choice(good)


def _time_name(text: bytes):
    import re

    names = set(re.split(rb"[,\t; ]+", text[:4000].replace(b"\r", b"\n")))
    names |= {n for ln in text[:4000].splitlines() for n in re.split(rb"[,\t;]+", ln.strip())}
    for tname in TIME_NAMES + ("%time", "#timestamp", "SampleTimeFine", "Frame", "loggingTime"):
        if tname.encode() in names:
            return tname
    return None


def _commands(rng, inp: Path, out: Path, text: bytes):
    """(verb, args, output path or None) for a random mix of every verb and option."""
    cmds = []
    bvh = inp.suffix == ".bvh"
    layout_in = {".tum": "tum", ".kitti": "kitti"}.get(inp.suffix)
    io_opts = []
    if rng.random() < 0.15:
        io_opts += ["--chunk-rows", _pick(rng, ["1", "7", "1024", "100000"])]
    if layout_in == "kitti" and rng.random() < 0.5:
        io_opts += ["--input-format", "kitti"]
    if rng.random() < 0.05:
        io_opts += ["--delimiter", rng.choice(["tab", ";", "whitespace", ",", "xx"])]
    if rng.random() < 0.05:
        io_opts += ["--skip-rows", _pick(rng, ["1", "3", "100"]), "--comment", rng.choice(["#", "//", "%"])]
    # convert
    conv = ["convert", inp, *io_opts]
    r = rng.random()
    if bvh and r < 0.5:
        o = out.with_suffix(".bvh")
        conv += ["-o", o] + (["--no-unwrap"] if rng.random() < 0.3 else [])
    elif r < 0.2 and not bvh:
        fmt = rng.choice(["tum", "kitti", "euroc"])
        o = out.with_name(f"out_poses.{fmt if fmt != 'euroc' else 'csv'}")  # not the input's name
        conv += ["--output-format", fmt, "-o", o]
        if fmt == "kitti":
            conv += ["--times-output", out.with_name("times.txt")]
        if rng.random() < 0.3:
            conv += ["--position", rng.choice(["x,y,z", "x.0,y.0,z.0", "tx,ty,tz", "a,b", "t,t,t"])]
        if rng.random() < 0.3:
            conv += ["--time", rng.choice(["t", "timestamp", "x", "nosuch", "secs+nsecs"])]
    else:
        o = out
        conv += ["--to", _pick(rng, SPECS, 0.05), "-o", o]
        if rng.random() < 0.2:
            conv += ["--sign", rng.choice(["keep", "positive", "continuous"])]
        if rng.random() < 0.1:
            conv += ["--strict"]
        if rng.random() < 0.1:
            conv += ["--keep-input"]
        if rng.random() < 0.1:
            conv += ["--unwrap"]
        if rng.random() < 0.15:
            conv += ["--from", rng.choice(["quat", "quat:xyzw", "matrix"]),
                     "-c", rng.choice(["qw,qx,qy,qz", "x,y,z,w", "x.1,y.1,z.1,w", "a,b,c", "qw,qw,qx,qy"])]
    if rng.random() < 0.3:
        conv += rng.choice(FRAMES)
    conv += _new_options(rng, bvh, tname=_time_name(text))
    cmds.append((conv, o))
    # resample
    tname = "time" if bvh else _time_name(text)
    if rng.random() < 0.6:
        rs = ["resample", inp, *io_opts]
        if tname and not bvh and rng.random() < 0.8:
            rs += ["--time", tname]
        k = rng.random()
        if k < 0.5:
            rs += ["--rate", _pick(rng, ["50", "10", "1", "200"])]
        elif k < 0.8:
            rs += ["--step", _pick(rng, ["0.02", "0.5", "1e-3"])]
        else:
            tf = inp.with_name("times.csv")
            tf.write_text(rng.choice(["t\n0.01\n0.02\n0.5\n", "t\n", "t\nabc\n", "#timestamp [ns]\n1403715524917143168\n",
                                      "t_ns\n10000000\n20000000\n", "0.1\n0.2\n"]))
            rs += ["--times", tf]
        if rng.random() < 0.3:
            rs += ["--method", rng.choice(["slerp", "squad"])]
        if rng.random() < 0.2:
            rs += ["--max-gap", _pick(rng, ["0.05", "1", "1e-9"])]
        if rng.random() < 0.15:
            rs += ["--by", rng.choice(["label", "nosuch", "t", "x"])]
        if rng.random() < 0.15:
            rs += rng.choice([["--sort"], ["--dedupe", "first"], ["--dedupe", "last"], ["--sort", "--dedupe", "x"]])
        if rng.random() < 0.15:
            rs += ["--start", _pick(rng, ["0", "0.1", "-5"]), "--end", _pick(rng, ["0.3", "100", "1e9"])]
        if rng.random() < 0.2:
            rs += ["--extrapolate", rng.choice(["clamp", "nan", "error"])]
        if rng.random() < 0.1:
            rs += ["--max-samples", _pick(rng, ["10", "1000"])]
        if rng.random() < 0.1:
            rs += ["--time-unit", rng.choice(["s", "ms", "us", "ns"])]
        if rng.random() < 0.2:
            rs += ["--to", _pick(rng, SPECS, 0.05)]
        ro = out.with_name("resampled" + out.suffix)
        if bvh and rng.random() < 0.5:
            ro = out.with_name("resampled.bvh")
        elif rng.random() < 0.1:
            ro = out.with_name("resampled.tum")
        if rng.random() < 0.1:
            rs += rng.choice(FRAMES)
        if rng.random() < 0.15:
            rs += rng.choice([["--angvel", "body"], ["--angacc", "world:deg"], ["--smooth", "mean:3"],
                              ["--mark"], ["--fill", "slerp"], ["--smooth", "lowpass:5"], ["--angvel", "sideways"]])
        cmds.append((rs + ["-o", ro], ro))
    if rng.random() < 0.4:
        cmds.append((["info", inp, *io_opts] + (["--json"] if rng.random() < 0.5 else []), None))
    cmds += _new_verbs(rng, inp, out, io_opts, tname)
    if rng.random() < 0.03:  # matplotlib: a few only
        po = out.with_name("plot.png")
        cmds.append((["plot", inp, *io_opts, "-o", po] + (["--time", tname] if tname and rng.random() < 0.5 else []),
                     po))
    if rng.random() < 0.02:
        cmds.append((["devices"] + (["--json"] if rng.random() < 0.5 else []), None))
    if rng.random() < 0.05:  # datasets folder mode: the input and a clean copy in a folder
        folder = inp.parent / "folder"
        folder.mkdir(exist_ok=True)
        (folder / inp.name).write_bytes(inp.read_bytes())
        verb = rng.choice(["convert", "resample"])
        extra = ["--to", rng.choice(SPECS)] if verb == "convert" else ["--rate", "20"] + (
            ["--time", tname] if tname else [])
        cmds.append(([verb, folder, "-o", inp.parent / "outdir", *extra, "-q"], inp.parent / "outdir"))
    return cmds


def _new_options(rng, bvh: bool, tname) -> list:
    """This round's options of convert (issues 24, 27, 28), hostile values among them."""
    opts = []
    if rng.random() < 0.12:
        opts += rng.choice([["--angvel", "body"], ["--angvel", "world:deg"], ["--angacc", "body"],
                            ["--angvel", "body", "--max-gap", _pick(rng, ["0.05", "-1", "x"])],
                            ["--angvel", "body", "--by", rng.choice(["label", "nosuch"])], ["--angvel", "up"]])
        if tname and rng.random() < 0.5:
            opts += ["--time", tname]
    if rng.random() < 0.12:
        opts += rng.choice([["--smooth", _pick(rng, ["mean:5", "gaussian:0.05", "lowpass:5", "lowpass:1e9",
                                                     "mean:0", "median:3"])],
                            ["--despike", _pick(rng, ["500", "-3", "x"])], ["--fill", rng.choice(["slerp", "squad"])],
                            ["--mark"], ["--tare", _pick(rng, ["0:0.1", "0:0.1:heading", "5:1", "1e9:2e9"])]])
    if bvh and rng.random() < 0.3:
        opts += rng.choice([["--global"], ["--global", "--positions"], ["--global", "--positions", "--end-sites"],
                            ["--global", "--joints", rng.choice(["Hips", "Hips,Nope"])], ["--end-sites"],
                            ["--bvh-order", rng.choice(["ZXY", "XYZ", "Hips=YXZ", "QQQ"])],
                            ["--position-unit", rng.choice(["m", "cm:mm", "furlong"])], ["--position-scale", "0"]])
    return opts


def _new_verbs(rng, inp: Path, out: Path, io_opts, tname) -> list:
    """guess, compare, mean and integrate on the mutated file (issues 24-27)."""
    cmds = []
    if rng.random() < 0.1:
        g = ["guess", str(inp), *io_opts]
        if rng.random() < 0.5:
            g += ["--gyro", rng.choice(["gx,gy,gz", "qx,qy,qz", "x,y,z", "a"])]
        cmds.append((g + (["--json"] if rng.random() < 0.5 else []), None))
    if rng.random() < 0.1:
        c = ["compare", str(inp), str(inp), *io_opts]
        c += rng.choice([[], ["--align", "world"], ["--delta", _pick(rng, ["1s", "10f", "1e9s"])],
                         ["--estimate-offset"], ["--align-positions", "se3"], ["--unit", "rad", "--json"]])
        eo = out.with_name("errors.csv") if rng.random() < 0.5 else None
        cmds.append((c + (["-o", str(eo)] if eo is not None else []), eo))
    if rng.random() < 0.08:
        mo = out.with_name("mean.csv")
        cmds.append((["mean", str(inp), *io_opts, "--to", rng.choice(["quat", "euler:ZYX:deg", "bad"]), "-o", str(mo)]
                     + (["--window", _pick(rng, ["0:1", "5:1"])] if rng.random() < 0.3 else []), mo))
    if rng.random() < 0.08:
        io = out.with_name("integrated.csv")
        cols = rng.choice(["qx,qy,qz", "x,y,z", "gx,gy,gz", "qw"])
        cmds.append((["integrate", str(inp), *io_opts, "-c", cols, "--to", "quat", "-o", str(io)]
                     + (["--method", rng.choice(["zoh", "midpoint", "rk4", "euler"])] if rng.random() < 0.5 else []),
                     io))
    return cmds


def check_contract(cmd, res, out: Path | None):
    problems = []
    if res.code not in (0, 1, 2):
        problems.append(f"exit {res.code}")
    if "Traceback" in res.err or "internal error" in res.err:
        problems.append("traceback/internal error")
    if "Warning:" in res.err:
        problems.append("a Python warning on stderr")
    folder = out is not None and out.name == "outdir"
    if res.code != 0 and res.code in (1, 2) and len(res.error_lines) != 1 and not folder:
        problems.append(f"{len(res.error_lines)} Error lines")
    if out is not None:
        if res.code == 0 or folder:  # a folder run keeps the files that worked
            try:
                if out.exists():
                    _valid_output(out)
                elif res.code == 0 and not folder:
                    problems.append("exit 0 and no output")
            except Exception as exc:  # noqa: BLE001
                problems.append(f"invalid output ({type(exc).__name__}: {exc})")
        elif out.exists():
            problems.append("output left behind after a failure")
        for d in {out.parent, *(p.parent for p in out.rglob("*"))} if out.is_dir() else {out.parent}:
            if leftovers(d):
                problems.append(f"temporary files left: {leftovers(d)}")
    return problems


def _report(path, k, counts, verbs, failures):
    """The figures so far, as JSON (ROTCLI_FUZZ_REPORT): a long run cut short still tells."""
    import json

    if path:
        with open(path, "w") as f:
            json.dump({"inputs": k, "commands": sum(counts.values()), "exit codes": counts, "per verb": verbs,
                       "failures": len(failures), "first failures": failures[:10]}, f, indent=1)


def fuzz(tmp_path, n: int, seed: int):
    """Run ``n`` mutated inputs; returns (failures, exit counts, per-verb exit counts)."""
    report = os.environ.get("ROTCLI_FUZZ_REPORT")
    rng = random.Random(seed)
    seeds = _seeds()
    failures = []
    counts = {0: 0, 1: 0, 2: 0}
    verbs: dict = {}
    for k in range(n):
        name, data = rng.choice(seeds)
        mutated, how = mutate(rng, name, data)
        case = tmp_path / f"case{k}"
        case.mkdir()
        inp = case / name
        inp.write_bytes(mutated)
        ext = ".parquet" if rng.random() < 0.25 else rng.choice([".csv", ".csv", ".tsv"])
        for cmd, out in _commands(rng, inp, case / f"out{ext}", mutated):
            res = run_cli(*cmd)
            counts[res.code] = counts.get(res.code, 0) + 1
            v = verbs.setdefault(cmd[0] + (" folder" if out is not None and out.name == "outdir" else ""), {})
            v[res.code] = v.get(res.code, 0) + 1
            problems = check_contract(cmd, res, out)
            if problems:
                failures.append(f"{inp} ({'+'.join(how)}): rotcli {' '.join(map(str, cmd[:1] + cmd[2:]))}: "
                                f"{'; '.join(problems)}; stderr: {res.err[-300:]!r}")
        if not failures:
            shutil.rmtree(case)
        if k % 50 == 49:
            _report(report, k + 1, counts, verbs, failures)
    _report(report, n, counts, verbs, failures)
    return failures, counts, verbs


def test_fuzz_cli_contract(tmp_path):
    failures, counts, verbs = fuzz(tmp_path, N, SEED)
    print(f"fuzz: {N} inputs, seed {SEED}, exit codes {counts}, per verb {verbs}")
    assert not failures, f"{len(failures)} contract failures:\n" + "\n".join(failures[:20])
    # the fuzzer must reach both outcomes, or it tests nothing
    assert counts.get(0, 0) > N // 20 and counts.get(1, 0) > N // 20, counts
    assert {"convert", "resample", "info"} <= set(verbs), verbs


@pytest.mark.slow
def test_fuzz_cli_10000(tmp_path):
    """The opt-in long run (docs/bad_input.md has its figures)."""
    n = int(os.environ.get("ROTCLI_FUZZ_LONG_N", "10000"))
    failures, counts, verbs = fuzz(tmp_path, n, int(os.environ.get("ROTCLI_FUZZ_SEED", "30")))
    print(f"fuzz: {n} inputs, exit codes {counts}, commands {sum(counts.values())}, per verb {verbs}, "
          f"failures {len(failures)}")
    assert not failures, f"{len(failures)} contract failures:\n" + "\n".join(failures[:40])
