"""Everything a plot shows, read and computed from the files (no matplotlib here).

:func:`prepare` reads INPUT with rotcli's reader, finds its rotation groups as `rotcli
convert` does (or takes them from ``-c``), converts each group with a
:class:`rotcli.Converter` to unit quaternions (for the angular speed and the NaN rows) and
to the representation shown, and finds the rows worth a mark.  Each ``--compare`` file is
matched to INPUT's groups by column names (then by group name) and put on the same time
axis.  The series stay whole here; :mod:`rotcli.plot.decimate` reduces them to the
figure's resolution when they are drawn.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import RotcliError, RotcliUsageError
from ..specs import Spec, parse_spec
from .series import angular_speed, finite_or_nan, gaps, sign_flips, unwrap_angles

MAX_GROUPS = 16
_QUAT = parse_spec("quat")
_EPOCH_S = 1e5  # a first time beyond this many seconds is shown relative to itself
_UNIT_SCALE = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}


@dataclass
class Track:
    """One file's series for one rotation group."""

    source: str
    x: np.ndarray  # (n,) seconds (or row numbers)
    values: np.ndarray | None  # (n, k) in the shown representation; None: speed only
    speed_x: np.ndarray  # (n - 1,) midpoints between rows
    speed: np.ndarray  # (n - 1,) degrees per second (or per row)


@dataclass
class Marks:
    nan_rows: np.ndarray  # rows that are not rotations (NaN, zero quaternion, det <= 0)
    gimbal_rows: np.ndarray  # Euler rows at gimbal lock (when Euler angles are shown)
    sign_flips: np.ndarray  # rows whose quaternion flips sign against the previous row
    gaps: np.ndarray  # rows i with x[i+1] - x[i] > 10 median steps


@dataclass
class GroupPlot:
    name: str
    columns: tuple
    spec: Spec  # what the file holds
    shown: Spec | None  # what is drawn (None: the angular speed only)
    labels: list  # one per component
    ylabel: str
    main: Track
    marks: Marks
    others: list = field(default_factory=list)  # Tracks of --compare files (or None: no match)


@dataclass
class PlotData:
    source: str
    rows: int
    xlabel: str
    speed_unit: str
    groups: list
    compare_sources: list
    x_range: tuple
    notes: list = field(default_factory=list)


@dataclass
class _Read:
    name: str
    groups: list  # rotcli.io.Group
    arrays: list  # (n, k) float64 per group
    t: np.ndarray | None  # raw time values (int64 or float64), None: no time column
    time_col: str | None
    notes: list


def parse_shown(text: str | None):
    """``--as``: None (the file's own representation), 'speed', or a Spec."""
    if text is None:
        return None
    if text.strip().lower() == "speed":
        return "speed"
    return parse_spec(text, "--as")


def prepare(input, ropts, converter, *, col_groups=None, from_spec=None, shown=None, time_col=None,
            time_unit=None, compare=(), unwrap=True) -> PlotData:
    """Read INPUT (and the --compare files) and compute what the figure shows.

    ``converter``: a :class:`rotcli.Converter`, or a function of the number of rows (the
    longest file's) that makes one once every file is read (a small job then needs no
    OpenCL device: see ``rotcli.cli.options.make_converter``)."""
    from ..io import ReadOptions

    main = _read(input, ropts, time_col=time_col, auto_time=time_col is None,
                 pick=lambda src, tcol: _main_groups(src, tcol, col_groups, from_spec))
    notes = list(main.notes)
    rows = main.arrays[0].shape[0] if main.arrays else 0
    if rows == 0:
        raise RotcliError(f"{main.name}: no data rows to plot")
    others = []
    for path in compare or ():
        opts = ReadOptions(chunk_rows=ropts.chunk_rows)
        other = _read(path, opts, time_col=main.time_col, auto_time=False, compare_to=main.name,
                      pick=lambda src, tcol: _compare_groups(src, tcol, main))
        notes += other.notes
        others.append((other, next(a.shape[0] for a in other.arrays if a is not None)))  # one matched
    if callable(converter) and not hasattr(converter, "convert_array"):
        converter = converter(max([rows] + [n for _, n in others]))
    tb = _TimeBase(main.time_col, main.t, time_unit, main.name)
    x = tb.x(main.t, rows)
    groups = []
    for g, a in zip(main.groups, main.arrays):
        view = g.spec if shown is None else (None if shown == "speed" else shown)
        track, marks = _analyse(converter, a, g.spec, view, x, unwrap, main.name, with_marks=True)
        groups.append(GroupPlot(name=_group_name(g, len(groups)), columns=tuple(g.columns), spec=g.spec,
                                shown=view, labels=_labels(g, view), ylabel=_ylabel(view, unwrap),
                                main=track, marks=marks))
    marks_gaps = gaps(x) if tb.has_time else np.empty(0, dtype=np.int64)
    for gp in groups:
        gp.marks.gaps = marks_gaps
        gp.main.speed[marks_gaps] = np.nan  # no speed across a gap: the line breaks there
    for other, n in others:
        ox = tb.x(other.t, n)
        for gp, og, oa in zip(groups, other.groups, other.arrays):
            if og is None:
                gp.others.append(None)
                continue
            track, _ = _analyse(converter, oa, og.spec, gp.shown, ox, unwrap, other.name, with_marks=False)
            gp.others.append(track)
    sources = [other.name for other, _ in others]
    xs = [gp.main.x for gp in groups[:1]] + [t.x for gp in groups for t in gp.others if t is not None]
    finite = [v[np.isfinite(v)] for v in xs]
    finite = [v for v in finite if v.size]
    if not finite:
        raise RotcliError(f"{main.name}: the --time column {main.time_col!r} holds no finite value")
    lo = min(float(v.min()) for v in finite)
    hi = max(float(v.max()) for v in finite)
    return PlotData(source=main.name, rows=rows, xlabel=tb.label, speed_unit=tb.speed_unit, groups=groups,
                    compare_sources=sources, x_range=(lo, hi), notes=notes)


