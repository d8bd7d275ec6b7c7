"""Click options of frames (docs/frames.md), shared by convert and resample."""

from __future__ import annotations

import click


def frame_options(f):
    """--axes, --pre, --post, --invert, --relative-to, --drop-reference."""
    opts = [
        click.option("--axes", "axes", metavar="MAP", default=None,
                     help="Re-express every rotation in re-labelled axes: a signed permutation "
                     "(new axis i = the old axis at position i), e.g. x,z,y or -y,x,z; det -1 "
                     "(a handedness change) is allowed. Presets: unity-to-ros, ros-to-unity, "
                     "enu-to-ned, ned-to-enu. R' = P R P^T."),
        click.option("--pre", "pre", multiple=True, metavar="SPEC=VALUES",
                     help="A constant rotation multiplied on the left, R' = PRE . R, in any spec: "
                     "euler:XYZ:deg=90,0,30, quat=1,0,0,0, rotvec=0.1,-0.2,0.3. Repeatable: "
                     "--pre A --pre B is A . B . R."),
        click.option("--post", "post", multiple=True, metavar="SPEC=VALUES",
                     help="A constant rotation multiplied on the right, R' = R . POST (e.g. a "
                     "sensor's mounting). Repeatable: --post C --post D is R . C . D."),
        click.option("--invert", is_flag=True, help="Write R^-1 (after everything else)."),
        click.option("--relative-to", "relative_to", metavar="GROUP", default=None,
                     help="Write every other group G as GROUP^-1 . G (its orientation in "
                     "GROUP's frame, e.g. a joint angle). GROUP: a group's prefix or first column."),
        click.option("--drop-reference", is_flag=True,
                     help="With --relative-to: leave the reference group out of the output."),
    ]
    for opt in reversed(opts):
        f = opt(f)
    return f


def make_frame(axes, pre, post, invert):
    """The Frame of the options (None when none is given); usage errors name the option."""
    if axes is None and not pre and not post and not invert:
        return None
    from ..frames import Frame

    return Frame.build(axes=axes, pre=list(pre), post=list(post), invert=invert)


def check_relative(relative_to, drop_reference):
    from ..errors import RotcliUsageError

    if drop_reference and relative_to is None:
        raise RotcliUsageError("--drop-reference needs --relative-to", option="--drop-reference")
