"""Click options shared by several commands (engine options, frames and spec strings)."""

from __future__ import annotations

import click

from ..errors import RotcliUsageError

CONTEXT_SETTINGS = {"help_option_names": ["-h", "--help"], "max_content_width": 100}


class SpecParam(click.ParamType):
    """A rotation spec string, checked when the command line is parsed."""

    name = "SPEC"

    def convert(self, value, param, ctx):
        from ..specs import Spec, parse_spec

        if isinstance(value, Spec):
            return value
        try:
            return parse_spec(value)
        except RotcliUsageError as exc:
            self.fail(str(exc), param, ctx)


SPEC = SpecParam()



def apply_options(f, opts):
    """``f`` decorated with the click options ``opts``, the first listed shown first in --help."""
    for opt in reversed(opts):
        f = opt(f)
    return f

def column_groups(columns, out_columns, from_spec):
    """(groups of -c, groups of --out-columns), checking that -c comes with --from."""
    from ..io.columns import split_columns  # rotcli.io: not at start-up (rotcli --help, devices)

    col_groups = split_columns(columns, "--columns")
    out_groups = split_columns(out_columns, "--out-columns")
    if col_groups and from_spec is None:
        raise RotcliUsageError("-c/--columns needs --from to say what the columns hold", option="--from")
    return col_groups, out_groups


def make_converter(device, precision, quiet: bool, rows: int | None = None):
    """A Converter whose notes go to stderr (rotcli.conversion.arrays.open_converter);
    ``device``: as --device, or a rotcli.Backend (then ``precision`` is its own)."""
    from ..conversion.arrays import open_converter  # numpy and the engine: only when converting

    return open_converter(device, precision, None if quiet else note, rows=rows)


def engine_options(f):
    """--device, --precision."""
    f = click.option(
        "--precision",
        type=click.Choice(["auto", "double", "single"], case_sensitive=False),
        default="auto",
        show_default=True,
        help="Floating-point precision; auto = double where the device has fp64.",
    )(f)
    f = click.option(
        "--device",
        metavar="DEV",
        default=None,
        help="OpenCL device: P:D, cpu, gpu, part of its name, or numpy "
        "(default: $ROTCLI_DEVICE, else a GPU, else the CPU; see 'rotcli devices').",
    )(f)
    return f


def debug_option(f):
    return click.option("--debug", is_flag=True, hidden=True, expose_value=False)(f)


def note(msg: str) -> None:
    click.echo(msg, err=True)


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
    return apply_options(f, opts)
