"""``convert --angvel/--angacc``: rate columns of a stream of batches (docs/rates.md).

:class:`ConvertRates` is the rates stage of :func:`rotcli.convert_file`.  For each output
batch it takes the group's rotations as unit quaternions *as written*, after the frame
(``--axes/--pre/--post/--invert``, ``--relative-to``): :meth:`ConvertRates.group_quats`.  A
stage before it that changes the rotations (clean, #27) hands its own quaternions to
:meth:`ConvertRates.push` instead.  Each track (``--by``) has a :class:`RateStream` per group
and option; a row leaves the stage once every stream has its rate (3 rows later, or at the
end of its track), so the output is byte-identical for every ``--chunk-rows``.
"""

from __future__ import annotations

import numpy as np

from ..conversion.relative import relative_frame
from ..errors import RotcliUsageError, RotcliError
from ..io.arrays import float_column_to_numpy, int_column_to_numpy, numpy_to_arrow
from ..io.timecols import (
    SCALE, default_time_column, parse_time_option, pick_time, resolve, unit_from_name, unit_from_values,
)
from ..io.timetext import PLACES, decimal_ns
from ..specs import parse_spec
from ..timebase import seconds, unit_seconds
from . import options
from .options import no_time_column, place, rate_names
from .samples import RateStream

QUAT = parse_spec("quat")
HELD_NOTE_ROWS = 1_000_000  # rows held for a waiting --by track before a note says so


def check_layout(plan, rates) -> None:
    """Rate columns go into a table: BVH, TUM, KITTI and EuRoC output have no place for them."""
    if plan.layout is not None:
        raise RotcliUsageError(f"{rates[0].option} adds columns, which {plan.layout.upper()} output cannot hold; "
                               "write a table (CSV, TSV, Parquet)", option=rates[0].option)


def split_out_columns(out_groups, groups, dst, rates):
    """(the rotation names per group, the rate names per group) of --out-columns."""
    return options.split_out_columns(out_groups, lambda gi: (dst or groups[gi].spec).ncols, rates)


def find_time(src, first, time, time_unit):
    """(TimeCol, unit) of the input's time column as resample finds it: ``--time``, else the
    format's own, else the one `rotcli info` names, chosen on the first batch; None if none."""
    own_unit = getattr(src, "time_unit", None)
    name = default_time_column(src, time)  # --time, else the format's own (BVH: time; TUM, EuRoC)
    try:
        _, unit, values = pick_time(first, name, src.name, time_unit, own_unit)
    except RotcliUsageError:
        if name is not None:
            raise
        return None, None  # no time column recognised
    if values is None:  # numbers with empty cells (their rows get NaN rates), else a data error

        tc = parse_time_option(name, first.column_names, src.name)
        v = _times_with_gaps(tc, first, f"{src.name}: ")
        found = unit_from_name(tc.parts[0]) or unit_from_values(v[np.isfinite(v)])[0]
        return tc, time_unit or own_unit or found
    return values.col, unit


def exact_text(tc, unit, first) -> bool:
    """Decimal time text that whole nanoseconds hold exactly (``0.02``, TUM's
    ``1403715524.907143168``): read as int64 ns, so that steps are exact differences."""
    return exact_times(tc, unit, first) is not None


def exact_times(tc, unit, first):
    """The first batch's times as exact int64 ns when its text is decimal that whole
    nanoseconds hold (:func:`exact_text`), else None.  Decided on the first batch from the
    text's form (not from whether a double would change it, which can differ from one chunk
    to the next)."""
    if len(tc.parts) != 1 or unit == "ns":
        return None
    col = first.column(tc.parts[0])
    # a sample with finer digits than a ns decides it, without the whole batch's pass (0.5 s a
    # 262,144-row batch): pyarrow writes 0.030000000000000002 for 3 steps of 0.01
    sample = decimal_ns(col.slice(0, 1000), unit) if len(col) > 1000 else None
    if sample is not None and sample[1] > 9 - PLACES[unit]:
        return None
    found = decimal_ns(col, unit)
    return found[0] if found is not None and found[1] <= 9 - PLACES[unit] else None


