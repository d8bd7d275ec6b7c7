"""Explicit rotation columns (``-c``): checked against the spec and the file, and the one
line that says which groups were found."""

from __future__ import annotations

import difflib
from typing import Sequence

from ..errors import RotcliError, RotcliUsageError
from ..specs import Spec
from .discover import _candidates, _list, derive_prefix, discover_groups
from .groups import RotationGroup


def describe_groups(groups: Sequence[RotationGroup], source_name: str) -> str:
    """One stderr line saying which rotation columns were found."""
    n = len(groups)
    shown = groups if n <= 8 else groups[:3]  # a BVH skeleton has dozens: name a few, count the rest
    parts = [f"{g.spec.text} [{', '.join(g.columns)}]" for g in shown]
    if len(shown) < n:
        rest: dict = {}
        for g in groups[len(shown):]:
            rest[g.spec.text] = rest.get(g.spec.text, 0) + 1
        parts.append(f"and {n - len(shown)} more (" + ", ".join(f"{k} x{v}" for k, v in rest.items())
                     + "; `rotcli info` lists them all)")
    return f"{source_name}: found {n} rotation group{'s' if n != 1 else ''}: " + "; ".join(parts)


def group_from_columns(columns: Sequence[str], spec: Spec, available: Sequence[str],
                       source_name: str = "input") -> RotationGroup:
    """A group for explicit ``-c`` columns: checked against ``spec`` and the file's columns."""
    cols = [str(c).strip() for c in columns]
    if len(cols) != spec.ncols:
        raise RotcliUsageError(
            f"-c/--columns {','.join(cols)}: {spec.text} has {spec.ncols} columns but {len(cols)} "
            f"were given", option="--columns")
    if len(set(cols)) != len(cols):
        dup = next(c for c in cols if cols.count(c) > 1)
        raise RotcliUsageError(f"-c/--columns: column {dup!r} is given twice", option="--columns")
    avail = [str(a) for a in available]
    aset = set(avail)
    for c in cols:
        if c not in aset:
            low = {a.lower(): a for a in avail}
            if c.lower() in low:  # a case slip first, then look-alikes
                near = [low[c.lower()]]
            else:
                near = [low[m] for m in difflib.get_close_matches(c.lower(), list(low), n=3, cutoff=0.5)]
            sugg = f"; did you mean {', '.join(repr(x) for x in near)}?" if near else \
                f"; the columns are: {_list(avail)}"
            raise RotcliUsageError(f"{source_name}: no column {c!r}{sugg}", option="--columns")
    return RotationGroup(tuple(cols), spec, derive_prefix(cols))


def name_conflict(columns: Sequence[str], spec: Spec) -> str | None:
    """A warning when ``-c`` quaternion names contradict ``spec``'s order, else None.

    ``-c qx,qy,qz,qw --from quat`` takes qx as w: say so, and which spec the names fit.
    """
    if spec.kind != "quat":
        return None
    cols = [str(c) for c in columns]
    found = [c for c in _candidates(cols) if c.kind == "quat" and set(c.columns) == set(cols)]
    if not found:
        return None
    says = {v: k for k, v in found[0].parts.items()}
    wrong = [(col, spec.layout[i], says[col]) for i, col in enumerate(cols) if says[col] != spec.layout[i]]
    if not wrong:
        return None
    order = "".join(says[c] for c in cols)
    fit = f"; the names fit --from quat:{order}" if order in ("wxyz", "xyzw") else ""
    col, taken, named = wrong[0]
    return (f"warning: -c {','.join(cols)} with --from {spec.text} ({','.join(spec.layout)}) takes {col!r} "
            f"as {taken}, but its name says {named}{fit}")


def check_out_columns(out_columns, n_groups: int, hint: str = "") -> None:
    """The one check that ``--out-columns`` is given once per rotation group (None: not given).
    ``hint``: the message's ending, as each verb has always said it."""
    if out_columns is not None and len(out_columns) != n_groups:
        raise RotcliUsageError(f"--out-columns was given {len(out_columns)} time(s) but there are {n_groups} "
                               f"rotation group(s){hint}", option="--out-columns")


def check_out_names(names, spec: Spec, suffixes: bool = False, got: bool = True) -> None:
    """The one check that one group's ``--out-columns`` names the output spec's columns
    (the message as each verb has always said it: ``suffixes`` lists the spec's standard
    suffixes (convert), ``got`` says how many were given (not: mean))."""
    if len(names) != spec.ncols:
        shown = f" ({', '.join(spec.default_suffixes())})" if suffixes else ""
        raise RotcliUsageError(f"--out-columns {','.join(names)}: {spec.text} has {spec.ncols} columns{shown}"
                               + (f", got {len(names)}" if got else ""), option="--out-columns")


