"""Text cells read as bytes, typed as UTF-8 strings over the same buffers (rotcli.io.reader).

Validating UTF-8 took about 0.17 s of CPU a 1e6-row, 5-column CSV (issue 29).  A column
read as numbers needs no check of its own: a cell that parses as a number is ASCII.  The
reader leaves those unchecked and checks one only when its parse fails, so a cell that is
not UTF-8 is still named with the same message (:func:`check_utf8`)."""

from __future__ import annotations

from ..errors import RotcliError


def text_column(col, check: bool = True):
    """A binary (or unchecked string) Arrow array as a string array over its buffers,
    validated as UTF-8 when ``check`` (pyarrow.ArrowInvalid when it is not)."""
    import pyarrow as pa

    text = pa.Array.from_buffers(pa.string(), len(col), col.buffers(), col.null_count, col.offset)
    if check:
        text.validate(full=True)
    return text


def check_utf8(col, name: str, source: str, where, rows_before: int = 0) -> None:
    """Raise the RotcliError naming the first cell of ``col`` (an array or chunked array of
    binary or unchecked strings) that is not UTF-8; ``where(row)`` words the 1-based data
    row.  Returns when every cell is UTF-8."""
    import pyarrow as pa

    for chunk in (col.chunks if isinstance(col, pa.ChunkedArray) else [col]):
        try:
            text_column(chunk)
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
            raw = pa.Array.from_buffers(pa.binary(), len(chunk), chunk.buffers(), chunk.null_count, chunk.offset)
            for k, v in enumerate(raw.to_pylist()):
                try:
                    v.decode("utf-8")
                except UnicodeDecodeError as exc:
                    raise RotcliError(
                        f"{source}: {where(rows_before + k + 1)}, column {_clip(name)!r}: "
                        f"not UTF-8 text (byte 0x{v[exc.start]:02x} at {_clip(repr(v), 60)}); "
                        "save the file as UTF-8 (iconv -f LATIN1 -t UTF-8)"
                    ) from None
                except AttributeError:  # None: an empty cell
                    continue
            raise
        rows_before += len(chunk)


def _clip(text: str, width: int = 40) -> str:
    text = str(text)
    return text if len(text) <= width else text[: width - 3] + "..."