# -- reading ------------------------------------------------------------------------------

def _main_groups(src, time_col, col_groups, from_spec):
    from ..io import describe_groups, discover_groups, group_from_columns

    notes = []
    if col_groups:
        groups = [group_from_columns(g, from_spec, src.columns, src.name) for g in col_groups]
    else:
        cands = [c for c in src.columns if c != time_col]
        groups = discover_groups(cands, from_spec, source_name=src.name)
        notes.append(describe_groups(groups, src.name))
    if len(groups) > MAX_GROUPS:
        raise RotcliUsageError(
            f"{src.name}: {len(groups)} rotation groups are too many for one figure (at most {MAX_GROUPS}); "
            "pick some with -c/--columns (once per group) and --from", option="--columns")
    if time_col is not None:
        for g in groups:
            if time_col in g.columns:
                raise RotcliUsageError(f"{src.name}: --time {time_col!r} is one of the rotation columns "
                                       f"({', '.join(g.columns)})", option="--time")
    return groups, notes


def _compare_groups(src, time_col, main: _Read):
    """For each of INPUT's groups, the same group in a --compare file (or None)."""
    from ..io import Group, derive_prefix, discover_groups

    have = set(src.columns)
    found = None
    out, notes = [], []
    for g in main.groups:
        if set(g.columns) <= have:  # the same columns: the same representation
            out.append(Group(tuple(g.columns), g.spec, g.prefix))
            continue
        if found is None:
            try:
                found = discover_groups([c for c in src.columns if c != time_col], None, source_name=src.name)
            except RotcliError:
                found = []
        name = g.prefix or derive_prefix(list(g.columns))
        same = [h for h in found if name and h.prefix == name]
        if not same and len(main.groups) == 1 and len(found) == 1:
            same = found
        out.append(same[0] if same else None)
    missing = [_group_name(g, i) for i, (g, o) in enumerate(zip(main.groups, out)) if o is None]
    if len(missing) == len(out):
        raise RotcliError(
            f"{src.name}: --compare: no rotation group matches {main.name}'s "
            f"({'; '.join(', '.join(g.columns) for g in main.groups[:4])}); the file's columns are: "
            f"{', '.join(src.columns[:12])}{', ...' if len(src.columns) > 12 else ''}")
    if missing:
        notes.append(f"note: {src.name}: no rotation group matches {', '.join(missing)}; drawn from "
                     f"{main.name} alone")
    return out, notes


