"""The skeleton options of convert and resample (issue 28, docs/skeleton.md), and the
SkeletonOptions they become (rotcli.skeleton.options)."""

from __future__ import annotations

import click

from .options import apply_options

_NAMES = ("world", "local", "positions", "end_sites", "joints", "skeleton", "bvh_order", "position_scale",
          "position_unit")


def skeleton_options(f):
    """--global, --local, --positions, --end-sites, --joints, --skeleton, --bvh-order,
    --position-scale, --position-unit."""
    opts = [
        click.option("--global", "world", is_flag=True,
                     help="BVH input (or a table with --skeleton): write each joint's world rotation (its parent "
                     "chain composed) as a table in any --to representation."),
        click.option("--local", "local", is_flag=True,
                     help="With --skeleton FILE.bvh: the table holds world rotations; write local ones (a table, "
                     "or BVH with -o FILE.bvh)."),
        click.option("--positions", is_flag=True,
                     help="With --global/--local: add each joint's world position as <joint>_px, _py, _pz."),
        click.option("--end-sites", is_flag=True, help="With --positions: the End Sites' positions too."),
        click.option("--joints", metavar="A,B,...", default=None,
                     help="With --global/--local: only these joints (and End Sites, <joint>_End), in this order "
                     "(`rotcli info FILE.bvh` lists them)."),
        click.option("--skeleton", metavar="FILE.bvh", default=None,
                     help="The hierarchy of a table of joint rotations (<joint>_qw.., <joint>_Zrotation, "
                     "<joint>.z): -o FILE.bvh writes BVH under it; joints the table lacks keep its first frame."),
        click.option("--bvh-order", "bvh_order", multiple=True, metavar="SEQ|JOINT=SEQ",
                     help="BVH output: every joint's rotation channels in order SEQ (e.g. ZXY), or one joint's; "
                     "repeatable. The rotations are unchanged."),
        click.option("--position-scale", metavar="F", default=None,
                     help="Multiply positions by F > 0: BVH OFFSETs and position channels, TUM/KITTI/EuRoC "
                     "positions, --position columns."),
        click.option("--position-unit", metavar="[FROM:]TO", default=None,
                     help="Positions into unit TO (mm, cm, m, in) from FROM (default: BVH cm, TUM/KITTI/EuRoC m; "
                     "a table: say FROM)."),
    ]
    return apply_options(f, opts)


def skeleton_from(kwargs: dict):
    """The SkeletonOptions of a command's kwargs (taken out of them), or None where none is given."""
    values = {k: kwargs.pop(k, None) for k in _NAMES}
    values["bvh_order"] = tuple(values["bvh_order"] or ())
    if not any(values.values()):
        return None
    from ..skeleton.options import SkeletonOptions

    return SkeletonOptions(**{k: (bool(v) if k in ("world", "local", "positions", "end_sites") else v)
                              for k, v in values.items()})
