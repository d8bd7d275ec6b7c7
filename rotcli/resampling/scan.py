"""The first read of a streamed resample (rotcli/resampling/streaming.py): what the whole-file
path decides over whole columns, gathered batch by batch in bounded memory.

- the type of every other column (text input: int64 / float64 / text, as ``infer_column``
  decides over the whole column: a column whose batches disagree beyond int-and-float is not
  streamed);
- the time column's numbers (int64 or float64 as ``numeric_times``, or exact ns where its decimal
  text is beyond a double, as ``decimal_ns``), checked to increase strictly within each track;
- the tracks of ``--by``, each a contiguous run of rows (a track that comes back later: not
  streamed);
- per track: its first and last time, its rows, its time steps as distinct values with counts
  (for the long-gap warning's median, exact) and its longest step;
- per column: the finite range and "a step over pi" (the angle rule's inputs), per track the
  finite range (the circle's wrap) and whether an integer column rises by a constant step.

Anything the whole-file path would refuse or decide differently raises :class:`Unstreamable`
with the reason, and the whole-file path then runs as before.
"""

from __future__ import annotations

import math

import numpy as np
from ..io import open_table
from ..io.numeric import infer_column
from ..io.timecols import numeric_times, unit_from_name, unit_from_values
from ..timebase import relative

STEP_LIMIT = 2_000_000  # distinct time steps kept (per run) to find a median exactly
_MERGE_AT = 1 << 17  # steps held before they are merged into distinct values and counts


class Unstreamable(Exception):
    """The input cannot be streamed with the same answer; ``str(exc)`` says why (``order``: the
    rows are not in order, which --sort or --dedupe puts right or the whole-file path refuses)."""

    def __init__(self, why: str, order: bool = False):
        super().__init__(why)
        self.order = order


