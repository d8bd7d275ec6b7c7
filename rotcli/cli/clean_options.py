"""The clean options of ``convert`` and ``resample`` (docs/clean.md): parsed into one
:class:`rotcli.CleanOptions` (checked when it is made: a bad value is one exit-2 line)."""

from __future__ import annotations

import click

from ..errors import RotcliUsageError
from .options import apply_options

_KEYS = ("smooth", "despike", "fill", "clean_max_gap", "mark", "tare", "up")


def clean_options(max_gap: bool = True):
    """--smooth, --despike, --fill, --mark, --tare, --up, and (convert) --max-gap; resample
    has its own --max-gap, which --fill uses too."""

    def decorate(f):
        opts = [
            click.option("--smooth", metavar="lowpass:HZ[:ORDER]|mean:N|gaussian:SECONDS", default=None,
                         help="Smooth the rotations on the rotation group: a zero-phase Butterworth low-pass "
                         "(uniform steps; needs rotcli[clean]), or a moving chordal mean of N rows or of a "
                         "Gaussian of SECONDS (docs/clean.md)."),
            click.option("--despike", metavar="DEG_PER_S", default=None,
                         help="Reject single-sample glitches: a row both neighbours reach faster than "
                         "DEG_PER_S while they agree with each other becomes NaN (a sign flip is not one)."),
            click.option("--fill", type=click.Choice(["slerp", "squad"]), default=None,
                         help="Interpolate missing and rejected rows from the rows around them (as resample "
                         "does, other columns too), up to --max-gap."),
        ]
        if max_gap:
            opts.append(click.option("--max-gap", "clean_max_gap", metavar="DT", default=None,
                                     help="With --fill: seconds; rows inside a longer gap stay NaN."))
        opts += [
            click.option("--mark", is_flag=True,
                         help="Add a column per group (PREFIXmark): key, filled, rejected or gap."),
            click.option("--tare", metavar="START:END[:world|body|heading]", default=None,
                         help="Make the mean orientation over START..END (time column units) the identity: "
                         "world M^-1 R (default), body R M^-1, heading (only M's turn about --up); prints "
                         "the same tare as a --pre/--post spec for the recording's other files."),
            click.option("--up", default="z", show_default=True, metavar="AXIS",
                         help="The up axis of --tare ...:heading: x, y, z (signed) or X,Y,Z."),
        ]
        return apply_options(f, opts)

    return decorate


def clean_from(kwargs: dict, max_gap=None):
    """The CleanOptions of a command's kwargs (their keys taken out), or None when none is given."""
    values = {k: kwargs.pop(k, None) for k in _KEYS}
    gap = values.pop("clean_max_gap")
    if max_gap is None:
        max_gap = gap
    up = values.pop("up") or "z"
    if not any(v for v in values.values()):
        if gap is not None:
            raise RotcliUsageError("--max-gap needs --fill (the gaps it fills)", option="--max-gap")
        return None
    from ..clean.options import CleanOptions

    return CleanOptions(max_gap=max_gap if values["fill"] else None, up=up, **values)
