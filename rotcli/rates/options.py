"""``--angvel FRAME[:deg]`` and ``--angacc FRAME[:deg]``: what they ask for, and the names of
the three columns each adds after a rotation group's columns (docs/rates.md).

Used by the file-level functions (:mod:`rotcli.rates.files`, :mod:`rotcli.rates.resampled`)
and checked once, when a ConvertJob or ResampleJob is made.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import RotcliUsageError

FRAMES = ("body", "world")
SUFFIXES = {1: ("wx", "wy", "wz"), 2: ("ax", "ay", "az")}
OPTIONS = {1: "--angvel", 2: "--angacc"}


@dataclass(frozen=True)
class RateOption:
    """One of ``--angvel``/``--angacc``: ``order`` 1 (velocity) or 2 (acceleration), ``frame``
    body or world, ``unit`` rad or deg (per second, per second squared)."""

    order: int
    frame: str
    unit: str

    @property
    def option(self) -> str:
        return OPTIONS[self.order]

    @property
    def suffixes(self) -> tuple[str, str, str]:
        return SUFFIXES[self.order]


def parse_rate(text, order: int) -> RateOption | None:
    """'body', 'world', 'body:deg', 'world:rad' -> RateOption (None for None); a usage error
    naming the option otherwise."""
    if text is None:
        return None
    if isinstance(text, RateOption):
        return text
    option = OPTIONS[order]
    parts = [p.strip().lower() for p in str(text).split(":")]
    frame, unit = parts[0], (parts[1] if len(parts) > 1 else "rad")
    if len(parts) > 2 or frame not in FRAMES or unit not in ("rad", "deg"):
        raise RotcliUsageError(
            f"{option} {text!r}: give body or world, optionally with :deg (e.g. {option} body, "
            f"{option} world:deg); body is what a gyro on the body measures, world the same "
            "vector in the fixed axes", option=option)
    return RateOption(order, frame, unit)


def rate_options(angvel, angacc) -> tuple[RateOption, ...]:
    """The rates asked for, velocity first."""
    return tuple(r for r in (parse_rate(angvel, 1), parse_rate(angacc, 2)) if r is not None)


def split_out_columns(out_groups, dst_ncols, rates) -> tuple[list | None, list | None]:
    """``--out-columns`` per group -> (the rotation's names per group, the rate names per group).

    A group's ``--out-columns`` may name its rate columns too, after its rotation columns:
    3 more names per rate option (``qw,qx,qy,qz,gx,gy,gz``).  ``dst_ncols(gi)``: the
    columns of group gi's output spec."""
    if not out_groups:
        return out_groups, None
    rot, named = [], []
    for gi, names in enumerate(out_groups):
        names = tuple(names)
        k = dst_ncols(gi)
        if rates and len(names) == k + 3 * len(rates):
            rot.append(names[:k])
            named.append(names[k:])
        else:
            rot.append(names)
            named.append(None)
    return rot, named


def rate_names(prefix: str, rates, given=None) -> tuple[str, ...]:
    """The rate columns of one group: ``given`` (from --out-columns) or prefix + wx.. / ax.."""
    if given:
        return tuple(given)
    return tuple(prefix + s for r in rates for s in r.suffixes)


def place(columns: list, after: dict) -> list:
    """``columns`` with ``after[name]`` inserted after ``name``; a name that would appear twice
    is a usage error naming --out-columns."""
    out = []
    for c in columns:
        out.append(c)
        out.extend(after.get(c, ()))
    seen = set()
    for c in out:
        if c in seen:
            raise RotcliUsageError(
                f"output column {c!r} would appear twice (a rate column has the name of another column); "
                "name the rate columns with --out-columns (the group's names, then 3 per rate option)",
                option="--out-columns")
        seen.add(c)
    return out


def no_time_column(source: str, rates) -> RotcliUsageError:
    opts = " and ".join(r.option for r in rates)
    return RotcliUsageError(
        f"{source}: {opts} need(s) the sample times, and no time column was recognised "
        "(see `rotcli info`); give --time COL (and --time-unit if it is not seconds)", option="--time")
