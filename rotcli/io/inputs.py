"""open_table: the reader for a path (a text or Parquet table, a BVH file, TUM/KITTI/EuRoC poses)."""

from __future__ import annotations

from ..errors import RotcliUsageError, RotcliError
from .options import POSE_LAYOUTS, ReadOptions, format_from_path, normalise_format
from .reader import TableSource


def open_table(path: str, opts: ReadOptions | None = None) -> TableSource:
    """Open ``path`` ('-' = stdin) for reading; see :class:`TableSource` (BVH: rotcli.io.bvh)."""
    opts = opts or ReadOptions()
    fmt = normalise_format(opts.format, "--input-format") or format_from_path(path)
    # the other readers are imported when used: not on every run's path
    if fmt == "bvh":
        from .bvh import BvhSource

        return BvhSource(path, opts)
    if fmt in POSE_LAYOUTS:
        from .poses import PoseSource

        return PoseSource(path, opts, fmt)
    if opts.times_file is not None:
        raise RotcliUsageError("--times-input is for KITTI poses (--input-format kitti), which have no "
                               "time column", option="--times-input")
    src = TableSource(path, opts)
    if fmt is None and [str(c).strip().upper() for c in src.columns] == ["HIERARCHY"]:
        src.close()  # a BVH piped in, or without its .bvh: read once, so it cannot be re-read as one

        raise RotcliError(f"{src.name}: this looks like a BVH file (it starts with HIERARCHY); give "
                          "--input-format bvh, or name it .bvh")
    return src
