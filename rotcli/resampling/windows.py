"""One track of a streamed resample (rotcli/resampling/streaming.py), window by window.

Rows come in as they are read; when a window holds enough of them the output samples whose
segments lie inside it are computed and written, and the rows before the last key each group
still needs are dropped.  A sample is taken only where, for every rotation group, its segment
is not the window's first (unless the window starts the track) nor one of its last two (unless
the track has ended), and its row segment is inside the window: squad's control points of a
segment read the keys on either side, and the window's end segments do not have them.
"""

from __future__ import annotations

import numpy as np

from ..errors import RotcliError
from ..timebase import TimeError, check_samples, fmt_t, relative, time_base
from .arrays import _to_quat
from .tables import _float_values
from .tracks import _track_label


class _Group:
    """A rotation group's state along one track: its first key (the origin of its key times),
    the hemisphere parity of the window's first key, the keys counted and the last key's time."""

    def __init__(self):
        self.origin = None
        self.first = None
        self.parity = False
        self.keys = 0
        self.counted = 0  # track rows whose keys are counted
        self.last = None
        self.window = None  # (relative key times, aligned keys, key rows, flips) of the window
        self.vals = None
        self.out = None


class _Track:
    def __init__(self, run, index: int, head):
        self.run, self.index = run, index
        sc = run.scan
        tr = sc.times.tracks[index]
        self.first, self.last, self.rows = tr.first, tr.last, sc.counts[index]
        self.start_row = sc.starts[index]
        self.kind = "i" if run.dtype == np.int64 else "f"
        self.where = run.where + (_track_label(head, run.by, 0) if run.by else "")
        self.count = time_base(self.first, self.last, count=True, **run.grid)
        run.total += self.count
        option = "--rate" if run.job.rate is not None else "--step"
        check_samples(run.total, lambda: f"{run.where}{len(sc.counts)} tracks", run.max_samples, option)
        self.k = 0
        self.tables, self.times = [], []
        self.held = 0
        self.buf_first = 0  # the track row of the window's first row
        self.next_at = run.window_rows
        self.groups = [_Group() for _ in run.plans.groups]
        self.long = None
        if run.gap is None and self.rows > 2:
            med = tr.steps.median()
            if med is not None and tr.max_d > 10.0 * med:
                self.long = [tr.max_d, tr.max_at, med, 0]

    def push(self, table, times) -> None:
        step = self.run.window_rows
        for a in range(0, table.num_rows, step):  # a batch of --chunk-rows in windows of at most step
            part = table.slice(a, step)
            self.tables.append(part)
            self.times.append(times[a:a + step])
            self.held += part.num_rows
            if self.held >= self.next_at:
                self._window(final=False)

    def finish(self) -> None:
        self._window(final=True)
        r = self.long
        if r is not None and r[3]:
            spu = float(self.run.unit)
            g = (r[0] * spu, r[1], r[2] * spu, r[3])
            if self.run.worst is None or g[0] > self.run.worst[0][0]:
                self.run.worst = (g, self.where, self.start_row + r[1] + 1, self.start_row + r[1] + 2)

    def _grid(self, k0, k1):
        return time_base(self.first, self.last, part=(k0, k1), **self.run.grid)

    # -- a window ----------------------------------------------------------------------------
    def _window(self, final: bool) -> None:
        import pyarrow as pa

        table = self.tables[0] if len(self.tables) == 1 else pa.concat_tables(self.tables)
        tt = self.times[0] if len(self.times) == 1 else np.concatenate(self.times)
        n = tt.shape[0]
        rel_rows = relative(tt, self.first, self.kind)
        for g, group in zip(self.groups, self.run.plans.groups):
            self._keys(g, group, table, tt)
        if final:
            self._check_keys()
        piece = self.run.window_rows
        while self.k < self.count:
            nt = self._grid(self.k, self.k + piece)
            m = nt.shape[0] if final else self._accepted(nt, rel_rows, n)
            if m:
                self.run.emit(self, table, tt, rel_rows, nt[:m])
                self.k += m
            if m < nt.shape[0]:
                break
        if final:
            return
        keep = n - 1 if self.k >= self.count else self._keep(rel_rows, n)
        for g in self.groups:  # the parity of the first key kept
            if g.window is not None:
                rows, flips = g.window[2], g.window[3]
                j = int(np.searchsorted(rows, keep, side="left"))
                if j < rows.shape[0]:
                    g.parity = bool(flips[j])
        table, tt = table.slice(keep), tt[keep:]
        self.buf_first += keep
        self.tables, self.times, self.held = [table], [tt], tt.shape[0]
        self.next_at = max(self.run.window_rows, 2 * self.held)

    def _keys(self, g, group, table, tt) -> None:
        cols, src = group.columns, group.spec
        vals = np.empty((tt.shape[0], len(cols)), dtype=np.float64)
        for j, c in enumerate(cols):
            vals[:, j] = _float_values(table.column(c), None) if c is not None else 0.0
        valid, q = _to_quat(vals, src, self.run.conv)
        rows = np.flatnonzero(valid)
        g.keys += int(np.count_nonzero(self.buf_first + rows >= g.counted))
        g.counted = self.buf_first + tt.shape[0]
        g.vals = vals
        if not rows.size:
            g.window = None
            return
        tk = tt[rows]
        if g.origin is None:
            g.origin, g.first = tk[0], tk[0]
        g.last = tk[-1]
        # ref.align_keys, carried on: the first key keeps the parity it had in the track
        flips = np.zeros(rows.shape[0], dtype=bool)
        if rows.shape[0] > 1:
            neg = np.einsum("ij,ij->i", q[1:], q[:-1]) < 0
            flips[1:] = (np.cumsum(neg) & 1).astype(bool)
        flips ^= g.parity
        q = np.array(q, dtype=np.float64, copy=True)
        if flips.any():
            q[flips] *= -1
        g.window = (relative(tk, g.origin, self.kind), q, rows, flips)

    def _accepted(self, nt, rel_rows, n) -> int:
        """How many of ``nt`` (sorted) this window computes as the whole track would."""
        ok = np.searchsorted(rel_rows, relative(nt, self.first, self.kind), side="right") - 1 <= n - 2
        for g in self.groups:
            if g.window is None or g.window[0].shape[0] < 3:
                return 0
            rel_k = g.window[0]
            idx = np.searchsorted(rel_k, relative(nt, g.origin, self.kind), side="right") - 1
            ok &= idx <= rel_k.shape[0] - 3
        return int(ok.shape[0] if ok.all() else np.argmin(ok))

    def _keep(self, rel_rows, n) -> int:
        """The first row the next sample's window needs: its row segment's first row, and each
        group's key before its segment."""
        s = self._grid(self.k, self.k + 1)
        keep = max(int(np.searchsorted(rel_rows, relative(s, self.first, self.kind)[0], side="right")) - 1, 0)
        for g in self.groups:
            if g.window is None:
                continue
            rel_k, _, rows, _ = g.window
            j = int(np.searchsorted(rel_k, relative(s, g.origin, self.kind)[0], side="right")) - 1
            keep = min(keep, int(rows[min(max(j - 1, 0), rows.shape[0] - 1)]))
        return keep

    def _check_keys(self) -> None:
        """prepare_keys' checks, on the whole track: 2 keys at least, and (--extrapolate error)
        every output time inside the keys."""
        run = self.run
        for g, group in zip(self.groups, run.plans.groups):
            gw = self.where + (f"group {group.label}: " if len(run.plans.groups) > 1 else "")
            if g.keys < 2:
                note = f" ({self.rows - g.keys} row(s) have no valid rotation and are not keys)" if g.keys < self.rows else ""
                raise RotcliError(f"{gw}resampling needs at least 2 keys (rows with a time and a valid rotation), "
                                  f"got {g.keys}{note}")
            if run.job.extrapolate != "error" or not self.count:
                continue
            lo, hi = self._grid(0, 1), self._grid(self.count - 1, self.count)
            span = relative(np.asarray([g.last]), g.origin, self.kind)[0]
            if relative(lo, g.origin, self.kind)[0] < 0:
                j, at = 0, lo[0]
            elif relative(hi, g.origin, self.kind)[0] > span:
                a, b = 0, self.count - 1  # the first sample past the last key
                while a < b:
                    mid = (a + b) // 2
                    if relative(self._grid(mid, mid + 1), g.origin, self.kind)[0] > span:
                        b = mid
                    else:
                        a = mid + 1
                j, at = a, self._grid(a, a + 1)[0]
            else:
                continue
            raise TimeError(
                f"{gw}output time: sample {j + 1} at {fmt_t(at)} is outside the input time range "
                f"[{fmt_t(g.first)}, {fmt_t(g.last)}]; use --extrapolate clamp|nan "
                "or an output range inside the input",
                j,
            )

    def count_long(self, rel_rows, rel_n) -> None:
        """Output samples inside gaps over 10x the median step (long_gap), in this window."""
        if self.long is None or rel_rows.shape[0] < 2:
            return
        at = np.searchsorted(rel_rows, rel_n, side="right") - 1
        n = rel_rows.shape[0]
        a = np.clip(at, 0, n - 2)
        inside = (at >= 0) & (at <= n - 2) & (np.diff(rel_rows)[a] > 10.0 * self.long[2]) & (rel_n > rel_rows[a])
        self.long[3] += int(inside.sum())
