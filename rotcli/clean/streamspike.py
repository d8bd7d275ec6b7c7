"""``--despike`` alone (with ``--mark`` or not) in ``convert``, streamed (docs/clean.md).

A row's verdict needs its nearest valid rows on both sides and nothing else, so each group
keeps the rows from its last valid row on (that row waits for the next valid one) and the
valid row before them (the left neighbour); the batches wait until every group has decided
their rows.  The angles are computed row by row (rotcli.clean.glitches.glitches), so the
output, the count and the first glitch are the whole track's, for every ``--chunk-rows``.
"""

from __future__ import annotations

import math

import numpy as np

from .common import as_quats
from .glitches import glitches


def only_despike(opts) -> bool:
    """Whether ``--despike`` is the only operation (``--mark`` aside): then it streams."""
    return opts.limit is not None and opts.fill is None and opts.taring is None and opts.smoothing is None


class GlitchStream:
    """One group's despike in chunks: :meth:`push` rows, :meth:`ready` says how many of the
    held rows are decided, :meth:`take` gives them (quaternions with the glitches NaN, the
    rejected mask, whether each row was valid)."""

    def __init__(self, limit_deg: float):
        self.lim = math.radians(limit_deg)
        self.q, self.raw, self.t, self.units = np.empty((0, 4)), np.empty((0, 4)), np.empty(0), np.empty(0)
        self.ok = np.empty(0, dtype=bool)
        self.left = None  # (quaternion, time) of the valid row before the held ones
        self.rows = 0  # rows taken so far
        self.count, self.first, self.first_time = 0, None, None

    def push(self, t, units, q) -> None:
        qn, ok = as_quats(q)
        self.q, self.raw = np.concatenate([self.q, qn]), np.concatenate([self.raw, q])
        self.t, self.units = np.concatenate([self.t, t]), np.concatenate([self.units, units])
        self.ok = np.concatenate([self.ok, ok])

    def ready(self, final: bool) -> int:
        if final:
            return self.q.shape[0]
        valid = np.flatnonzero(self.ok)
        return int(valid[-1]) if valid.size else self.q.shape[0]

    def take(self, k: int):
        rows = np.flatnonzero(self.ok)
        mine = rows[rows < k]
        ctx = mine if rows.size == mine.size else np.append(mine, rows[mine.size])  # + the right neighbour
        v, tv = self.q[ctx], self.t[ctx]
        if self.left is not None:
            v, tv = np.concatenate([self.left[0][None], v]), np.concatenate([[self.left[1]], tv])
        mask = glitches(v, tv, self.lim)  # for v[1:-1]
        offset = 1 if self.left is not None else 0  # v[offset + i] is held row ctx[i]
        rejected = np.zeros(k, dtype=bool)
        for_rows = ctx[max(0, 1 - offset):]  # the held rows that are some v[1 + i]
        for_rows = for_rows[:mask.size]
        rejected[for_rows[mask[:for_rows.size]]] = True
        if mine.size:
            self.left = (self.q[mine[-1]].copy(), self.t[mine[-1]])
        q = self.q[:k].copy()
        q[rejected] = np.nan
        raw = self.raw[:k]
        n = int(rejected.sum())
        if n and self.first is None:
            i = int(np.flatnonzero(rejected)[0])
            self.first, self.first_time = self.rows + i, float(self.units[i])
        self.count += n
        self.rows += k
        self.q, self.raw, self.t, self.units, self.ok = (a[k:] for a in (self.q, self.raw, self.t, self.units, self.ok))
        return q, rejected, raw


def _marks(raw, rejected):
    """clean_track's marks without --fill: key, gap (not a rotation in the input), rejected."""
    valid = np.isfinite(raw).all(axis=1) & (np.einsum("ij,ij->i", np.nan_to_num(raw), np.nan_to_num(raw)) > 0)
    marks = np.where(valid, "key", "gap").astype("<U8")
    marks[rejected] = "rejected"
    return marks


def streamed_despike(stage, batches, progress, times_of):
    """(batch, each group's despiked rotations, marks or None) of ``batches``; then each
    group's warning, as the whole track's (rotcli.clean.track.clean_track)."""
    import pyarrow as pa

    opts = stage.opts
    streams = [GlitchStream(opts.limit) for _ in stage.groups]
    times, pending = None, []
    for final, batch in _with_last(batches):
        if batch is not None:
            if times is None:
                times = times_of(batch)
            rel, units = times(batch)
            for s, q in zip(streams, stage.tc.frame_quats(batch)):
                s.push(rel, units, q)
            pending.append(batch)
            if progress is not None:
                progress.update(batch.num_rows)
        k = min(s.ready(final) for s in streams)
        if k == 0 or not pending:
            continue
        table = pa.concat_tables(pending) if len(pending) > 1 else pending[0]
        pending = [table.slice(k)] if table.num_rows > k else []
        got = [s.take(k) for s in streams]
        yield (table.slice(0, k), [g[0] for g in got],
               [_marks(g[2], g[1]) for g in got] if opts.mark else None)
    for s, where in zip(streams, stage.where):
        if s.count and stage.say is not None:
            stage.say(f"warning: {where}--despike {opts.despike}: {s.count} row(s) rejected as single-sample "
                      f"glitches (first: row {s.first + 1}, time {s.first_time!r}); --fill interpolates them")


def _with_last(batches):
    """(False, batch) for each batch, then (True, None)."""
    for b in batches:
        yield False, b
    yield True, None
