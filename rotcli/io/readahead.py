"""Read the next chunk while the current one is converted and written.

Reading (pyarrow's CSV parser, the float parser) and writing (the CSV/Parquet writers)
run mostly in C with the GIL released, so on two cores a reader thread one chunk ahead
overlaps them: a 1e6-row CSV conversion took 1.30 s, now 1.02 s.  Errors reach the
consumer at the chunk where they happened; at most ``depth`` chunks wait, so peak
memory stays bounded."""

from __future__ import annotations

import ctypes
import os
import queue
import sys
import threading
from typing import Iterable, Iterator, TypeVar

T = TypeVar("T")

_END = object()


def read_ahead(items: Iterable[T], depth: int = 1) -> Iterator[T]:
    """Yield what ``items`` yields, computing the next item on a thread meanwhile.

    When the consumer stops early (an error, Ctrl-C, a closed stdout), the thread stops
    at its next hand-over and is not waited for long: it is a daemon."""
    q: queue.Queue = queue.Queue(maxsize=depth)
    stop = threading.Event()

    def hand_over(entry) -> bool:
        while not stop.is_set():
            try:
                q.put(entry, timeout=0.05)
                return True
            except queue.Full:
                continue
        return False

    def produce():
        try:
            for item in items:
                if not hand_over((item, None)):
                    return
            hand_over((_END, None))
        except BaseException as exc:  # raised in the consumer, at this point of the stream
            hand_over((_END, exc))

    steady_heap()  # before the first chunk's temporaries
    worker = threading.Thread(target=produce, name="rotcli-read-ahead", daemon=True)
    worker.start()
    try:
        while True:
            item, exc = q.get()
            if item is _END:
                if exc is not None:
                    raise exc
                return
            yield item
    finally:
        stop.set()
        worker.join(timeout=1.0)


_STEADY = []
MMAP_THRESHOLD = 2 << 20  # glibc's M_MMAP_THRESHOLD while streaming (steady_heap)


def steady_heap() -> None:
    """Keep the heaps from growing with a stream's large temporaries (issue 29); once per
    process, when a stream starts (a small job's blocks are below the thresholds: no change).

    - glibc raises its mmap threshold each time a large block is freed, so after the first
      chunk every NumPy temporary of a chunk (megabytes each, on the reader's, the main and
      the writer's threads, each with its own arena) came from heaps that keep the memory.
      The threshold is fixed at 2 MiB (blocks above it are mapped and returned when freed).
      At 1 MiB the text reader's 1 MiB blocks (and their copies) were mapped too, each page
      faulted in afresh: 220,000 page faults a 1e6-row CSV convert against 132,000, 1.0 s of
      system time against 0.6 (issue 29), for 10 MB more peak RSS at 5e6 rows.
    - Arrow's buffers go to its jemalloc pool where pyarrow has one and the user has not
      chosen one (ARROW_DEFAULT_MEMORY_POOL): mimalloc, the default, kept more of the freed
      chunks.  Buffers already made stay with the pool that made them.

    Peak RSS of a 5e6-row CSV convert: 416 MB, 401 with the threshold, 376 with both
    (docs/memory.md)."""
    if _STEADY:
        return
    _STEADY.append(True)

    try:
        if sys.platform.startswith("linux"):
            ctypes.CDLL(None).mallopt(-3, MMAP_THRESHOLD)  # M_MMAP_THRESHOLD (also stops its adjustment)
    except (OSError, AttributeError, ValueError):
        pass
    if "ARROW_DEFAULT_MEMORY_POOL" not in os.environ:
        import pyarrow as pa

        try:
            pa.set_memory_pool(pa.jemalloc_memory_pool())
        except (NotImplementedError, AttributeError, pa.ArrowException):  # a build without it
            pass
