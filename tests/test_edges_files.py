"""Issue 12, files: inputs and outputs that are not regular files.

Inputs (/dev/stdin, a FIFO, process substitution, /proc/self/fd/N) are opened once and
never sought, so every row arrives; outputs that are not regular files (/dev/null, a FIFO,
/dev/stdout and links to it) are written into and never replaced; a link to a regular file
replaces the file it points to, only with --overwrite; a dangling link is refused; long
output names work or give a clear error.  Real processes (bash -c), real files read back
with the csv module and pyarrow."""

from __future__ import annotations

import csv
import io
import os
import shutil
import stat
import subprocess
import sys
import threading

import numpy as np
import pyarrow.parquet as pq
import pytest

from test_hostile_cli import assert_clean_error, leftovers, run_cli

from rotcli.io.atomic import classify

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROTCLI = f"{sys.executable} -m rotcli"
N = 30_000  # 2.7 MB: three of the reader's 1 MiB blocks (rotcli/io/streams.py BLOCK), ten of its first sample
ARGS = "--from quat -c qw,qx,qy,qz --to quat:xyzw --device numpy -q"
ARGV = ARGS.split()

pytestmark = pytest.mark.skipif(not shutil.which("bash") or not hasattr(os, "mkfifo"),
                                reason="needs bash and FIFOs")


