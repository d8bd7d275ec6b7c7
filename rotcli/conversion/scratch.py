"""A rotation group's input rows, output rows and status bytes, reused from chunk to chunk
of a stream (issue 29).

Each chunk's (n, k) arrays are megabytes, above the heap's mmap threshold
(rotcli.io.readahead.steady_heap), so each new one was mapped and every page of it faulted
in and zeroed by the kernel again: for a 1e6-row CSV convert quat -> matrix about 5% of the
process's CPU time, most of it inside the kernels' first stores.  A stream's chunks have one
size (the last one smaller), so one set of buffers serves them all.

Nothing may keep a view of them past its chunk: TableConverter copies every output
column out of ``out`` (rotcli.conversion.tables), and the engine reads ``rows`` and writes
``out``/``status`` only during the call.  The output is placed as the engine places its
own (engine.convert.alloc_out: 64-byte aligned, clear of 4K aliasing with the input), so
the kernels' non-temporal stores still apply.
"""

from __future__ import annotations

import numpy as np

# chunks smaller than this allocate as before (a small job's arrays are below the mmap
# threshold anyway, and it never imports the engine's allocator)
MIN_ROWS = 65536


class Scratch:
    """Reused buffers of one group: :meth:`rows` for its input, :meth:`outputs` for the
    conversion's values and status."""

    def __init__(self):
        self._rows = None
        self._out = None
        self._status = None

    def rows(self, n: int, k: int) -> np.ndarray | None:
        """An uninitialised (n, k) float64 C-contiguous array, or None below MIN_ROWS."""
        if n < MIN_ROWS:
            return None
        if self._rows is None or self._rows.shape[0] < n or self._rows.shape[1] != k:
            self._rows, self._out, self._status = np.empty((n, k), dtype=np.float64), None, None
        return self._rows[:n]

    def outputs(self, a: np.ndarray, k_out: int, dtype) -> tuple:
        """(out, status) for the rows ``a`` (from :meth:`rows`), or (None, None)."""
        n = a.shape[0]
        if self._rows is None or n < MIN_ROWS or not np.shares_memory(a, self._rows):
            return None, None
        dtype = np.dtype(dtype)
        if self._out is None or self._out.shape[0] < n or self._out.shape[1] != k_out or self._out.dtype != dtype:
            from ..engine.convert import alloc_out

            self._out = alloc_out(self._rows, k_out, dtype)
            self._status = np.empty(self._rows.shape[0], dtype=np.uint8)
        return self._out[:n], self._status[:n]
