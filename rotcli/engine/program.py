"""Kernel sources, build options and compiled programs.

Kernels live in ``kernels/*.cl`` (installed as the ``rotcli.kernels`` package data).
``#include "rotmath.h"`` lines are expanded here, so the text handed to the driver is
self-contained.  One program is built per (context, source, precision, vector width) and
kept for the life of the process; its binary is kept in rotcli's cache with a checksum,
next to PoCL's own disk cache, which rotcli checks too (engine/cachedir.py).
"""

from __future__ import annotations

import hashlib
import os
import re
import sys
import tempfile
import warnings
from contextlib import contextmanager
from functools import lru_cache
from importlib import resources
from pathlib import Path

from ..errors import RotcliError
from .cachedir import kernel_cache_dir

_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.M)


def _kernel_dir():
    try:
        return resources.files("rotcli.kernels")
    except (ModuleNotFoundError, TypeError):  # running from a source tree without install
        return Path(__file__).resolve().parents[2] / "kernels"


@lru_cache(maxsize=None)
def kernel_source(name: str) -> str:
    """The text of ``kernels/NAME`` with its ``#include "..."`` lines expanded."""
    base = _kernel_dir()
    try:
        text = (base / name).read_text(encoding="utf-8")
    except (OSError, FileNotFoundError) as exc:
        raise RotcliError(
            f"kernel source {name} is missing from the installation ({exc}); reinstall rotcli"
        ) from None

    def expand(m):
        return kernel_source(m.group(1))

    return _INCLUDE.sub(expand, text)


# Rows per work-item for kernels that call transcendental functions: PoCL vectorises
# atan2/sin/... only inside vector types, not across work-items.  Kernels of plain
# arithmetic run one row per work-item (VW=1) and PoCL vectorises across work-items.
DEFAULT_VECTOR_WIDTH = {"double": 8, "single": 16}


def build_options(precision: str, vector_width: int, clang_sqrt: bool = False) -> list[str]:
    opts = [f"-DVW={vector_width}"]
    opts.append("-DUSE_DOUBLE=1" if precision == "double" else "-DUSE_DOUBLE=0")
    if clang_sqrt:
        opts.append("-DROTCLI_CLANG_SQRT=1")
    return opts


_programs: dict = {}


def get_program(context, name: str, precision: str, vector_width: int, clang_sqrt: bool = False,
                defines: tuple = (), notify=None, label: str | None = None, device_label: str = ""):
    """Build (once per process) and return the program ``name`` for ``context``.

    ``defines``: extra ``-D`` options (e.g. the kinds of a conversion kernel).
    ``notify``: called with one note before a program that no cache holds yet is
    compiled (seconds, once per device and precision); ``label`` names it there."""
    import pyopencl as cl

    key = (id(context), name, precision, vector_width, clang_sqrt, tuple(defines))
    prog = _programs.get(key)
    if prog is not None:
        return prog
    src, options, path = _program_key(context, name, precision, vector_width, clang_sqrt, defines)
    prog = _from_binary_cache(context, path, options)
    if prog is not None:
        _programs[key] = prog
        return prog
    if notify is not None and _first_use(path):
        on = f" on {device_label}" if device_label else " on this device"
        notify(f"note: building the OpenCL kernel for {label or name} ({precision}; first use{on}, "
               "a few seconds once; 'rotcli devices --build' builds them all ahead)")
    try:
        with warnings.catch_warnings(), _compiler_output_hidden():
            # PoCL prints ABI notes about wide vector arguments, and its compiler writes
            # warnings straight to file descriptor 2; they are not for users
            warnings.simplefilter("ignore")
            prog = cl.Program(context, src).build(options=options)
    except cl.Error as exc:
        first = str(exc).strip().splitlines()
        raise KernelBuildError(
            f"building kernels/{name} ({precision}) failed on this device: "
            f"{first[0] if first else exc}"
        ) from None
    _programs[key] = prog
    _to_binary_cache(path, prog)
    return prog


def _program_key(context, name, precision, vector_width, clang_sqrt, defines):
    """(source text, build options, binary cache path) of a program."""
    src = kernel_source(name)
    options = build_options(precision, vector_width, clang_sqrt) + list(defines)
    return src, options, _binary_path(context, src, options)


