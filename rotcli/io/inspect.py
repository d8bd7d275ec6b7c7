"""What `rotcli info` reports about a table, computed chunk by chunk (bounded memory)."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ..errors import RotcliError, RotcliUsageError
from .columns import find_groups
from .discover import _candidates, _FAMILY, _label, _natural_spec, derive_prefix
from .numeric import text_type_name
from .textscan import delimiter_name
from .timecols import (
    ColumnView, _is_iso as is_iso, describe, pick_time, time_candidates, to_seconds_scale, numeric_times,
    unit_from_name, unit_from_values,
)

# Two gap rules, on purpose: `info` counts every step over 1.5 median steps (one dropped
# frame is a gap worth knowing about); `plot` draws a band and breaks its speed line, and
# `resample` warns, only past 10 median steps (rotcli.plot.series.GAP_FACTOR): a line broken
# at every dropped frame of a jittery logger says nothing.  info reports both counts.
GAP_STEPS = 1.5
LONG_GAP_STEPS = 10.0

_NUM = r"^\s*[+-]?(\d+\.?\d*([eE][+-]?\d+)?|\.\d+([eE][+-]?\d+)?|[nN][aA][nN]|[iI]nf(inity)?)\s*$"


def _merge_type(a: str | None, b: str) -> str:
    if a is None or a == b:
        return b
    if a == "empty":
        return b
    if b == "empty":
        return a
    if {a, b} == {"int64", "float64"}:
        return "float64"
    return "string"


def _lenient_float(col):
    """(float64 numpy array with NaN for empty/bad, count of non-empty non-numeric cells)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    if isinstance(col, pa.ChunkedArray):
        col = col.combine_chunks()
    if not pa.types.is_string(col.type):
        try:
            return pc.cast(col, pa.float64()).to_numpy(zero_copy_only=False).astype(float), 0
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
            return np.full(len(col), np.nan), len(col)
    ok = pc.fill_null(pc.match_substring_regex(col, _NUM), False)
    empty = pc.fill_null(pc.equal(pc.utf8_trim_whitespace(col), ""), True)
    bad = int(pc.sum(pc.and_(pc.invert(ok), pc.invert(empty))).as_py() or 0)
    vals = pc.if_else(ok, pc.utf8_trim_whitespace(col), pa.scalar(None, pa.string()))
    out = pc.cast(vals, pa.float64()).to_numpy(zero_copy_only=False)
    return np.asarray(out, dtype=float), bad


def time_stats(name: str, t, unit: str = "s", why: str | None = None) -> dict:
    scale = to_seconds_scale(unit)
    out = {"column": name, "unit": unit, "rows": int(len(t))}
    if why:
        out["unit_from"] = why
    if len(t) < 2:
        return out
    if t.dtype.kind == "f":
        good = np.isfinite(t)
        out["missing"] = int((~good).sum())
        t = t[good]
        if len(t) < 2:
            return out
    d = np.diff(t)
    df = d.astype(float) * scale
    pos = df[df > 0]
    out["start"] = float(t[0]) * scale if t.dtype.kind == "f" else int(t[0])
    out["duration_s"] = float((t[-1] - t[0]) * scale) if t.dtype.kind == "f" else float(int(t[-1]) - int(t[0])) * scale
    nonincr = np.nonzero(df <= 0)[0]
    out["non_increasing_steps"] = int(len(nonincr))
    if len(nonincr):
        out["first_non_increasing_row"] = int(nonincr[0]) + 2  # 1-based data row of the later time
    if len(pos):
        med = float(np.median(pos))
        out["median_step_s"] = med
        out["median_rate_hz"] = 1.0 / med if med > 0 else None
        regular = pos[pos <= GAP_STEPS * med]  # gaps are counted below, not as jitter
        dev = regular - med
        out["jitter_std_s"] = float(np.std(dev))
        out["jitter_max_s"] = float(np.max(np.abs(dev)))
        gaps = np.nonzero(df > GAP_STEPS * med)[0]
        out["gaps"] = int(len(gaps))
        out["long_gaps"] = int(np.count_nonzero(df > LONG_GAP_STEPS * med))
        if len(gaps):
            k = int(gaps[np.argmax(df[gaps])])
            out["largest_gap_s"] = float(df[k])
            out["largest_gap_row"] = k + 2
    return out