class Steps:
    """Time steps as distinct values with their counts: the exact median in bounded memory
    while the steps repeat (a clock's ticks), :class:`Unstreamable` past STEP_LIMIT values.
    ``what``: the option that makes the median unneeded (None: not needed, nothing kept)."""

    def __init__(self, what: str | None = "--max-gap"):
        self.what = what
        self.v = np.empty(0, np.float64)
        self.c = np.empty(0, np.int64)
        self._pending: list = []
        self._held = 0

    def add(self, d: np.ndarray) -> None:
        if d.size and self.what is not None:
            self._pending.append(d)
            self._held += d.size
            if self._held > self.v.size + _MERGE_AT:
                self._merge()

    def _merge(self) -> None:
        if not self._pending:
            return
        v = np.concatenate([self.v] + self._pending)
        c = np.concatenate([self.c] + [np.ones(p.size, np.int64) for p in self._pending])
        self.v, inv = np.unique(v, return_inverse=True)
        self.c = np.bincount(inv.reshape(-1), weights=c, minlength=self.v.size).astype(np.int64)
        self._pending, self._held = [], self.v.size
        if self.v.size > STEP_LIMIT:
            raise Unstreamable(f"more than {STEP_LIMIT:,} distinct time steps (their median is found exactly); "
                               f"{self.what} streams it")

    def median(self):
        """np.median of all the values added (None when there are none)."""
        self._merge()
        n = int(self.c.sum())
        if n == 0:
            return None
        cum = np.cumsum(self.c)
        at = [n // 2] if n % 2 else [n // 2 - 1, n // 2]
        return float(np.median(self.v[np.searchsorted(cum, at, side="right")]))


class TrackTimes:
    """One track's times in one representation: first/last, rows, steps, longest step."""

    def __init__(self, first, kind: str, steps: bool):
        self.first, self.last, self.kind = first, None, kind
        self.rows = 0
        self.steps = Steps("--max-gap" if steps else None)
        self.max_d, self.max_at = None, None
        self._last_rel = None

    def add(self, t: np.ndarray, where) -> None:
        if self.last is not None:
            t_all = np.concatenate([np.asarray([self.last], dtype=t.dtype), t])
        else:
            t_all = t
        if t_all.shape[0] > 1 and not (t_all[1:] > t_all[:-1]).all():
            raise Unstreamable(f"the times do not increase strictly within {where}", order=True)
        rel = relative(t, self.first, self.kind)
        d = np.diff(rel) if self._last_rel is None else np.diff(np.concatenate([[self._last_rel], rel]))
        if d.size:
            k = int(np.argmax(d))
            if self.max_d is None or d[k] > self.max_d:
                self.max_d, self.max_at = float(d[k]), self.rows - (self._last_rel is not None) + k
            self.steps.add(d[d > 0])
        self._last_rel = rel[-1]
        self.last = t[-1]
        self.rows += t.shape[0]


class TimeRep:
    """The time column in one representation ('num': numeric_times; 'ns': exact decimal ns)."""

    def __init__(self, track_steps: bool = True, raw_steps: bool = True):
        self.kind = None  # 'i' or 'f'
        self.tracks: list[TrackTimes] = []
        self.mag = None
        self.track_steps = track_steps  # each track's median step: the long-gap warning (no --max-gap)
        self.raw_steps = Steps("--time-unit" if raw_steps else None)  # unit_from_values' median
        self._prev = None

    def add(self, t: np.ndarray, runs, new_first: bool, where_of) -> None:
        kind = "i" if t.dtype.kind == "i" else "f"
        if self.kind is None:
            self.kind = kind
        elif kind != self.kind:
            raise Unstreamable("the time column holds integers in some rows and decimals in others")
        if kind == "f" and not np.isfinite(t).all():
            raise Unstreamable("a time is not a finite number")
        m = float(np.abs(t.astype(np.float64)).max()) if t.size else None
        self.mag = m if self.mag is None or (m is not None and m > self.mag) else self.mag
        d = np.diff(t) if self._prev is None else np.diff(np.concatenate([np.asarray([self._prev], t.dtype), t]))
        self.raw_steps.add(d[d > 0].astype(np.float64) if kind == "i" else d[d > 0])
        self._prev = t[-1]
        for j, (a, b) in enumerate(runs):
            if j > 0 or new_first or not self.tracks:
                self.tracks.append(TrackTimes(t[a], kind, self.track_steps))
            self.tracks[-1].add(t[a:b], where_of(len(self.tracks) - 1))

    def unit(self, name_unit):
        """(unit, why) as unit_from_values over the whole column."""
        step = self.raw_steps.median()
        # a few values with the same magnitude and median positive step (all unit_from_values reads)
        if self.kind == "i":
            mag = int(self.mag)
            if step is None:
                v = np.array([mag], dtype=np.int64)
            else:
                a, b = math.floor(step), math.ceil(step)  # median of [a, b] is step (x.5 or whole)
                lo = mag - a - b if a + b <= 2 * mag else -((a + b) // 2)  # (a step over 2 mag: no epoch)
                v = np.array([lo, lo + a, lo + a + b], dtype=np.int64)
        else:
            v = np.array([self.mag] if step is None else [0.0, step, -self.mag])
        return unit_from_values(v)


class ColumnStats:
    """One other column: the kinds its batches had, its nulls, its finite range and steps."""

    def __init__(self):
        self.kinds: set = set()
        self.nulls = 0
        self.size, self.lo, self.hi, self.big = 0, math.inf, -math.inf, False
        self._last = None
        self.ranges: list = []  # per track: [lo, hi] of its finite values
        self.steps: list = []  # per track: [previous, first step, constant so far]

    def kind(self) -> str:
        k = self.kinds - {"empty"}
        if not k or k == {"string"}:
            return "string"
        if k <= {"int", "float"}:
            return "float" if "float" in k else "int"
        if len(k) == 1:
            return next(iter(k))
        raise Unstreamable("a column holds numbers in some rows and text in others")

    def add(self, arr, kind: str, runs, new_first: bool) -> None:
        import pyarrow as pa

        self.kinds.add(kind)
        self.nulls += len(arr) if kind == "empty" else arr.null_count  # empty cells: nulls once typed
        if kind not in ("int", "float"):  # text, or empty cells: no range, no step
            for j in range(len(runs)):
                if j > 0 or new_first or not self.ranges:
                    self.ranges.append([math.inf, -math.inf])
                    self.steps.append([None, None, True])
            return
        v = arr.to_numpy(zero_copy_only=False) if arr.null_count == 0 or kind == "float" else \
            arr.cast(pa.float64()).to_numpy(zero_copy_only=False)
        f = v.astype(np.float64, copy=False)
        fin = f[np.isfinite(f)]
        if fin.size:
            self.size += fin.size
            self.lo, self.hi = min(self.lo, float(fin.min())), max(self.hi, float(fin.max()))
            chain = fin if self._last is None else np.concatenate([[self._last], fin])
            self.big = self.big or bool((np.abs(np.diff(chain)) > math.pi).any())
            self._last = fin[-1]
        for j, (a, b) in enumerate(runs):
            if j > 0 or new_first or not self.ranges:
                self.ranges.append([math.inf, -math.inf])
                self.steps.append([None, None, True])
            part = f[a:b]
            pf = part[np.isfinite(part)]
            if pf.size:
                r = self.ranges[-1]
                r[0], r[1] = min(r[0], float(pf.min())), max(r[1], float(pf.max()))
            if kind == "int" and arr.null_count == 0:
                s = self.steps[-1]
                seg = v[a:b].astype(np.int64)
                chain = seg if s[0] is None else np.concatenate([[s[0]], seg])
                d = np.diff(chain)
                if d.size:
                    if s[1] is None:
                        s[1] = d[0]
                    s[2] = bool(s[2] and (d == s[1]).all())
                s[0] = seg[-1]

    def values(self) -> np.ndarray:
        """Values with this column's finite count, range and "a step over pi" (angle_rule's inputs)."""
        if self.size == 0:
            return np.empty(0)
        if self.size == 1:
            return np.array([self.lo])
        if self.big or self.hi - self.lo <= math.pi / 2:
            return np.array([self.lo, self.hi])
        n = int(math.ceil((self.hi - self.lo) / (math.pi / 2))) + 1
        return np.linspace(self.lo, self.hi, n)

    def constant_step(self, track: int) -> bool:
        s = self.steps[track]
        return bool(s is not None and s[1] is not None and s[1] > 0 and s[2])

    def track_range(self, track: int) -> np.ndarray:
        r = self.ranges[track]
        return np.empty(0) if r is None or r[0] > r[1] else np.array(r)


def runs_of(batch, by_cols) -> list[tuple[int, int]]:
    """[(start, stop)] of the rows of ``batch`` that share their ``by_cols`` values."""
    n = batch.num_rows
    if not by_cols or n == 0:
        return [(0, n)]
    new = np.zeros(n, dtype=bool)
    for c in by_cols:
        new[1:] |= ~_same_as_previous(batch.column(c))
    starts = np.concatenate([[0], np.flatnonzero(new)])
    return list(zip(starts.tolist(), starts[1:].tolist() + [n]))


def _same_as_previous(col) -> np.ndarray:
    import pyarrow as pa
    import pyarrow.compute as pc

    col = col.combine_chunks() if isinstance(col, pa.ChunkedArray) else col
    nulls = col.is_null().to_numpy(zero_copy_only=False)
    if pa.types.is_floating(col.type):
        v = col.cast(pa.float64()).fill_null(0.0).to_numpy(zero_copy_only=False)
        same = (v[1:] == v[:-1]) | (np.isnan(v[1:]) & np.isnan(v[:-1]))
    else:
        eq = pc.equal(col.slice(1), col.slice(0, len(col) - 1))
        same = eq.fill_null(False).to_numpy(zero_copy_only=False)
    return np.where(nulls[1:] | nulls[:-1], nulls[1:] & nulls[:-1], same)


def track_key(batch, by_cols, row: int) -> tuple:
    """The --by values of one row, as a key that is equal where _key_codes gives one code."""
    out = []
    for c in by_cols:
        v = batch.column(c)[row].as_py()
        out.append(("nan",) if isinstance(v, float) and v != v else v)
    return tuple(out)


class Scan:
    """What the first read found (see the module docstring)."""

    def __init__(self):
        self.rows = 0
        self.starts: list[int] = []  # each track's first data row (0-based)
        self.counts: list[int] = []  # each track's rows
        self.columns: dict[str, ColumnStats] = {}
        self.kinds: dict[str, str] = {}
        self.times: TimeRep | None = None
        self.decimal = None  # (unit, fraction digits) when the times are exact decimal ns
        self.unit = None


def batch_kind(arr, text: bool) -> tuple[object, str]:
    """(the batch's column as the whole-file path would type it alone, its kind)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    arr = arr.combine_chunks() if isinstance(arr, pa.ChunkedArray) else arr
    typ = arr.type
    if text and (pa.types.is_string(typ) or pa.types.is_large_string(typ)):
        new = infer_column(arr)
        if new.type == typ:
            blank = pc.equal(pc.utf8_trim_whitespace(arr), "")
            if len(arr) == 0 or pc.all(pc.fill_null(blank, True)).as_py():
                return arr, "empty"
            return arr, "string"
        arr, typ = new, new.type
    if pa.types.is_floating(typ):
        return arr, "float"
    if pa.types.is_integer(typ):
        return arr, "int"
    return arr, str(typ)


def scan_input(path: str, read_options, numeric, time: str, by_cols, others, time_unit, max_gap=None) -> Scan:
    """Read ``path`` once (the same batches as the whole-file path) and gather a :class:`Scan`;
    :class:`Unstreamable` when the input is not sorted or a column cannot be decided in pieces."""
    from ..io.timetext import decimal_ns
    from pyarrow import types as pa_types

    s = Scan()
    s.columns = {c: ColumnStats() for c in others}
    known = time_unit or unit_from_name(time)
    u0 = known or "s"  # decimal text: checked against the unit found from the values at the end
    num, ns = TimeRep(max_gap is None, known is None), TimeRep(max_gap is None, False)
    dec_alive, inexact, digits = True, False, 0
    finished: set = set()
    last_key = None
    with open_table(path, read_options) as src:
        text = src.format != "parquet"
        for batch in src.batches(numeric=numeric):
            n = batch.num_rows
            if n == 0:
                continue
            typed = {c: batch_kind(batch.column(c), text) for c in others}
            runs, new_first, last_key = _runs(s, typed, by_cols, n, finished, last_key)
            tcol = batch.column(time)
            if not text and not (pa_types.is_integer(tcol.type) or pa_types.is_floating(tcol.type)):
                raise Unstreamable(f"the time column is of type {tcol.type}")
            v = numeric_times(tcol)
            if v is None or tcol.null_count:
                raise Unstreamable("the time column is not numbers in every row")
            if text and v.dtype.kind == "f":  # decimal text beyond a double: as decimal_ns decides
                full = decimal_ns(tcol, u0) if dec_alive else None
                dec_alive = full is not None
                if not inexact:
                    inexact = decimal_ns(tcol, u0, inexact_only=True) is not None
                if inexact and not dec_alive:
                    raise Unstreamable("the time column's decimal text is exact in some rows only")
                if full is not None:
                    digits = max(digits, full[1])
                    ns.add(full[0], runs, new_first, _where(by_cols))
            else:
                dec_alive = False
            num.add(v, runs, new_first, _where(by_cols))
            for c in others:
                s.columns[c].add(typed[c][0], typed[c][1], runs, new_first)
            s.rows += n
    if text and inexact and not dec_alive:
        raise Unstreamable("the time column's decimal text is exact in some rows only")
    s.kinds = {c: st.kind() for c, st in s.columns.items()}
    unit = time_unit or unit_from_name(time) or num.unit(None)[0]
    s.unit = unit
    if text and dec_alive and inexact:
        if unit != u0:
            raise Unstreamable("decimal time text in a unit found from its values")
        s.times, s.decimal = ns, (unit, digits)
    else:
        s.times = num
    return s


def _runs(s: Scan, typed, by_cols, n: int, finished: set, last_key):
    """(the batch's runs of rows of one track, whether its first run starts a track, the last
    track's key); each new track is entered in ``s`` (its first row, rows)."""
    if not by_cols:
        new_first = not s.starts
        if new_first:
            s.starts.append(0)
            s.counts.append(0)
        s.counts[-1] += n
        return [(0, n)], new_first, last_key
    import pyarrow as pa

    keys = pa.table({c: typed[c][0] for c in by_cols})
    runs = runs_of(keys, by_cols)
    first_key = track_key(keys, by_cols, 0)
    new_first = last_key is None or first_key != last_key
    for j, (a, b) in enumerate(runs):
        k = first_key if j == 0 else track_key(keys, by_cols, a)
        if j > 0 or new_first:
            if k in finished:
                raise Unstreamable(f"the rows of track {_show(by_cols, k)} are not together "
                                   f"(it comes back at data row {s.rows + a + 1})")
            if last_key is not None:
                finished.add(last_key)
            s.starts.append(s.rows + a)
            s.counts.append(0)
            last_key = k
        s.counts[-1] += b - a
    return runs, new_first, last_key


def _where(by_cols):
    return lambda i: f"track {i + 1}" if by_cols else "the input"


def _show(by_cols, key) -> str:
    return ", ".join(f"{c}={v!r}" for c, v in zip(by_cols, key))
