"""Where compiled kernels are kept, and what happens when that place is damaged or unusable.

Two caches live below :func:`cache_dir`:

- ``programs/``: rotcli's binaries of the programs it builds, each with a checksum that is
  verified before the driver sees it (engine/program.py).
- ``pocl/``: PoCL's own disk cache (``POCL_CACHE_DIR``).  PoCL maps the kernel libraries
  it finds there without checking them, so one damaged file (a full disk, a killed copy)
  crashed every later run with a bus error.  rotcli records the size, modification time
  and SHA-256 of each file there when a run ends (``pocl.manifest``) and, before PoCL
  loads, removes every program folder holding a file whose content changed since, or an
  unrecorded kernel library that is cut short (:func:`check_pocl_cache`).  PoCL rebuilds
  them.  Without that cache a warm run rebuilds each kernel for its launch size
  (about 2 s a program on a 2-core CPU): docs/bad_input.md has the numbers.
  A ``POCL_CACHE_DIR`` set by the user is used as it is, unchecked.

pyopencl's caches are turned off (``PYOPENCL_NO_CACHE=1`` unless the user set it): its
program cache is unused on PoCL and CUDA, and the pytools sqlite cache of its kernel
invokers, which saved nothing measurable, was a traceback when corrupt or unwritable.

An unusable cache folder (HOME missing or a file, a read-only disk) falls back to
``$TMPDIR/rotcli-cache-UID`` (a folder of this user's, not a symlink), else to a private
temporary folder for this run, else to no cache, with one note.
"""

from __future__ import annotations

import atexit
import json
import os
import shutil
import stat
import struct
import tempfile
import time
from pathlib import Path

_private: list[str] = []  # temporary folders of this process, removed at exit
_resolved: dict = {}  # wanted folder -> (usable folder or None, note or None)
_prepared = False
_MANAGED = "ROTCLI_POCL_CACHE_DIR"  # the POCL_CACHE_DIR rotcli chose (for processes it starts)
atexit.register(lambda: remove_private_caches())  # os._exit in cli/main.py calls it itself


def cache_dir() -> Path:
    """rotcli's cache folder as configured: ``ROTCLI_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/rotcli``, else ``~/.cache/rotcli`` (it may not be usable)."""
    base = os.environ.get("ROTCLI_CACHE_DIR")
    if base:
        return Path(base)
    xdg = os.environ.get("XDG_CACHE_HOME")
    if xdg and os.path.isabs(xdg):
        return Path(xdg) / "rotcli"
    return Path(_home() or "~") / ".cache" / "rotcli"


def _home() -> str | None:
    home = os.environ.get("HOME")
    if home is None:
        home = os.path.expanduser("~")  # the password database
        if home == "~":
            return None
    return home or None


def _why_unusable(path: Path) -> str | None:
    """None when ``path`` is (made) a writable folder, else why not.  Never creates a
    missing home folder: only the folders below it."""
    if not os.environ.get("ROTCLI_CACHE_DIR"):
        if not (os.environ.get("XDG_CACHE_HOME") or "").startswith("/"):
            home = _home()
            if home is None:
                return "HOME is not set"
            if not os.path.isdir(home):
                return f"HOME {home} is {'a file' if os.path.exists(home) else 'missing'}"
        elif not os.path.isdir(os.path.dirname(os.environ["XDG_CACHE_HOME"].rstrip("/")) or "/"):
            return "the folder above XDG_CACHE_HOME does not exist"
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path, prefix=".probe", delete=True):
            pass
    except FileExistsError:
        return "it is a file"
    except NotADirectoryError:
        return "a folder above it is a file"
    except OSError as exc:
        return (exc.strerror or str(exc)).lower()
    return None


def _shared_fallback() -> Path | None:
    """``$TMPDIR/rotcli-cache-UID``: kept across runs, used only if it is this user's own
    folder (not a symlink someone else planted)."""
    uid = os.getuid() if hasattr(os, "getuid") else None
    path = Path(tempfile.gettempdir()) / f"rotcli-cache-{uid if uid is not None else 'user'}"
    try:
        path.mkdir(mode=0o700, exist_ok=True)
        st = os.lstat(path)
        if not stat.S_ISDIR(st.st_mode) or (uid is not None and st.st_uid != uid):
            return None
        if _probe(path):
            return path
    except OSError:
        return None
    return None


def _probe(path: Path) -> bool:
    try:
        with tempfile.NamedTemporaryFile(dir=path, prefix=".probe", delete=True):
            pass
        return True
    except OSError:
        return False


