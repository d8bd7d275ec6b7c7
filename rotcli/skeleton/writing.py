"""A :class:`Bvh` written through rotcli's BVH writer (rotcli.io.bvh_writer.BvhSink)."""

from __future__ import annotations

import os
import tempfile

from ..io import WriteOptions
from ..io.bvh_writer import BvhSink


class _Template:
    """What BvhSink reads of a source: the HIERARCHY text, channel names, Frame Time."""

    def __init__(self, bvh):
        self.hierarchy_text = bvh.skeleton.hierarchy_text
        self.channel_columns = bvh.skeleton.channel_columns
        self.frame_time_text = bvh.frame_time_text
        self.name = "<skeleton>"


def write_bvh(bvh, path: str, overwrite: bool = False) -> None:
    """Write ``bvh`` (HIERARCHY, then MOTION with its frames) to ``path`` atomically."""
    import pyarrow as pa

    cols = bvh.skeleton.channel_columns
    table = pa.table([pa.array(bvh.values[:, k]) for k in range(len(cols))], names=cols)
    sink = BvhSink(path, WriteOptions(overwrite=overwrite), (), _Template(bvh), frames=bvh.frames)
    with sink:
        sink.write(table)


def bvh_text(bvh) -> str:
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "out.bvh")
        write_bvh(bvh, path)
        with open(path, encoding="utf-8") as f:
            return f.read()
