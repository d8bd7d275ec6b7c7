"""Many inputs to an output folder, in-process and on spawned local workers (rotcli.datasets)."""

from __future__ import annotations

import os
import subprocess
import sys

import pyarrow as pa
import pyarrow.csv as pcsv
import pyarrow.parquet as pq
import pytest

from clirun import ROOT, run, run_process
from datasets_util import HEADER, archive, split_tracks, track_rows, write_csv

CONVERT = ["--to", "euler:ZYX:deg", "-q"]
RESAMPLE = ["--time", "t", "--rate", "50", "--method", "slerp", "-q"]


def files_below(root):
    return sorted(os.path.relpath(os.path.join(d, f), root) for d, _, fs in os.walk(root) for f in fs)


def same_as_single(tmp_path, src_root, out_root, extra, n, verb="convert"):
    """The ``n`` files below ``out_root`` each byte for byte the single-file command's output
    of the input at the same path below ``src_root``."""
    names = files_below(out_root)
    assert len(names) == n, names
    for rel in names:
        want = single(tmp_path, verb, src_root / rel, "x" + os.path.splitext(rel)[1], extra)
        assert (out_root / rel).read_bytes() == want, rel


def single(tmp_path, verb, src, name, extra):
    out = tmp_path / "single" / name
    out.parent.mkdir(exist_ok=True)
    if out.exists():
        out.unlink()
    r = run([verb, src, "-o", out, *extra])
    assert r.code == 0, r.err
    return out.read_bytes()


def test_folder_is_mirrored_and_every_file_is_byte_identical_to_the_single_file_command(tmp_path):
    srcs = archive(tmp_path / "in", n_files=3)
    r = run(["convert", tmp_path / "in", "-o", tmp_path / "out", *CONVERT])
    assert r.code == 0, r.err
    assert files_below(tmp_path / "out") == ["sub/take_01.csv", "take_00.csv", "take_02.csv"]
    for s in srcs:
        rel = os.path.relpath(s, tmp_path / "in")
        assert (tmp_path / "out" / rel).read_bytes() == single(tmp_path, "convert", s, "x.csv", CONVERT)


def test_glob_several_files_output_format_and_resample(tmp_path):
    archive(tmp_path / "in", n_files=3)
    # a quoted glob: paths below its wildcard-free folders; --output-format renames the extension
    r = run(["convert", str(tmp_path / "in" / "**" / "*.csv"), "-o", tmp_path / "pq", "--output-format",
             "parquet", *CONVERT])
    assert r.code == 0, r.err
    assert files_below(tmp_path / "pq") == ["sub/take_01.parquet", "take_00.parquet", "take_02.parquet"]
    want = single(tmp_path, "convert", tmp_path / "in" / "sub" / "take_01.csv", "x.parquet", CONVERT)
    assert (tmp_path / "pq" / "sub" / "take_01.parquet").read_bytes() == want
    # several files name by name: each file's name; resample per file
    a, b = tmp_path / "in" / "take_00.csv", tmp_path / "in" / "sub" / "take_01.csv"
    r = run(["resample", a, b, "-o", tmp_path / "rs", *RESAMPLE])
    assert r.code == 0, r.err
    assert files_below(tmp_path / "rs") == ["take_00.csv", "take_01.csv"]
    assert (tmp_path / "rs" / "take_01.csv").read_bytes() == single(tmp_path, "resample", b, "r.csv", RESAMPLE)


def test_one_file_into_an_output_folder(tmp_path):
    src = archive(tmp_path / "in", n_files=1)[0]
    (tmp_path / "out").mkdir()
    r = run(["convert", src, "-o", tmp_path / "out", *CONVERT])
    assert r.code == 0, r.err
    assert (tmp_path / "out" / "take_00.csv").read_bytes() == single(tmp_path, "convert", src, "x.csv", CONVERT)


