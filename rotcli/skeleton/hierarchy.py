"""A BVH skeleton: joints, End Sites, parents, OFFSETs, channels (docs/skeleton.md).

:class:`Skeleton` is built from the HIERARCHY text that rotcli.io.bvh keeps as written
(``BvhSource.hierarchy_text``), so the reader's checks (braces, channel names, duplicate
names renamed ``name.1``) hold here too; :func:`read_bvh` opens a file through that reader
and returns the skeleton with its frames as float64 (:class:`Bvh`).

Nodes are the ROOT and JOINTs and, after them in file order, End Sites (named
``<joint>_End``, or ``<joint>_End2`` for a second one); ``parent`` is the index of the parent
node (-1 for the root).  File order is a depth-first preorder, so every parent comes before
its children: forward kinematics walks nodes in that order (:attr:`Skeleton.order`), or
level by level (:attr:`Skeleton.levels`).
"""

from __future__ import annotations

import dataclasses
import re
from fractions import Fraction

import numpy as np

from ..errors import RotcliError, RotcliUsageError
from ..io import ReadOptions, open_table

_SPLIT = re.compile(r"(\s+)")


@dataclasses.dataclass(frozen=True)
class Node:
    """A joint or an End Site of a :class:`Skeleton`."""

    name: str
    parent: int  # node index, -1 for the root
    offset: tuple  # (x, y, z) floats
    channels: tuple  # channel names ('Xposition', ..., 'Zrotation'); () for End Sites
    first: int  # index of the first channel in a frame's values
    end: bool  # an End Site
    offset_line: int  # line of its OFFSET in the hierarchy text (0-based)
    channels_line: int  # line of its CHANNELS (-1: none)

    @property
    def rotation_axes(self) -> str:
        """The rotation channels' axes in channel order ('ZXY', or 'Z' for a hinge)."""
        return "".join(c[0] for c in self.channels if c.endswith("rotation"))

    def channels_of_rotation(self) -> list:
        """The columns of the rotation channels in a frame's values, in channel order."""
        return [self.first + k for k, c in enumerate(self.channels) if c.endswith("rotation")]

    def channel_index(self, name: str) -> int:
        """The column of channel ``name`` in a frame's values, -1 if the node has none."""
        return self.first + self.channels.index(name) if name in self.channels else -1


class Skeleton:
    """The hierarchy of a BVH file; see the module docstring.

    Parameters
    ----------
    nodes : list of Node
        Joints and End Sites in file order (each with its name, parent, OFFSET and channels).
    text : str
        The HIERARCHY text as written (kept for writing).

    Attributes
    ----------
    joint_names : list of str
        The joints (no End Sites), in file order.
    nchannels : int
        The channels of a frame.

    Examples
    --------
    >>> from rotcli.skeleton import Skeleton
    >>> text = '''HIERARCHY
    ... ROOT Hips
    ... {
    ...   OFFSET 0 0 0
    ...   CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
    ...   JOINT Knee
    ...   {
    ...     OFFSET 0 -40 0
    ...     CHANNELS 1 Xrotation
    ...     End Site
    ...     {
    ...       OFFSET 0 -45 0
    ...     }
    ...   }
    ... }'''
    >>> s = Skeleton.from_text(text)
    >>> s.joint_names, s.nchannels, [n.name for n in s.nodes]
    (['Hips', 'Knee'], 7, ['Hips', 'Knee', 'Knee_End'])
    """

    def __init__(self, nodes: list, text: str):
        self.nodes = list(nodes)
        self.hierarchy_text = text
        self.joints = [i for i, n in enumerate(self.nodes) if not n.end]
        self.end_sites = [i for i, n in enumerate(self.nodes) if n.end]
        self.nchannels = sum(len(n.channels) for n in self.nodes)
        self.parents = np.array([n.parent for n in self.nodes], dtype=np.int64)
        depth = []
        for n in self.nodes:
            depth.append(0 if n.parent < 0 else depth[n.parent] + 1)
        self.depth = np.array(depth, dtype=np.int64)
        self.order = np.arange(len(self.nodes))  # parents first (file order)
        self.levels = [np.flatnonzero(self.depth == d) for d in range(int(self.depth.max()) + 1)]
        self._index = {n.name: i for i, n in enumerate(self.nodes)}

    @property
    def joint_names(self) -> list:
        return [self.nodes[i].name for i in self.joints]

    @property
    def channel_columns(self) -> list:
        """``<joint>_<channel>`` in frame order, as rotcli.io.bvh names the table's columns."""
        return [f"{n.name}_{c}" for n in self.nodes for c in n.channels]

    def index(self, name: str) -> int:
        """The node index of joint or End Site ``name`` (a usage error naming the joints if none)."""
        i = self._index.get(name)
        if i is None:
            raise RotcliUsageError(f"no joint {name!r} in the skeleton (joints: {_listing(self.joint_names)})",
                                   option="--joints")
        return i

    def select(self, names, end_sites: bool = False) -> list:
        """Node indices of ``names`` (all joints when None), End Sites after them if asked for."""
        if names is None:
            picked = list(self.joints) + (list(self.end_sites) if end_sites else [])
        else:
            picked = [self.index(n) for n in names]
        return picked

    @classmethod
    def from_text(cls, text: str) -> "Skeleton":
        """Parse HIERARCHY text (as rotcli.io.bvh keeps it: its checks have run)."""
        return cls(_parse(text.split("\n")), text)

    @classmethod
    def from_source(cls, source) -> "Skeleton":
        """The skeleton of an open rotcli.io.bvh.BvhSource (its joint names, renames included)."""
        skel = cls.from_text(source.hierarchy_text)
        names = [j.name for j in source.joints]
        if skel.joint_names != names:  # pragma: no cover - both parsers read the same text
            raise RotcliError(f"{source.name}: internal error: the skeleton's joints differ from the reader's")
        return skel


