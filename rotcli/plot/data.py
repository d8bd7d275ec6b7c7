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

import os
from dataclasses import dataclass, field

import numpy as np

from ..conversion.arrays import Backend, Converter, open_converter  # the engine's Backend, as conversion uses it
from ..errors import RotcliError, RotcliUsageError
from ..io import ReadOptions, RotationGroup, derive_prefix, find_groups, open_table
from ..io.arrays import float_column_to_numpy
from ..io.columns import resolve_time as named_time
from ..io.options import FORMATS, normalise_format
from ..io.readahead import read_ahead
from ..io.timecols import exact_decimal_time
from ..reference.convert import STATUS_GIMBAL
from ..specs import Spec, parse_spec
from .series import RatesView, angular_speed, angular_velocity_rows, finite_or_nan, gaps, sign_flips, unwrap_angles
from .timeaxis import TimeAxis, resolve_time, time_request

MAX_GROUPS = 16
_QUAT = parse_spec("quat")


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
    time: object  # rotcli.io.timecols.TimeValues, None: no time column (rows)
    notes: list
    own_unit: str | None = None  # the format's own time unit (EuRoC, TUM, KITTI, BVH)
    by_name: bool = False  # its time column was named (--time, or INPUT's for a --compare file)
    time_text: object = None  # the time column as read (decimal text is read exactly)

    @property
    def t(self):
        return None if self.time is None else self.time.values

    def exact_unit(self, unit):
        """The unit of the times drawn (``unit``, else the column's own); decimal text that a
        double would change (TUM's 1403715524.907143168) becomes exact int64 ns."""
        if self.time is None:
            return unit
        unit = unit or self.time.unit
        if self.time.kind == "number" and self.time_text is not None:
            tv = exact_decimal_time(self.time, self.time_text, unit, None, None, None)[0]
            if tv.kind == "decimal":
                self.time, unit = tv, "ns"
        return unit


def parse_shown(text: str | None):
    """``--as``: None (the file's own representation), 'speed', or a Spec."""
    if text is None:
        return None
    if text.strip().lower() == "speed":
        return "speed"
    if text.strip().lower().split(":")[0] == "rates":
        frame = (text.strip().lower().split(":") + ["body"])[1]
        if frame not in ("body", "world") or text.count(":") > 1:
            raise RotcliUsageError(f"--as {text!r}: rates, rates:body or rates:world", option="--as")
        return RatesView(frame)
    try:
        return parse_spec(text, "--as")
    except RotcliUsageError as exc:  # the forms of a spec, and the one --as adds
        raise RotcliUsageError(f"{exc}; or speed (the angular speed alone), or rates[:body|world] (the "
                               "angular velocity components)", option="--as") from None


def prepare(input, ropts, backend, *, col_groups=None, from_spec=None, shown=None, time_col=None,
            time_unit=None, compare=(), unwrap=True, on_note=None) -> PlotData:
    """Read INPUT (and the --compare files) and compute what the figure shows.

    ``backend``: a :class:`rotcli.Backend` (or a device, as ``--device``).  A named device is
    opened at once (and checked); otherwise the converter is opened once every file is read,
    for the longest file's row count, so that a small job needs no OpenCL device (the
    backend's small-job rule).  An open :class:`rotcli.Converter` is used as it is.
    ``on_note`` hears the converter's notes (NumPy fallback, kernel builds)."""
    converter = backend if isinstance(backend, Converter) else None
    if converter is None and Backend.of(backend).named:
        converter = open_converter(backend, on_note=on_note)
    main = _read(input, ropts, time=time_col, auto=time_col is None,
                 pick=lambda src, req: _main_groups(src, req, col_groups, from_spec))
    notes = list(main.notes)
    rows = main.arrays[0].shape[0] if main.arrays else 0
    if rows == 0:
        raise RotcliError(f"{main.name}: no data rows to plot")
    others = []
    for spec in compare or ():
        path, fmt = compare_source(spec)
        opts = ReadOptions(format=fmt, chunk_rows=ropts.chunk_rows)
        # its time: INPUT's column name where it has one, else found by its own rules
        other = _read(path, opts, time=None if main.time is None else main.time.col.label,
                      auto=main.time is not None, compare_to=main.name,
                      pick=lambda src, req: _compare_groups(src, req, main))
        if main.time is not None and other.time is None:
            raise RotcliError(f"{other.name}: --compare: no time column to put it on {main.name}'s time axis "
                              "(none found by name, or its times do not increase; KITTI poses have none); "
                              "compare a file with times")
        notes += other.notes
        others.append((other, next(a.shape[0] for a in other.arrays if a is not None)))  # one matched
    if converter is None:
        converter = open_converter(backend, on_note=on_note, rows=max([rows] + [n for _, n in others]))
    tb = TimeAxis(main.time, main.exact_unit(time_unit or main.own_unit))
    x = tb.x(main.t, rows)
    groups = []
    for g, a in zip(main.groups, main.arrays):
        view = g.spec if shown is None else (None if shown == "speed" else shown)
        track, marks = _analyse(converter, a, g.spec, view, x, unwrap, main.name, with_marks=True)
        groups.append(GroupPlot(name=_group_name(g, len(groups)), columns=tuple(g.columns), spec=g.spec,
                                shown=view, labels=_labels(g, view), ylabel=_ylabel(view, unwrap, tb.speed_unit),
                                main=track, marks=marks))
    marks_gaps = gaps(x) if tb.has_time else np.empty(0, dtype=np.int64)
    for gp in groups:
        gp.marks.gaps = marks_gaps
        gp.main.speed[marks_gaps] = np.nan  # no speed across a gap: the line breaks there
    for other, n in others:
        # each file's times in its own unit (a TUM file in seconds beside EuRoC's ns)
        ounit = other.exact_unit(other.own_unit or (time_unit if other.by_name else None))
        ox = tb.x_in(other.t, n, ounit)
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
        raise RotcliError(f"{main.name}: the time column {tb.tv.col.label!r} holds no finite value")
    lo = min(float(v.min()) for v in finite)
    hi = max(float(v.max()) for v in finite)
    return PlotData(source=main.name, rows=rows, xlabel=tb.label, speed_unit=tb.speed_unit, groups=groups,
                    compare_sources=sources, x_range=(lo, hi), notes=notes)