def test_usage_errors(tmp_path):
    srcs = archive(tmp_path / "in", n_files=2)
    r = run(["convert", *srcs, *CONVERT])
    assert r.code == 2 and r.error_lines and "-o OUTDIR" in r.error_lines[0]
    r = run(["convert", str(tmp_path / "nothing*.csv"), "-o", tmp_path / "o", *CONVERT])
    assert r.code == 2 and "no file matches" in r.err
    write_csv(tmp_path / "dup" / "take_00.csv", HEADER, track_rows(5, 0))
    r = run(["convert", srcs[0], tmp_path / "dup" / "take_00.csv", "-o", tmp_path / "o", *CONVERT])
    assert r.code == 2 and "would both be written" in r.err
    r = run(["convert", tmp_path / "in", "-o", tmp_path / "o", *CONVERT])
    assert r.code == 0
    r = run(["convert", tmp_path / "in", "-o", tmp_path / "o", *CONVERT])
    assert r.code == 2 and "exists" in r.err and "--overwrite" in r.err
    assert run(["convert", tmp_path / "in", "-o", tmp_path / "o", "--overwrite", *CONVERT]).code == 0


def test_a_bad_file_is_one_line_and_the_others_are_written(tmp_path):
    srcs = archive(tmp_path / "in", n_files=3)
    bad = write_csv(tmp_path / "in" / "bad.csv", ["a", "b"], [["1", "2"]])
    trunc = tmp_path / "in" / "sub" / "cut.csv.gz"
    trunc.write_bytes(b"\x1f\x8b\x08\x00\x00\x00")
    r = run(["convert", tmp_path / "in", "-o", tmp_path / "out", *CONVERT])
    assert r.code == 1
    lines = r.error_lines
    assert len(lines) == 3, r.err
    assert lines[0].startswith(f"Error: {bad}:") and lines[1].startswith(f"Error: {trunc}")
    assert lines[-1] == f"Error: 2 of 5 files failed: {bad}, {trunc}"
    assert files_below(tmp_path / "out") == ["sub/take_01.csv", "take_00.csv", "take_02.csv"]
    same_as_single(tmp_path, tmp_path / "in", tmp_path / "out", CONVERT, 3)  # the good files, whole
    # --fail-fast: stops at the first failure (in input order, in-process)
    r = run(["convert", tmp_path / "in", "-o", tmp_path / "ff", "--fail-fast", *CONVERT])
    assert r.code == 1 and "--fail-fast" in r.error_lines[-1]
    assert files_below(tmp_path / "ff") == []  # bad.csv sorts first
    assert srcs


def test_hive_partitioned_parquet_keeps_its_partitioning(tmp_path):
    for site in ("A", "B"):
        for day in (1, 2):
            t = pcsv.read_csv(write_csv(tmp_path / "csv" / f"{site}{day}.csv", HEADER, track_rows(50, day)))
            d = tmp_path / "ds" / f"site={site}" / f"day={day}"
            d.mkdir(parents=True)
            pq.write_table(t, d / "part-0.parquet")
    (tmp_path / "ds" / "_SUCCESS").write_text("")
    r = run(["convert", tmp_path / "ds", "-o", tmp_path / "out", "--to", "matrix", "-q"])
    assert r.code == 0, r.err
    assert files_below(tmp_path / "out") == [f"site={s}/day={d}/part-0.parquet" for s in "AB" for d in (1, 2)]
    back = pq.read_table(tmp_path / "out")  # pyarrow reads it back as one hive dataset
    assert back.num_rows == 200 and {"site", "day", "r11", "r33"} <= set(back.column_names)
    src = tmp_path / "ds" / "site=B" / "day=2" / "part-0.parquet"
    assert (tmp_path / "out" / "site=B" / "day=2" / "part-0.parquet").read_bytes() == single(
        tmp_path, "convert", src, "x.parquet", ["--to", "matrix", "-q"])