def is_cached(context, name: str, precision: str, vector_width: int, clang_sqrt: bool = False,
              defines: tuple = ()) -> bool:
    """Whether rotcli's binary cache holds this program (built in this process or stored by
    an earlier one): a hash and a file lookup, no build (the test suite's header counts the
    programs a cold run will compile with it)."""
    key = (id(context), name, precision, vector_width, clang_sqrt, tuple(defines))
    if key in _programs:
        return True
    path = _program_key(context, name, precision, vector_width, clang_sqrt, defines)[2]
    return path is not None and path.is_file() and path.stat().st_size > 0


def _binary_path(context, src: str, options: list[str]) -> Path | None:
    """Where rotcli's binary cache keeps this program (None if the device will not say)."""
    import pyopencl as cl

    try:
        dev = context.devices[0]
        parts = (src, " ".join(options), dev.name, dev.version, dev.driver_version,
                 dev.platform.name, dev.platform.version, cl.VERSION_TEXT)
    except cl.Error:
        return None
    h = hashlib.sha256()
    for part in parts:
        h.update(part.encode("utf-8", "replace") + b"\0")
    folder, _ = kernel_cache_dir()
    if folder is None:
        return None
    return folder / "programs" / (h.hexdigest() + ".bin")


_MAGIC = b"ROTCLIB1"  # then the SHA-256 of the binary, then the binary


def _first_use(path: Path | None) -> bool:
    """No cache entry yet, in a cache that keeps one (an unwritable cache would make every
    run look like the first: PoCL's fallback cache serves those builds quickly)."""
    if path is None or path.exists():
        return False
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(path.parent, os.W_OK)


def _from_binary_cache(context, path: Path | None, options: list[str]):
    """The program from rotcli's binary cache, or None (not there yet, or damaged).

    An entry is checked against the checksum stored with it before the driver sees it: a
    truncated or corrupt binary handed to clCreateProgramWithBinary can crash the driver
    (PoCL: a segfault).  A damaged entry is removed, and the build from source replaces
    it.  Loading skips PoCL's front end (about 40 ms a program)."""
    import pyopencl as cl

    if path is None:
        return None
    try:
        blob = path.read_bytes()
    except OSError:
        return None
    if not blob:
        _remove(path)  # an empty marker left by rotcli 0.1.0: build from source, store
        return None
    head = len(_MAGIC) + 32
    binary = blob[head:]
    if (len(blob) <= head or not blob.startswith(_MAGIC)
            or hashlib.sha256(binary).digest() != blob[len(_MAGIC):head]):
        _remove(path)  # truncated, corrupt, or an entry of an older rotcli
        return None
    try:
        with warnings.catch_warnings(), _compiler_output_hidden():
            warnings.simplefilter("ignore")
            return cl.Program(context, context.devices, [binary]).build(options=options)
    except cl.Error:
        _remove(path)
        return None


def _to_binary_cache(path: Path | None, prog) -> None:
    """Keep the binary of a program just built from source, with its checksum.

    Stored at the first build, so one cold run leaves the cache warm (issue 33).  Asking
    PoCL for the binary of a program it has just compiled costs another 0.4-0.5 s once;
    rotcli 0.1.0 skipped that by leaving an empty marker and storing the binary at the
    second build, which made a cold test run leave the cache half warm and made users
    compile each pair twice."""
    import pyopencl as cl

    if path is None:
        return
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        binary = bytes(prog.binaries[0])
        if binary:
            _write_atomic(path, _MAGIC + hashlib.sha256(binary).digest() + binary)
    except (OSError, cl.Error, IndexError):
        pass


def _write_atomic(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        _remove(Path(tmp))
        raise


def _remove(path: Path) -> None:
    try:
        path.unlink()
    except OSError:
        pass


class KernelBuildError(RotcliError):
    pass


@contextmanager
def _compiler_output_hidden():
    """Send what the driver's compiler writes to stderr (fd 2) to a scratch file."""
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError, AttributeError):
        yield
        return
    try:
        with tempfile.TemporaryFile() as scratch:
            os.dup2(scratch.fileno(), 2)
            try:
                yield
            finally:
                os.dup2(saved, 2)
    finally:
        os.close(saved)
