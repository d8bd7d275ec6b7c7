"""Outputs with a layout of their own for convert and resample: BVH (the input's skeleton,
new frames) and TUM / KITTI / EuRoC poses; and ``--unwrap``."""

from __future__ import annotations

import click


def layout_options(f):
    """--unwrap/--no-unwrap, --position, --times-output."""
    opts = [
        click.option("--unwrap/--no-unwrap", "unwrap", default=None,
                     help="Euler, rotation-vector and axis-angle output: each row the equivalent value "
                     "closest to the previous row's (no jumps of a turn; default: on for BVH output, "
                     "else off: scipy's ranges)."),
        click.option("--position", metavar="X,Y,Z", default=None,
                     help="TUM/KITTI/EuRoC output: the position columns (default: found by name: x,y,z, "
                     "tx.., p_*_x, pos_x, 'Position X', KITTI's translation)."),
        click.option("--times-output", metavar="FILE", default=None,
                     help="KITTI output: write the times (seconds, one a line) to FILE."),
    ]
    for o in reversed(opts):
        f = o(f)
    return f


def time_options(f):
    """--time, --time-unit (convert: for pose output; resample has its own)."""
    f = click.option("--time-unit", type=click.Choice(["s", "ms", "us", "ns"]), default=None,
                     help="TUM/KITTI/EuRoC output: the unit of the time column (default: the input "
                     "layout's, else from its name or size).")(f)
    f = click.option("--time", "time_col", metavar="COL", default=None,
                     help="TUM/KITTI/EuRoC output: the time column (default: found by name).")(f)
    return f


class OutputPlan:
    """What a command writes: a plain table, a BVH under the input's skeleton, or poses."""

    def __init__(self, output, output_format, *, unwrap, position, times_output, to_spec=None, from_spec=None,
                 col_groups=(), out_groups=(), keep_input=False, by=None, times_file=None):
        from ..errors import RotcliUsageError
        from ..io.options import output_layout, unknown_extension_note
        from .options import split_columns

        self.output = output
        self.layout = layout = output_layout(output, output_format)
        self.format_note = unknown_extension_note(output, output_format)
        self.source = None
        self.pose = None
        if layout == "bvh":
            why = ("does not apply to BVH output: every joint with three rotation channels is written in "
                   "its own channel order, in degrees")
            for option, value in (("--to", to_spec), ("--from", from_spec), ("-c/--columns", col_groups),
                                  ("--out-columns", out_groups), ("--keep-input", keep_input),
                                  ("--position", position), ("--times-output", times_output)):
                if value:
                    raise RotcliUsageError(f"{option} {why}", option=option.split("/")[-1])
            if by:
                raise RotcliUsageError("--by does not apply to BVH output: a BVH file holds one take",
                                       option="--by")
            if times_file:
                raise RotcliUsageError("BVH output needs evenly spaced frames: give --rate or --step, "
                                       "not --times", option="--times")
            self.unwrap = True if unwrap is None else unwrap
        elif layout is not None:
            what = layout.upper() if layout != "euroc" else "EuRoC"
            for option, value in (("--to", to_spec), ("--out-columns", out_groups), ("--keep-input", keep_input),
                                  ("--unwrap", unwrap)):
                if value:
                    raise RotcliUsageError(f"{option} does not apply to {what} output, which has its own "
                                           "rotation columns", option=option)
            if by:
                raise RotcliUsageError(f"--by does not apply to {what} output: it holds one trajectory",
                                       option="--by")
            self.unwrap = False
        else:
            for option, value in (("--position", position), ("--times-output", times_output)):
                if value:
                    raise RotcliUsageError(f"{option} applies to --output-format tum, kitti or euroc",
                                           option=option)
            self.unwrap = bool(unwrap)
        self.position = split_columns([position], "--position")[0] if position else None
        self.times_output = times_output

    def groups(self, src, find, tell=None):
        """The rotation groups: each BVH joint's rotation channels, else ``find()``."""
        self.source = src
        if tell is not None and self.format_note:
            tell(self.format_note)
        if self.layout == "bvh":
            from ..io.bvh_writer import bvh_groups, require_skeleton

            require_skeleton(src, self.output)
            groups = bvh_groups(src)
            if tell is not None:
                orders = sorted({g.spec.layout for g in groups})
                tell(f"{src.name}: BVH output: the rotations of {len(groups)} joint(s) in their own channel "
                     f"order ({', '.join(orders)}), degrees{', unwrapped' if self.unwrap else ''}")
            return groups
        return find()

    def dst(self, to_spec):
        """The output spec: BVH: each joint's own (None); poses: the layout's."""
        if self.layout == "bvh":
            return None
        if self.layout is not None:
            from ..io.poses import rotation_spec

            return rotation_spec(self.layout)
        return to_spec

    def out_columns(self, out_groups):
        if self.layout not in (None, "bvh"):
            from ..io.poses import rotation_names

            return [rotation_names(self.layout)]
        return out_groups or None

    def bind(self, src, groups, *, time=None, time_unit=None):
        """Poses: which columns hold the time and the position (usage errors before any output)."""
        if self.layout not in (None, "bvh"):
            from ..io import resolve_names, resolve_time
            from ..io.poses import plan_pose_output

            position = resolve_names(src, self.position, "--position") if self.position else None
            self.pose = plan_pose_output(src, self.layout, groups, time=resolve_time(src, time),
                                         time_unit=time_unit, position=position,
                                         times_output=self.times_output)

    def open(self, wopts, inputs, *, frames=None, frame_time=None):
        if self.layout == "bvh":
            from ..io.bvh_writer import BvhSink

            return BvhSink(self.output, wopts, inputs, self.source, frames=frames, frame_time=frame_time)
        if self.layout is not None:
            from ..io.poses import PoseSink

            return PoseSink(self.output, wopts, inputs, self.pose)
        from ..io import open_output

        return open_output(self.output, wopts, inputs=inputs)


def default_time_column(src, time_col):
    """--time, else the input's own (BVH: 'time'; TUM/KITTI/EuRoC), else None."""
    if time_col is not None:
        return time_col
    if getattr(src, "hierarchy_text", None) is not None:
        return "time"
    return getattr(src, "time_column", None)
