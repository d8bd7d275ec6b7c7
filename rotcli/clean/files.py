"""The clean stage of ``convert`` (docs/clean.md): between the frames and the output
conversion of :func:`rotcli.convert_file`.

:class:`ConvertStage` takes the input batches and gives back, batch by batch, each group's
cleaned rotations (:meth:`ConvertStage.cleaned`: the place for a later stage that works on
the cleaned rotations, such as rates) and the output tables (:meth:`ConvertStage.output`).

A moving mean alone streams: each group's :class:`rotcli.MovingMean` gets the chunks and
gives back the rows whose window is complete, and the batches wait for them, so chunks
overlap by the window and the output is byte-identical for every ``--chunk-rows``.  The
other operations (--despike, --fill, --tare, --smooth lowpass) read the track whole, within
the memory the budget allows (rotcli.io.budget.WholeFile), and are then written in the
input's batches.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import RotcliError, RotcliUsageError
from ..io.budget import WholeFile
from ..io.timecols import parse_time_option, resolve, to_seconds_scale, default_time_column, pick_time
from .means import MovingMean
from .others import interpolate_others
from .streamspike import only_despike, streamed_despike
from .gaps import MARKS
from .streamtare import only_tare, streamed_tare
from .track import TrackResult, clean_track, keep_missing


@dataclass
class Cleaned:
    """One batch through the clean stage: the input ``batch`` (its other columns), each
    group's cleaned rotations ``quats`` ((n, 4) w,x,y,z) and ``marks`` ((n,) or None)."""

    batch: object
    quats: list
    marks: list | None


def mark_name(prefix: str) -> str:
    """The --mark column of a group: its prefix + 'mark' ('Hips_mark', or 'mark')."""
    return f"{prefix}mark"


def mark_columns(out_columns, groups, mark: bool) -> list:
    """[(mark column name, the group's last output column)] (a name already taken is an error)."""
    if not mark:
        return []
    out, taken = [], set(out_columns)
    for prefix, names in groups:
        name = mark_name(prefix)
        if name in taken:
            raise RotcliUsageError(f"--mark: the column {name!r} of group {','.join(names)} is already taken",
                                   option="--mark")
        taken.add(name)
        out.append((name, names[-1]))
    return out


def with_marks(table, marks, placed):
    """``table`` with each group's mark column right after the group's output columns."""
    for m, (name, after) in zip(marks, placed):
        i = table.column_names.index(after) + 1
        table = table.add_column(i, name, _mark_array(m))
    return table


def _mark_array(m):
    """The Arrow strings of a mark column, built from their four words' bytes (pa.array of
    the cells imports pandas, 0.4 s, and converts every cell)."""
    import pyarrow as pa


    codes = np.zeros(m.shape[0], dtype=np.intp)
    seen = m == MARKS[0]
    for k, word in enumerate(MARKS[1:], 1):
        hit = m == word
        codes[hit] = k
        seen |= hit
    if not seen.all():  # pragma: no cover - clean_track writes only these words
        return pa.array(m, type=pa.string())
    table = np.zeros((len(MARKS), 8), dtype=np.uint8)
    for k, word in enumerate(MARKS):
        table[k, :len(word)] = np.frombuffer(word.encode(), dtype=np.uint8)
    size = np.array([len(w) for w in MARKS], dtype=np.int32)[codes]
    offsets = np.zeros(m.shape[0] + 1, dtype=np.int32)
    np.cumsum(size, out=offsets[1:])
    data = table[codes][np.arange(8) < size[:, None]]
    return pa.Array.from_buffers(pa.string(), m.shape[0], [None, pa.py_buffer(offsets), pa.py_buffer(data)])