class _GroupStats:
    def __init__(self, columns, spec, kind):
        self.columns = tuple(columns)
        self.spec = spec
        self.kind = kind  # quat, matrix, euler, other
        self.rows = 0
        self.nan_rows = 0
        self.bad_cells = 0
        self.first_nan_row = None
        self.min = math.inf
        self.max = -math.inf
        self.det_min = math.inf
        self.det_max = -math.inf
        self.flips = 0
        self.wraps = 0
        self.absmax = 0.0
        self.zero_rows = 0  # all-zero quaternions / matrices: not rotations (invalid rows)
        self.first_zero_row = None
        self.prev = None
        self._np = np

    def update(self, a, bad):
        # values like 1e308 overflow in norms and determinants: inf is the honest answer,
        # and a RuntimeWarning on stderr is not for users
        with self._np.errstate(all="ignore"):
            self._update(a, bad)

    def _update(self, a, bad):
        np = self._np
        self.bad_cells += bad
        nan = np.isnan(a).any(axis=1)
        if nan.any() and self.first_nan_row is None:
            self.first_nan_row = self.rows + int(np.argmax(nan)) + 1
        self.nan_rows += int(nan.sum())
        good = a[~nan]
        if self.kind in ("quat", "matrix") and len(a):
            zero = ~nan & (a == 0).all(axis=1)
            if zero.any():
                if self.first_zero_row is None:
                    self.first_zero_row = self.rows + int(np.argmax(zero)) + 1
                self.zero_rows += int(zero.sum())
                good = a[~nan & ~zero]
        if self.kind == "quat" and len(good):
            n = np.linalg.norm(good, axis=1)
            self.min, self.max = min(self.min, float(n.min())), max(self.max, float(n.max()))
        elif self.kind == "matrix" and len(good):
            m = good.reshape(-1, 3, 3)
            if self.spec.layout == "col":
                m = m.transpose(0, 2, 1)
            e = np.linalg.norm(m @ m.transpose(0, 2, 1) - np.eye(3), axis=(1, 2))
            dets = np.linalg.det(m)
            self.min, self.max = min(self.min, float(e.min())), max(self.max, float(e.max()))
            self.det_min, self.det_max = min(self.det_min, float(dets.min())), max(self.det_max, float(dets.max()))
        elif self.kind == "euler" and len(good):
            self.absmax = max(self.absmax, float(np.abs(good).max()))
        # consecutive-row checks across chunk borders (rows with NaN break the chain)
        if self.kind in ("quat", "euler"):
            seq = a if self.prev is None else np.vstack([self.prev[None, :], a])
            if len(seq) >= 2:
                x, y = seq[:-1], seq[1:]
                ok = ~(np.isnan(x).any(axis=1) | np.isnan(y).any(axis=1))
                if self.kind == "quat":
                    dots = np.einsum("ij,ij->i", x[ok], y[ok])
                    self.flips += int((dots < 0).sum())
                else:
                    half = 180.0 if self.spec is not None and self.spec.degrees else math.pi
                    jump = np.abs(y[ok] - x[ok]).max(axis=1) if ok.any() else np.zeros(0)
                    self.wraps += int((jump > half).sum())
            if len(a):
                self.prev = a[-1].copy()
        self.rows += len(a)

    def result(self) -> dict:
        out = {"spec": self.spec.text if self.spec is not None else None, "columns": list(self.columns),
               "prefix": derive_prefix(list(self.columns)), "rows": self.rows, "nan_rows": self.nan_rows}
        if self.first_nan_row is not None:
            out["first_nan_row"] = self.first_nan_row
        if self.bad_cells:
            out["non_numeric_cells"] = self.bad_cells
        if self.kind in ("quat", "matrix"):
            out["invalid_rows"] = self.zero_rows  # all zeros: no rotation
            if self.first_zero_row is not None:
                out["first_invalid_row"] = self.first_zero_row
        fin = math.isfinite(self.min)
        if self.kind == "quat":
            out["norm_min"] = self.min if fin else None
            out["norm_max"] = self.max if fin else None
            out["sign_flips"] = self.flips
        elif self.kind == "matrix":
            out["orthogonality_error_max"] = self.max if fin else None
            out["det_min"] = self.det_min if math.isfinite(self.det_min) else None
            out["det_max"] = self.det_max if math.isfinite(self.det_max) else None
        elif self.kind == "euler":
            out["abs_max"] = self.absmax
            out["wraps"] = self.wraps
        return out


def _header_texts(src, cols) -> dict:
    """name -> its header cell where that is the name behind a comment mark ('#timestamp
    [ns]' read as 'timestamp [ns]'): --time takes both spellings."""
    raw = getattr(getattr(src, "header", None), "raw_text", None) or {}
    return {c: raw[c] for c in cols if c in raw and raw[c] != c and raw[c].lstrip("#/ ") == c}