def _reference_by(tmp_path, all_rows, header, extra):
    ref_csv = write_csv(tmp_path / "all.csv", header, all_rows)
    r = run(["resample", ref_csv, "--by", "subject,trial", "-o", tmp_path / "ref.parquet", *extra])
    assert r.code == 0, r.err
    return pq.read_table(tmp_path / "ref.parquet")


def check_by_output(tmp_path, out, all_rows, extra):
    ref = _reference_by(tmp_path, all_rows, ["t", "trial"] + HEADER[1:] + ["subject"], extra)
    parts = files_below(out)
    assert parts == [f"subject={s}/trial={t}/part-0.parquet" for s in ("S1", "S2") for t in (1, 2)]
    total = 0
    for p in parts:
        s = p.split("/")[0].split("=")[1]
        t = int(p.split("/")[1].split("=")[1])
        got = pq.read_table(out / p)
        mask = [a == s and b == t for a, b in zip(ref.column("subject").to_pylist(), ref.column("trial").to_pylist())]
        want = ref.filter(pa.array(mask)).drop_columns(["subject", "trial"])
        assert got.equals(want), p
        check_slerp(got, [r for r in all_rows if r[-1] == s and r[1] == str(t)], extra)
        total += got.num_rows
    assert total == ref.num_rows


def check_slerp(got, rows, extra):
    """One track's output against scipy's Slerp of its rows (t, trial, frame, qw..qz, ...) on the
    grid from its first time every 1/rate (--rate R --method slerp in ``extra``)."""
    import numpy as np
    from scipy.spatial.transform import Rotation, Slerp

    assert extra[extra.index("--method") + 1] == "slerp"
    step = 1 / float(extra[extra.index("--rate") + 1])
    rows = sorted(rows, key=lambda r: float(r[0]))
    tk = np.array([float(r[0]) for r in rows])
    keys = Rotation.from_quat(np.array([[float(v) for v in r[3:7]] for r in rows]), scalar_first=True)
    n = int(np.floor((tk[-1] - tk[0]) / step + 1e-9)) + 1
    tt = tk[0] + np.arange(n) * step
    assert got.num_rows == n
    assert np.abs(got.column("t").to_numpy() - tt).max() < 1e-12
    q = np.column_stack([got.column(c).to_numpy() for c in ("qw", "qx", "qy", "qz")])
    err = (Rotation.from_quat(q, scalar_first=True).inv() * Slerp(tk, keys)(tt)).magnitude()
    assert err.max() < 1e-12


def test_resample_by_gathers_tracks_split_across_files_and_partitions(tmp_path):
    _, all_rows = split_tracks(tmp_path / "ds")
    out = tmp_path / "out"
    r = run(["resample", tmp_path / "ds", "--by", "subject,trial", "-o", out, *RESAMPLE])
    assert r.code == 0, r.err
    check_by_output(tmp_path, out, all_rows, RESAMPLE)
    assert not [f for f in os.listdir(out) if f.startswith(".")]  # the scratch folder is gone
    # a bad track (a time given twice, in a third file) is reported, the others written
    write_csv(tmp_path / "ds" / "subject=S2" / "part-2.csv", ["t", "trial"] + HEADER[1:],
              [[repr(float(all_rows[-1][0])), "2", "0", "1", "0", "0", "0"]])
    r = run(["resample", tmp_path / "ds", "--by", "subject,trial", "-o", tmp_path / "o2", *RESAMPLE])
    assert r.code == 1, r.err
    assert len(r.error_lines) == 2 and "track subject='S2', trial='2'" in r.error_lines[0], r.err
    assert r.error_lines[1].startswith("Error: 1 of 4 tracks failed: ")
    assert files_below(tmp_path / "o2") == [f"subject={s}/trial={t}/part-0.parquet"
                                            for s, t in (("S1", 1), ("S1", 2), ("S2", 1))]
    for s, t in (("S1", 1), ("S1", 2), ("S2", 1)):  # the good tracks: whole and right
        got = pq.read_table(tmp_path / "o2" / f"subject={s}" / f"trial={t}" / "part-0.parquet")
        assert got.equals(pq.read_table(out / f"subject={s}" / f"trial={t}" / "part-0.parquet"))
        check_slerp(got, [r for r in all_rows if r[-1] == s and r[1] == str(t)], RESAMPLE)