class TrackTimes:
    """The time column of a streamed table: each batch's times in seconds from the first
    row's, and in the column's own units; increasing over the whole stream."""

    def __init__(self, src, first_batch, time, time_unit, tell):
        self.name = src.name
        label, unit, values = pick_time(first_batch, default_time_column(src, time), src.name, time_unit,
                                        getattr(src, "time_unit", None), tell)
        if values is None:
            raise RotcliError(f"{src.name}: the time column {label!r} holds no times")
        self.label, self.scale = label, to_seconds_scale(unit)
        self.origin = values.values[0] if len(values.values) else 0
        self.last, self.rows = None, 0

    def __call__(self, batch) -> tuple[np.ndarray, np.ndarray]:
        tv = resolve(parse_time_option(self.label, batch.column_names, self.name), batch.column, guess_unit=False)
        if tv is None:
            raise RotcliError(f"{self.name}: time column {self.label!r} is not numeric")
        v = tv.values
        units = v.astype(np.float64)
        rel = (v - self.origin).astype(np.float64) * self.scale
        bad = ~np.isfinite(units)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise RotcliError(f"{self.name}: row {self.rows + i + 1}: time column {self.label!r} has no time")
        full = rel if self.last is None else np.concatenate([[self.last], rel])
        step = np.diff(full) > 0
        if not step.all():
            i = int(np.flatnonzero(~step)[0]) + (0 if self.last is None else -1) + 1
            raise RotcliError(f"{self.name}: row {self.rows + i + 1}: time {units[i]!r} does not come after the "
                              f"previous row's; the clean options need increasing times (rotcli resample --sort "
                              f"--dedupe first, or sort the file)")
        if rel.size:
            self.last = rel[-1]
        self.rows += v.shape[0]
        return rel, units


