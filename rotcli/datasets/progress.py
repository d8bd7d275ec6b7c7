"""Progress of a many-file run on stderr: files and rows done out of the total.

Shown only when stderr is a terminal (or ``--progress``).  The row totals are counted in a
background thread while the work runs: exact for Parquet (its footer), the number of lines
for text files (so a '~': header and comment lines count too); BVH files count as their
frames are not known until read.
"""

from __future__ import annotations

import sys
import threading
import time
from ..io.options import format_from_path, split_gz


def count_rows(path: str) -> tuple[int, bool]:
    """(rows, exact) of a file, cheaply."""
    fmt = format_from_path(path)
    if fmt == "parquet":
        import pyarrow.parquet as pq

        return pq.ParquetFile(path).metadata.num_rows, True
    if split_gz(path)[1]:
        import gzip

        opener = gzip.open
    else:
        opener = open
    lines = 0
    with opener(path, "rb") as f:
        while True:
            block = f.read(1 << 22)
            if not block:
                break
            lines += block.count(b"\n")
    return max(lines - 1, 0), False


class FilesProgress:
    def __init__(self, enabled, command: str, items, stream=None, delay: float = 0.5, rows=None):
        self.stream = stream or sys.stderr
        if enabled is None:
            try:
                enabled = self.stream.isatty()
            except (AttributeError, ValueError):
                enabled = False
        self.enabled = bool(enabled)
        self.command = command
        self.n = len(items)
        self.rows = list(rows) if rows is not None else [None] * self.n
        self.exact = True
        self.files_done = 0
        self.failed = 0
        self.rows_done = 0
        self.finished = [False] * self.n
        self.start = time.monotonic()
        self.delay = delay
        self.shown = False
        self._lock = threading.Lock()
        self._thread = None
        if self.enabled and rows is None:
            paths = [it.path for it in items]
            self._thread = threading.Thread(target=self._count, args=(paths,), daemon=True)
            self._thread.start()

    def _count(self, paths):
        for i, p in enumerate(paths):
            try:
                rows, exact = count_rows(p)
            except Exception:  # noqa: BLE001 - a file that cannot be counted is reported by its job
                rows, exact = 0, False
            with self._lock:
                self.rows[i] = rows
                self.exact = self.exact and exact
                if self.finished[i]:
                    self.rows_done += rows

    def done(self, i: int, ok: bool = True) -> None:
        with self._lock:
            self.finished[i] = True
            self.files_done += 1
            self.failed += 0 if ok else 1
            if self.rows[i] is not None:
                self.rows_done += self.rows[i]
        self.show()

    def text(self) -> str:
        with self._lock:
            counted = all(r is not None for r in self.rows)
            total = sum(r for r in self.rows if r is not None)
            approx = "" if self.exact else "~"
            rows = f"{approx}{self.rows_done:,}/{approx}{total:,}{'' if counted else '+'} rows"
            failed = f", {self.failed} failed" if self.failed else ""
            return (f"rotcli {self.command}: {self.files_done}/{self.n} files{failed}, {rows}, "
                    f"{time.monotonic() - self.start:.0f} s")

    def show(self) -> None:
        if not self.enabled or time.monotonic() - self.start < self.delay:
            return
        self.stream.write("\r\x1b[K" + self.text())
        self.stream.flush()
        self.shown = True

    def clear(self) -> None:
        if self.shown:
            self.stream.write("\r\x1b[K")
            self.stream.flush()
            self.shown = False

    def close(self) -> None:
        self.clear()
