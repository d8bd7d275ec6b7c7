"""Rows as text: the cells of prepared Arrow columns formatted exactly as rotcli writes them
(pyarrow's writer for shortest round-trip floats, RFC 4180 quoting only where a cell needs
it, a --float-format applied in Python).  Every function here works row by row, so a
slice of rows gives exactly those rows' bytes (rotcli.io.textpieces relies on it)."""

from __future__ import annotations

import re

import numpy as np


def _format_floats(arr, spec):
    import pyarrow as pa

    f, pct = spec
    if isinstance(arr, pa.ChunkedArray):
        arr = arr.combine_chunks()
    valid = None if arr.null_count == 0 else np.asarray(arr.is_valid())
    vals = arr.to_numpy(zero_copy_only=False).astype(np.float64).tolist()
    # map over Python floats: about 2x faster than numpy.char.mod
    txt = list(map(f.__mod__, vals)) if pct else [format(v, f) for v in vals]
    return pa.array(txt, type=pa.string(), mask=None if valid is None else ~valid)


def _needs_quoting(col, special: bytes) -> bool:
    """Whether a cell of a string (chunked) array holds one of the ``special`` bytes (the
    delimiter, a quote, CR or LF).  Looks at the UTF-8 data buffers directly: in UTF-8
    these ASCII bytes only ever stand for themselves (and pyarrow.compute, 30 ms to
    import, stays out of a small job)."""
    for chunk in (col.chunks if hasattr(col, "chunks") else [col]):
        if len(chunk) == 0:
            continue
        _, offsets, data = chunk.buffers()
        if data is None:
            continue
        offs = np.frombuffer(offsets, dtype=np.int32, count=len(chunk) + 1, offset=chunk.offset * 4)
        raw = np.frombuffer(data, dtype=np.uint8)[int(offs[0]):int(offs[-1])]
        if np.isin(raw, np.frombuffer(special, dtype=np.uint8)).any():
            return True
    return False


def _format_rows(t2, quote, delim):
    """The text of the rows of ``t2`` (prepared columns): pyarrow's writer where no cell
    needs quotes, else :func:`_join_rows`.  Row by row: a slice gives its rows' bytes."""
    if not any(quote):
        import pyarrow as pa
        import pyarrow.csv as pcsv

        buf = pa.BufferOutputStream()
        pcsv.write_csv(t2, buf, pcsv.WriteOptions(include_header=False, delimiter=delim,
                                                  quoting_style="none", batch_size=8192))
        return buf.getvalue()
    return _join_rows(t2.columns, quote, delim)


def _join_rows(cols, quote, delim) -> bytes:
    """Rows as CSV bytes, quoting (RFC 4180) only the cells that need it."""
    import pyarrow as pa
    import pyarrow.compute as pc

    pat = "[" + re.escape(delim) + '"\r\n]'
    parts = []
    for col, q in zip(cols, quote):
        if not pa.types.is_string(col.type):
            col = pc.cast(col, pa.string())
        if q:
            quoted = pc.binary_join_element_wise('"', pc.replace_substring(col, '"', '""'), '"', "")
            col = pc.if_else(pc.fill_null(pc.match_substring_regex(col, pat), False), quoted, col)
        parts.append(pc.cast(col, pa.large_string()))
    large = pa.large_string()
    lines = pc.binary_join_element_wise(*parts, pa.scalar(delim, large), null_handling="replace",
                                        null_replacement="")
    lines = pc.binary_join_element_wise(lines, pa.scalar("", large), pa.scalar("\n", large))
    if isinstance(lines, pa.ChunkedArray):
        lines = lines.combine_chunks()
    offs = np.frombuffer(lines.buffers()[1], dtype=np.int64)[lines.offset: lines.offset + len(lines) + 1]
    return memoryview(lines.buffers()[2])[int(offs[0]):int(offs[-1])]