class ConvertStage:
    """The clean options of a conversion, between :meth:`TableConverter.frame_quats` and
    the output conversion (see the module notes)."""

    def __init__(self, opts, src, table_converter, groups, plan, time=None, time_unit=None,
                 say=None, tell=None, relative_to=None):
        if relative_to is not None:
            raise RotcliUsageError("the clean options do not work with --relative-to yet; convert with "
                                   "--relative-to first, then clean the output", option="--relative-to")
        opts.check_layout(plan.layout)
        self.opts, self.src, self.tc = opts, src, table_converter
        self.say, self.tell = say, tell
        self.time, self.time_unit = time, time_unit
        self.groups = [(prefix, p.out_names) for prefix, p in zip([g.prefix for g in groups], table_converter.plans)]
        self.where = [f"{src.name}: " + (f"group {','.join(p.columns)}: " if len(groups) > 1 else "")
                      for p in table_converter.plans]
        self.placed = mark_columns(table_converter.output_columns, self.groups, opts.mark)

    def output(self, item: Cleaned):
        """The output table of one cleaned batch (output spec, marks)."""
        out = self.tc.convert_batch(item.batch, quats=item.quats)
        return with_marks(out, item.marks, self.placed) if self.opts.mark else out

    def output_columns(self) -> list:
        """The output's column names: the converter's, each group's mark column after it."""
        cols = list(self.tc.output_columns)
        for name, after in self.placed:
            cols.insert(cols.index(after) + 1, name)
        return cols

    @staticmethod
    def rate_quats(item: Cleaned, groups) -> list:
        """[(quaternions, valid)] of ``groups`` for the rate columns (rotcli.rates.files): the
        cleaned rotations, a NaN row (missing, rejected, a gap) not valid."""
        return [(item.quats[gi], np.isfinite(item.quats[gi]).all(axis=1)) for gi in groups]

    def empty(self, batch):
        """The output of an input without rows (the header, mark columns included)."""
        n = len(self.groups)
        return self.output(Cleaned(batch, [np.empty((0, 4))] * n, [np.empty(0, dtype="<U8")] * n))

    def tables(self, batches, progress=None):
        """The output tables of the input ``batches``."""
        for item in self.cleaned(batches, progress):
            yield self.output(item)

    def cleaned(self, batches, progress=None):
        """:class:`Cleaned` batches of the input ``batches`` (the same rows, in order; the
        batches may be cut differently)."""
        if self.opts.streams:
            yield from self._streamed(batches, progress)
        elif only_tare(self.opts) or only_despike(self.opts):  # streamtare.py, streamspike.py
            run = streamed_tare if only_tare(self.opts) else streamed_despike
            for item in run(self, batches, progress,
                            lambda b: TrackTimes(self.src, b, self.time, self.time_unit, self.tell)):
                yield Cleaned(*item)
        else:
            yield from self._whole(batches, progress)

    # ------------------------------------------------------------------ streaming: mean/gaussian
    def _streamed(self, batches, progress):
        times = None
        kind = self.opts.smoothing[:2] if self.opts.smoothing is not None else None
        means = [MovingMean(*kind, converter=self.tc.converter) for _ in self.groups] if kind else None
        pending, rows_in = [], 0
        for batch in batches:
            if times is None and self.opts.needs_times:
                times = TrackTimes(self.src, batch, self.time, self.time_unit, self.tell)
            t = times(batch)[0] if times is not None else np.arange(rows_in, rows_in + batch.num_rows, dtype=np.float64)
            rows_in += batch.num_rows
            qs = self.tc.frame_quats(batch)
            if progress is not None:
                progress.update(batch.num_rows)
            if means is None:
                yield Cleaned(batch, qs, self._marks(qs))
                continue
            pending.append((batch, qs))
            done = [m.push(t, q) for m, q in zip(means, qs)]
            yield from self._release(pending, done)
        if means is not None:
            yield from self._release(pending, [m.finish() for m in means])

    def _release(self, pending, done):
        """The first rows of the pending batches, now that their means are ``done``."""
        import pyarrow as pa

        k = done[0].shape[0]
        if any(d.shape[0] != k for d in done):  # pragma: no cover - one time column for every group
            raise RotcliError("internal: the groups' moving means are not aligned")
        if k == 0:
            return
        table = pa.concat_tables([b for b, _ in pending]) if len(pending) > 1 else pending[0][0]
        raw = [np.concatenate([qs[g] for _, qs in pending]) for g in range(len(done))]
        rest = table.num_rows - k
        pending.clear()
        if rest:
            pending.append((table.slice(k), [r[k:] for r in raw]))
        yield Cleaned(table.slice(0, k), [keep_missing(d, r[:k]) for d, r in zip(done, raw)],
                      self._marks([r[:k] for r in raw]))

    def _marks(self, qs):
        if not self.opts.mark:
            return None
        return [np.where(np.isfinite(q).all(axis=1), "key", "gap") for q in qs]

    # ------------------------------------------------------------------ the whole track
    def _whole(self, batches, progress):
        import pyarrow as pa

        guard = WholeFile(self.src, "convert " + self.opts.describe(), "--smooth mean:N or gaussian:SECONDS "
                          "alone streams a file of any size; or clean parts of the file")
        held, quats, t_sec, t_units, times = [], [], [], [], None
        for batch in batches:
            guard(batch)
            if times is None:
                times = TrackTimes(self.src, batch, self.time, self.time_unit, self.tell)
            rel, units = times(batch)
            t_sec.append(rel)
            t_units.append(units)
            quats.append(self.tc.frame_quats(batch))
            held.append(batch)
            if progress is not None:
                progress.update(batch.num_rows)
        if not held:
            return
        ts, tu = np.concatenate(t_sec), np.concatenate(t_units)
        results: list[TrackResult] = []
        for g in range(len(self.groups)):
            q = np.concatenate([qs[g] for qs in quats])
            results.append(clean_track(self.opts, ts, tu, q, self.where[g], say=self.say,
                                       converter=self.tc.converter))
        for p, r in zip(self.tc.plans, results):  # rows filled are no longer written as NaN
            if self.opts.fill is not None and p.track.n_invalid:
                gap = np.flatnonzero(r.marks == "gap")
                p.track.first_invalid[:] = (gap[:5] + 1).tolist()
                p.track.n_invalid = int(gap.size)
        table = pa.concat_tables(held) if len(held) > 1 else held[0]
        sizes = [b.num_rows for b in held]
        del held, quats
        if self.opts.fill is not None:
            every = np.logical_and.reduce([r.filled for r in results])
            table = interpolate_others(table, every, ts, self.tc, times.label, self.say)
        start = 0
        for n in sizes:
            yield Cleaned(table.slice(start, n), [r.quats[start:start + n] for r in results],
                          [r.marks[start:start + n] for r in results] if self.opts.mark else None)
            start += n
