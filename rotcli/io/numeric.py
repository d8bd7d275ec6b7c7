"""Raw text cells -> numbers: parsing rotation columns, and exact type inference."""

from __future__ import annotations

import re
from typing import Sequence

import numpy as np

from ..errors import RotcliError
from .arrays import numpy_to_arrow

# Cells that mean "no value" in a numeric column (besides the empty cell).
NA_TOKENS = ("NA", "N/A", "n/a", "na", "null", "NULL", "Null", "None", "none", "#N/A", "-", "?")
_PLAIN_INT = r"^(0|-?[1-9][0-9]*)$"  # round-trips exactly as text: no '+', no leading zeros
_ANY_INT = r"^[+-]?[0-9]+$"


# Cells that Arrow's cast and Python's float() read alike (both round correctly, and both
# overflow to inf): small chunks of them are parsed without importing pyarrow.compute
# (30 ms, more than a small job's work).  Anything else takes Arrow's path.
_SIMPLE_FLOAT = re.compile(r"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?")
_SMALL_CHUNK = 4096


def _parse_simple(arr):
    """A small string array of simple numbers (or empty cells) -> float64 Arrow array, or None."""
    match = _SIMPLE_FLOAT.fullmatch
    vals = arr.to_pylist()
    out = np.empty(len(vals), dtype=np.float64)
    for i, v in enumerate(vals):
        if v is None or v == "":
            out[i] = np.nan
        elif match(v):
            out[i] = float(v)
        else:
            return None
    return numpy_to_arrow(out)


def _pa():
    import pyarrow as pa
    import pyarrow.compute as pc

    return pa, pc


def _clean(arr):
    """Trim blanks; empty and NA tokens -> null."""
    pa, pc = _pa()
    t = pc.utf8_trim_whitespace(arr)
    na = pc.or_(pc.equal(t, ""), pc.is_in(t, value_set=pa.array(NA_TOKENS)))
    return pc.if_else(na, pa.scalar(None, pa.string()), t)


def parse_float_column(arr, column: str, source: str, row_offset: int = 0, where=None):
    """A string (or numeric) Arrow array -> float64 numpy-friendly Arrow array, nulls as NaN.

    ``row_offset``: data rows before this chunk, so errors name the row in the whole file;
    ``where``: 1-based data row -> its text in messages (default 'row R').
    """
    import pyarrow as pa

    if isinstance(arr, pa.ChunkedArray):
        arr = arr.combine_chunks()
    if pa.types.is_float64(arr.type) and not arr.null_count:
        return arr  # Parquet's float columns: nothing to do (and no pyarrow.compute import)
    if pa.types.is_string(arr.type) and len(arr) <= _SMALL_CHUNK:
        out = _parse_simple(arr)
        if out is not None:
            return out
    pa, pc = _pa()
    if pa.types.is_dictionary(arr.type):
        arr = arr.cast(arr.type.value_type)
    if pa.types.is_floating(arr.type) or pa.types.is_integer(arr.type) or pa.types.is_boolean(arr.type) \
            or pa.types.is_decimal(arr.type) or pa.types.is_null(arr.type):
        out = pc.cast(arr, pa.float64())
        return pc.fill_null(out, float("nan")) if out.null_count else out
    if pa.types.is_large_string(arr.type):
        arr = arr.cast(pa.string())
    if not pa.types.is_string(arr.type):
        raise RotcliError(
            f"{source}: column {column!r} holds {arr.type} values, not numbers; "
            "pick other columns with -c/--columns"
        )
    try:
        out = pc.cast(arr, pa.float64())
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
        cleaned = _clean(arr)
        try:
            out = pc.cast(cleaned, pa.float64())
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
            _raise_bad_cell(arr, cleaned, column, source, row_offset, where)
    if out.null_count:
        out = pc.fill_null(out, float("nan"))
    return out


def _clip(text: str, width: int = 60) -> str:
    return text if len(text) <= width else text[: width - 3] + "..."


def _raise_bad_cell(raw, cleaned, column, source, row_offset, where=None):
    values = cleaned.to_pylist()
    for k, v in enumerate(values):
        if v is None:
            continue
        try:
            float(v)
        except ValueError:
            bad = raw[k].as_py()
            break
    else:  # pragma: no cover - Arrow refused something Python accepts (e.g. '1_000')
        k, bad = 0, values[0]
        for k, v in enumerate(values):
            if v is not None and "_" in v:
                bad = raw[k].as_py()
                break
    at = where(row_offset + k + 1) if where is not None else f"row {row_offset + k + 1}"
    raise RotcliError(
        f"{source}: {at}, column {_clip(repr(column), 60)}: {_clip(repr(bad))} is not a number; "
        "this column must hold numbers, empty cells or NaN (check -c/--columns, "
        "--delimiter, --skip-rows)"
    )


def infer_column(arr):
    """One raw-text column -> int64 / float64 where exact, else unchanged.

    int64: every non-empty cell a plain integer that reads back as the same text (no
    leading zeros like '00472', no '+', fits int64).  float64: every non-empty cell a
    number and at least one not an integer.  Blanks around a cell are ignored; empty cells
    become nulls.  A column that is all empty, holds text or zero-padded codes stays a string.
    """
    pa, pc = _pa()
    if isinstance(arr, pa.ChunkedArray):
        arr = arr.combine_chunks()
    if not (pa.types.is_string(arr.type) or pa.types.is_large_string(arr.type)):
        return arr
    if len(arr) == 0:
        return arr
    # Space-padded numbers (OpenSim .mot: '      0.50000000') are numbers too.
    trimmed = pc.utf8_trim_whitespace(arr)
    empty = pc.equal(trimmed, "")
    if arr.null_count:
        empty = pc.fill_null(empty, True)
    n_empty = pc.sum(empty).as_py() or 0
    if n_empty == len(arr):
        return arr
    vals = pc.if_else(empty, pa.scalar(None, arr.type), trimmed) if n_empty else trimmed
    any_int = pc.match_substring_regex(vals, _ANY_INT)
    all_int = pc.all(any_int, skip_nulls=True).as_py()
    if all_int:
        plain = pc.all(pc.match_substring_regex(vals, _PLAIN_INT), skip_nulls=True).as_py()
        if not plain:
            return arr  # zero-padded codes or '+1': keep the text
        try:
            return pc.cast(vals, pa.int64())
        except (pa.ArrowInvalid, OverflowError):
            return arr  # beyond int64: a float would round it, so keep the text
    try:
        return pc.cast(vals, pa.float64())
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
        return arr


def infer_types(table, columns: Sequence[str] | None = None):
    """Raw-text columns of ``table`` (all, or those named) -> int64/float64 where exact."""
    names = table.column_names if columns is None else list(columns)
    out = table
    for name in names:
        i = out.schema.get_field_index(name)
        if i < 0:
            continue
        col = out.column(i)
        new = infer_column(col)
        if new is not col and new.type != col.type:
            out = out.set_column(i, out.schema.field(i).with_type(new.type), new)
    return out


def text_type_name(arr) -> str:
    """What a raw-text column holds: int64, float64, string or empty (for `rotcli info`)."""
    pa, pc = _pa()
    if isinstance(arr, pa.ChunkedArray):
        arr = arr.combine_chunks()
    if not (pa.types.is_string(arr.type) or pa.types.is_large_string(arr.type)):
        return str(arr.type)
    new = infer_column(arr)
    if new.type == arr.type:
        empty = pc.equal(arr, "")
        if len(arr) and pc.all(pc.fill_null(empty, True)).as_py():
            return "empty"
        return "string"
    return str(new.type).replace("double", "float64")