def split_columns(values, option):
    """('a,b,c', 'd,e,f') -> [['a','b','c'], ['d','e','f']] for repeated -c options."""
    groups = []
    for v in values or ():
        cols = [c.strip() for c in v.split(",")]
        if any(c == "" for c in cols):
            raise RotcliUsageError(f"{option} {v!r}: empty column name in the list", option=option)
        groups.append(cols)
    return groups


class TableColumns:
    """The column names of a table in memory as :func:`find_groups` reads an open input: the
    Python API's tables (convert_table, resample_table) go through the same finder and
    checks as files.  ``name``: what messages call the table."""

    renamed: dict = {}

    def __init__(self, columns: Sequence[str], name: str = "table"):
        self.columns = [str(c) for c in columns]
        self.name = name

    def check_unique(self, columns: Sequence[str]) -> None:
        """As :meth:`rotcli.io.TableSource.check_unique`: a rotation column whose name the
        table holds more than once is refused."""
        for c in columns:
            where = [str(i + 1) for i, n in enumerate(self.columns) if n == c]
            if len(where) > 1:
                raise RotcliError(
                    f"{self.name}: column name {c!r} appears {len(where)} times in the header "
                    f"(columns {', '.join(where)}), so it is not clear which one holds the rotation; "
                    "rename the columns of the table so that each is unique"
                )


def find_groups(src, columns, from_spec: Spec | None, candidates: Sequence[str] | None = None, *,
                on_note=None, tell: bool = True) -> list[RotationGroup]:
    """The rotation groups of an open input ``src``: the given ``columns`` (one list per group,
    checked against ``from_spec`` and the file; ``on_note`` hears where their names contradict
    ``from_spec``), else the groups discovered among ``candidates`` (default: every column),
    refusing a column whose name the file holds twice; ``tell``: ``on_note`` hears which.

    The one place the CLI, plot and the Python API find rotation groups.
    """
    say = on_note or (lambda line: None)
    if columns:
        given = [group_from_columns(resolve_names(src, g, "-c/--columns"), from_spec, src.columns, src.name)
                 for g in columns]
        for g in given:
            warning = name_conflict(g.columns, g.spec)
            if warning:
                say(warning)
        return given
    found = discover_groups(src.columns if candidates is None else candidates, from_spec, source_name=src.name)
    src.check_unique([c for g in found if not g.by_position for c in g.columns])
    if tell:
        say(describe_groups(found, src.name))
    return found


def resolve_names(src, names: Sequence[str], option: str) -> list[str]:
    """The columns the user named with ``option`` (-c, --time, --position, --by), checked for
    names the header holds more than once (issue 30: ``-c x,y,z,w`` on a ROS bag2csv export,
    position x,y,z then orientation x,y,z,w, took the position's x,y,z with no error).

    Such a name is an error listing each occurrence's unique name and its neighbours; the
    reader names later ones ``x.1``, ``x.2``, and ``x.0`` names the first (where no column is
    really called that).  Other names are returned as given."""
    renamed = getattr(src, "renamed", None) or {}
    if not renamed:
        return [str(n) for n in names]
    cols = [str(c) for c in src.columns]
    file_name = {c: renamed.get(c, c) for c in cols}
    twice = set(renamed.values())
    out = []
    for n in (str(x).strip() for x in names):
        base, _, k = n.rpartition(".")
        if n not in cols and k == "0" and base in twice and base in cols:
            out.append(base)  # x.0: the first of the repeated x
            continue
        if n in twice and n in cols:
            where = [i for i, c in enumerate(cols) if file_name[c] == n]
            shown = []
            for i in where:
                alias = cols[i] if cols[i] != n or f"{n}.0" in cols else f"{n}.0"
                near = [repr(cols[j]) for j in (i - 1, i + 1) if 0 <= j < len(cols)]
                shown.append(f"{alias} (column {i + 1}, next to {' and '.join(near) or 'nothing'})")
            raise RotcliUsageError(
                f"{src.name}: {option} {n!r}: the header holds {n!r} {len(where)} times, so it is not clear "
                f"which is meant; name one of: {'; '.join(shown)}", option=option.split("/")[-1])
        out.append(n)
    return out


def resolve_time(src, time: str | None, option: str = "--time") -> str | None:
    """``--time COL`` or ``SECS+NSECS`` through :func:`resolve_names`, part by part."""
    if time is None or not getattr(src, "renamed", None):
        return time
    parts = [time] if time in src.columns or "+" not in time else time.split("+")
    return "+".join(resolve_names(src, parts, option))
