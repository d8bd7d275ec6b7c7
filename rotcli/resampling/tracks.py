"""The tracks of ``resample --by``: row numbers per distinct key, in order of first appearance."""

from __future__ import annotations

import numpy as np


def _key_codes(col) -> np.ndarray:
    """int64 codes of a --by column: equal values share a code, every NaN one code, nulls -1."""
    import pyarrow as pa
    import pyarrow.compute as pc

    col = col.combine_chunks() if isinstance(col, pa.ChunkedArray) else col
    nulls = col.is_null().to_numpy(zero_copy_only=False)
    if pa.types.is_floating(col.type):
        v = col.cast(pa.float64()).to_numpy(zero_copy_only=False)
        codes = np.unique(v, return_inverse=True)[1].reshape(-1).astype(np.int64)  # NaNs are one value
    else:
        codes = pc.dictionary_encode(col).indices.to_numpy(zero_copy_only=False)
        codes = np.nan_to_num(codes, nan=-1).astype(np.int64) if codes.dtype.kind == "f" else codes.astype(np.int64)
    codes[nulls] = -1
    return codes


def _tracks(table, by_cols) -> list[np.ndarray]:
    """Row numbers of each track, tracks in order of first appearance, rows in file order.

    One stable sort of the key codes: O(n log n) in rows, whatever the number of tracks.
    """
    n = table.num_rows
    if not by_cols:
        return [np.arange(n)]
    codes = [_key_codes(table.column(c)) for c in by_cols]
    if len(codes) == 1:
        key = codes[0]
    else:
        key = np.unique(np.stack(codes, axis=1), axis=0, return_inverse=True)[1].reshape(-1) if n else np.empty(0, np.int64)
    _, first, inv = np.unique(key, return_index=True, return_inverse=True)
    inv = inv.reshape(-1)
    order = np.argsort(first)  # groups in order of first appearance
    rank = np.empty_like(order)
    rank[order] = np.arange(order.shape[0])
    g = rank[inv]
    srt = np.argsort(g, kind="stable")
    bounds = np.flatnonzero(np.diff(g[srt])) + 1
    return np.split(srt, bounds)


def _track_label(table, by_cols, row) -> str:
    vals = [table.column(c)[int(row)].as_py() for c in by_cols]
    shown = [repr(v) if len(repr(v)) <= 40 else repr(v)[:37] + "..." for v in vals]
    return ", ".join(f"{c}={v}" for c, v in zip(by_cols, shown)) + ": "
