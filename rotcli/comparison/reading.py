"""Reading one side of ``rotcli compare`` (REF or EST) from a file: its rotation groups as
arrays, its times in their own unit, and its positions.

Built on the readers of convert and resample: :func:`rotcli.io.open_table` (every input
format, ``FILE:FORMAT`` as plot's ``--compare``), :func:`rotcli.io.find_groups` (``-c`` or
discovery), and the verbs' :func:`rotcli.io.timecols.pick_time` (``--time`` or the
column `rotcli info` names, its unit from ``--time-unit``, the format, the name or the
values).  Positions are the layout's own (TUM, KITTI, EuRoC) or ``--ref-position`` /
``--est-position`` columns.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..errors import RotcliError, RotcliUsageError
from ..io import ReadOptions, find_groups, infer_types, open_table, resolve_names, resolve_time, split_columns
from ..io.arrays import float_column_to_numpy
from ..io.timecols import default_time_column, parse_time_option, pick_time, time_candidates
from ..plot.data import compare_source
from ..specs import Spec, parse_spec


@dataclass(frozen=True)
class SideOptions:
    """How to read one side: ``read`` options, ``columns`` (one 'a,b,c' per group, with
    ``from_spec``), ``time`` (None: found), ``time_unit``, ``position`` ('x,y,z' or None:
    the layout's own)."""

    read: ReadOptions = field(default_factory=ReadOptions)
    columns: Sequence = ()
    from_spec: Spec | str | None = None
    time: str | None = None
    time_unit: str | None = None
    position: str | None = None

    def __post_init__(self):
        put = object.__setattr__
        if self.from_spec is not None and not isinstance(self.from_spec, Spec):
            put(self, "from_spec", parse_spec(str(self.from_spec)))
        texts = [c if isinstance(c, str) else ",".join(map(str, c)) for c in self.columns or ()]
        put(self, "columns", tuple(tuple(g) for g in split_columns(texts, "--columns")))
        if self.columns and self.from_spec is None:
            raise RotcliUsageError("-c/--columns needs --from to say what the columns hold", option="--from")
        if self.position is not None:
            cols = split_columns([self.position], "--position")[0]
            if len(cols) != 3:
                raise RotcliUsageError(f"--position {self.position!r}: give three columns X,Y,Z",
                                       option="--position")


@dataclass
class Side:
    """One side as read: per group its name, spec and (n, k) values; the times in ``unit``."""

    name: str  # the file's name in messages
    label: str  # REF or EST
    time_column: str
    times: np.ndarray  # int64 or float64, as read
    unit: str
    groups: list  # rotcli.io.Group
    values: list  # (n, k) float64 per group
    positions: np.ndarray | None  # (n, 3) or None
    time_text: object = None  # the time column as read (for -o)

    def group_name(self, i: int) -> str:
        p = (self.groups[i].prefix or "").strip(" _.-:/[(")
        return p or f"group {i + 1}"


def split_format(path: str) -> tuple[str, str | None]:
    """``FILE[:FORMAT]`` as plot's ``--compare`` reads it."""
    return compare_source(path)


def read_side(path: str, side: SideOptions, label: str, on_note=None, quiet: bool = False) -> Side:
    """Read REF or EST (``label``) from ``path`` ('-': stdin; ``FILE:FORMAT``)."""
    say = on_note or (lambda line: None)
    path, fmt = split_format(path)
    read = dataclasses.replace(side.read, format=fmt or side.read.format)
    with open_table(path, read) as src:
        time_col = resolve_time(src, default_time_column(src, side.time))
        if time_col is not None:
            time_parts = parse_time_option(time_col, src.columns, src.name).parts
        else:
            time_parts = [p for c in time_candidates(src.columns) for p in c.parts]
        pos_cols = _position_columns(src, side.position, label)
        candidates = [c for c in src.columns if c not in time_parts and c not in (pos_cols or ())]
        groups = find_groups(src, side.columns, side.from_spec, candidates, on_note=say, tell=not quiet)
        rot = [c for g in groups for c in g.columns]
        if time_col is not None and set(time_parts) & set(rot):
            raise RotcliUsageError(f"{src.name}: --time {time_col!r} is one of the rotation columns",
                                   option="--time")
        table = src.read_all(numeric=rot + list(pos_cols or ()))
        for w in src.warnings:
            say(w)
    if table.num_rows < 2:
        raise RotcliError(f"{label} {src.name}: needs at least 2 rows with a time and a rotation, "
                          f"got {table.num_rows}")
    texts = [c for c in time_parts if c in table.column_names and c not in rot]
    table = infer_types(table, [c for c in table.column_names if c not in rot and c not in texts])
    tell = None if quiet else say
    try:
        label_t, unit, tv = pick_time(table, time_col, src.name, side.time_unit, getattr(src, "time_unit", None),
                                      tell)
    except RotcliUsageError as exc:
        if getattr(src, "layout", None) == "kitti":  # KITTI poses have no times of their own
            raise RotcliUsageError(f"{label} {src.name}: KITTI poses have no times; give their times file "
                                   "with --times-input FILE", option="--times-input") from None
        raise RotcliUsageError(f"{label} {exc}", option=exc.option) from None
    if tv is None:
        raise RotcliError(f"{label} {src.name}: the time column {label_t!r} holds no usable times")
    values = [np.stack([float_column_to_numpy(table.column(c)) for c in g.columns], axis=1) for g in groups]
    positions = None
    if pos_cols:
        positions = np.stack([float_column_to_numpy(table.column(c)) for c in pos_cols], axis=1)
    times = np.asarray(tv.values)
    return Side(src.name, label, label_t, times, unit, groups, values, positions,
                table.column(tv.col.parts[0]) if len(tv.col.parts) == 1 else None)


def _position_columns(src, position: str | None, label: str):
    """The three position columns: given, else the pose layout's own, else None."""
    if position is not None:
        cols = resolve_names(src, split_columns([position], "--position")[0], f"--{label.lower()}-position")
        missing = [c for c in cols if c not in src.columns]
        if missing:
            raise RotcliUsageError(f"{src.name}: --{label.lower()}-position: no column {missing[0]!r} "
                                   f"(columns: {', '.join(map(str, src.columns[:12]))})",
                                   option=f"--{label.lower()}-position")
        return tuple(cols)
    own = getattr(src, "position_columns", None)
    return tuple(own) if own else None


def match_groups(ref: Side, est: Side) -> list[tuple[int, int]]:
    """Pairs (REF group, EST group): one each; several matched by name, else in order."""
    nr, ne = len(ref.groups), len(est.groups)
    if nr != ne:
        raise RotcliUsageError(
            f"REF {ref.name} has {nr} rotation group(s) ({_names(ref)}) but EST {est.name} has {ne} "
            f"({_names(est)}); choose them with --ref-columns/--est-columns (once per group, in matching order)",
            option="--est-columns")
    rn = [ref.group_name(i) for i in range(nr)]
    en = [est.group_name(i) for i in range(ne)]
    if nr > 1 and sorted(rn) == sorted(en) and len(set(rn)) == nr:
        return [(i, en.index(n)) for i, n in enumerate(rn)]
    return [(i, i) for i in range(nr)]


def _names(side: Side) -> str:
    return "; ".join(side.group_name(i) for i in range(len(side.groups))[:6])