# -- reading ------------------------------------------------------------------------------

def compare_source(spec: str) -> tuple[str, str | None]:
    """``--compare FILE[:FORMAT]`` -> (FILE, FORMAT or None: from its extension).  FORMAT is an
    --input-format name (tum, euroc, kitti, bvh, csv, tsv, txt, parquet); a file whose own name
    ends in ':NAME' is taken whole."""
    text = str(spec)
    if os.path.exists(text) or ":" not in text:
        return text, None
    path, fmt = text.rsplit(":", 1)
    try:
        return path, normalise_format(fmt, "--compare")
    except RotcliUsageError:
        if not os.path.exists(path):
            return text, None  # neither: open_table says that the file is missing

        raise RotcliUsageError(f"--compare {text}: unknown format {fmt!r}; use FILE:FORMAT with one of "
                               f"{', '.join(FORMATS)}", option="--compare") from None


def _main_groups(src, req, col_groups, from_spec):
    notes = []  # as convert and resample find them: -c checked (names that contradict --from), or found
    groups = find_groups(src, col_groups, from_spec, [c for c in src.columns if c not in req.parts],
                         on_note=notes.append)
    if len(groups) > MAX_GROUPS:
        raise RotcliUsageError(
            f"{src.name}: {len(groups)} rotation groups are too many for one figure (at most {MAX_GROUPS}); "
            "pick some with -c/--columns (once per group) and --from", option="--columns")
    if req.explicit:
        for g in groups:
            if req.parts & set(g.columns):
                raise RotcliUsageError(f"{src.name}: --time {req.candidates[0].label!r} is one of the rotation "
                                       f"columns ({', '.join(g.columns)})", option="--time")
    return groups, notes


def _compare_groups(src, req, main: _Read):
    """For each of INPUT's groups, the same group in a --compare file (or None)."""
    have = set(src.columns)
    found = None
    out, notes = [], []
    for g in main.groups:
        if set(g.columns) <= have:  # the same columns: the same representation
            out.append(RotationGroup(g.columns, g.spec, g.prefix))
            continue
        if found is None:
            try:
                found = find_groups(src, (), None, [c for c in src.columns if c not in req.parts], tell=False)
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


def _read(path, ropts, *, time, auto, pick, compare_to=None) -> _Read:
    """One file's rotation groups (``pick(src, request)``) as arrays, and its time."""
    with open_table(path, ropts) as src:
        req = time_request(src, named_time(src, time), auto, compare_to)
        groups, notes = pick(src, req)
        rot = list(dict.fromkeys(c for g in groups if g is not None for c in g.columns))
        raw = {p: [] for p in req.parts if p not in rot}
        parts = [[] for _ in groups]
        from ..io.budget import WholeFile

        guard = WholeFile(src, "plot", "plot a part of it (head -n 1000000 FILE | rotcli plot - -o OUT)")
        for batch in read_ahead(src.batches(numeric=rot)):
            guard(batch.select(rot + list(raw)))
            for i, g in enumerate(groups):
                if g is not None:
                    a = np.empty((batch.num_rows, len(g.columns)))
                    for j, c in enumerate(g.columns):
                        a[:, j] = float_column_to_numpy(batch.column(c))
                    parts[i].append(a)
            for p, chunks in raw.items():
                chunks.extend(batch.column(p).chunks)
        arrays = [np.concatenate(p) if p else (np.empty((0, g.spec.ncols)) if g is not None else None)
                  for p, g in zip(parts, groups)]
        tv, note = resolve_time(req, src.columns, raw, rot)
        if note:
            notes.append(note)
        text = None
        if tv is not None and len(tv.col.parts) == 1 and raw.get(tv.col.parts[0]):
            import pyarrow as pa

            text = pa.chunked_array(raw[tv.col.parts[0]])
        return _Read(src.name, groups, arrays, tv, notes, req.own_unit, req.explicit, text)


# -- what is drawn ------------------------------------------------------------------------

def _analyse(conv, a, spec, shown, x, unwrap, source, with_marks):
    """(Track, Marks) of one group's rows ``a`` in representation ``spec``."""
    q = conv.convert_array(a, spec, _QUAT)
    valid = ~q.invalid
    qv = np.asarray(q.values, dtype=np.float64)
    sx, sp = angular_speed(qv, x, valid)
    gimbal = np.empty(0, dtype=np.int64)
    values = None
    if isinstance(shown, RatesView):
        values = finite_or_nan(angular_velocity_rows(qv, x, valid, shown.frame))
    elif shown is not None:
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


def _ylabel(shown, unwrap, speed_unit="deg/s"):
    if shown is None:
        return ""
    if isinstance(shown, RatesView):
        return f"angular velocity\n{shown.frame} ({speed_unit})"
    unit = "deg" if shown.degrees else "rad"
    if shown.kind == "euler":
        how = "intrinsic" if shown.layout.isupper() else "extrinsic"
        return f"Euler {shown.layout} {how}\n{'unwrapped ' if unwrap else ''}({unit})"
    if shown.kind == "axisangle":
        return f"axis (1), angle ({unit})"
    if shown.kind == "rotvec":
        return f"rotation vector ({unit})"
    return f"{_NAMES[shown.kind]} (1)"
