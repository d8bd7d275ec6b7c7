"""The other columns of the rows that ``--fill`` interpolated (docs/clean.md): as ``resample``
does between keys (rotcli.resampling.columns: floats linear, angles on the circle, counters
interpolated and rounded), from the rows around them that were not filled.  Columns
``resample`` holds (ids, codes, text) keep each row's own value; so do the time column,
the rotation columns and every row that was not filled.  A text cell that is replaced
becomes the shortest text that reads back as its value."""

from __future__ import annotations

import numpy as np

from ..io.numeric import infer_column
from ..io.timecols import parse_time_option
from ..reference.resample import find_segments
from ..resampling.columns import plan_columns, resample_other


def interpolate_others(table, rows, t_sec, table_converter, time_label, say=None):
    """``table`` with the other columns of ``rows`` (a mask) interpolated from the rows that
    are not in it, at ``t_sec``; the table unchanged when no row is or fewer than 2 are keys."""
    import pyarrow as pa

    keys = np.flatnonzero(~rows)
    todo = np.flatnonzero(rows)
    if todo.size == 0 or keys.size < 2:
        return table
    rotation = {c for p in table_converter.plans for c in p.columns}

    skip = rotation | set(parse_time_option(time_label, table.column_names, "input").parts)
    typed, kinds = {}, {}
    for c in table.column_names:
        if c in skip:
            continue
        col = infer_column(table.column(c))
        if pa.types.is_floating(col.type) or pa.types.is_integer(col.type):
            typed[c] = col
            kinds[c] = "float" if pa.types.is_floating(col.type) else "int"
    if not typed:
        return table
    values = {c: _numbers(col) for c, col in typed.items()}
    rules = plan_columns(kinds, values.__getitem__)
    idx, frac = find_segments(t_sec[keys], t_sec[todo])
    for c, rule in rules.items():
        v = values[c]
        if kinds[c] == "int" and np.isnan(v[keys]).any():
            continue  # an empty cell among the keys: held, as resample holds such columns
        vk = v[keys] if kinds[c] == "float" else v[keys].astype(np.int64)
        r = resample_other(rule, vk, idx, frac)
        if r is None:
            continue
        table = table.set_column(table.column_names.index(c), c, _put(table.column(c), todo, r))
    return table


def _numbers(col) -> np.ndarray:
    import pyarrow as pa

    if isinstance(col, pa.ChunkedArray):
        col = col.combine_chunks()
    return col.cast(pa.float64()).to_numpy(zero_copy_only=False)


def _text(x) -> str:
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    return repr(float(x))


def _put(col, rows, values):
    """The column with ``rows`` set to ``values`` (text cells as text, numbers as its type)."""
    import pyarrow as pa

    if isinstance(col, pa.ChunkedArray):
        col = col.combine_chunks()
    if pa.types.is_string(col.type) or pa.types.is_large_string(col.type):
        cells = np.array(col.to_pylist(), dtype=object)
        cells[rows] = ["nan" if isinstance(v, float) and np.isnan(v) else _text(v) for v in values.tolist()]
        return pa.array(cells.tolist(), type=col.type)
    out = col.to_numpy(zero_copy_only=False).copy()
    out = out.astype(np.float64) if out.dtype.kind == "f" or np.asarray(values).dtype.kind == "f" else out
    out[rows] = values
    return pa.array(out).cast(col.type, safe=False)
