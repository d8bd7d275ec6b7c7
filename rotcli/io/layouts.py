"""The output side of a table for convert and resample: a plain table, a BVH under the input's
skeleton (new frames), or TUM / KITTI / EuRoC poses; which rotation groups it writes, under
which spec and names, and which sink writes it."""

from __future__ import annotations

from ..errors import RotcliUsageError
from .columns import resolve_names, resolve_time, split_columns
from .options import output_layout, unknown_extension_note
from .writer import open_output


class OutputPlan:
    """What a command writes: a plain table, a BVH under the input's skeleton, or poses."""

    def __init__(self, output, output_format, *, unwrap, position, times_output, to_spec=None, from_spec=None,
                 col_groups=(), out_groups=(), keep_input=False, by=None, times_file=None):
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
            if len(position) > 1:
                raise RotcliUsageError(f"--position was given {len(position)} times; {what} output holds one "
                                       "position a line", option="--position")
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
            if times_output:
                raise RotcliUsageError("--times-output applies to --output-format kitti",
                                       option="--times-output")
            self.unwrap = bool(unwrap)
        self.positions_given = [None if p.strip() == "-" else tuple(split_columns([p], "--position")[0])
                                for p in position]
        self.position = self.positions_given[0] if layout is not None and position else None
        self.times_output = times_output
        self.frame = None

    def groups(self, src, find, tell=None, hinges=False):
        """The rotation groups: each BVH joint's rotation channels (``hinges``: joints with one
        or two too, rotcli.io.bvh_writer.bvh_groups), else ``find()``."""
        self.source = src
        if tell is not None and self.format_note:
            tell(self.format_note)
        if self.layout == "bvh":
            from .bvh_writer import bvh_groups, require_skeleton

            require_skeleton(src, self.output)
            groups = bvh_groups(src, hinges)
            if tell is not None:
                orders = sorted({g.spec.layout for g in groups if None not in g.columns})
                tell(f"{src.name}: BVH output: the rotations of {len(groups)} joint(s) in their own channel "
                     f"order ({', '.join(orders)}), degrees{', unwrapped' if self.unwrap else ''}")
            return groups
        return find()

    def dst(self, to_spec):
        """The output spec: BVH: each joint's own (None); poses: the layout's."""
        if self.layout == "bvh":
            return None
        if self.layout is not None:
            from .poses import rotation_spec

            return rotation_spec(self.layout)
        return to_spec

    def out_columns(self, out_groups):
        if self.layout not in (None, "bvh"):
            from .poses import rotation_names

            return [rotation_names(self.layout)]
        return out_groups or None

    def bind(self, src, groups, *, time=None, time_unit=None, tell=None):
        """Poses: which columns hold the time and the position (usage errors before any output);
        ``tell`` hears that declared millimetres (Qualisys, Motive) are written as metres."""
        if self.layout not in (None, "bvh"):
            from .poses import plan_pose_output

            position = resolve_names(src, self.position, "--position") if self.position else None
            self.pose = plan_pose_output(src, self.layout, groups, time=resolve_time(src, time),
                                         time_unit=time_unit, position=position,
                                         times_output=self.times_output)
            if self.pose.note and tell is not None:
                tell(self.pose.note)

    def positions(self, groups, frame, relative_to, tell=None):
        """The position triples that follow the frame: (group index or None, (x, y, z)) each
        (rotcli/frames/positions.py); a table without --position: ``tell`` says only the
        rotations moved.  A BVH's hinge joints cannot follow a frame: a usage error."""
        from .bvh_writer import refuse_hinges_under_a_frame

        refuse_hinges_under_a_frame(self.source, frame, relative_to)
        self.frame = frame
        given = self.positions_given
        if self.layout is None and given and len(given) != len(groups):
            raise RotcliUsageError(
                f"--position was given {len(given)} time(s) but there are {len(groups)} rotation group(s) ("
                + "; ".join(",".join(c for c in g.columns if c) for g in groups[:4]) + "); give it once per group, in that "
                "order, '-' for a group without positions", option="--position")
        if self.layout is None and given:  # checked by the table, and moved when the frame moves positions
            return [(gi, cols) for gi, cols in enumerate(given) if cols is not None]
        if relative_to is None and not (frame is not None and frame.moves_positions):
            return []
        if self.layout == "bvh":
            from .bvh_writer import bvh_positions

            return bvh_positions(self.source, groups, frame, relative_to)
        if self.layout is not None:
            return [(0, tuple(self.pose.positions))]
        known = getattr(self.source, "known_positions", None)  # a BVH's world positions (--global --positions)
        if known is not None and self.source.position_triples:
            return known(groups, frame, relative_to)
        if getattr(self.source, "hierarchy_text", None) is not None and relative_to is None:
            from .bvh_writer import bvh_positions  # a BVH's own position channels, as a table

            return bvh_positions(self.source, groups, frame, None, bvh_output=False)
        if tell is not None:  # a table without --position: its positions cannot be known
            from .poses import find_positions

            found = find_positions(self.source.columns, [c for g in groups for c in g.columns if c])
            seen = f" ({'; '.join(','.join(t) for t in found[:3])} look like positions)" if found else ""
            tell(f"note: {self.source.name}: only the rotations were transformed; positions{seen} are "
                 "written as they are: give --position X,Y,Z to move them with the frame")
        return []

    def open(self, wopts, inputs, *, frames=None, frame_time=None):
        if self.layout == "bvh":
            from .bvh_writer import BvhSink

            moved = self.frame is not None and self.frame.moves_positions
            return BvhSink(self.output, wopts, inputs, self.source, frames=frames, frame_time=frame_time,
                           offsets=self.frame.position_matrix if moved else None)
        if self.layout is not None:
            from .poses import PoseSink

            return PoseSink(self.output, wopts, inputs, self.pose)

        return open_output(self.output, wopts, inputs=inputs)