def _parse(lines: list) -> list:
    """Nodes of HIERARCHY lines (ROOT/JOINT/End Site, braces, OFFSET, CHANNELS)."""
    nodes: list = []
    stack: list = []
    pending = None
    seen: dict = {}
    first = 0
    for li, raw in enumerate(lines):
        line = raw.strip()
        while line:
            word, rest = (re.split(r"\s+", line, maxsplit=1) + [""])[:2]
            key = word.upper()
            if word.startswith("{"):
                stack.append(len(nodes))
                nodes.append(pending)
                pending = None
                line = line[1:].strip()
            elif word.startswith("}"):
                stack.pop()
                line = line[1:].strip()
            elif key in ("ROOT", "JOINT"):
                name = rest[:-1].strip() if rest.endswith("{") else rest
                if name in seen:
                    seen[name] += 1
                    name = f"{name}.{seen[name]}"
                else:
                    seen[name] = 0
                pending = {"name": name, "parent": stack[-1] if stack else -1, "end": False}
                line = "{" if rest.endswith("{") else ""
            elif key == "END":
                parent = stack[-1]
                k = sum(1 for n in nodes if n["end"] and n["parent"] == parent)
                pending = {"name": f"{nodes[parent]['name']}_End{k + 1 if k else ''}", "parent": parent, "end": True}
                line = "{" if rest.endswith("{") else ""
            elif key == "OFFSET":
                node = nodes[stack[-1]]
                try:
                    vals = tuple(float(v) for v in rest.split())
                except ValueError:
                    vals = ()
                if len(vals) != 3:
                    raise RotcliError(f"HIERARCHY line {li + 1}: OFFSET of {node['name']!r} is not three numbers "
                                      f"({rest[:40]!r})")
                node["offset"], node["offset_line"] = vals, li
                line = ""
            elif key == "CHANNELS":
                node = nodes[stack[-1]]
                node["channels"] = tuple(_canon(c) for c in rest.split()[1:])
                node["channels_line"] = li
                line = ""
            else:
                line = ""  # MOTION is not part of the kept text; the reader checked the rest
    out = []
    for n in nodes:
        if "offset" not in n:
            raise RotcliError(f"HIERARCHY: {'End Site' if n['end'] else 'joint'} {n['name']!r} has no OFFSET")
        ch = n.get("channels", ())
        out.append(Node(n["name"], n["parent"], n["offset"], ch, first, n["end"], n["offset_line"],
                        n.get("channels_line", -1)))
        first += len(ch)
    return out