def _read(path, ropts, *, time_col, auto_time, pick, compare_to=None) -> _Read:
    from ..io import open_table
    from ..io.arrays import float_column_to_numpy
    from ..io.inspect import find_time_column
    from ..io.readahead import read_ahead

    with open_table(path, ropts) as src:
        notes = []
        if time_col is not None and time_col not in src.columns:
            whose = f" (the time column of {compare_to})" if compare_to else ""
            raise RotcliUsageError(
                f"{src.name}: no time column {time_col!r}{whose}; the columns are: "
                f"{', '.join(src.columns[:12])}{', ...' if len(src.columns) > 12 else ''}", option="--time")
        groups, more = pick(src, None if auto_time else time_col)
        notes += more
        rot = [c for g in groups if g is not None for c in g.columns]
        if auto_time:
            cands = [c for c in find_time_column(src.columns) if c not in rot]
            time_col = cands[0] if cands else None
        parts = [[] for _ in groups]
        times = []
        row = 0
        for batch in read_ahead(src.batches(numeric=list(dict.fromkeys(rot)))):
            for i, g in enumerate(groups):
                if g is not None:
                    a = np.empty((batch.num_rows, len(g.columns)))
                    for j, c in enumerate(g.columns):
                        a[:, j] = float_column_to_numpy(batch.column(c))
                    parts[i].append(a)
            if time_col is not None:
                t = _time_chunk(batch.column(time_col), time_col, src.name, row, strict=not auto_time)
                if t is None:  # a guessed time column that is not numbers: rows instead
                    notes.append(f"note: {src.name}: column {time_col!r} is not numeric; "
                                 "the x axis is the row number (give --time COL)")
                    time_col, times = None, []
                else:
                    times.append(t)
            row += batch.num_rows
        arrays = [np.concatenate(p) if p else (np.empty((0, g.spec.ncols)) if g is not None else None)
                  for p, g in zip(parts, groups)]
        if time_col is None:
            t = None
        elif all(v.dtype.kind == "i" for v in times):
            t = np.concatenate(times) if times else np.empty(0, np.int64)
        else:
            t = np.concatenate([v.astype(np.float64) for v in times])
        return _Read(src.name, groups, arrays, t, time_col, notes)


def _time_chunk(col, name, source, row_offset, strict):
    """Raw time values of one chunk: int64 (exact) or float64 (NaN for empty cells);
    None for a column that is not numbers when ``strict`` is off."""
    import pyarrow as pa
    import pyarrow.compute as pc

    from ..io.arrays import float_column_to_numpy

    if isinstance(col, pa.ChunkedArray):
        col = pa.concat_arrays(col.chunks) if col.num_chunks != 1 else col.chunk(0)
    if pa.types.is_dictionary(col.type):
        col = col.cast(col.type.value_type)
    if pa.types.is_timestamp(col.type):
        col = pc.cast(pc.cast(col, pa.timestamp("ns")), pa.int64())
    if pa.types.is_large_string(col.type):
        col = col.cast(pa.string())
    if pa.types.is_string(col.type):
        text, col = col, _numbers(col)
        if col is None:
            if not strict:
                return None
            _raise_not_numbers(text, name, source, row_offset)
    if pa.types.is_integer(col.type) and not col.null_count:
        return _int64(col)
    if pa.types.is_integer(col.type) or pa.types.is_floating(col.type) or pa.types.is_decimal(col.type) \
            or pa.types.is_boolean(col.type) or pa.types.is_null(col.type):
        return float_column_to_numpy(col).astype(np.float64, copy=False)
    if not strict:
        return None
    raise RotcliError(f"{source}: --time column {name!r} holds {col.type} values, not numbers")


def _numbers(text):
    """A text column as int64 (every cell an integer) or float64 (NaN for empty and NA
    cells), or None when some cell is not a number.  The plain casts come first: they
    are ~10x faster than the exact inference the writer needs."""
    import pyarrow as pa
    import pyarrow.compute as pc

    from ..io.numeric import NA_TOKENS, infer_column

    first = next((v for v in text.slice(0, 64).to_pylist() if v), "")
    integral = first.strip().lstrip("+-").isdigit()  # a failing int64 cast costs a whole pass
    for typ in ((pa.int64(), pa.float64()) if integral else (pa.float64(),)):
        try:
            return pc.cast(text, typ)
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
            pass
    t = pc.utf8_trim_whitespace(text)
    na = pc.or_(pc.equal(t, ""), pc.is_in(t, value_set=pa.array(NA_TOKENS)))
    cleaned = pc.if_else(pc.fill_null(na, True), pa.scalar(None, pa.string()), t)
    if cleaned.null_count == len(cleaned):
        return pa.nulls(len(cleaned), pa.float64())
    new = infer_column(cleaned)
    return None if pa.types.is_string(new.type) else new


def _raise_not_numbers(text, name, source, row_offset):
    from ..io.numeric import NA_TOKENS

    for k, v in enumerate(text.to_pylist()):
        cell = (v or "").strip()
        if cell and cell not in NA_TOKENS:
            try:
                float(cell)
            except ValueError:
                raise RotcliError(f"{source}: row {row_offset + k + 1}, --time column {name!r}: "
                                  f"{v!r} is not a number") from None
    raise RotcliError(f"{source}: --time column {name!r} is not numeric")  # pragma: no cover


