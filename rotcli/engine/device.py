"""OpenCL device discovery and choice.

Nothing here imports pyopencl at module import time: ``rotcli --help`` stays fast and a
machine without OpenCL still gets the NumPy path.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, asdict

from ..errors import RotcliUsageError
from .cachedir import cache_dir, remove_private_caches  # noqa: F401 - part of this module's API
from .cachedir import prepare_environment as _prepare_caches

NUMPY = "numpy"


@dataclass
class DeviceInfo:
    index: str  # "P:D"
    platform: str
    name: str
    type: str  # "GPU", "CPU", "ACCELERATOR", ...
    compute_units: int
    global_mem_bytes: int
    max_work_group_size: int
    fp64: bool
    opencl_c_version: str
    default: bool = False
    simulator: bool = False  # Oclgrind, or a platform/device that calls itself a simulator/emulator

    def as_dict(self) -> dict:
        return asdict(self)


_env_notes: list[str] = []  # what prepare_environment() had to say, for every Converter


def prepare_environment() -> list[str]:
    """Settle the kernel caches before pyopencl loads (engine/cachedir.py); returns notes."""
    notes = _prepare_caches()
    _env_notes.extend(notes)
    return notes


def pin_pocl_threads(environ=os.environ) -> bool:
    """Ask PoCL to pin its worker threads, one to each CPU (POCL_AFFINITY=1), where this
    process may run on every CPU of the machine and the user has not set POCL_AFFINITY.

    Unpinned, the scheduler often woke both workers on the same core for a while: a
    kernel then ran on one core's worth of time (2-core EPYC, quat->mrp: 3.2 ns a row
    against 1.65 at up to 3e5 rows; at 1e6 rows a third of the calls took 3.0-3.4 ms
    against 1.7).  PoCL pins worker i to CPU i, so a process confined to some CPUs
    (taskset, a cpuset) is left as it is.  Returns whether it set the variable."""
    if "POCL_AFFINITY" in environ:
        return False
    try:
        allowed = os.sched_getaffinity(0)
    except (AttributeError, OSError):  # not Linux
        return False
    count = os.cpu_count()
    if not count or allowed != set(range(count)):
        return False
    environ["POCL_AFFINITY"] = "1"
    return True


def environment_notes() -> list[str]:
    """Notes from setting up the OpenCL environment (an unwritable kernel cache)."""
    return list(_env_notes)


def _cl():
    """Import pyopencl, or return None when it (or its ICD loader) is unusable."""
    if os.environ.get("ROTCLI_NO_OPENCL"):
        return None
    prepare_environment()
    pin_pocl_threads()
    try:
        import pyopencl as cl  # noqa: F401
    except Exception:  # ImportError, or a loader failing inside the import
        return None
    _guard_vendor_queries()
    return cl


def _guard_vendor_queries() -> None:
    """Ask NVIDIA's compute-capability query only of devices that list its extension.

    pyopencl asks every device for it (characterize.nv_compute_capability) when it builds
    a program and when it makes a kernel's argument setter, and treats an error as "not
    NVIDIA".  A device without cl_nv_device_attribute_query (Oclgrind, any OpenCL 1.2
    device) answers CL_INVALID_VALUE, which OCLGRIND_CHECK_API=1 reported on every run
    (issue 34).  The answer is the same; the failing query is not made."""
    try:
        from pyopencl import characterize
    except Exception:
        return
    asked = characterize.nv_compute_capability
    if getattr(asked, "rotcli_guarded", False):
        return

    def nv_compute_capability(dev):
        try:
            if "cl_nv_device_attribute_query" not in dev.extensions:
                return None
        except Exception:
            return None
        return asked(dev)

    nv_compute_capability.rotcli_guarded = True
    characterize.nv_compute_capability = nv_compute_capability


def _platforms(cl):
    try:
        return cl.get_platforms()
    except Exception:  # pyopencl raises LogicError/RuntimeError when no ICD is found
        return []


_TYPE_NAMES = (
    ("GPU", 1 << 2),
    ("CPU", 1 << 1),
    ("ACCELERATOR", 1 << 3),
    ("CUSTOM", 1 << 4),
)


def _type_name(t: int) -> str:
    names = [name for name, bit in _TYPE_NAMES if t & bit]
    return "/".join(names) if names else "DEFAULT"


def _has_fp64(dev) -> bool:
    if os.environ.get("ROTCLI_FORCE_NO_FP64"):
        return False
    if _ask(dev, "double_fp_config", 0):
        return True
    return "cl_khr_fp64" in str(_ask(dev, "extensions", ""))


def _opencl_c_version(dev) -> str:
    return str(_ask(dev, "opencl_c_version", None) or _ask(dev, "version", "")).strip()


def _ask(obj, name: str, absent):
    """``obj.<name>``, or ``absent`` where the device answers the query with an error: a
    device that cannot say is taken not to have the property (no error is shown)."""
    try:
        return getattr(obj, name)
    except Exception:
        return absent


def _as_int(value) -> int:
    try:
        return int(value)
    except (TypeError, ValueError):
        return 0


_SIMULATOR_WORDS = ("oclgrind", "simulat", "emulat")  # simulator, emulation, ...


def _is_simulator(platform: str, name: str) -> bool:
    """Oclgrind, or any device whose platform or name says simulator/emulator (an FPGA
    emulator, a vendor's CPU emulation of a GPU): correct but very slow, never chosen by
    default."""
    text = f"{platform} {name}".lower()
    return any(word in text for word in _SIMULATOR_WORDS)


def opencl_devices():
    """[(DeviceInfo, pyopencl.Device)] for every OpenCL device, with the default marked."""
    cl = _cl()
    if cl is None:
        return []
    found = []
    for p_i, plat in enumerate(_platforms(cl)):
        try:
            devs = plat.get_devices()
        except Exception:
            continue
        platform = str(_ask(plat, "name", "")).strip()
        for d_i, dev in enumerate(devs):
            name = str(_ask(dev, "name", "")).strip()
            info = DeviceInfo(
                index=f"{p_i}:{d_i}",
                platform=platform,
                name=name,
                type=_type_name(_as_int(_ask(dev, "type", 0))),
                compute_units=_as_int(_ask(dev, "max_compute_units", 0)),
                global_mem_bytes=_as_int(_ask(dev, "global_mem_size", 0)),
                max_work_group_size=_as_int(_ask(dev, "max_work_group_size", 0)),
                fp64=_has_fp64(dev),
                opencl_c_version=_opencl_c_version(dev),
                simulator=_is_simulator(platform, name),
            )
            found.append((info, dev))
    default = _default_index(found)
    if default is not None:
        found[default][0].default = True
    return found


def _default_index(found) -> int | None:
    """The default device: a GPU with fp64, else a GPU, else a CPU device (the first of
    each, in platform order), never a simulator or emulator; None (the NumPy reference)
    when there is none of those."""
    ranks = []
    for i, (info, _) in enumerate(found):
        types = info.type.split("/")
        if info.simulator:
            continue
        if "GPU" in types:
            ranks.append((0 if info.fp64 else 1, i))
        elif "CPU" in types:
            ranks.append((2, i))
    return min(ranks)[1] if ranks else None


def list_devices() -> list[DeviceInfo]:
    """The OpenCL devices found (what ``rotcli devices`` lists), in the order of ``--device P:D``.

    Returns
    -------
    list of DeviceInfo
        Each with ``index`` ('P:D'), ``platform``, ``name``, ``type`` ('GPU', 'CPU', ...),
        ``fp64``, ``default`` (the device used without ``--device``) and the sizes; empty
        without pyopencl or a platform (rotcli then runs on NumPy).

    Examples
    --------
    >>> import rotcli
    >>> devices = rotcli.list_devices()
    >>> all(d.index.count(":") == 1 for d in devices), sum(d.default for d in devices) <= 1
    (True, True)
    """
    return [info for info, _ in opencl_devices()]


@dataclass
class Choice:
    """The outcome of device selection: an OpenCL device, or the NumPy path."""

    info: DeviceInfo | None  # None for NumPy
    device: object | None  # pyopencl.Device
    note: str | None = None  # one line for stderr, when falling back

    @property
    def is_numpy(self) -> bool:
        return self.device is None

    @property
    def label(self) -> str:
        if self.info is None:
            return "numpy (NumPy reference, no OpenCL)"
        return f"{self.info.index} {self.info.name} ({self.info.platform})"


def choose_device(wanted: str | None = None) -> Choice:
    """Pick a device from ``--device`` / ``ROTCLI_DEVICE`` (SPEC section 3).

    ``wanted`` may be ``P:D``, ``cpu``, ``gpu``, a substring of a device or platform
    name, or ``numpy``.  With nothing asked for: the default device (_default_index: a
    GPU with fp64, a GPU, a CPU device; never a simulator), else NumPy with a note.
    Asking for a device that does not exist is a usage error.
    """
    source = "--device"
    if wanted is None or str(wanted).strip() == "":
        wanted = os.environ.get("ROTCLI_DEVICE") or None
        source = "ROTCLI_DEVICE"
    if wanted is not None:
        wanted = str(wanted).strip()
    if wanted is not None and wanted.lower() == NUMPY:
        return Choice(None, None)
    found = opencl_devices()
    if wanted is None:
        for info, dev in found:
            if info.default:
                return Choice(info, dev)
        if found:  # only simulators (or devices of no usable type)
            names = ", ".join(f"{i.index} {i.name}" for i, _ in found)
            return Choice(None, None, note=f"note: no GPU or CPU OpenCL device ({names}: name one "
                          "with --device to use it); using the NumPy reference path")
        return Choice(
            None,
            None,
            note="note: no OpenCL device found; using the NumPy reference path "
            "(install pyopencl[pocl] for the CPU OpenCL device)",
        )
    if not found:
        raise RotcliUsageError(
            f"{source} {wanted!r}: no OpenCL platform is available on this machine; "
            "use --device numpy, or install an OpenCL driver (pip install 'pyopencl[pocl]')",
            option="--device",
        )
    low = wanted.lower()
    if ":" in wanted:
        for info, dev in found:
            if info.index == wanted:
                return Choice(info, dev)
    elif low in ("cpu", "gpu", "accelerator"):
        for info, dev in found:  # a type is not a name: simulators only by index or name
            if low.upper() in info.type.split("/") and not info.simulator:
                return Choice(info, dev)
    else:
        for info, dev in found:
            if low in info.name.lower() or low in info.platform.lower():
                return Choice(info, dev)
    listing = "; ".join(f"{i.index} {i.name} [{i.type}{', simulator' if i.simulator else ''}]"
                        for i, _ in found)
    raise RotcliUsageError(
        f"{source} {wanted!r} matches no OpenCL device; available: {listing}; "
        "or use 'numpy' (see 'rotcli devices')",
        option="--device",
    )


def resolve_precision(precision: str, fp64: bool):
    """(precision actually used, warning or None) for ``--precision auto|double|single``."""
    precision = (precision or "auto").lower()
    if precision not in ("auto", "double", "single"):
        raise RotcliUsageError(
            f"--precision {precision!r}: use auto, double or single", option="--precision"
        )
    if precision == "single":
        return "single", None
    if fp64:
        return "double", None
    if precision == "double":
        raise RotcliUsageError(
            "--precision double: this device has no double precision (fp64); use --precision "
            "single (angular error up to ~1e-5 rad), --precision auto, or --device numpy",
            option="--precision",
        )
    note = "warning: this device has no double precision (fp64); computing in single precision (angular error up to ~1e-5 rad)"
    return "single", note
