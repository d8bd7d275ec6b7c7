"""Memory at the edges (issue 30): the verbs that read a file whole (resample, plot) check,
before and while reading, that it fits in the memory available.

Before: an estimate of the table in memory from what the file says of itself (Parquet's
uncompressed row-group sizes; a gzip member's ISIZE, never below the compressed size; a plain
file's size).  While reading: the bytes of the chunks read so far (a gzip file over 4 GiB,
whose ISIZE wraps, or stdin).  Either way, one error naming the file, the size, the memory
available and what streams instead -- not swap or the OOM killer."""

from __future__ import annotations

import os

from ..errors import RotcliError

# The table in memory is about the text's size (float64 cells are 8 bytes, a text cell its
# bytes plus a 4-byte offset); a whole-file verb holds the table, its float arrays and its
# output: NEED times the table must fit.
NEED = 3


def _meminfo_available() -> int | None:
    try:
        with open("/proc/meminfo", "rb") as f:
            for line in f:
                if line.startswith(b"MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def _address_space_left() -> int | None:
    """RLIMIT_AS minus the address space in use (a ulimit -v shell, a container's limit)."""
    try:
        import resource

        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
        if soft in (resource.RLIM_INFINITY, -1):
            return None
        with open("/proc/self/statm", "rb") as f:
            used = int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
        return max(0, soft - used)
    except (ImportError, OSError, ValueError, IndexError):
        return None


def available() -> int | None:
    """Bytes this process may still take: the least of MemAvailable and RLIMIT_AS's room."""
    env = os.environ.get("ROTCLI_MEMORY_AVAILABLE", "").strip()  # tests, and a user's own cap
    if env:
        try:
            return int(float(env))
        except ValueError:
            pass
    vals = [v for v in (_meminfo_available(), _address_space_left()) if v is not None]
    return min(vals) if vals else None


def estimate(src) -> tuple[int | None, str]:
    """(bytes of the table in memory, how it was estimated) from the file alone, or (None, '')."""
    pf = getattr(src, "_pf", None)
    if pf is not None:
        md = pf.metadata
        size = sum(md.row_group(i).total_byte_size for i in range(md.num_row_groups))
        return size, "from its Parquet metadata"
    path = getattr(src, "path", "-")
    if path == "-" or not os.path.isfile(path):
        return None, ""
    size = os.path.getsize(path)
    if path.lower().endswith(".gz") and size >= 18:
        try:
            with open(path, "rb") as f:  # a second handle on a regular file: the input is not sought
                f.seek(-4, os.SEEK_END)
                isize = int.from_bytes(f.read(4), "little")
        except OSError:
            return size, "from its compressed size"
        return max(isize, size), "from its gzip size field"
    return size, "from its size"


def _mb(n: int) -> str:
    return f"{n / 1e9:.1f} GB" if n >= 1e9 else f"{n / 1e6:.0f} MB"


class WholeFile:
    """The check for a verb that reads ``src`` whole; call it with each chunk read.
    ``upfront=False``: no estimate of the whole file first (a stage that holds only a part
    of it, as long as it must: the chunks it holds are checked)."""

    def __init__(self, src, verb: str, instead: str, upfront: bool = True):
        self.src, self.verb, self.instead = src, verb, instead
        self.avail = available()
        self.read = 0
        est, how = estimate(src) if upfront else (None, "")
        if est is not None:
            self._check(est, f"about {_mb(est)} {how}")

    def _check(self, size: int, what: str) -> None:
        if self.avail is not None and size * NEED > self.avail:
            raise RotcliError(
                f"{self.src.name}: {self.verb} reads the whole file, {what}, and needs about {NEED}x that; "
                f"{_mb(self.avail)} of memory is available; {self.instead}")

    def __call__(self, batch) -> None:
        self.read += batch.nbytes
        self._check(self.read, f"over {_mb(self.read)} read so far")


class MemoryBound(int):
    """An output-row bound (``--max-samples``'s default) from the memory available, with the
    sentence that says so (rotcli.timebase.check_samples shows it)."""

    why: str = ""


def output_bound(default: int, columns: int):
    """``default`` (MAX_SAMPLES), or fewer where the output rows of ``columns`` columns would
    not fit in memory: 1e9 rows of a small file's columns were an OOM kill (issue 30)."""
    avail = available()
    per_row = 8 * (columns + 8) * NEED  # the output columns, times, indices, fractions
    if avail is None or avail // per_row >= default:
        return default
    bound = MemoryBound(max(1, avail // per_row))
    bound.why = (f"at about {per_row} bytes a row that is more than the {_mb(avail)} of memory available "
                 f"(at most {int(bound):,} rows); use a coarser --rate/--step or a shorter --start/--end")
    return bound