def private_dir(prefix: str) -> Path | None:
    """A new temporary folder of this process, removed at exit."""
    try:
        path = tempfile.mkdtemp(prefix=prefix)
    except OSError:
        return None
    _private.append(path)
    return Path(path)


def remove_private_caches() -> None:
    """At the end of a run: record PoCL's cache (see above), remove temporary folders."""
    record_pocl_cache()
    while _private:
        shutil.rmtree(_private.pop(), ignore_errors=True)


def kernel_cache_dir() -> tuple[Path | None, str | None]:
    """(the folder that holds rotcli's compiled programs, or None for no cache; a note
    when it is not the configured one)."""
    wanted = cache_dir()
    key = str(wanted)
    if key not in _resolved:
        why = _why_unusable(wanted)
        if why is None:
            _resolved[key] = (wanted, None)
        else:
            shared = _shared_fallback()
            if shared is not None:
                _resolved[key] = (shared, f"note: kernel cache {wanted} is not writable ({why}); using "
                                          f"{shared} (set ROTCLI_CACHE_DIR to choose another folder)")
            else:
                _resolved[key] = (private_dir("rotcli-cache-"),
                                  f"note: kernel cache {wanted} is not writable ({why}); compiled "
                                  "kernels will not be kept")
    return _resolved[key]


def prepare_environment() -> list[str]:
    """Before pyopencl loads: its caches off, rotcli's cache folder settled, PoCL's cache
    checked.  Returns at most one note (the first time only)."""
    global _prepared, _pocl_checked
    if _prepared:
        return []
    _prepared = True
    os.environ.setdefault("PYOPENCL_NO_CACHE", "1")
    folder, note = kernel_cache_dir()
    user_pocl = os.environ.get("POCL_CACHE_DIR")
    if user_pocl and user_pocl == os.environ.get(_MANAGED):
        user_pocl = None  # set by the rotcli process that started this one: check it again
    if user_pocl and _probe_dir(Path(user_pocl)):
        return [note] if note else []
    # PoCL reports no devices when it cannot write its cache: always give it one
    pocl = folder / "pocl" if folder is not None else None
    if pocl is None or not _probe_dir(pocl):
        pocl = private_dir("rotcli-pocl-")
    else:
        try:
            check_pocl_cache(pocl)
            _pocl_checked = pocl
        except OSError:
            pocl = private_dir("rotcli-pocl-")
    if pocl is not None:
        os.environ["POCL_CACHE_DIR"] = os.environ[_MANAGED] = str(pocl)
    if note is None and user_pocl:
        note = f"note: kernel cache {user_pocl} (POCL_CACHE_DIR) is not writable; using {pocl}"
    return [note] if note else []