def inspect_table(src) -> dict:
    """Everything `rotcli info` prints, as a dict (JSON-ready)."""
    cols = list(src.columns)
    report: dict = {"file": src.name, "format": src.format}
    if src.format != "parquet":
        report["delimiter"] = delimiter_name(src.header.delimiter)
        report["data_line"] = src.header.data_line
        if src.header.vendor:
            report["exporter"] = src.header.vendor
        if src.notes:
            report["notes"] = list(src.notes)
    hints: list[str] = []
    try:
        groups = find_groups(src, None, None, tell=False)
        report["groups_error"] = None
    except RotcliError as exc:
        groups = []
        report["groups_error"] = str(exc)
    chosen = {frozenset(g.columns) for g in groups}
    stats = []
    for g in groups:
        kind = g.spec.kind if g.spec.kind in ("quat", "matrix", "euler") else "other"
        stats.append(_GroupStats(g.columns, g.spec, kind))
    others = []
    for c in _candidates(cols):
        if frozenset(c.columns) in chosen:
            continue
        spec = _natural_spec(c)
        fam = _FAMILY[c.kind]
        if fam == "euler":
            cols_xyz = tuple(c.parts[a] for a in "xyz") if spec is None else tuple(c.parts[i] for i in (1, 2, 3))
            others.append(_GroupStats(cols_xyz, spec, "euler"))
        else:
            others.append(None)
        report.setdefault("other_candidates", []).append(_label(c))
    time_cands = time_candidates(cols)
    tvals: dict = {c: [] for tc in time_cands for c in tc.parts}
    types: dict = {}
    rows = 0
    for batch in src.batches():
        rows += batch.num_rows
        for i, c in enumerate(batch.column_names):
            col = batch.column(i)
            t = text_type_name(col) if src.format != "parquet" else str(col.type)
            types[c] = _merge_type(types.get(c), t)
        if rows == batch.num_rows:  # the first batch: ISO-8601 text columns are times whatever their names
            tvals.update({c: [] for c in batch.column_names if c not in tvals and is_iso(batch.column(c))})
        for c in tvals:
            tvals[c].append(batch.column(c))
        for st in stats + [o for o in others if o is not None]:
            parts = [_lenient_float(batch.column(c)) for c in st.columns]
            a = np.column_stack([p[0] for p in parts]) if parts else np.zeros((batch.num_rows, 0))
            st.update(a, sum(p[1] for p in parts))
    report["rows"] = rows
    report["columns"] = [{"name": c, "type": types.get(c, "empty" if src.format != "parquet" else "?")}
                         for c in cols]
    for c, text in _header_texts(src, cols).items():
        report["columns"][cols.index(c)]["header"] = text
    if src.format == "parquet":
        report["columns"] = [{"name": f.name, "type": str(f.type)} for f in src.schema]
    report["groups"] = [s.result() for s in stats]
    euler_other = [o.result() for o in others if o is not None]
    if euler_other:
        report["euler_candidates"] = euler_other
    for g in report["groups"] + euler_other:
        if g.get("abs_max", 0) > 2 * math.pi and not (g.get("spec") or "").endswith(":deg"):
            hints.append(f"Euler columns {', '.join(g['columns'])} reach {g['abs_max']:.4g}, beyond 2*pi: "
                         "they are probably degrees; use --from euler:SEQ:deg")
        if g.get("norm_min") is not None and (g["norm_min"] < 0.99 or g["norm_max"] > 1.01):
            hints.append(f"quaternion norms of {', '.join(g['columns'])} range {g['norm_min']:.4g}.."
                         f"{g['norm_max']:.4g}: they are normalised on input")
    for g in report["groups"]:
        if g.get("invalid_rows"):
            hints.append(f"{g['invalid_rows']} row(s) of {', '.join(g['columns'])} are all zeros (first: data row "
                         f"{g['first_invalid_row']}): not rotations; convert counts them as invalid rows, "
                         "resample skips them")
    flips = [g for g in report["groups"] if g.get("sign_flips")]
    if flips:
        hints.append(f"{sum(g['sign_flips'] for g in flips)} quaternion sign flip(s) between consecutive rows "
                     f"in {len(flips)} group(s): --sign continuous makes tracks continuous (resample does it "
                     "itself)")
    import pyarrow as pa

    try:  # the time column as every verb picks it (timecols.pick_time)
        _, _, tv = pick_time(ColumnView(cols, lambda c: pa.chunked_array(tvals[c], type=tvals[c][0].type)
                                        if tvals.get(c) else pa.array([], pa.string())), None, src.name)
    except RotcliUsageError:
        tv = None
    if tv is not None:
        report["time"] = time_stats(tv.col.label, tv.values, tv.unit, tv.why)
        report["time"]["kind"] = tv.kind
        others = [tc.label for tc in time_cands if tc.label != tv.col.label]
        if others:
            report["time"]["other_time_columns"] = others
        if tv.kind == "number" and tv.why.startswith("integer steps"):
            hints.append(f"time {describe(tv)}: resample reads it so; --time-unit overrides it")
    else:
        report["time"] = None
    report["hints"] = hints
    return report


# The time helpers other modules used before rotcli/io/timecols.py (io/poses.py).
def find_time_column(columns: Sequence[str]) -> list[str]:
    """Single columns whose name says time, best first (timecols.time_candidates)."""
    return [tc.label for tc in time_candidates(columns) if not tc.split]


def _time_values(col):
    """A time column's numbers (int64 exact, or float64), or None when it is not numbers."""
    return numeric_times(col)


def _unit_scale(name: str, values) -> tuple[str, float]:
    """(unit, seconds per unit): from the name, else from the values (timecols)."""
    unit = unit_from_name(name) or unit_from_values(values)[0]
    return unit, to_seconds_scale(unit)