def test_dask_is_not_imported_with_one_job(tmp_path):
    archive(tmp_path / "in", n_files=2)
    code = (
        "import sys; from rotcli.cli.main import main\n"
        "try:\n"
        f"    main(['convert', {str(tmp_path / 'in')!r}, '-o', {str(tmp_path / 'out')!r}, '--to', 'rotvec', '-q'])\n"
        "except SystemExit as e:\n"
        "    assert e.code == 0, e.code\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed')]\n"
        "assert not bad, bad\n"
        "print('ok')\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert p.stdout.strip() == "ok", p.stderr
    same_as_single(tmp_path, tmp_path / "in", tmp_path / "out", ["--to", "rotvec", "-q"], 2)


def test_without_dask_scheduler_says_what_to_install(tmp_path):
    archive(tmp_path / "in", n_files=2)
    block = tmp_path / "block"
    block.mkdir()
    (block / "distributed.py").write_text("raise ImportError('blocked for the test')\n")
    env = {"PYTHONPATH": str(block)}
    r = run_process(["convert", tmp_path / "in", "-o", tmp_path / "out", "--to", "rotvec",
                     "--scheduler", "tcp://127.0.0.1:8786"], env=env)
    assert r.code == 2 and r.error_lines == [
        'Error: --scheduler needs dask.distributed, which is not installed: pip install "rotcli[dask]" '
        '(dask and distributed)'], r.err
    # --jobs without Dask: local worker processes (issue 29: forked from a preloaded forkserver)
    r = run_process(["convert", tmp_path / "in", "-o", tmp_path / "out", "--to", "rotvec", "--jobs", "2"], env=env)
    assert r.code == 0 and "(worker processes (forkserver, preloaded))" in r.err, r.err
    same_as_single(tmp_path, tmp_path / "in", tmp_path / "out", ["--to", "rotvec", "-q"], 2)


def test_unreachable_scheduler_is_one_line_and_quick(tmp_path):
    import time

    archive(tmp_path / "in", n_files=1)
    t0 = time.monotonic()
    r = run_process(["convert", tmp_path / "in", "-o", tmp_path / "out", "--to", "rotvec"],
                    env={"ROTCLI_SCHEDULER": "tcp://127.0.0.1:9", "ROTCLI_CONNECT_TIMEOUT": "2"})
    assert time.monotonic() - t0 < 30
    assert r.code == 1 and len(r.err.strip().splitlines()) == 1, r.err
    assert r.err.startswith("Error: --scheduler tcp://127.0.0.1:9: cannot reach the Dask scheduler")
    assert not os.path.exists(tmp_path / "out")


# The crash tests: files of CRASH_ROWS rows in chunks of CRASH_CHUNK (the CLI's floor), so that a
# worker dies with 1,024 of 2,500 rows written (test_the_crash_hook_dies_half_way_through_a_file).
CRASH_ROWS, CRASH_CHUNK = 2500, 1024
CRASH_EXTRA = ["--to", "euler:ZYX:deg", "--chunk-rows", str(CRASH_CHUNK), "-q"]


def test_the_crash_hook_dies_half_way_through_a_file(tmp_path, monkeypatch):
    """The worker the crash tests kill dies with the first 1,024 of 2,500 rows in its temporary
    file (half-written, not whole and not yet renamed), and that file is removed.
    Planted bug caught: the crash tests' 300-row files in chunks raised to 1,024 (one chunk)."""
    from hooks import rotcli_crash_hook as hook
    from rotcli.datasets import jobs
    from rotcli.io import writer

    write_csv(tmp_path / "in" / "dies_always.csv", HEADER, track_rows(CRASH_ROWS, 1))
    out = tmp_path / "out"
    seen = {}

    class Died(BaseException):
        pass

    def exit_here(code):  # instead of os._exit: what the dying worker leaves at that moment
        seen.update(code=code, files={e: (out / e).read_bytes() for e in os.listdir(out)})
        raise Died("worker died")

    monkeypatch.setattr(writer.TableSink, "write", writer.TableSink.write)  # the hook replaces it
    monkeypatch.setattr(hook, "_in_a_worker", lambda: True)  # the hook lives in tests/hooks (issue 23)
    monkeypatch.setattr(jobs, "call_verb", hook.wrapped(jobs.call_verb))
    monkeypatch.setattr(hook.os, "_exit", exit_here)
    monkeypatch.setenv("ROTCLI_TEST_CRASH", "dies_always")
    r = run(["convert", tmp_path / "in", "-o", out, *CRASH_EXTRA])
    assert r.code == 1 and "worker died" in r.err, r.err
    assert seen["code"] == 70 and len(seen["files"]) == 1, seen.get("files", {}).keys()
    (name, part), = seen["files"].items()
    assert name.startswith(".dies_always.csv.") and name.endswith(".tmp")
    monkeypatch.undo()
    whole = single(tmp_path, "convert", tmp_path / "in" / "dies_always.csv", "x.csv", CRASH_EXTRA)
    lines = whole.splitlines(keepends=True)
    assert len(lines) == 1 + CRASH_ROWS
    assert part == b"".join(lines[:1 + CRASH_CHUNK])  # the header and the first chunk, no more
    assert files_below(out) == []


@pytest.mark.parametrize("workers", ["processes"])
def test_spawned_workers_same_bytes_and_a_dying_worker_leaves_nothing_half_written(tmp_path, workers):
    srcs = archive(tmp_path / "in", n_files=4, rows=CRASH_ROWS)
    os.rename(srcs[1], tmp_path / "in" / "sub" / "dies_once.csv")
    os.rename(srcs[2], tmp_path / "in" / "dies_always.csv")
    (tmp_path / "marks").mkdir()
    env = {"ROTCLI_LOCAL_WORKERS": workers,
           "ROTCLI_TEST_CRASH": f"dies_always,dies_once@{tmp_path / 'marks'}"}
    extra = CRASH_EXTRA
    r = run_process(["convert", tmp_path / "in", "-o", tmp_path / "out", "--jobs", "2", *extra], env=env)
    assert r.code == 1, r.err
    assert r.error_lines[0].startswith(f"Error: {tmp_path / 'in' / 'dies_always.csv'}: a worker process died")
    assert r.error_lines[-1] == f"Error: 1 of 4 files failed: {tmp_path / 'in' / 'dies_always.csv'}"
    # retried once on a fresh process and then whole; no temporary file left behind
    assert files_below(tmp_path / "out") == ["sub/dies_once.csv", "sub/take_03.csv", "take_00.csv"]
    assert os.listdir(tmp_path / "marks") == ["dies_once.csv.crashed"]
    for rel in ("sub/dies_once.csv", "sub/take_03.csv"):
        assert (tmp_path / "out" / rel).read_bytes() == single(tmp_path, "convert", tmp_path / "in" / rel,
                                                               "x.csv", extra)


def test_progress_shows_files_and_rows_out_of_the_total(tmp_path):
    import io

    from rotcli.datasets.inputs import expand_inputs
    from rotcli.datasets.progress import FilesProgress

    archive(tmp_path / "in", n_files=3, rows=200)
    pq.write_table(pcsv.read_csv(tmp_path / "in" / "take_00.csv"), tmp_path / "in" / "take_09.parquet")

    class Tty(io.StringIO):
        def isatty(self):
            return True

    stream = Tty()
    bar = FilesProgress(None, "convert", expand_inputs([tmp_path / "in"]), stream=stream, delay=0)
    bar._thread.join(timeout=30)
    bar.done(0)
    bar.done(3, ok=False)
    assert stream.getvalue().endswith("rotcli convert: 2/4 files, 1 failed, ~400/~800 rows, 0 s")
    bar.close()
    assert stream.getvalue().endswith("\r\x1b[K")
    assert FilesProgress(None, "convert", [], stream=io.StringIO()).enabled is False  # not a terminal


def test_a_worker_keeps_one_opencl_context_for_all_its_files(tmp_path):
    from rotcli.engine import context
    from rotcli.engine.device import list_devices

    if not list_devices():
        pytest.skip("no OpenCL device on this machine")
    archive(tmp_path / "a", n_files=1)
    archive(tmp_path / "b", n_files=3)
    assert run(["convert", tmp_path / "a", "-o", tmp_path / "oa", *CONVERT]).code == 0
    before = {k: id(v) for k, v in context._contexts.items()}
    assert before
    assert run(["convert", tmp_path / "b", "-o", tmp_path / "ob", *CONVERT]).code == 0
    assert {k: id(v) for k, v in context._contexts.items()} == before
    same_as_single(tmp_path, tmp_path / "b", tmp_path / "ob", CONVERT, 3)


def test_bvh_files_stay_bvh_or_follow_output_format(tmp_path):
    pattern = os.path.join(ROOT, "tests", "data", "*.bvh")
    r = run(["convert", pattern, "-o", tmp_path / "out", "-q"])
    assert r.code == 0, r.err
    names = files_below(tmp_path / "out")
    assert names == ["bvh_mixamo_20tab_test_freebvh.bvh", "bvh_mocapbank_20tab_test.bvh"]
    src = os.path.join(ROOT, "tests", "data", names[1])
    assert (tmp_path / "out" / names[1]).read_bytes() == single(tmp_path, "convert", src, "x.bvh", ["-q"])
    r = run(["convert", pattern, "-o", tmp_path / "csv", "--output-format", "csv", "--to", "quat", "-q"])
    assert r.code == 0, r.err
    assert files_below(tmp_path / "csv") == [n[:-4] + ".csv" for n in names]
    for n in names:
        want = single(tmp_path, "convert", os.path.join(ROOT, "tests", "data", n), "x.csv", ["--to", "quat", "-q"])
        assert (tmp_path / "csv" / (n[:-4] + ".csv")).read_bytes() == want, n


def test_output_format_keeps_a_gz_and_the_files_are_gzip(tmp_path):
    """a.tsv.gz with --output-format csv is a.csv.gz (gzip), b.csv is b.tsv, parquet has no .gz.
    Planted bug caught: the '.gz' dropped in rotcli/datasets/inputs.output_name (a.tsv.gz -> a.csv)."""
    import gzip

    rows = track_rows(1200, 3)
    a = tmp_path / "in" / "a.tsv.gz"
    a.parent.mkdir()
    a.write_bytes(gzip.compress(("\t".join(HEADER) + "\n" + "".join("\t".join(r) + "\n" for r in rows)).encode()))
    b = write_csv(tmp_path / "in" / "sub" / "b.csv", HEADER, rows)
    for fmt, names in (("csv", ["a.csv.gz", "sub/b.csv"]), ("tsv", ["a.tsv.gz", "sub/b.tsv"]),
                       ("parquet", ["a.parquet", "sub/b.parquet"])):
        out = tmp_path / fmt
        r = run(["convert", tmp_path / "in", "-o", out, "--output-format", fmt, *CONVERT])
        assert r.code == 0, r.err
        assert files_below(out) == names, fmt
        ext = names[0].split(".", 1)[1].removesuffix(".gz")
        data = (out / names[0]).read_bytes()
        if names[0].endswith(".gz"):
            assert data[:2] == b"\x1f\x8b", fmt  # gzip, as its name says
            data = gzip.decompress(data)
        assert data == single(tmp_path, "convert", a, "x." + ext, CONVERT), fmt
        assert (out / names[1]).read_bytes() == single(tmp_path, "convert", b, "x." + ext, CONVERT), fmt