def _probe_dir(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return _probe(path)


# -- PoCL's cache, checked ------------------------------------------------------------------
_pocl_checked: Path | None = None
_start = None  # (folder, its snapshot after the check, when) for record_pocl_cache
_SKIP = ("last_accessed",)  # PoCL touches it on every use


def _manifest_path(pocl: Path) -> Path:
    return pocl.with_name(pocl.name + ".manifest")


def _snapshot(pocl: Path, reuse: dict | None = None, since_ns: int = 0) -> dict:
    """{'XX/HASH': {relative file: [size, mtime_ns]}} for PoCL's program folders.  With
    ``reuse`` (an earlier snapshot), a folder PoCL has not used since ``since_ns`` (its
    ``last_accessed``) is taken from there rather than walked again."""
    out: dict = {}

    def files_below(path: str, rel: str, files: dict) -> None:
        for e in os.scandir(path):
            if e.is_dir(follow_symlinks=False):
                files_below(e.path, rel + e.name + "/", files)
            elif e.name not in _SKIP:
                st = e.stat(follow_symlinks=False)
                files[rel + e.name] = [st.st_size, st.st_mtime_ns]

    for top in os.scandir(pocl):
        if top.is_dir(follow_symlinks=False):
            for prog in os.scandir(top.path):
                if prog.is_dir(follow_symlinks=False):
                    key = f"{top.name}/{prog.name}"
                    if reuse is not None and key in reuse:
                        try:
                            used = os.stat(os.path.join(prog.path, "last_accessed")).st_mtime_ns
                        except OSError:
                            used = since_ns
                        if used < since_ns:
                            out[key] = reuse[key]
                            continue
                    files: dict = {}
                    files_below(prog.path, "", files)
                    out[key] = files
    return out


def _load_manifest(pocl: Path):
    try:
        data = json.loads(_manifest_path(pocl).read_text(encoding="utf-8"))
    except FileNotFoundError:
        return {}
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def check_pocl_cache(pocl: Path) -> list[str]:
    """Remove the PoCL program folders that could crash PoCL; returns them.

    A file recorded by an earlier run (:func:`record_pocl_cache`) must still have its
    recorded size and modification time, or else its recorded SHA-256 (a file written
    again with the same content, by a run whose record was overwritten, is sound); a file no
    run recorded (another variant, a killed run, an older rotcli) must be whole: a kernel
    library an ELF file with its sections and segments inside it, a program.bc LLVM
    bitcode.  An unreadable manifest trusts nothing."""
    known = _load_manifest(pocl)
    now = _snapshot(pocl)
    removed, trusted = [], {}
    for key, files in now.items():
        entry = None if known is None else _verify(pocl, key, files, known.get(key) or {})
        if entry is None:
            shutil.rmtree(os.path.join(pocl, key), ignore_errors=True)
            removed.append(key)
        else:
            trusted[key] = entry
    global _start
    _start = (pocl, trusted, time.time_ns() - 2_000_000_000)
    return sorted(removed)


def _verify(pocl: Path, key: str, files: dict, rec: dict) -> dict | None:
    """{file: [size, mtime_ns, sha256 or None]} for a sound folder, None for a damaged one."""
    entry = {}
    for f, (size, mtime) in files.items():
        r = rec.get(f)
        if r is not None and r[:2] == [size, mtime]:
            entry[f] = r
            continue
        path = os.path.join(pocl, key, f)
        if r is not None and len(r) > 2 and r[2]:
            digest = _sha256(path)
            if digest != r[2]:
                return None
            entry[f] = [size, mtime, digest]
        elif _whole(path):
            entry[f] = [size, mtime, None]  # hashed when the run ends
        else:
            return None
    return entry


def _sha256(path: str) -> str | None:
    import hashlib

    h = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
    except OSError:
        return None
    return h.hexdigest()


def _whole(path: str) -> bool:
    if path.endswith(".so"):
        return _elf_whole(path)
    if path.endswith(".bc"):
        try:
            with open(path, "rb") as f:
                return f.read(4) == b"BC\xc0\xde"
        except OSError:
            return False
    return True


def _elf_whole(path: str) -> bool:
    """A kernel library that is not cut short: its section headers and loaded segments lie
    inside the file (mapping a truncated one is the bus error)."""
    try:
        with open(path, "rb") as f:
            head = f.read(64)
            size = os.fstat(f.fileno()).st_size
            if len(head) < 64 or head[:4] != b"\x7fELF" or head[4] != 2:  # 64-bit only
                return head[:4] == b"\x7fELF" and head[4] == 1
            end = "<" if head[5] == 1 else ">"
            phoff, shoff = struct.unpack_from(end + "QQ", head, 32)
            phentsize, phnum, shentsize, shnum = struct.unpack_from(end + "HHHH", head, 54)
            if shoff + shentsize * shnum > size or phoff + phentsize * phnum > size:
                return False
            f.seek(phoff)
            table = f.read(phentsize * phnum)
        for i in range(phnum):
            p_type, _flags, p_offset = struct.unpack_from(end + "IIQ", table, i * phentsize)
            p_filesz = struct.unpack_from(end + "Q", table, i * phentsize + 32)[0]
            if p_type == 1 and p_offset + p_filesz > size:  # PT_LOAD
                return False
        return True
    except (OSError, struct.error):
        return False


def record_pocl_cache() -> None:
    """At the end of a run: note PoCL's files as they are now, with their SHA-256 (those
    of runs going on at the same time too: PoCL renames each file into place whole), so
    that the next run can tell damage from them."""
    pocl = _pocl_checked
    if pocl is None or not pocl.is_dir():
        return
    try:
        base = _start[1] if _start is not None and _start[0] == pocl else {}
        since = _start[2] if _start is not None and _start[0] == pocl else 0
        stats = _snapshot(pocl, {k: {f: v[:2] for f, v in e.items()} for k, e in base.items()}, since)
        old = _load_manifest(pocl) or {}
        now = {}
        for key, files in stats.items():
            known = {**old.get(key, {}), **base.get(key, {})}
            entry = {}
            for f, st in files.items():
                r = known.get(f)
                digest = r[2] if r is not None and r[:2] == st and len(r) > 2 and r[2] else None
                entry[f] = [*st, digest or _sha256(os.path.join(pocl, key, f))]
            now[key] = entry
        if old == now:
            return
        man = _manifest_path(pocl)
        fd, tmp = tempfile.mkstemp(dir=man.parent, prefix=".manifest-")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                json.dump(now, f, separators=(",", ":"))
            os.replace(tmp, man)
        except BaseException:
            try:
                os.unlink(tmp)
            except OSError:
                pass
            raise
    except OSError:
        pass
