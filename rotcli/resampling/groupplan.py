"""The rotation groups of resample_table: their columns, specs and output names
(``plan_groups``), and where they go in the output (``output_layout``)."""

from __future__ import annotations

from typing import Sequence

from ..errors import RotcliUsageError
from ..io.columns import TableColumns, check_out_columns, check_out_names, find_groups
from ..io.discover import derive_prefix
from ..io.groups import RotationGroup
from ..specs import parse_spec


def group_prefix(cols: Sequence[str]) -> str:
    """The group's name prefix for default output names (as rotcli.io derives it)."""
    return derive_prefix(list(cols))


class Plans:
    """The groups of a resample and what the track loop needs of them."""

    def __init__(self):
        self.groups: list[RotationGroup] = []  # planned: out_spec and out_names set
        self.owned = set()
        self.unwrap = False
        self.frame = None  # rotcli.Frame
        self.reference = None  # index of the --relative-to group
        self.drop_reference = False
        self.clean, self.clean_scale, self.say = None, 1.0, None  # rotcli.CleanOptions, s per time unit
        self.positions = []  # (group index or None, (x, y, z)) that follow the frame
        self.rates = None  # rotcli.rates.resampled.CurveRates


def plan_groups(names, groups, dst, out_columns, time) -> Plans:
    plans = Plans()
    if groups is None:  # the one group finder, with its checks
        groups = find_groups(TableColumns(names, "input"), (), None, [n for n in names if n != time], tell=False)
    check_out_columns(out_columns, len(groups), "; give it once per group, in the order of --columns")
    for gi, g in enumerate(groups):
        g = as_group(g)
        cols, src, given, prefix = g.columns, g.spec, g.out_names, g.prefix
        if out_columns is not None:
            given = out_columns[gi]
        if None in cols and (given is not None or (dst is not None and dst != src) or src.kind != "euler"):
            raise RotcliUsageError("a rotation group with absent angles (None) is an Euler group resampled "
                                   "in its own spec", option="--columns")
        if len(cols) != src.ncols:
            raise RotcliUsageError(
                f"--columns {','.join(cols)}: {src.text} has {src.ncols} columns, got {len(cols)}",
                option="--columns",
            )
        for c in cols:
            if c is None:  # an angle the input does not have (a BVH joint with 1 or 2 rotation channels): 0
                continue
            if c not in names:
                raise RotcliUsageError(f"column {c!r} is not in the input", option="--columns")
            if c in plans.owned:
                raise RotcliUsageError(f"column {c!r} is in two rotation groups", option="--columns")
            if c == time:
                raise RotcliUsageError(f"column {c!r} is the time column and cannot be a rotation column", option="--columns")
        plans.owned.update(c for c in cols if c is not None)
        gdst = dst or src
        if given is not None:
            out_names = tuple(given)
            check_out_names(out_names, gdst)
        elif gdst == src or gdst.text == src.text:
            out_names = cols
        else:
            out_names = tuple(prefix + s for s in gdst.default_suffixes())
        plans.groups.append(g.planned(gdst, out_names))
    return plans


def as_group(g) -> RotationGroup:
    """A group of resample_table's ``groups``: a :class:`rotcli.io.RotationGroup` (its
    ``out_names``, where set, are the output names), or the tuple (columns, spec[, out_names
    [, prefix]]) of the public API (default prefix: the columns')."""
    if isinstance(g, RotationGroup):
        return RotationGroup(g.columns, parse_spec(g.spec, "--from"), g.prefix, g.by_position, out_names=g.out_names)
    cols = tuple(g[0])
    prefix = g[3] if len(g) > 3 else group_prefix(cols)
    return RotationGroup(cols, parse_spec(g[1], "--from"), prefix, out_names=g[2] if len(g) > 2 else None)


def output_layout(names, plans: Plans) -> list[str]:
    # a group written under its own names keeps each column where it stood in the input
    same = {c for gi, g in enumerate(plans.groups) if g.out_names == g.columns
            and not (plans.drop_reference and gi == plans.reference) for c in g.columns}
    first = {g.columns[0]: g for gi, g in enumerate(plans.groups)
             if not set(g.columns) <= same and not (plans.drop_reference and gi == plans.reference)}
    out = []
    for c in names:
        if c in same:
            out.append(c)
        elif c in first:
            out.extend(first[c].out_names)
        elif c not in plans.owned:
            out.append(c)
    if len(set(out)) != len(out):
        dup = next(n for n in out if out.count(n) > 1)
        raise RotcliUsageError(
            f"output column {dup!r} would appear twice; choose names with --out-columns", option="--out-columns"
        )
    return out
