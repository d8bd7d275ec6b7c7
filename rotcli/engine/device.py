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
    try:
        return bool(dev.double_fp_config) or "cl_khr_fp64" in dev.extensions
    except Exception:
        return False


def _opencl_c_version(dev) -> str:
    try:
        return dev.opencl_c_version.strip()
    except Exception:
        return dev.version.strip()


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
        for d_i, dev in enumerate(devs):
            info = DeviceInfo(
                index=f"{p_i}:{d_i}",
                platform=plat.name.strip(),
                name=dev.name.strip(),
                type=_type_name(dev.type),
                compute_units=int(dev.max_compute_units),
                global_mem_bytes=int(dev.global_mem_size),
                max_work_group_size=int(dev.max_work_group_size),
                fp64=_has_fp64(dev),
                opencl_c_version=_opencl_c_version(dev),
            )
            found.append((info, dev))
    default = _default_index(found)
    if default is not None:
        found[default][0].default = True
    return found


def _default_index(found) -> int | None:
    for want in ("GPU", "CPU"):
        for i, (info, _) in enumerate(found):
            if want in info.type.split("/"):
                return i
    return 0 if found else None


def list_devices() -> list[DeviceInfo]:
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

    ``wanted`` may be ``P:D``, ``cpu``, ``gpu``, a substring of a device name, or
    ``numpy``.  With nothing asked for: a GPU, else a CPU device, else NumPy with a note.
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
        for info, dev in found:
            if low.upper() in info.type.split("/"):
                return Choice(info, dev)
    else:
        for info, dev in found:
            if low in info.name.lower() or low in info.platform.lower():
                return Choice(info, dev)
    listing = "; ".join(f"{i.index} {i.name} [{i.type}]" for i, _ in found)
    raise RotcliUsageError(
        f"{source} {wanted!r} matches no OpenCL device; available: {listing}; "
        "or use 'numpy' (see 'rotcli devices')",
        option="--device",
    )


def resolve_precision(precision: str, fp64: bool):
    """(precision actually used, warning or None) for ``--precision auto|double|single``."""
    precision = (precision or "auto").lower()
    if precision not in ("auto", "double", "single"):
        from ..errors import RotcliUsageError

        raise RotcliUsageError(
            f"--precision {precision!r}: use auto, double or single", option="--precision"
        )
    if precision == "single":
        return "single", None
    if fp64:
        return "double", None
    if precision == "double":
        from ..errors import RotcliUsageError

        raise RotcliUsageError(
            "--precision double: this device has no double precision (fp64); use --precision "
            "single (angular error up to ~1e-5 rad), --precision auto, or --device numpy",
            option="--precision",
        )
    note = "warning: this device has no double precision (fp64); computing in single precision (angular error up to ~1e-5 rad)"
    return "single", note