def batch_times(tc, unit, batch, decimal=None, where=""):
    """The batch's times: int64 or float64 numbers in ``unit``; with ``decimal`` (the text's
    own unit) exact int64 ns."""
    if decimal is not None:
        found = decimal_ns(batch.column(tc.parts[0]), decimal)
        if found is not None:
            return found[0]
    values = resolve(tc, batch.column)
    if values is None:
        return _times_with_gaps(tc, batch, where)
    if decimal is not None:  # whole numbers of the text's unit in this batch
        return values.values.astype(np.int64) * np.int64(SCALE["ns"] // SCALE[decimal])
    return values.values


def _times_with_gaps(tc, batch, where=""):
    """Numbers with empty cells (NaN: those rows get NaN rates, as a NaN rotation does); other
    text is a data error naming the column."""
    import pyarrow as pa
    import pyarrow.compute as pc

    col = batch.column(tc.parts[0])
    if len(tc.parts) == 1 and pa.types.is_string(col.type):
        t = pc.utf8_trim_whitespace(col)
        try:
            t = pc.if_else(pc.equal(t, ""), pa.scalar(None, pa.string()), t)
            return float_column_to_numpy(t.cast(pa.float64()))
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
            pass
    raise RotcliError(f"{where}time column {tc.label!r} holds text that is not a time (numbers, SECS+NSECS or "
                      "ISO-8601); give the time column with --time")


class ConvertRates:
    """The rate columns of convert: ``push(batch, out)`` per batch, ``finish()`` at the end."""

    def __init__(self, rates, table_converter, prefixes, time, time_unit, by, max_gap, source_name: str,
                 given_names=None, tell=None, columns=None):
        self.rates, self.tc = tuple(rates), table_converter
        self.time, self.time_unit, self.max_gap = time, time_unit, max_gap
        self.by = tuple(by or ())
        self.where = f"{source_name}: " if source_name else ""
        plans = table_converter.plans
        dropped = table_converter.reference if table_converter.drop_reference else None
        self.groups = [gi for gi in range(len(plans)) if gi != dropped]
        after, self.names = {}, {}
        for gi in self.groups:
            p = plans[gi]
            given = given_names[gi] if given_names else None
            self.names[gi] = rate_names(prefixes[gi], self.rates, given)
            if len(self.names[gi]) != 3 * len(self.rates):
                raise RotcliUsageError(f"--out-columns: the rate columns of {','.join(p.columns)} need "
                                       f"{3 * len(self.rates)} names", option="--out-columns")
            after[p.out_names[-1]] = self.names[gi]
        # ``columns``: the output's columns before the rates (the clean stage's --mark columns too)
        self.output_columns = place(list(columns or table_converter.output_columns), after)
        for c in self.by:
            if c not in table_converter.input_columns:
                raise RotcliUsageError(f"--by column {c!r} is not a column", option="--by")
        self.tcol = self.unit = self.decimal = self.gap_units = self._first = None
        self.streams = {}  # track label -> [RateStream per (group, option)]
        self.waiting = {}  # track label -> list of row numbers (global) without rates yet
        self.base = 0  # global row number of the first pending row
        self.pending = []  # output tables not written yet
        self.values = {}  # (group, option) -> (pending rows, 3) rates, NaN until known
        self.rows_in = 0
        self.tell = tell
        self.nan_times = 0  # rows without a time: NaN rates
        self.held_noted = False
        self._scratch = {}  # group -> _QuatScratch (the batch's quaternions, reused)

    def bind(self, src, first) -> None:
        """Find the time column on the first batch (a usage error naming --time if none)."""
        self.tcol, self.unit = find_time(src, first, self.time, self.time_unit)
        if self.tcol is None:
            raise no_time_column(src.name, self.rates)
        if self.tell is not None and self.time is None:
            self.tell(f"{src.name}: time column {self.tcol.label!r} ({self.unit}) for "
                      f"{' and '.join(r.option for r in self.rates)}; --time COL to choose another")
        ns = exact_times(self.tcol, self.unit, first)
        if ns is not None:  # the first batch's times, read once
            self.decimal, self.unit, self._first = self.unit, "ns", (first, ns)
        if self.max_gap is not None:  # seconds -> the time column's units

            self.gap_units = float(seconds(self.max_gap, "--max-gap") / unit_seconds(self.unit))

    def group_quats(self, batch):
        """[(unit quaternions (n, 4), valid (n,))] of the rate groups, as the output writes them:
        after --axes/--pre/--post/--invert and --relative-to.  The quaternions may be a
        buffer reused by the next batch (the streams copy them)."""
        tc, conv = self.tc, self.tc.converter
        raw = {}

        def plain(gi):
            if gi not in raw:
                a, _ = tc.group_input(batch, tc.plans[gi])
                res = conv.convert_array(a, tc.plans[gi].src, QUAT)
                raw[gi] = np.asarray(res.values)
            return raw[gi]

        out = []
        for gi in self.groups:
            if tc.reference is not None and gi != tc.reference:
                res = conv.convert_array(plain(gi), QUAT, QUAT, frame=relative_frame(tc.frame),
                                         ref_quats=plain(tc.reference))
            else:
                a, _ = tc.group_input(batch, tc.plans[gi])
                q, st = self._scratch.setdefault(gi, _QuatScratch()).get(a.shape[0], conv.dtype)
                res = conv.convert_array(a, tc.plans[gi].src, QUAT, frame=tc.frame, out=q, status=st)
            out.append((np.asarray(res.values), ~res.invalid))
        return out

    def summary_lines(self) -> list[str]:
        if not self.nan_times:
            return []
        return [f"warning: {self.where}{self.nan_times} row(s) have no time in {self.tcol.label!r}: their "
                f"{' and '.join(r.option for r in self.rates)} columns are NaN (their neighbours take "
                "one-sided differences)"]

    def empty(self, src, batch, out):
        """A header-only input: the output's columns, no rows."""
        if self.tcol is None:
            self.bind(src, batch)
        self.push(batch, out)
        import pyarrow as pa

        return pa.table({c: out.column(c) if c in out.column_names else pa.array([], type=pa.float64())
                         for c in self.output_columns})

    def _tracks(self, batch) -> dict:
        """{track label: the batch's rows of that track, in order}."""
        n = batch.num_rows
        if not self.by:
            return {None: np.arange(n)}
        if len(self.by) == 1:
            import pyarrow.compute as pc

            enc = pc.dictionary_encode(batch.column(self.by[0])).combine_chunks()
            codes = int_column_to_numpy(enc.indices.fill_null(-1))
            labels = enc.dictionary.to_pylist() + [None]
            order = np.argsort(codes, kind="stable")
            cut = np.flatnonzero(np.diff(codes[order])) + 1
            return {labels[codes[rows[0]]]: rows for rows in np.split(order, cut) if rows.size}
        cols = [batch.column(c).to_pylist() for c in self.by]
        return _rows_by_label(list(zip(*cols)))

    def _stream(self, label):
        if label not in self.streams:
            where = self.where + (f"track {label!r}: " if self.by else "")
            self.streams[label] = [RateStream(order=r.order, frame=r.frame, unit=r.unit, max_gap=self.gap_units,
                                              time_unit=self.unit, converter=self.tc.converter, where=where)
                                   for _ in self.groups for r in self.rates]
            self.waiting[label] = _RowQueue()
        return self.streams[label]

    def push(self, batch, out, quats=None):
        """Add ``out`` (the converted ``batch``) to the stage; returns the rows whose rates are
        all known, with their rate columns (None when there are none yet)."""
        quats = self.group_quats(batch) if quats is None else quats
        n = batch.num_rows
        first, self._first = self._first, None
        t = first[1] if first is not None and first[0] is batch else \
            batch_times(self.tcol, self.unit, batch, self.decimal, self.where)
        if t.dtype.kind == "f":
            self.nan_times += int(np.count_nonzero(~np.isfinite(t)))
        if not self.by:  # one track: its rows leave in order, as soon as every stream has them
            self.rows_in += n
            self.pending.append(out)
            return self._emit_one([s.push_unit(t, q, v, view=True)
                                   for s, (q, v) in zip(self._stream(None), self._per_stream(quats))])
        self._grow(out, n)
        for label, rows in self._tracks(batch).items():
            self._feed(label, rows + self.rows_in, t[rows], [(q[rows], v[rows]) for q, v in quats], final=False)
        self.rows_in += n
        return self._emit()

    def finish(self):
        """The rows still waiting for their last neighbours."""
        if not self.by:
            return self._emit_one([s.finish(view=True) for s in self.streams.get(None, ())])
        for label in list(self.streams):
            self._feed(label, np.empty(0, dtype=np.int64), None, None, final=True)
        return self._emit()

    def _per_stream(self, quats):
        """The (quaternions, valid) of each stream, in the streams' order (group, option)."""
        return [quats[gi] for gi in range(len(self.groups)) for _ in self.rates]

    def _emit_one(self, got):
        """One track (no --by): the next rows of the pending tables, with the rates each
        stream returned for them (views of its buffer: copied here into the new columns)."""
        import pyarrow as pa

        m = got[0].shape[0] if got else 0
        if any(g.shape[0] != m for g in got):  # every stream of a track holds its rows alike
            raise AssertionError("rate streams of one track out of step")
        if m == 0:
            return None
        table = pa.concat_tables(self.pending, promote_options="default") if len(self.pending) > 1 else self.pending[0]
        head, rest = table.slice(0, m), table.slice(m)
        self.pending = [rest] if rest.num_rows else []
        produced = {}
        streams = self.streams[None]
        for k, (s, v) in enumerate(zip(streams, got)):
            gi_index, r = divmod(k, len(self.rates))
            names = self.names[self.groups[gi_index]]
            cols = np.empty((3, m), dtype=v.dtype)  # contiguous columns, new memory (the writer holds them)
            if s.factor != 1.0:
                np.multiply(v.T, s.factor, out=cols)
            else:
                cols[...] = v.T
            for j in range(3):
                produced[names[3 * r + j]] = numpy_to_arrow(cols[j])
        self.base += m
        arrays = [produced[c] if c in produced else head.column(c) for c in self.output_columns]
        return pa.table(arrays, names=self.output_columns)

    def _feed(self, label, rows, t, quats, final):
        streams = self._stream(label)
        waiting = self.waiting[label]
        waiting.extend(rows)
        k = 0
        for j, s in enumerate(streams):
            gi, r = divmod(j, len(self.rates))
            if final:
                got = s.finish()
            else:
                q, v = quats[gi]
                got = s.push_unit(t, q, v)
            k = got.shape[0]
            if k:
                at = waiting.first(k) - self.base
                self.values[(gi, r)].put(at, got)
        waiting.drop(k)

    def _grow(self, out, n):
        self.pending.append(out)
        dtype = self.tc.converter.dtype
        for gi in range(len(self.groups)):
            for r in range(len(self.rates)):
                self.values.setdefault((gi, r), _Rows(dtype)).add(n)

    def _emit(self):
        import pyarrow as pa

        held = [w.head() for w in self.waiting.values() if w.n]
        total = sum(t.num_rows for t in self.pending)
        m = (min(held) - self.base) if held else total
        if total - m > HELD_NOTE_ROWS and not self.held_noted and self.tell is not None:
            self.held_noted = True
            label = next(k for k, w in self.waiting.items() if w.n and w.head() == min(held))
            self.tell(f"note: {self.where}--by track {label!r} waits for its next rows since data row "
                      f"{min(held) + 1}: the {total - m:,} rows after it are held in memory until it has them or "
                      "the file ends (a file in time order streams in bounded memory)")
        if m <= 0:
            return None
        table = pa.concat_tables(self.pending, promote_options="default") if len(self.pending) > 1 else self.pending[0]
        head, rest = table.slice(0, m), table.slice(m)
        self.pending = [rest] if rest.num_rows else []
        produced = {}
        for gi_index, gi in enumerate(self.groups):
            names = self.names[gi]
            for r in range(len(self.rates)):
                v = self.values[(gi_index, r)].take(m)  # (3, m), each row contiguous
                for j in range(3):
                    produced[names[3 * r + j]] = numpy_to_arrow(v[j])
        self.base += m
        arrays = [produced[c] if c in produced else head.column(c) for c in self.output_columns]
        return pa.table(arrays, names=self.output_columns)


class _QuatScratch:
    """A group's (n, 4) quaternions and status bytes of a batch, reused from batch to batch
    (rotcli.conversion.scratch: a new array of megabytes has its pages zeroed again)."""

    def __init__(self):
        self.q = self.status = None

    def get(self, n: int, dtype):
        if self.q is None or self.q.shape[0] < n or self.q.dtype != dtype:
            self.q, self.status = np.empty((n, 4), dtype=dtype), np.empty(n, dtype=np.uint8)
        return self.q[:n], self.status[:n]


class _Rows:
    """(rows, 3) rates of the pending rows, NaN until known: appended at the end, taken from
    the front.  Held column by column (3, capacity) from ``start``: a take is one copy whose
    columns are contiguous; the capacity doubles when the rows outgrow it (a track that waits
    for the end of the file holds every row after it: each row is copied a bounded number of
    times), and the rows move to the front when half of it is free."""

    def __init__(self, dtype):
        self.buf = np.empty((3, 0), dtype=dtype)
        self.start = self.n = 0

    def put(self, at: np.ndarray, got: np.ndarray) -> None:
        """Rows ``at`` (indices among the pending rows, in order) get their rates ``got`` (k, 3)."""
        k = at.size
        if k and int(at[-1]) - int(at[0]) == k - 1:  # one run of rows (a single track): a slice
            self.buf[:, self.start + int(at[0]): self.start + int(at[0]) + k] = got.T
        else:
            self.buf[:, self.start + at] = got.T

    def add(self, k: int) -> None:
        cap = self.buf.shape[1]
        if self.start + self.n + k > cap:
            if 2 * (self.n + k) <= cap:  # room enough once the rows move to the front
                self.buf[:, : self.n] = self.buf[:, self.start: self.start + self.n]
            else:
                new = np.empty((3, max(2 * (self.n + k), 1024)), dtype=self.buf.dtype)
                new[:, : self.n] = self.buf[:, self.start: self.start + self.n]
                self.buf = new
            self.start = 0
        self.buf[:, self.start + self.n: self.start + self.n + k] = np.nan
        self.n += k

    def take(self, m: int) -> np.ndarray:
        """(3, m): the first ``m`` rows' rates, a copy (the buffer is reused)."""
        out = self.buf[:, self.start: self.start + m].copy()
        self.start += m
        self.n -= m
        return out


class _RowQueue:
    """The row numbers of a track that wait for their rates, in order: arrays appended at the
    end, taken from the front (no Python list of a million ints)."""

    def __init__(self):
        self.parts, self.n = [], 0

    def extend(self, rows: np.ndarray) -> None:
        if rows.size:
            self.parts.append(np.asarray(rows, dtype=np.int64))
            self.n += rows.size

    def head(self) -> int:
        return int(self.parts[0][0])

    def first(self, k: int) -> np.ndarray:
        """The first ``k`` rows (k <= n)."""
        if self.parts[0].size >= k:
            return self.parts[0][:k]
        got, size = [], 0
        for part in self.parts:
            got.append(part)
            size += part.size
            if size >= k:
                break
        return np.concatenate(got)[:k]

    def drop(self, k: int) -> None:
        self.n -= k
        while k:
            first = self.parts[0]
            if first.size > k:
                self.parts[0] = first[k:]
                return
            k -= first.size
            self.parts.pop(0)


def _rows_by_label(labels) -> dict:
    out = {}
    for i, lab in enumerate(labels):
        out.setdefault(lab, []).append(i)
    return {k: np.asarray(v, dtype=np.int64) for k, v in out.items()}
