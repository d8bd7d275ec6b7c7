"""Text output on every core (issue 29).

Formatting rows as text (pyarrow's ``write_csv``, shortest round-trip floats) is most of
a CSV conversion's time, and it runs in C with the GIL released.  :class:`PieceWriter`
cuts each batch into as many row ranges as the process may use cores
(``os.sched_getaffinity``), formats them at once on a few daemon threads and writes the
pieces in row order on another, while the caller goes on reading and converting the next
batch.  A row's text does not depend on the rows around it, so the bytes are the same as
one call on the whole batch.

At most one batch is in flight: :meth:`PieceWriter.submit` first waits for the previous
one, so memory stays bounded by one batch's text more than before.  An error of the
formatting or of the write is raised by the next ``submit`` or by :meth:`finish`;
:meth:`cancel` (an error, Ctrl-C, SIGTERM in the caller) drops what is not yet written
and waits for the threads to let go of the output before the caller removes it.
"""

from __future__ import annotations

import collections
import os
import queue
import threading
from typing import Callable

# a batch is cut only into pieces of at least this many rows (below 2x it: one call, no
# thread): a 100-row job starts no thread, a 262,144-row chunk on 2 cores is 2 pieces
MIN_PIECE_ROWS = 16384
# and into pieces of at most this many rows, no more than cores + 1 of them formatted and
# not yet written: a piece's text (about 7 MB for 32,768 rows of 11 floats) is what is held,
# not a whole chunk's (pyarrow's output buffer grows by doubling: up to 3x the text)
MAX_PIECE_ROWS = 32768
CANCEL_WAIT_S = 10.0  # a write blocked on a pipe nobody reads is not waited for longer


def usable_cores() -> int:
    """The cores this process may use; a local worker of a run with N of them, its share
    (ROTCLI_CORE_SHARE, set by rotcli.datasets.runner: N writers on every core each were N^2 threads)."""
    try:
        cores = max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # not Linux
        cores = max(1, os.cpu_count() or 1)
    share = os.environ.get("ROTCLI_CORE_SHARE", "")
    return min(cores, int(share)) if share.isdigit() and int(share) > 0 else cores


def piece_bounds(rows: int, pieces: int, min_rows: int | None = None,
                 max_rows: int | None = None) -> list[tuple[int, int]]:
    """(start, length) of consecutive row ranges covering ``rows`` rows: ``pieces`` of them
    where each gets ``min_rows`` or more, more where a piece would exceed ``max_rows``
    (its text is held until written), one when the rows are too few to cut."""
    min_rows = MIN_PIECE_ROWS if min_rows is None else max(1, int(min_rows))
    max_rows = MAX_PIECE_ROWS if max_rows is None else max(1, int(max_rows))
    n = max(1, min(int(pieces), rows // min_rows), -(-rows // max_rows))
    step, extra = divmod(rows, n)
    out, start = [], 0
    for i in range(n):
        length = step + (1 if i < extra else 0)
        out.append((start, length))
        start += length
    return out


class _Job:
    __slots__ = ("fn", "args", "done", "value", "error")

    def __init__(self, fn, *args):
        self.fn, self.args = fn, args
        self.done = threading.Event()
        self.value = self.error = None

    def run(self):
        try:
            self.value = self.fn(*self.args)
        except BaseException as exc:  # noqa: BLE001 - handed to whoever waits for the job
            self.error = exc
        finally:
            self.fn = self.args = None
            self.done.set()

    def result(self):
        self.done.wait()
        if self.error is not None:
            raise self.error
        return self.value


_STOP = object()


class PieceWriter:
    """``submit(fmt, table)``: ``fmt(table_slice) -> bytes`` for each row range of ``table``,
    ``pieces`` at a time; ``write(bytes)`` for each, in order, on a background thread."""

    def __init__(self, write: Callable[[bytes], object], pieces: int | None = None):
        self._write = write
        self.pieces = usable_cores() if pieces is None else max(1, int(pieces))
        self._tasks: queue.SimpleQueue | None = None  # pieces to format
        self._batches: queue.SimpleQueue | None = None  # batches to write, in order
        self._threads: list[threading.Thread] = []
        self._pending: _Job | None = None  # the write of the batch in flight
        self._cancelled = threading.Event()

    def submit(self, fmt: Callable, table) -> None:
        self.wait()
        if self.pieces == 1 or table.num_rows < MIN_PIECE_ROWS:
            for start, length in piece_bounds(table.num_rows, 1):  # one core, or a small batch: no thread
                self._write(fmt(table if length == table.num_rows else table.slice(start, length)))
            return
        self._start()
        self._pending = _Job(self._write_batch, fmt, table)
        self._batches.put(self._pending)

    def _write_batch(self, fmt, table):
        todo = collections.deque(piece_bounds(table.num_rows, self.pieces))
        running: collections.deque = collections.deque()
        while todo or running:
            while todo and len(running) <= self.pieces:
                start, length = todo.popleft()
                running.append(_Job(fmt, table.slice(start, length)))
                self._tasks.put(running[-1])
            data = running.popleft().result()
            if self._cancelled.is_set():
                return
            self._write(data)
            del data  # its text goes as soon as it is written

    def wait(self) -> None:
        """Until the batch in flight is written; raises its error."""
        job, self._pending = self._pending, None
        if job is not None:
            job.result()

    def finish(self) -> None:
        """Everything written (errors raised), the threads stopped."""
        try:
            self.wait()
        finally:
            self._stop()

    def cancel(self) -> None:
        """Drop what is not written yet; return once no thread touches the output (or
        after CANCEL_WAIT_S, for a write blocked on a pipe)."""
        self._cancelled.set()
        job, self._pending = self._pending, None
        if job is not None:
            job.done.wait(CANCEL_WAIT_S)
        self._stop()

    def _start(self):
        if self._threads:
            return
        self._tasks, self._batches = queue.SimpleQueue(), queue.SimpleQueue()
        for i in range(self.pieces):
            self._threads.append(threading.Thread(target=self._work, args=(self._tasks,),
                                                  name=f"rotcli-text-{i}", daemon=True))
        self._threads.append(threading.Thread(target=self._work, args=(self._batches,),
                                              name="rotcli-text-writer", daemon=True))
        for t in self._threads:
            t.start()

    def _work(self, tasks):
        while True:
            job = tasks.get()
            if job is _STOP:
                return
            if self._cancelled.is_set():  # nothing more is formatted or written
                job.error = RuntimeError("cancelled")
                job.fn = job.args = None
                job.done.set()
                continue
            job.run()

    def _stop(self):
        threads, self._threads = self._threads, []
        for t in threads:
            (self._batches if t.name == "rotcli-text-writer" else self._tasks).put(_STOP)
