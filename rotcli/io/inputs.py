"""open_table: the reader for a path (a text or Parquet table, or a BVH file)."""

from __future__ import annotations

from .bvh import BvhSource
from .options import ReadOptions, format_from_path, normalise_format
from .reader import TableSource


def open_table(path: str, opts: ReadOptions | None = None) -> TableSource:
    """Open ``path`` ('-' = stdin) for reading; see :class:`TableSource` (BVH: rotcli.io.bvh)."""
    opts = opts or ReadOptions()
    if (normalise_format(opts.format, "--input-format") or format_from_path(path)) == "bvh":
        return BvhSource(path, opts)
    return TableSource(path, opts)
