"""``--angvel FRAME[:deg]`` and ``--angacc FRAME[:deg]`` (convert and resample; docs/rates.md);
convert's ``--by``/``--max-gap`` for them."""

from __future__ import annotations

import click

_FRAME_HELP = ("FRAME: body (what a gyro on the body measures) or world (the same vector in the fixed "
               "axes); :deg for degrees. Three columns after each rotation group's, named by --out-columns "
               "(the group's names, then 3 per option) or <prefix>")


def rate_options(f):
    """--angvel, --angacc."""
    f = click.option("--angacc", "angacc", metavar="FRAME[:deg]", default=None,
                     help=f"Add the angular acceleration (rad/s^2). {_FRAME_HELP}ax,ay,az.")(f)
    f = click.option("--angvel", "angvel", metavar="FRAME[:deg]", default=None,
                     help=f"Add the angular velocity (rad/s), from the times (--time, --time-unit). "
                     f"{_FRAME_HELP}wx,wy,wz.")(f)
    return f


def convert_track_options(f):
    """convert's --by and --max-gap (where the tracks and gaps of --angvel/--angacc are)."""
    f = click.option("--max-gap", type=str, default=None, metavar="DT",
                     help="Seconds.  With --angvel/--angacc: a longer step breaks the track (one-sided "
                     "differences beside it); with --fill: rows inside a longer gap stay NaN.")(f)
    f = click.option("--by", default=None, metavar="COL[,COL]",
                     help="With --angvel/--angacc: differentiate every group of rows with the same values in "
                     "these columns on its own.")(f)
    return f
