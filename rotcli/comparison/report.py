"""What ``rotcli compare`` reports: the statistics table, the same as JSON, the per-row
table (``-o``) and the figure (``--plot``)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import RotcliError
from ..io import open_output
from .metrics import STATISTICS

_UNITS = {"trans": "pos", "rel_trans": "pos"}


def _unit(column: str, unit: str) -> str:
    return _UNITS.get(column, unit)


def _fmt(v) -> str:
    if isinstance(v, int):
        return str(v)
    if not math.isfinite(v):
        return "nan"
    return f"{v:.6g}"


def table_text(result) -> str:
    """The compact statistics table, then one line each for what was left out, the offset
    and the alignment (as reusable --pre/--post options)."""
    lines = [f"compare: REF {result.ref} ({result.time_column}, {result.time_unit}), EST {result.est}"]
    head = ["group", "error", "unit"] + list(STATISTICS)
    rows = []
    for g in result.groups:
        res = g.result
        for col, st in res.stats.items():
            rows.append([g.name, col, _unit(col, res.unit)] + [_fmt(st[k]) for k in STATISTICS])
    widths = [max(len(r[k]) for r in rows + [head]) for k in range(len(head))]
    for r in [head] + rows:
        lines.append("  ".join(c.ljust(w) if k < 3 else c.rjust(w) for k, (c, w) in enumerate(zip(r, widths))).rstrip())
    for g in result.groups:
        lines += [f"{g.name}: {line}" for line in _details(g.result)]
    return "\n".join(lines) + "\n"


def _details(res) -> list:
    lo = res.left_out
    out = [f"REF rows used {res.rows.shape[0]}, left out: outside EST {lo['outside']}, in EST gaps over max-dt "
           f"{res.max_dt:.6g} s {lo['est_gap']}, not rotations {lo['ref_invalid']}; EST rows not rotations "
           f"{lo['est_invalid']}"]
    if res.offset is not None:
        out.append(f"time offset found: {res.time_offset!r} s (correlation {res.offset.correlation:.6f}, "
                   f"grid step {res.offset.step:.6g} s); it is used (as --time-offset {res.time_offset!r})")
    elif res.time_offset:
        out.append(f"time offset {res.time_offset!r} s added to EST's times")
    a = res.alignment
    if a.method != "none":
        conv = f", {a.iterations} rounds, {'converged' if a.converged else 'NOT converged'}" if a.method == "both" else ""
        out.append(f"alignment {a.method}{conv}: rotcli convert EST {a.options}")
    p = res.position_alignment
    if p is not None and p.method != "none":
        out.append(f"position alignment {p.method}: scale {p.scale!r}, translation "
                   f"{', '.join(repr(float(v)) for v in p.translation)}")
    return out


def json_dict(result) -> dict:
    """The report as JSON-ready values (NaN as null)."""
    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        return v

    groups = []
    for g in result.groups:
        res = g.result
        a, p = res.alignment, res.position_alignment
        item = {
            "name": g.name, "ref_columns": list(g.ref_columns), "est_columns": list(g.est_columns),
            "unit": res.unit, "rows_used": int(res.rows.shape[0]), "left_out": dict(res.left_out),
            "max_dt": res.max_dt, "time_offset": res.time_offset,
            "stats": {c: {k: clean(v) for k, v in st.items()} for c, st in res.stats.items()},
            "alignment": {"method": a.method, "pre": a.pre, "post": a.post, "options": a.options,
                          "iterations": a.iterations, "converged": a.converged},
        }
        if res.offset is not None:
            item["offset"] = {"offset": res.offset.offset, "correlation": res.offset.correlation,
                              "step": res.offset.step}
        if p is not None:
            item["position_alignment"] = {"method": p.method, "scale": p.scale,
                                          "rotation": np.asarray(p.rotation).tolist(),
                                          "translation": np.asarray(p.translation).tolist()}
        groups.append(item)
    return {"ref": result.ref, "est": result.est, "time_column": result.time_column,
            "time_unit": result.time_unit, "groups": groups}


def _columns(result) -> dict:
    """{name: values} of the per-row table after the time (prefixed by the group's name when
    there are several; relative errors at the pair's first row, NaN elsewhere)."""
    several = len(result.groups) > 1
    cols = {}
    for g in result.groups:
        res = g.result
        pre = f"{g.name}_" if several else ""
        m = res.rows.shape[0]
        for k, v in res.errors.items():
            cols[pre + k] = v
        for k, v in res.relative.items():
            full = np.full(m, np.nan)
            full[res.pairs[0]] = v
            cols[pre + k] = full
    return cols


def write_rows(output, result, ref_side, write, keep_est: bool, inputs) -> None:
    """The per-row table: REF's time column (its values as read), each error column, and
    EST's interpolated quaternion (``est_qw..``) with ``keep_est``; one table for every
    group, so the groups must use the same REF rows."""
    import pyarrow as pa

    rows = result.groups[0].result.rows
    for g in result.groups[1:]:
        if not np.array_equal(g.result.rows, rows):
            raise RotcliError("-o: the groups use different REF rows (NaN rotations in some); compare them "
                              "one at a time with --ref-columns/--est-columns")
    if ref_side.time_text is not None:
        time = ref_side.time_text.take(pa.array(rows))
    else:
        time = pa.array(ref_side.times[rows])
    names, arrays = [result.time_column], [time]
    for k, v in _columns(result).items():
        names.append(k)
        arrays.append(pa.array(np.asarray(v, dtype=np.float64)))
    if keep_est:
        several = len(result.groups) > 1
        for g in result.groups:
            pre = f"{g.name}_" if several else ""
            for j, c in enumerate("wxyz"):
                names.append(f"{pre}est_q{c}")
                arrays.append(pa.array(np.ascontiguousarray(g.result.est_quats[:, j])))
    with open_output(output, write, inputs) as sink:
        sink.write(pa.table(arrays, names=names))


def plot_errors(path, result, overwrite: bool, inputs) -> None:
    """``--plot FILE``: per group, the errors over REF's time and their distribution."""
    from ..plot.errors import ErrorPanel, render_errors

    panels = []
    for g in result.groups:
        res = g.result
        t = res.times.astype(np.float64)
        t = (t - t[0]) * {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}[result.time_unit]
        series = {k: v for k, v in res.errors.items() if k != "trans"}
        trans = {"trans": res.errors["trans"]} if "trans" in res.errors else {}
        panels.append(ErrorPanel(g.name, t, series, res.unit, trans))
    render_errors(path, panels, overwrite, inputs, xlabel=f"{result.time_column} (s from REF's first row)")
