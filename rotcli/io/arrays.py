"""numpy <-> Arrow for float (and integer) columns without importing pandas.

pyarrow's own conversions (``pa.array(ndarray)``, ``Array.to_numpy`` even zero-copy,
``ChunkedArray.to_numpy``) import pandas when it is installed: 0.4 s, more than a whole
small job takes.  These go through the buffers instead (zero-copy where possible).
"""

from __future__ import annotations

import numpy as np

_FLOAT = {"double": np.dtype(np.float64), "float": np.dtype(np.float32), "halffloat": np.dtype(np.float16)}


def float_column_to_numpy(col) -> np.ndarray:
    """An Arrow (chunked) array as a float numpy array: ints cast to float64, nulls NaN."""
    chunks = col.chunks if hasattr(col, "chunks") else [col]
    parts = [_chunk_to_numpy(c) for c in chunks]
    if not parts:
        return np.empty(0, dtype=np.float64)
    return parts[0] if len(parts) == 1 else np.concatenate(parts)


def _chunk_to_numpy(chunk) -> np.ndarray:
    import pyarrow as pa

    if not pa.types.is_floating(chunk.type):
        chunk = chunk.cast(pa.float64())
    if chunk.null_count:
        import pyarrow.compute as pc

        chunk = pc.fill_null(chunk, pa.scalar(float("nan"), chunk.type))
    dtype = _FLOAT[str(chunk.type)]
    buf = chunk.buffers()[1]
    if buf is None or len(chunk) == 0:
        return np.empty(0, dtype=dtype)
    return np.frombuffer(buf, dtype=dtype, count=len(chunk), offset=chunk.offset * dtype.itemsize)


def int_column_to_numpy(col) -> np.ndarray:
    """An Arrow (chunked) integer array as int64 numpy; with nulls, float64 with NaN."""
    import pyarrow as pa

    if col.null_count:
        return float_column_to_numpy(col)
    chunks = col.chunks if hasattr(col, "chunks") else [col]
    parts = []
    for c in chunks:
        if c.type != pa.int64():
            c = c.cast(pa.int64())
        buf = c.buffers()[1]
        parts.append(np.empty(0, np.int64) if buf is None or len(c) == 0 else
                     np.frombuffer(buf, dtype=np.int64, count=len(c), offset=c.offset * 8))
    if not parts:
        return np.empty(0, dtype=np.int64)
    return parts[0] if len(parts) == 1 else np.concatenate(parts)


def bool_column_to_numpy(col) -> np.ndarray:
    """An Arrow (chunked) boolean array without nulls as a numpy bool array (its bits unpacked)."""
    chunks = col.chunks if hasattr(col, "chunks") else [col]
    parts = []
    for c in chunks:
        buf = c.buffers()[1]
        if buf is None or len(c) == 0:
            parts.append(np.empty(0, dtype=bool))
            continue
        bits = np.unpackbits(np.frombuffer(buf, dtype=np.uint8), bitorder="little")
        parts.append(bits[c.offset: c.offset + len(c)].astype(bool))
    if not parts:
        return np.empty(0, dtype=bool)
    return parts[0] if len(parts) == 1 else np.concatenate(parts)


def numpy_to_arrow(arr: np.ndarray):
    """A 1-d float32/float64 (or int64: row numbers, integer times) numpy array as an Arrow
    array sharing its memory; other dtypes as float64."""
    import pyarrow as pa

    arr = np.ascontiguousarray(arr)
    typ = pa.float64() if arr.dtype == np.float64 else pa.float32() if arr.dtype == np.float32 else \
        pa.int64() if arr.dtype == np.int64 else None
    if typ is None:
        arr = arr.astype(np.float64)
        typ = pa.float64()
    return pa.Array.from_buffers(typ, len(arr), [None, pa.py_buffer(arr)])


def arrow_array(arr: np.ndarray):
    """``pa.array(arr)`` of a 1-d numpy array, zero-copy (and without importing pandas)
    for float64, float32 and int64; any other dtype through ``pa.array``."""
    if arr.dtype in (np.float64, np.float32, np.int64):
        return numpy_to_arrow(arr)
    import pyarrow as pa

    return pa.array(arr)


def take_rows(col, rows: np.ndarray | None):
    """``col`` (Arrow) at the row numbers ``rows`` (numpy ints); the column itself when
    ``rows`` is None or every row in order (the whole-file track: no copy)."""
    if rows is None:
        return col
    n = len(col)
    if rows.shape[0] == n and (n == 0 or (rows[0] == 0 and rows[-1] == n - 1 and bool(np.all(np.diff(rows) == 1)))):
        return col
    return col.take(numpy_to_arrow(rows.astype(np.int64, copy=False)))
