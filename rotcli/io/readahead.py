"""Read the next chunk while the current one is converted and written.

Reading (pyarrow's CSV parser, the float parser) and writing (the CSV/Parquet writers)
run mostly in C with the GIL released, so on two cores a reader thread one chunk ahead
overlaps them: a 1e6-row CSV conversion took 1.30 s, now 1.02 s.  Errors reach the
consumer at the chunk where they happened; at most ``depth`` chunks wait, so peak
memory stays bounded."""

from __future__ import annotations

import queue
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


def steady_heap() -> None:
    """Keep the C heap from growing with a stream's large temporaries (issue 29).

    glibc raises its mmap threshold each time a large block is freed, so after the first
    chunk every NumPy temporary of a chunk (megabytes each, on the reader's, the main and
    the writer's threads, each with its own arena) comes from heaps that keep the memory:
    peak RSS of a 1e6-row CSV convert 420 MB, 357 MB with the threshold fixed at 1 MiB
    (blocks above it are mapped and returned when freed).  Once per process; not glibc:
    nothing.  A small job's blocks are all below it: no change there."""
    if _STEADY:
        return
    _STEADY.append(True)
    try:
        import ctypes
        import sys

        if not sys.platform.startswith("linux"):
            return
        libc = ctypes.CDLL(None)
        libc.mallopt(-3, 1 << 20)  # M_MMAP_THRESHOLD (also stops its adjustment)
    except (OSError, AttributeError, ValueError):
        pass