def _int64(arr) -> np.ndarray:
    """An Arrow integer array without nulls as int64 numpy (through its buffer: no pandas)."""
    import pyarrow as pa

    if arr.type != pa.int64():
        arr = arr.cast(pa.int64())
    if len(arr) == 0:
        return np.empty(0, np.int64)
    return np.frombuffer(arr.buffers()[1], dtype=np.int64, count=len(arr), offset=arr.offset * 8).copy()


class _TimeBase:
    """The x axis: the time column in seconds (relative to its first value when that is an
    epoch-like number), or the row number."""

    def __init__(self, column, t, unit, source):
        from ..io.inspect import guess_time_unit

        self.column = column
        self.has_time = column is not None
        if not self.has_time:
            self.scale, self.t0 = 1.0, None
            self.label, self.speed_unit = "row", "deg/row"
            return
        if unit is None:
            unit, _ = guess_time_unit(column, t)
        self.unit = unit
        self.scale = _UNIT_SCALE[unit]
        fin = t[np.isfinite(t)] if t.dtype.kind == "f" else t
        first = fin[0] if fin.size else 0
        self.t0 = first if abs(float(first) * self.scale) > _EPOCH_S else None
        self.speed_unit = "deg/s"
        if self.t0 is None:
            self.label = f"{column} (s)"
        else:
            self.label = f"{column} (s after {self.t0} {unit})"

    def x(self, t, n) -> np.ndarray:
        if not self.has_time:
            return np.arange(n, dtype=np.float64)
        if self.t0 is None:
            return t.astype(np.float64) * self.scale
        if t.dtype.kind == "i" and isinstance(self.t0, (int, np.integer)):
            return (t - np.int64(self.t0)).astype(np.float64) * self.scale  # exact before the cast
        return (t.astype(np.float64) - float(self.t0)) * self.scale


# -- what is drawn ------------------------------------------------------------------------

def _analyse(conv, a, spec, shown, x, unwrap, source, with_marks):
    """(Track, Marks) of one group's rows ``a`` in representation ``spec``."""
    q = conv.convert_array(a, spec, _QUAT)
    valid = ~q.invalid
    qv = np.asarray(q.values, dtype=np.float64)
    sx, sp = angular_speed(qv, x, valid)
    gimbal = np.empty(0, dtype=np.int64)
    values = None
    if shown is not None:
        if shown == spec and shown.kind != "euler":
            values = np.array(a, dtype=np.float64)  # the file's own numbers ...
            values[~valid] = np.nan  # ... but no spike to a zero quaternion: a break, marked red
        else:
            res = conv.convert_array(a, spec, shown)
            if shown == spec:
                values = np.array(a, dtype=np.float64)
                values[~valid] = np.nan
            else:
                values = np.asarray(res.values, dtype=np.float64)
            if shown.kind == "euler":
                from ..reference.convert import STATUS_GIMBAL

                gimbal = np.flatnonzero(res.status & STATUS_GIMBAL)
        if shown.kind == "euler" and unwrap:
            values = unwrap_angles(values, shown.degrees)
        values = finite_or_nan(values)
    marks = None
    if with_marks:
        flips = sign_flips(qv, valid) if spec.is_quat else np.empty(0, dtype=np.int64)
        marks = Marks(nan_rows=np.flatnonzero(~valid), gimbal_rows=gimbal, sign_flips=flips,
                      gaps=np.empty(0, dtype=np.int64))
    return Track(source, x, values, sx, sp), marks


def _group_name(g, i: int) -> str:
    p = (g.prefix or "").strip(" _.-:/[(")
    return p or f"group {i + 1}"


def _labels(g, shown):
    if shown is None:
        return []
    if shown == g.spec:
        p = g.prefix or ""
        return [c[len(p):] if p and c.startswith(p) and len(c) > len(p) else c for c in g.columns]
    return list(shown.default_suffixes())


_NAMES = {"quat": "quaternion", "matrix": "rotation matrix", "rotvec": "rotation vector",
          "mrp": "modified Rodrigues parameters", "gibbs": "Gibbs vector", "6d": "6D (first two matrix columns)"}


def _ylabel(shown, unwrap):
    if shown is None:
        return ""
    unit = "deg" if shown.degrees else "rad"
    if shown.kind == "euler":
        how = "intrinsic" if shown.layout.isupper() else "extrinsic"
        return f"Euler {shown.layout} {how}\n{'unwrapped ' if unwrap else ''}({unit})"
    if shown.kind == "axisangle":
        return f"axis (1), angle ({unit})"
    if shown.kind == "rotvec":
        return f"rotation vector ({unit})"
    return f"{_NAMES[shown.kind]} (1)"