def _canon(c: str) -> str:
    low = c.lower()
    return low[0].upper() + low[1:]


def _listing(names, k: int = 8) -> str:
    names = list(names)
    return ", ".join(names[:k]) + (f", ... ({len(names)} in all)" if len(names) > k else "")


def replace_tokens(line: str, keyword: str, new: list) -> str:
    """``line`` with the words after ``keyword`` (OFFSET, CHANNELS) replaced by ``new`` (the
    whitespace between them kept where the count is unchanged, single spaces otherwise)."""
    parts = _SPLIT.split(line)
    lead = parts[0] == ""
    words = parts[2::2] if lead else parts[0::2]
    start = [w.upper() for w in words].index(keyword) + 1
    if len(words) - start == len(new):
        k0 = 2 if lead else 0
        for i, w in enumerate(new):
            parts[k0 + 2 * (start + i)] = w
        return "".join(parts)
    indent = line[: len(line) - len(line.lstrip())]
    return indent + " ".join(words[:start] + list(new))


@dataclasses.dataclass
class Bvh:
    """A skeleton and its frames, as :func:`rotcli.read_bvh` returns them.

    Parameters
    ----------
    skeleton : Skeleton
    values : ndarray (frames, channels)
        float64 in the skeleton's channel order (degrees, file units).
    frame_time : fractions.Fraction
        Seconds, exact.
    frame_time_text : str
        As written.
    notes : list of str
        What an operation reports (joints kept from a template, ...).

    Examples
    --------
    >>> import rotcli
    >>> b = rotcli.read_bvh("tests/data/bvh_mocapbank_20tab_test.bvh")
    >>> b.frames, b.frame_time, b.times()[:3]
    (455, Fraction(33333, 1000000), array([0.      , 0.033333, 0.066666]))
    """

    skeleton: Skeleton
    values: np.ndarray
    frame_time: Fraction
    frame_time_text: str
    notes: list = dataclasses.field(default_factory=list)

    @property
    def frames(self) -> int:
        return int(self.values.shape[0])

    def times(self) -> np.ndarray:
        """Frame k at k * Frame Time seconds (the double nearest to the exact product)."""
        p, q = self.frame_time.numerator, self.frame_time.denominator
        return np.array([float(Fraction(k * p, q)) for k in range(self.frames)])

    def write(self, path: str, overwrite: bool = False) -> None:
        """Write a BVH file through rotcli's BVH writer (rotcli.io.bvh_writer)."""
        from .writing import write_bvh

        write_bvh(self, path, overwrite=overwrite)

    def text(self) -> str:
        """The BVH file as text (what :meth:`write` writes)."""
        from .writing import bvh_text

        return bvh_text(self)


def read_bvh(path: str, chunk_rows: int = 262144) -> Bvh:
    """A BVH file: its :class:`Skeleton` and frames (float64), read by rotcli.io.bvh.

    Parameters
    ----------
    path : str
        The BVH file.
    chunk_rows : int, optional
        Frames read per batch.

    Returns
    -------
    Bvh

    Raises
    ------
    rotcli.RotcliError
        A file that is not a BVH, or whose frames do not match its channels (one line, the row).

    Examples
    --------
    >>> import rotcli
    >>> b = rotcli.read_bvh("tests/data/bvh_mocapbank_20tab_test.bvh")
    >>> b.values.shape, b.skeleton.joint_names[:3], b.frame_time_text
    ((455, 60), ['Hips', 'Chest', 'Chest2'], '0.033333')
    """
    with open_table(path, ReadOptions(format="bvh", chunk_rows=chunk_rows)) as src:
        if getattr(src, "hierarchy_text", None) is None:
            raise RotcliUsageError(f"{path}: not a BVH file (a skeleton needs a HIERARCHY)", option="--skeleton")
        skel = Skeleton.from_source(src)
        table = src.read_all(numeric=src.channel_columns)
        values = np.empty((table.num_rows, skel.nchannels), dtype=np.float64)
        for k, name in enumerate(src.channel_columns):
            values[:, k] = table.column(name).to_numpy()
        return Bvh(skel, values, src.frame_time, src.frame_time_text)
