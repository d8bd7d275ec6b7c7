"""Issue 12, the process: SIGTERM and SIGHUP, closed standard streams, damaged or unusable
kernel caches.  Real processes; the caches are real PoCL and rotcli entries, damaged the way
a full disk or a killed copy leaves them."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import seed_width_verdicts
from test_hostile_cli import leftovers

from rotcli.conversion.arrays import Converter
from rotcli.engine import cachedir
from rotcli.engine import context as context_mod
from rotcli.engine import program as program_mod
from rotcli.specs import parse_spec
from rotcli.engine.device import prepare_environment

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROTCLI = f"{sys.executable} -m rotcli"
SMALL = "t,qw,qx,qy,qz\n0,1,0,0,0\n1,0,1,0,0\n2,0.5,0.5,0.5,0.5\n"
NUMPY = "--from quat -c qw,qx,qy,qz --to quat:xyzw --device numpy -q"
WANT = ["t,qx,qy,qz,qw", "0,0,0,0,1", "1,1,0,0,0", "2,0.5,0.5,0.5,0.5"]
# an OpenCL conversion (its kernel is built or loaded from the cache)
CL = "--from quat -c qw,qx,qy,qz --to matrix"
CL_WANT = [1, 0, 0, 0, 1, 0, 0, 0, 1]


def bash(script, env=None, timeout=120):
    full = dict(os.environ)
    full.update(env or {})
    for k in [k for k, v in full.items() if v is None]:
        del full[k]
    return subprocess.run(["bash", "-c", script], capture_output=True, timeout=timeout, cwd=ROOT, env=full)


@pytest.fixture
def small(tmp_path):
    p = tmp_path / "in.csv"
    p.write_text(SMALL)
    return p


def no_traceback(p):
    err = p.stderr.decode()
    assert "Traceback" not in err and "Exception ignored" not in err and "internal error" not in err, err
    return err


def notes(err):
    return [ln for ln in err.splitlines() if ln.startswith(("note:", "warning:"))]


# -- signals ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def big_input(tmp_path_factory):
    n = 400_000
    q = np.random.default_rng(3).standard_normal((n, 4))
    path = tmp_path_factory.mktemp("signals") / "big.csv"
    with open(path, "w") as fh:
        fh.write("t,qw,qx,qy,qz\n")
        np.savetxt(fh, np.column_stack([np.arange(n), q]), delimiter=",", fmt="%.17g")
    return path


@pytest.mark.parametrize("name, code, line", [("SIGTERM", 143, "Error: terminated (SIGTERM)"),
                                              ("SIGHUP", 129, "Error: hung up (SIGHUP)")])
def test_sigterm_and_sighup_clean_up_like_ctrl_c(big_input, tmp_path, name, code, line):
    outdir = tmp_path / "out"
    outdir.mkdir()
    out = outdir / "o.csv"
    p = subprocess.Popen([sys.executable, "-m", "rotcli", "convert", str(big_input), *NUMPY.split(),
                          "-o", str(out), "--chunk-rows", "10000"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)
    deadline = time.monotonic() + 60
    while not leftovers(outdir) and p.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert p.poll() is None, "finished before it could be signalled; make the input larger"
    p.send_signal(getattr(signal, name))
    _, err = p.communicate(timeout=60)
    err = err.decode()
    assert p.returncode == code, err
    assert "Traceback" not in err and err.strip().splitlines()[-1] == line
    assert not out.exists() and os.listdir(outdir) == []


# -- closed standard streams -----------------------------------------------------------------
def test_closed_standard_streams(small, tmp_path):
    out = tmp_path / "o.csv"
    p = bash(f"{ROTCLI} convert - {NUMPY} <&-")
    assert p.returncode == 1 and p.stderr.decode().splitlines() == [
        "Error: <stdin>: standard input is closed; give the input file's name"]
    p = bash(f"{ROTCLI} convert {small} {NUMPY} >&-")
    assert p.returncode == 1 and p.stderr.decode().splitlines() == [
        "Error: <stdout>: standard output is closed; give -o FILE"]
    # everything written: exit 0 with stderr (and all three) closed, and the file is right;
    # an error with stderr closed: its exit code, and nothing on stdout
    script = (f"{ROTCLI} convert {small} {NUMPY} -o {out} 2>&-; echo $?; "
              f"{ROTCLI} convert {small} --from quat -c qw,qx,qy,qz --to quat:xyzw -o {out} --overwrite "
              f"<&- >&- 2>&- ; echo $?; {ROTCLI} convert {tmp_path / 'missing.csv'} {NUMPY} 2>&-; echo $?")
    p = bash(script)
    assert p.stdout.decode().split() == ["0", "0", "1"] and p.stderr == b"", p.stderr.decode()
    assert out.read_text().splitlines() == WANT
    assert leftovers(tmp_path) == []


# -- rotcli's program binaries ---------------------------------------------------------------
def convert_in_a_process(src, cache, extra_env=None):
    seed_width_verdicts(cache)
    env = {"ROTCLI_CACHE_DIR": str(cache), "ROTCLI_DEVICE": None}
    env.update(extra_env or {})
    p = bash(f"{ROTCLI} convert {src} {CL} -q", env=env)
    assert p.returncode == 0, (p.returncode, p.stderr.decode())  # -11: segfault, 135: bus error
    no_traceback(p)
    rows = [ln.split(",") for ln in p.stdout.decode().splitlines()]
    assert [float(x) for x in rows[1][1:]] == CL_WANT
    return p


def program_entries(cache):
    return sorted((Path(cache) / "programs").glob("*.bin"))


def test_damaged_program_binaries_are_rebuilt_never_loaded(small, tmp_path, opencl, monkeypatch):
    prepare_environment()
    warm_pocl = {"POCL_CACHE_DIR": os.environ["POCL_CACHE_DIR"]}  # PoCL warm: builds are quick
    cache = tmp_path / "cache"
    monkeypatch.setenv("ROTCLI_CACHE_DIR", str(cache))
    for _ in range(2):  # the binary with its checksum at the first build; the second loads it
        monkeypatch.setattr(context_mod, "_contexts", {})
        monkeypatch.setattr(program_mod, "_programs", {})
        conv = Converter(opencl.index, "double")
        m = conv.convert_array(np.array([[1.0, 0, 0, 0]]), parse_spec("quat"), parse_spec("matrix")).values
        assert m.ravel().tolist() == CL_WANT
    (entry,) = program_entries(cache)
    good = entry.read_bytes()
    assert good.startswith(b"ROTCLIB1") and len(good) > 1000
    raw = good[40:]
    damaged = {
        "truncated": good[: len(good) // 3],
        "a flipped byte": good[:5000] + bytes([good[5000] ^ 0x55]) + good[5001:],
        "rotcli 0.1.0's format, truncated": raw[: len(raw) // 2],  # crashed PoCL (segfault)
        "the header only": good[:40],
    }
    for what, data in damaged.items():
        entry.write_bytes(data)
        convert_in_a_process(small, cache, warm_pocl)
        # removed, and the build from source stored a good entry at once (issue 33: no marker)
        again = entry.read_bytes()
        assert again.startswith(b"ROTCLIB1") and hashlib.sha256(again[40:]).digest() == again[8:40], what
    convert_in_a_process(small, cache, warm_pocl)
    assert entry.read_bytes() == again  # a later run loads it, leaving it as it is
    assert not list((cache / "programs").glob(".tmp-*"))


# -- PoCL's cache ----------------------------------------------------------------------------
def _elf_library() -> bytes:
    """A real ELF shared library to stand for a kernel library."""
    import _ctypes

    return Path(_ctypes.__file__).read_bytes()


def fake_pocl(root: Path, names=("AA/PROG1", "AB/PROG2")) -> Path:
    pocl = root / "pocl"
    lib = _elf_library()
    for n in names:
        d = pocl / n / "kern" / "0-0-0"
        d.mkdir(parents=True)
        (d / "kern.so").write_bytes(lib)
        (pocl / n / "program.bc").write_bytes(b"BC\xc0\xde" + b"\0" * 1000)
        (pocl / n / "last_accessed").write_bytes(b"")
    return pocl


def test_pocl_cache_check_removes_changed_and_cut_short_entries(tmp_path, monkeypatch):
    pocl = fake_pocl(tmp_path)
    monkeypatch.setattr(cachedir, "_pocl_checked", pocl)
    assert cachedir.check_pocl_cache(pocl) == []  # unrecorded, but whole: kept
    cachedir.record_pocl_cache()
    assert set(json.loads((pocl.parent / "pocl.manifest").read_text())) == {"AA/PROG1", "AB/PROG2"}
    (pocl / "AA/PROG1/last_accessed").write_bytes(b"")  # PoCL touches it: not damage
    assert cachedir.check_pocl_cache(pocl) == []
    so = pocl / "AA/PROG1/kern/0-0-0/kern.so"
    so.write_bytes(so.read_bytes()[:1000])  # truncated: the bus error
    assert cachedir.check_pocl_cache(pocl) == ["AA/PROG1"] and not (pocl / "AA/PROG1").exists()
    so2 = pocl / "AB/PROG2/kern/0-0-0/kern.so"
    so2.write_bytes(so2.read_bytes())  # written again, unchanged (PoCL loading a binary): kept
    os.utime(so2, ns=(1, 1))
    assert cachedir.check_pocl_cache(pocl) == []
    data = bytearray(so2.read_bytes())
    data[100] ^= 1
    so2.write_bytes(bytes(data))  # same size, rewritten in place
    assert cachedir.check_pocl_cache(pocl) == ["AB/PROG2"]
    # entries no run recorded (an older rotcli, a killed run): each file must be whole
    pocl3 = fake_pocl(tmp_path / "third", names=("CC/CUT", "CC/BADBC", "CC/GOOD"))
    so3 = pocl3 / "CC/CUT/kern/0-0-0/kern.so"
    so3.write_bytes(so3.read_bytes()[:3000])
    (pocl3 / "CC/BADBC/program.bc").write_bytes(b"\0" * 100)
    assert cachedir.check_pocl_cache(pocl3) == ["CC/BADBC", "CC/CUT"]
    # a variant added to a recorded entry later: checked the same way
    monkeypatch.setattr(cachedir, "_pocl_checked", pocl3)
    cachedir.record_pocl_cache()
    extra = pocl3 / "CC/GOOD/kern/256-1-1/kern.so"
    extra.parent.mkdir()
    extra.write_bytes(_elf_library()[:5000])
    assert cachedir.check_pocl_cache(pocl3) == ["CC/GOOD"]
    # a manifest that is not JSON: nothing is trusted
    pocl4 = fake_pocl(tmp_path / "fourth")
    (pocl4.parent / "pocl.manifest").write_bytes(b"\0garbage")
    assert cachedir.check_pocl_cache(pocl4) == ["AA/PROG1", "AB/PROG2"]


def test_a_damaged_pocl_cache_entry_does_not_crash_a_run(small, tmp_path, opencl):
    """The real thing: a PoCL entry of this conversion, its kernel libraries cut short."""
    prepare_environment()
    session_pocl = Path(os.environ["POCL_CACHE_DIR"])
    session_cache = Path(os.environ["ROTCLI_CACHE_DIR"])
    start = time.time()
    convert_in_a_process(small, session_cache)  # warm: uses (and records) its PoCL entry
    used = [d for d in session_pocl.glob("*/*")
            if (d / "last_accessed").exists() and (d / "last_accessed").stat().st_mtime >= start - 1]
    if not used:
        pytest.skip("PoCL did not mark its cache entry as used (another PoCL version?)")
    cache = tmp_path / "cache"
    manifest = json.loads((session_pocl.parent / "pocl.manifest").read_text())
    mine = {}
    for d in used:
        key = f"{d.parent.name}/{d.name}"
        shutil.copytree(d, cache / "pocl" / key, copy_function=shutil.copy2)
        mine[key] = {f: [*st, cachedir._sha256(str(cache / "pocl" / key / f))]
                     for f, st in cachedir._snapshot(cache / "pocl")[key].items()}
        assert manifest.get(key) is not None
    (cache / "pocl.manifest").write_text(json.dumps(mine))
    libs = list((cache / "pocl").rglob("*.so"))
    assert libs
    for so in libs:
        so.write_bytes(so.read_bytes()[:2000])
    convert_in_a_process(small, cache)  # was: exit 135 (bus error)
    convert_in_a_process(small, cache)
    assert all(so.stat().st_size > 2000 for so in (cache / "pocl").rglob("*.so"))


# -- an unusable cache folder ----------------------------------------------------------------
def test_unusable_cache_folders_fall_back_with_one_note(small, tmp_path, opencl):
    prepare_environment()
    a_file = tmp_path / "a_file"
    a_file.write_text("not a folder")
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    base = {"ROTCLI_CACHE_DIR": None, "XDG_CACHE_HOME": None, "TMPDIR": str(tmp),
            "POCL_CACHE_DIR": os.environ["POCL_CACHE_DIR"]}  # PoCL warm: builds are quick
    cases = {
        "HOME a file": {"HOME": str(a_file)},
        "HOME missing": {"HOME": str(tmp_path / "gone" / "home")},
        "HOME empty": {"HOME": ""},
        "XDG_CACHE_HOME a file": {"XDG_CACHE_HOME": str(a_file), "HOME": str(tmp_path / "gone" / "home")},
        "ROTCLI_CACHE_DIR a file": {"ROTCLI_CACHE_DIR": str(a_file)},
    }
    uid = os.getuid() if hasattr(os, "getuid") else "user"
    seed_width_verdicts(tmp / f"rotcli-cache-{uid}")  # the fallback folder, as a first run leaves it
    for what, env in cases.items():
        p = bash(f"{ROTCLI} convert {small} {CL}", env={**base, **env})
        err = no_traceback(p)
        assert p.returncode == 0, (what, err)
        got = [n for n in notes(err) if "building the OpenCL kernel" not in n]  # issue 18's note
        assert len(got) == 1 and "kernel cache" in got[0] and "not writable" in got[0], (what, err)
        assert str(tmp / f"rotcli-cache-{uid}") in got[0], (what, got)
    assert not (tmp_path / "gone").exists()  # a missing HOME is not created
    assert program_entries(tmp / f"rotcli-cache-{uid}")
    # the shared fallback is used only if it is this user's folder, not a link planted there
    shutil.rmtree(tmp / f"rotcli-cache-{uid}")
    (tmp / "elsewhere").mkdir()
    (tmp / f"rotcli-cache-{uid}").symlink_to(tmp / "elsewhere")
    p = bash(f"{ROTCLI} convert {small} {CL}", env={**base, "HOME": str(a_file)})
    got = [n for n in notes(no_traceback(p)) if "building the OpenCL kernel" not in n]
    assert p.returncode == 0 and len(got) == 1 and "will not be kept" in got[0], p.stderr.decode()
    assert os.listdir(tmp / "elsewhere") == []
    assert [n for n in os.listdir(tmp) if n.startswith("rotcli-")] == [f"rotcli-cache-{uid}"]  # private ones gone


def test_pyopencl_caches_cannot_break_a_run(small, tmp_path, opencl):
    """pytools' sqlite cache of pyopencl's invokers, corrupt or below a file: not used."""
    prepare_environment()
    xdg = tmp_path / "xdg"
    env = {"XDG_CACHE_HOME": str(xdg), "ROTCLI_CACHE_DIR": os.environ["ROTCLI_CACHE_DIR"]}
    # with pyopencl's caches on (PYOPENCL_NO_CACHE=0, the user's choice), one is written ...
    convert_in_a_process(small, env["ROTCLI_CACHE_DIR"], {**env, "PYOPENCL_NO_CACHE": "0"})
    dbs = list((xdg / "pytools").glob("*.sqlite"))
    assert dbs
    for db in dbs:
        db.write_bytes(os.urandom(20000))  # ... and damaged: rotcli does not read it
    p = convert_in_a_process(small, env["ROTCLI_CACHE_DIR"], {**env, "PYOPENCL_NO_CACHE": None})
    assert p.stderr == b""
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    p = convert_in_a_process(small, env["ROTCLI_CACHE_DIR"], {"XDG_CACHE_HOME": str(a_file),
                                                              "PYOPENCL_NO_CACHE": None})


def test_the_suite_uses_a_temporary_cache():
    from rotcli.engine.cachedir import cache_dir

    home_cache = Path(os.path.expanduser("~")) / ".cache"
    assert os.environ["ROTCLI_CACHE_DIR"] and home_cache not in cache_dir().parents
    prepare_environment()
    assert home_cache not in Path(os.environ["POCL_CACHE_DIR"]).parents