def make_csv(path, n):
    """An n-row CSV (t = row number, unit quaternions)."""
    rng = np.random.default_rng(12)
    q = rng.standard_normal((n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    with open(path, "w") as fh:
        fh.write("t,qw,qx,qy,qz\n")
        np.savetxt(fh, np.column_stack([np.arange(n), q]), delimiter=",", fmt=["%d"] + ["%.17g"] * 4)
    return path, q


@pytest.fixture(scope="module")
def big(tmp_path_factory):
    return make_csv(tmp_path_factory.mktemp("edges_in") / "big.csv", N)


@pytest.fixture(scope="module")
def medium(tmp_path_factory):
    """10,000 rows (900 kB): more than the reader's first sample of 256 kB."""
    return make_csv(tmp_path_factory.mktemp("edges_in") / "medium.csv", 10_000)


def bash(script: str, timeout: float = 120, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", "-c", script], capture_output=True, timeout=timeout, cwd=ROOT, **kw)


def check_all_rows(out: bytes, q) -> None:
    rows = list(csv.reader(io.StringIO(out.decode())))
    assert rows[0] == ["t", "qx", "qy", "qz", "qw"]
    got = np.array(rows[1:], dtype=float)
    n = len(q)
    assert len(got) == n, f"{n - len(got)} rows went missing"
    assert np.array_equal(got[:, 0], np.arange(n))
    assert np.abs(got[:, 1:] - q[:, [1, 2, 3, 0]]).max() < 1e-15


# -- inputs ----------------------------------------------------------------------------------
def test_every_row_arrives_through_dev_stdin_a_fifo_and_process_substitution(big, tmp_path):
    src, q = big
    fifo = tmp_path / "in.fifo"
    os.mkfifo(fifo)
    cases = {
        "/dev/stdin": f"cat {src} | {ROTCLI} convert /dev/stdin {ARGS}",
        "process substitution": f"{ROTCLI} convert <(cat {src}) {ARGS}",
        "FIFO": f"cat {src} > {fifo} & {ROTCLI} convert {fifo} {ARGS}; s=$?; wait; exit $s",
    }
    for what, script in cases.items():
        p = bash(script, timeout=60)
        assert p.returncode == 0, (what, p.stderr.decode())
        check_all_rows(p.stdout, q)


def test_parquet_gzip_and_proc_fd_through_pipes(medium, tmp_path):
    src, q = medium
    p = bash(f"exec 7< <(cat {src}); {ROTCLI} convert /proc/self/fd/7 {ARGS}", timeout=60)
    assert p.returncode == 0, p.stderr.decode()
    check_all_rows(p.stdout, q)
    pq_path = tmp_path / "big.parquet"
    p = bash(f"{ROTCLI} convert {src} -o {pq_path} --from quat -c qw,qx,qy,qz --to quat --device numpy -q")
    assert p.returncode == 0, p.stderr.decode()
    gz = tmp_path / "big.csv.gz"
    bash(f"gzip -c {src} > {gz}")
    for name, data, extra in (("named.parquet", pq_path, ""), ("noext", pq_path, ""),
                              ("named.csv.gz", gz, "")):
        fifo = tmp_path / name
        os.mkfifo(fifo)
        p = bash(f"cat {data} > {fifo} & {ROTCLI} convert {fifo} {extra} --from quat -c qw,qx,qy,qz "
                 f"--to quat:xyzw --device numpy -q; s=$?; wait; exit $s", timeout=60)
        assert p.returncode == 0, (name, p.stderr.decode())
        check_all_rows(p.stdout, q)
    # info reads a Parquet pipe too (whole, once)
    p = bash(f"cat {pq_path} | {ROTCLI} info /dev/stdin")
    assert p.returncode == 0 and f"rows: {len(q)}" in p.stdout.decode(), p.stderr.decode()


def test_gzip_on_stdin_says_how_to_feed_it():
    """Gzip data on stdin cannot be 'named .gz': the message says what works instead."""
    import gzip

    data = gzip.compress(b"t,qw,qx,qy,qz\n0,1,0,0,0\n")
    for verb in (["convert", "-", "--to", "matrix"], ["info", "-"], ["resample", "-", "--rate", "10"]):
        r = run_cli(*verb, stdin=data)
        assert_clean_error(r, 1, "<stdin>", "gzip-compressed", "zcat")
        assert "name it .gz" not in r.err


# -- outputs ---------------------------------------------------------------------------------
@pytest.fixture
def small(tmp_path):
    path = tmp_path / "in.csv"
    path.write_text("t,qw,qx,qy,qz\n0,1,0,0,0\n1,0,1,0,0\n2,0.5,0.5,0.5,0.5\n")
    return path


SMALL_OUT = ["t,qx,qy,qz,qw", "0,0,0,0,1", "1,1,0,0,0", "2,0.5,0.5,0.5,0.5"]


def test_dev_null_is_written_into_and_never_replaced(small, tmp_path):
    # first without running rotcli: a regression here must not get to replace /dev/null
    assert classify("/dev/null").kind == "special"
    before = os.stat("/dev/null")
    for extra in ([], ["--overwrite"]):
        res = run_cli("convert", small, *ARGV, "-o", "/dev/null", *extra)
        assert res.code == 0 and res.out == b"" and res.err == "", res.err
        after = os.stat("/dev/null")
        assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev and after.st_ino == before.st_ino
    assert not [n for n in os.listdir("/dev") if n.startswith(".null.")]


def test_a_fifo_output_is_written_into(small, tmp_path):
    fifo = tmp_path / "out.fifo"
    os.mkfifo(fifo)
    for fmt in ("csv", "parquet"):
        got = {}
        reader = threading.Thread(target=lambda: got.setdefault("data", fifo.read_bytes()))
        reader.start()
        res = run_cli("convert", small, *ARGV, "-o", fifo, "--output-format", fmt)
        reader.join(60)
        assert res.code == 0, res.err
        assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
        if fmt == "csv":
            assert got["data"].decode().splitlines() == SMALL_OUT
        else:
            t = pq.read_table(io.BytesIO(got["data"]))
            assert t.column_names == ["t", "qx", "qy", "qz", "qw"] and t.column("qw").to_pylist() == [1, 0, .5]
    assert leftovers(tmp_path) == []


def test_dev_stdout_and_links_to_it_write_into_stdout(small, tmp_path):
    link = tmp_path / "to_stdout"
    link.symlink_to("/dev/stdout")
    targets = ("/dev/stdout", str(link), "/dev/fd/1", "/proc/self/fd/1")
    p = bash("; ".join(f"{ROTCLI} convert {small} {ARGS} -o {t} || exit 9" for t in targets))
    assert p.returncode == 0, p.stderr.decode()
    assert p.stdout.decode().splitlines() == SMALL_OUT * len(targets)
    assert os.readlink(link) == "/dev/stdout"
    # stdout appending to a file (>>): the table follows what was there
    log = tmp_path / "log.txt"
    log.write_text("earlier line\n")
    p = bash(f"{ROTCLI} convert {small} {ARGS} -o {link} >> {log}")
    assert p.returncode == 0, p.stderr.decode()
    assert log.read_text().splitlines() == ["earlier line"] + SMALL_OUT
    assert os.path.islink(link) and leftovers(tmp_path) == []


def test_a_link_to_a_regular_file_replaces_its_target_only_with_overwrite(small, tmp_path):
    real_dir, link_dir = tmp_path / "real", tmp_path / "links"
    real_dir.mkdir()
    link_dir.mkdir()
    target = real_dir / "out.csv"
    target.write_text("precious\n")
    link = link_dir / "out.csv"
    link.symlink_to(os.path.relpath(target, link_dir))
    assert_clean_error(run_cli("convert", small, *ARGV, "-o", link), 2, "exists", "--overwrite")
    assert target.read_text() == "precious\n"
    res = run_cli("convert", small, *ARGV, "-o", link, "--overwrite")
    assert res.code == 0, res.err
    assert os.path.islink(link) and os.readlink(link) == os.path.relpath(target, link_dir)
    assert target.read_text().splitlines() == SMALL_OUT
    assert leftovers(real_dir) == [] and leftovers(link_dir) == []


def test_a_dangling_link_is_refused(small, tmp_path):
    link = tmp_path / "out.csv"
    link.symlink_to("missing/nothere.csv")
    for extra in ([], ["--overwrite"]):
        res = run_cli("convert", small, *ARGV, "-o", link, *extra)
        assert_clean_error(res, 2, "symbolic link", "does not exist")
        assert os.readlink(link) == "missing/nothere.csv"
    assert sorted(os.listdir(tmp_path)) == ["in.csv", "out.csv"]


def test_long_output_names(small, tmp_path):
    for name in ("a" * 250 + ".csv", "é" * 125 + ".csv"):  # 254 bytes: the temporary name is shortened
        res = run_cli("convert", small, *ARGV, "-o", tmp_path / name)
        assert res.code == 0, res.err
        assert (tmp_path / name).read_text().splitlines() == SMALL_OUT
    assert_clean_error(run_cli("convert", small, *ARGV, "-o", tmp_path / ("b" * 300 + ".csv")), 1,
                       "file name is too long")
    assert leftovers(tmp_path) == [] and not [n for n in os.listdir(tmp_path) if n.startswith("b")]


def test_classify_names_what_a_path_is(tmp_path):
    reg = tmp_path / "f.csv"
    reg.write_text("x")
    (tmp_path / "l1").symlink_to("f.csv")
    (tmp_path / "l2").symlink_to("l1")
    (tmp_path / "loop").symlink_to("loop")
    os.mkfifo(tmp_path / "p")
    assert classify(str(tmp_path / "new.csv")).kind == "new"
    assert (classify(str(tmp_path / "l2")).kind, classify(str(tmp_path / "l2")).path) == ("regular", str(reg))
    assert classify(str(tmp_path / "p")).kind == "special"
    # '..' in a link inside a linked folder counts from the real folder
    (tmp_path / "d" / "real").mkdir(parents=True)
    (tmp_path / "d" / "t.csv").write_text("x")
    (tmp_path / "dlink").symlink_to("d/real")
    (tmp_path / "d" / "real" / "l.csv").symlink_to("../t.csv")
    assert classify(str(tmp_path / "dlink" / "l.csv")).path == str(tmp_path / "d" / "t.csv")
    assert classify(str(tmp_path)).kind == "directory"
    assert classify("/dev/stdout").fd == 1 and classify("/dev/fd/2").fd == 2
    from rotcli.errors import RotcliError

    with pytest.raises(RotcliError, match="too many levels"):
        classify(str(tmp_path / "loop"))


def test_parquet_to_dev_stdout_on_a_terminal_is_refused(small):
    import pty

    main, term = pty.openpty()
    try:
        p = subprocess.run([sys.executable, "-m", "rotcli", "convert", str(small), *ARGV, "-o", "/dev/stdout",
                            "--output-format", "parquet"], stdout=term, stderr=subprocess.PIPE, timeout=60,
                           cwd=ROOT)
    finally:
        os.close(term)
        os.close(main)
    err = p.stderr.decode()
    assert p.returncode == 2 and err.splitlines()[-1].startswith("Error: refusing to write Parquet"), err
