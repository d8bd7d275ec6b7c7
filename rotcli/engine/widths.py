"""Which vector widths a device computes right: a probe of its built-in functions.

rotcli's kernels take several rows per work-item in OpenCL vector types (``double4``,
``double8``, ...), and pass those vectors to the driver's built-in functions (``sin``,
``atan2``, ``isnan``, ``convert_uchar8``).  A driver can get that wrong without any error.
Seen here: PoCL 3.0 on an AMD EPYC with AVX-512 that its LLVM does not know compiles the
kernels for ``znver3`` (no AVX-512) but links the AVX-512 build of its kernel library, so a
``double8`` or ``float16`` argument or result crosses the call in the wrong registers
("AVX vector argument ... without 'avx512f' enabled changes the ABI") and comes back as
garbage: every status byte of a conversion, and resampled values, at exit 0.

So before a context uses a width above 1, :func:`widest_sound` runs one small kernel
(engine/width_probe.py) that calls those built-ins on vectors of 2, 4, ... rows and
compares every lane with the same kernel built for one row per work-item.  It runs in a
child process, because a wrong width can also write out of bounds and crash (float16,
seen here).  The widest width that agrees is used; the verdict is kept in the kernel
cache, keyed by the device, the driver and the host's CPU flags, so the probe runs once
per machine (about a second), and later runs read one small file.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

from .cachedir import kernel_cache_dir

_PROBE = Path(__file__).with_name("width_probe.py")
_checked: dict = {}  # (device identity, precision, width) -> widest sound width, this process


def widest_sound(context, precision: str, want: int) -> int:
    """The widest power of two up to ``want`` whose vectors this device's built-ins get
    right in ``precision`` (1 needs no probe: no vector crosses a call)."""
    if want <= 1:
        return max(1, want)
    dev = context.devices[0]
    key = _identity(dev, precision, want)
    if key in _checked:
        return _checked[key]
    path = _verdict_path(key)
    width = _read_verdict(path, want)
    if width is None:
        width, final = probe(dev, precision, want)
        if final:
            _write_verdict(path, width)
    _checked[key] = width
    return width


def probe(dev, precision: str, want: int) -> tuple[int, bool]:
    """(widest sound width, whether that verdict may be kept) from the probe run in a
    child process: the widest 'ok' before its first 'bad' line, or before the width it
    crashed at.  A probe that cannot start, does not finish or says nothing gives 1,
    not kept (the next run asks again)."""
    import pyopencl as cl

    where = None
    for p, platform in enumerate(cl.get_platforms()):
        for d, other in enumerate(platform.get_devices()):
            if other == dev:
                where = (p, d)
    if where is None:
        return 1, False
    width, final = _run_probe(where, precision, [want])
    if width == want or not final or want <= 2:
        return width, final
    # the common case costs one child and two builds; a device that fails the widest
    # width is asked about the narrower ones from 2 up (a crash stops a child)
    return _run_probe(where, precision, [1 << k for k in range(1, want.bit_length() - 1)])


def _run_probe(where, precision: str, widths: list[int]) -> tuple[int, bool]:
    env = dict(os.environ)
    env.pop("PYTHONSTARTUP", None)
    args = [sys.executable, str(_PROBE), str(where[0]), str(where[1]), precision, *map(str, widths)]
    try:
        run = subprocess.run(args, capture_output=True, timeout=_TIMEOUT_S, env=env, stdin=subprocess.DEVNULL)
        out, stopped = run.stdout, run.returncode < 0  # killed by a signal: that width is unsound
    except subprocess.TimeoutExpired as exc:
        # hung at a width (killed after the timeout): unsound too, and kept, so that no later
        # run waits for it again
        out, stopped = exc.stdout, True
    except (OSError, subprocess.SubprocessError):
        return 1, False
    width, seen = 1, stopped
    for line in (out or b"").decode("ascii", "replace").splitlines():
        verdict, _, w = line.partition(" ")
        if not w.isdigit():
            continue
        seen = True
        if verdict != "ok":
            break
        width = int(w)
    return width, seen


_TIMEOUT_S = 60  # Oclgrind interprets the probe: 0.6 s there; PoCL compiling it cold, 1-3 s


def _identity(dev, precision: str, want: int) -> tuple:
    parts = []
    for name in ("name", "version", "driver_version"):
        try:
            parts.append(str(getattr(dev, name)))
        except Exception:  # pyopencl.Error on a device that does not answer
            parts.append("?")
    try:
        parts.append(str(dev.platform.version))
    except Exception:
        parts.append("?")
    return (*parts, _host_cpu_flags(), precision, want)


def _host_cpu_flags() -> str:
    """The first 'flags' line of /proc/cpuinfo (which kernel library PoCL links depends on
    the host's features, not only on the device it reports), '' where there is none."""
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith(("flags", "Features")):
                    return line.split(":", 1)[-1].strip()
    except OSError:
        pass
    return ""


def _verdict_path(key: tuple):
    folder, _ = kernel_cache_dir()
    if folder is None:
        return None
    h = hashlib.sha256()
    for part in key:
        h.update(str(part).encode("utf-8", "replace") + b"\0")
    h.update(_PROBE.read_bytes())
    return folder / "programs" / f"width-{h.hexdigest()}.txt"


def _read_verdict(path, want: int) -> int | None:
    if path is None:
        return None
    try:
        text = path.read_text(encoding="ascii").strip()
    except (OSError, UnicodeDecodeError):
        return None
    if text.isdigit():
        width = int(text)
        if 1 <= width <= want and width & (width - 1) == 0:
            return width
    return None  # damaged: probe again, and the write below replaces it


def _write_verdict(path, width: int) -> None:
    if path is None:
        return
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
        tmp.write_text(f"{width}\n", encoding="ascii")
        os.replace(tmp, path)
    except OSError:
        pass  # no cache: the probe runs again next time
