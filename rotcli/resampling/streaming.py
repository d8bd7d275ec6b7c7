"""Streamed resample (issue 29): an input sorted by time (or by track, then time, with ``--by``)
resampled in a bounded window of keys, with the same output bytes as the whole-file path
(:func:`rotcli.resampling.tables.resample_table`).

Two reads of the file.  The first (:mod:`rotcli.resampling.scan`) gathers what the whole-file
path decides over whole columns (types, time unit, angle units, each track's first and last
time, median step and ranges) and checks the order; the second resamples window by window.
A window holds a few thousand rows more than it needs: an output sample is computed in a window
only where its segment is at least one key from the window's first key and two from its last,
so that squad's control points (from the neighbouring keys) are the whole-track ones, and
the keys' hemisphere flips carry over from window to window.  Times are taken from the
track's own origins (its first row, each group's first key), as the whole-file path does.

Which path: :func:`whole_file_reason` is the one predicate.  A job field that is not in
:data:`STREAMED` and not at its default (``--times``, ``--relative-to``, an option added
later) keeps the whole-file path; so do stdin, stdout, BVH and pose layouts, Parquet output, and
inputs under :data:`STREAM_BYTES` unless ``ResampleJob.stream`` is True.  An input that is not
sorted (``--sort``/``--dedupe`` then sort or drop rows) or whose columns cannot be decided in
pieces is resampled whole, with a note saying why (docs/memory.md).
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np

from ..conversion.arrays import open_converter
from ..errors import RotcliError, RotcliUsageError
from ..io.options import format_from_path, normalise_format
from ..io.readahead import steady_heap
from ..io.timecols import SCALE, numeric_times
from ..reference import resample as ref
from ..specs import parse_spec
from ..timebase import MAX_SAMPLES, exact, relative, seconds, unit_seconds
from .arrays import _evaluate, _from_quat
from .columns import circular, counter, keys_as_given, plan_columns, wrap_like
from .scan import Unstreamable, batch_kind, scan_input
from .groupplan import output_layout, plan_groups
from .tables import _float_kind, _float_values
from .windows import _Track

STREAM_BYTES = 128 << 20  # inputs from this size are streamed (ResampleJob.stream=None)
WINDOW_ROWS = 65536  # the most rows a window computes at once (--chunk-rows when smaller)
# the job fields the streamed path handles; any other one away from its default: the whole file
STREAMED = frozenset({
    "from_spec", "to_spec", "columns", "out_columns", "device", "precision", "axes", "pre", "post", "invert",
    "read", "write", "quiet", "time", "rate", "step", "method", "time_unit", "start", "end", "extrapolate",
    "by", "max_gap", "max_samples", "angle_units", "sort", "dedupe", "stream", "unwrap",
})


def whole_file_reason(job, input, src, plan, source) -> str | None:
    """Why ``job`` on ``input`` takes the whole-file path (None: it can be streamed)."""
    for f in dataclasses.fields(job):
        if f.name in STREAMED or not f.init:
            continue
        default = f.default_factory() if f.default is dataclasses.MISSING else f.default
        if getattr(job, f.name) != default:
            return f"{f.name} is given"
    if job.stream is False:
        return "not asked for"
    if not isinstance(input, str) or input == "-" or not os.path.isfile(input):
        return "the input is not a file that can be read twice"
    if plan.layout is not None or getattr(src, "hierarchy_text", None) is not None \
            or getattr(src, "time_column", None) is not None:
        return "a BVH or pose layout"
    if plan.unwrap or source.positions or source.linear:
        return "--unwrap or positions"
    if source.time is None or len(source.time_parts) != 1 or source.time in source.rotation_columns:
        return "the time column is not one column named with --time"
    if plan.output in (None, "-"):  # an error found at a track's end would follow rows already written
        return "the output is stdout"

    out_format = normalise_format(job.write.format, "--output-format") or format_from_path(
        None if plan.output in (None, "-") else plan.output) or "csv"
    if out_format == "parquet":
        return "Parquet output (its row groups would differ)"
    if job.stream is None and os.path.getsize(input) < STREAM_BYTES:
        return "a small input"
    return None


def plan_stream(input, src, plan, job, source, tell):
    """A :class:`Stream` for ``input``, or None (the whole-file path; ``tell`` hears why when the
    input itself is the reason)."""
    if whole_file_reason(job, input, src, plan, source) is not None:
        return None
    numeric = list(source.rotation_columns)
    others = [c for c in src.columns if c not in numeric and c != source.time]
    try:
        scan = scan_input(input, job.read, numeric, source.time, list(source.by or ()), others, job.time_unit,
                          job.max_gap)
    except Unstreamable as exc:
        if tell is not None and (job.sort or job.dedupe or not exc.order):  # else the error says it
            tell(f"note: {src.name}: resampled whole in memory, not streamed: {exc} (docs/memory.md)")
        return None
    if not scan.rows:
        return None  # the whole-file path says so
    return Stream(job, source, scan, plan)


class Stream:
    """The second read: every track window by window into ``sink``."""

    def __init__(self, job, source, scan, plan):
        self.job, self.source, self.scan, self.plan = job, source, scan, plan
        self.total = 0
        self.worst = None

    def run(self, src, sink, converter, say, tell, progress) -> None:
        steady_heap()  # as convert's stream: the windows' temporaries do not pile up in the heaps
        job, source, scan = self.job, self.source, self.scan
        self.where = f"{src.name}: "
        self.decimal = scan.decimal
        self.time_unit = "ns" if scan.decimal else scan.unit
        self.unit = unit_seconds(self.time_unit)
        self.text = src.format != "parquet"
        names = list(src.columns)
        self.names = names
        self.conv = converter or open_converter(job.backend, on_note=tell, rows=scan.rows)

        to = self.plan.dst(job.to_spec)
        plans = plan_groups(names, source.specs, parse_spec(to, "--to") if to is not None else None, None, source.time)
        plans.frame = job.frame
        if not plans.groups:
            raise RotcliUsageError("no rotation group to resample: give the columns with -c/--columns",
                                   option="--columns")
        self.plans = plans
        self.by = list(source.by or ())
        self.gap = None
        if job.max_gap is not None:
            self.gap = float(seconds(job.max_gap, "--max-gap") / self.unit)
            if not self.gap > 0:
                raise RotcliUsageError(f"--max-gap {self.gap!r}: must be a positive time", option="--max-gap")
        start, end = job.start, job.end
        if scan.decimal:  # --start/--end in the column's unit, as exact ns (exact_decimal_time)

            k = SCALE["ns"] // SCALE[scan.decimal[0]]
            start, end = (None if x is None else str(round(exact(x, o) * k))
                          for x, o in ((start, "--start"), (end, "--end")))
        self.dtype = np.int64 if scan.times.kind == "i" else np.float64
        self.max_samples = job.max_samples if job.max_samples is not None else MAX_SAMPLES
        self.grid = dict(rate=job.rate, step=job.step, start=start, end=end, time_unit=self.time_unit,
                         dtype=self.dtype, max_samples=self.max_samples)
        kinds = {c: scan.kinds[c] for c in names
                 if c != source.time and c not in self.by and c not in plans.owned and scan.kinds[c] in ("float", "int")}
        self.rules = plan_columns(kinds, lambda c: scan.columns[c].values(), (), source.declared_angle_unit,
                                  source.angle_units, self.where, tell or _ignore)
        self.window_rows = min(max(int(job.read.chunk_rows), 16), WINDOW_ROWS)
        self.out_names = output_layout(names, plans)
        self.sink = sink
        self._tracks(src, progress)
        if self.worst is not None:
            (gs, _, med, n_in), tw, r1, r2 = self.worst
            say(f"warning: {tw}a gap of {gs:.6g} s between keys (rows {r1} and {r2}) is {gs / med:.0f}x the median "
                f"step ({med:.3g} s); {n_in} output row(s) inside gaps over 10x the median step are interpolated "
                f"across them; --max-gap {10 * med:.3g} leaves them NaN")

    def _tracks(self, src, progress) -> None:
        counts = self.scan.counts
        ti, left, track = 0, counts[0], None
        for batch in src.batches(numeric=self.source.rotation_columns):
            progress.update(batch.num_rows)
            table, times = self._typed(batch)
            pos, n = 0, batch.num_rows
            while pos < n:
                if track is None:
                    track = _Track(self, ti, table.slice(pos, 1))
                take = min(left, n - pos)
                track.push(table.slice(pos, take), times[pos:pos + take])
                pos += take
                left -= take
                if left == 0:
                    track.finish()
                    ti, track = ti + 1, None
                    left = counts[ti] if ti < len(counts) else 0
        if track is not None or ti != len(counts):
            raise RotcliError(f"{self.where}the input changed between its two reads")

    def _typed(self, batch):
        """The batch with every other column of the type the whole-file path gives it, and its
        times (int64, float64, or exact ns)."""
        import pyarrow as pa

        from ..io.timetext import decimal_ns

        time = self.source.time
        tcol = batch.column(time)
        times = decimal_ns(tcol, self.decimal[0])[0] if self.decimal else numeric_times(tcol)
        if times is None or (times.dtype.kind == "i") != (self.dtype == np.int64):
            raise RotcliError(f"{self.where}the input changed between its two reads")
        if self.text:
            for c, kind in self.scan.kinds.items():
                i = batch.schema.get_field_index(c)
                arr, k = batch_kind(batch.column(i), True)
                if kind in ("int", "float") and k != kind:
                    typ = pa.int64() if kind == "int" else pa.float64()
                    arr = pa.nulls(len(arr), typ) if k == "empty" else arr.cast(typ)
                elif kind == "string":
                    continue
                batch = batch.set_column(i, batch.schema.field(i).with_type(arr.type), arr)
        return batch, times

    # -- one window ------------------------------------------------------------------------
    def emit(self, track, table, tt, rel_rows, nt) -> None:
        """The output rows at ``nt`` (within the window ``table``) written to the sink."""
        import pyarrow as pa

        plans, job, time = self.plans, self.job, self.source.time
        kind = track.kind
        res = {time: nt}
        for g, group in zip(track.groups, plans.groups):
            rel_k, q, _, _ = g.window
            quats = _evaluate(rel_k, q, relative(nt, g.origin, kind), job.method, job.extrapolate, self.gap,
                              self.conv, True)
            g.out = _from_quat(quats, group.out_spec, self.conv, plans.frame)
        rel_n = relative(nt, track.first, kind)
        idx, frac = ref.find_segments(rel_rows, rel_n)
        outside = (frac < 0) | (frac > 1)
        frac = np.clip(frac, 0.0, 1.0)
        prev = np.where(frac >= 1.0, idx + 1, idx)
        for g, group in zip(track.groups, plans.groups):
            out, src, gdst, out_names = g.out, group.spec, group.out_spec, group.out_names
            if gdst == src and src.kind == "euler" and plans.frame is None:
                out, _ = keys_as_given(out, g.vals, idx, frac, outside, 1e-12 * (360.0 if src.degrees else 6.3))
            for j, name in enumerate(out_names):
                if name is not None:
                    res[name] = np.ascontiguousarray(out[:, j])
        for c in table.column_names:
            if c == time or c in plans.owned:
                continue
            col = table.column(c)
            rule = self.rules.get(c)
            r = None
            if rule is not None and (rule == ("linear",) or self.scan.columns[c].nulls == 0 or _float_kind(col.type)):
                v = _float_values(col, None) if rule == ("linear",) or _float_kind(col.type) else \
                    col.to_numpy().astype(np.int64)
                r = _other(rule, v, idx, frac, self.scan.columns[c], track.index)
            if r is not None:
                bad = outside.copy() if job.extrapolate == "nan" else np.zeros(r.shape[0], dtype=bool)
                if self.gap is not None:
                    bad |= (np.diff(rel_rows)[idx] > self.gap) & (frac > 0) & (frac < 1)
                if r.dtype.kind == "f":
                    r[bad] = np.nan
                    res[c] = r
                else:
                    res[c] = pa.chunked_array([pa.array(r, mask=bad if bad.any() else None).cast(col.type, safe=False)])
            else:
                res[c] = col.take(pa.array(prev))
        track.count_long(rel_rows, rel_n)
        self.sink.write(self._table(table, res))

    def _table(self, table, res):
        import pyarrow as pa

        time = self.source.time
        cols = {}
        if self.text:  # the time column was text: written as numbers, or exact decimal text
            if self.decimal:
                from ..io.timetext import ns_decimal_text

                cols[time] = ns_decimal_text(res[time], *self.decimal)
            else:
                cols[time] = pa.array(res[time])
        for name in self.out_names:
            if name in cols:
                continue
            v = res[name]
            if isinstance(v, np.ndarray):
                arr = pa.array(v)
                if name == time:
                    arr = arr.cast(table.column(time).type, safe=False)
                elif name in self.names and _float_kind(table.column(name).type):
                    arr = arr.cast(table.column(name).type, safe=False)
                cols[name] = arr
            else:
                cols[name] = v
        return pa.table([cols[n] for n in self.out_names], names=self.out_names)


def _other(rule, v, idx, frac, stats, track):
    """resample_other (rotcli/resampling/columns.py) with the track's constant step and range
    from the first read (the window holds part of the track)."""
    kind = rule[0]
    if kind == "steps":
        kind = "counter" if stats.constant_step(track) else "hold"
    if kind == "hold":
        return None
    if kind == "counter":
        return counter(v, idx, frac)
    rng = stats.track_range(track)
    if kind == "degrees":
        r = np.floor(circular(v.astype(np.float64), idx, frac, 360.0, rng) + 0.5)
        return wrap_like(r, rng, 360.0).astype(np.int64)
    v = v.astype(np.float64, copy=False)
    if kind == "circle":
        return circular(v, idx, frac, rule[1], rng)
    a, b = v[idx], v[idx + 1]
    with np.errstate(invalid="ignore"):
        return np.where(frac == 0, a, np.where(frac == 1, b, a + frac * (b - a)))


def _ignore(line) -> None:
    """quiet: notes are not shown."""

