"""BVH output: the input's HIERARCHY as written, then MOTION with the new frames.

Only a BVH input has a skeleton (joints, offsets, channel orders, End Sites), so BVH output
needs one (:func:`require_skeleton`).  Frame lines hold the channels in the order of the
hierarchy's CHANNELS lines; a joint with three rotation channels is one rotation group
(:func:`bvh_groups`), written back in its own channel order, in degrees (the reading of
rotcli.io.bvh: intrinsic angles in channel order).  Values that passed through are the
input's text, so is a computed value that equals the input's value at that frame (the
``frame`` column says which input frame a row is at: a key, or an unchanged angle); other
computed ones are the shortest text that reads back to the same double.
"""

from __future__ import annotations

import dataclasses
import re
from fractions import Fraction

import numpy as np

from ..errors import RotcliError, RotcliUsageError
from ..specs import parse_spec
from .groups import RotationGroup
from .writer import TableSink


def has_skeleton(source) -> bool:
    return getattr(source, "hierarchy_text", None) is not None


def require_skeleton(source, output: str | None) -> None:
    """A usage error unless ``source`` is a BVH input (a table has no skeleton to write)."""
    if not has_skeleton(source):
        where = output if output not in (None, "-") else "--output-format bvh"
        raise RotcliUsageError(
            f"{where}: BVH output needs a skeleton (the HIERARCHY of joints, offsets and channels), "
            f"which only a BVH input has; {source.name} is a table: write .csv, .tsv, .txt or "
            ".parquet instead",
            option="--output",
        )


def refuse_hinges_under_a_frame(source, frame, relative_to) -> None:
    """A usage error when a BVH input has a joint with one or two rotation channels (a
    hinge) and the rotations are to change frame (``--axes``/``--pre``/``--post``/
    ``--invert``) or be taken ``--relative-to`` a joint: the changed rotation turns about
    axes the hinge has no channel for, so its angles would be written unchanged (wrong)."""
    if (frame is None and relative_to is None) or not has_skeleton(source):
        return
    hinges = [j for j in source.joints
              if j.rotation_order is None and any(c.endswith("rotation") for c in j.channels)]
    if not hinges:
        return
    j = hinges[0]
    rot = [c for c in j.channels if c.endswith("rotation")]
    option = "--relative-to" if frame is None else "--axes/--pre/--post/--invert"
    more = f" (and {len(hinges) - 1} more joint(s) like it)" if len(hinges) > 1 else ""
    raise RotcliUsageError(
        f"{source.name}: joint {j.name!r} has {len(rot)} rotation channel(s) ({' '.join(rot)}){more}: "
        f"{option} would turn it about axes it has no channel for; give it three rotation channels first "
        f"(rotcli convert {source.name} {' '.join(f'--bvh-order {h.name}=ZXY' for h in hinges)} -o three.bvh) "
        f"and apply {option.split('/')[0]} "
        "to that file",
        option=option.split("/")[0])


def bvh_groups(source, hinges: bool = False) -> list[RotationGroup]:
    """One rotation group per joint with three rotation channels, in its channel order.

    ``hinges``: also joints with one or two rotation channels, as Euler groups whose absent
    angles are None (0): the channels in their order, then the absent axes (``Zrotation``
    alone is ``euler:ZXY:deg`` with X = Y = 0), so they are interpolated as rotations."""
    groups = []
    for j in source.joints:
        order = j.rotation_order
        if order is None:
            axes = "".join(c[0] for c in j.channels if c.endswith("rotation"))
            if not hinges or not axes:
                continue
            rest = "".join(a for a in "XYZ" if a not in axes)
            cols = tuple(f"{j.name}_{a}rotation" for a in axes) + (None,) * len(rest)
            groups.append(RotationGroup(cols, parse_spec(f"euler:{axes + rest}:deg"), f"{j.name}_"))
            continue
        cols = tuple(f"{j.name}_{a}rotation" for a in order)
        groups.append(RotationGroup(cols, parse_spec(f"euler:{order}:deg"), f"{j.name}_"))
    return groups


def bvh_positions(source, groups, frame, relative_to, bvh_output: bool = True) -> list:
    """Every joint's position channels as a triple that follows the frame (with its joint's
    rotation group).  BVH output: --invert and --relative-to are usage errors, as a joint's
    OFFSET is one per file, in the HIERARCHY, and cannot follow a per-frame inverse or
    reference (a table of the channels can)."""
    for option, value in (("--invert", frame is not None and frame.invert), ("--relative-to", relative_to)):
        if value and bvh_output:
            raise RotcliUsageError(
                f"{option} does not apply to BVH output: each joint's OFFSET is fixed in the HIERARCHY (one "
                "per file), so the positions could not follow; write a table (.csv) instead", option=option)
    index = {g.prefix: gi for gi, g in enumerate(groups)}
    out = []
    for j in source.joints:
        have = [c for c in j.channels if c.endswith("position")]
        if not have:
            continue
        if len(have) != 3:
            raise RotcliUsageError(
                f"joint {j.name} has the position channel(s) {', '.join(have)} but not all three, so "
                "--axes/--pre cannot move its position; leave them out for this file", option="--axes")
        out.append((index.get(f"{j.name}_"), tuple(f"{j.name}_{a}position" for a in "XYZ")))
    return out


_OFFSET = re.compile(r"^(\s*OFFSET\s+)(\S+)(\s+)(\S+)(\s+)(\S+)(\s*)$", re.I)


def move_offsets(hierarchy: str, m) -> str:
    """Every OFFSET (joints and End Sites) as m . OFFSET: a signed permutation moves the text (and
    its sign) exactly, anything else writes the shortest text of the product."""
    m = np.asarray(m, dtype=np.float64)
    perm = bool(np.all(np.isin(m, (-1.0, 0.0, 1.0))) and np.all(np.abs(m).sum(axis=1) == 1))
    lines = hierarchy.split("\n")
    for i, line in enumerate(lines):
        hit = _OFFSET.match(line)
        if hit is None:
            if re.match(r"^\s*OFFSET\b", line, re.I):
                raise RotcliError(f"HIERARCHY line {i + 1}: OFFSET {line.strip()[6:40]!r} is not three numbers; "
                                  "--axes/--pre cannot move it")
            continue
        cells = [hit.group(k) for k in (2, 4, 6)]
        try:
            v = np.array([float(c) for c in cells])
        except ValueError:
            raise RotcliError(f"HIERARCHY line {i + 1}: OFFSET {' '.join(cells)[:40]!r} is not three numbers; "
                              "--axes/--pre cannot move it") from None
        if perm:
            new = []
            for r in range(3):
                k = int(np.abs(m[r]).argmax())
                c = cells[k]
                if m[r, k] < 0 and v[k] != 0:  # a zero keeps its text
                    c = c[1:] if c.startswith("-") else "-" + c.lstrip("+")
                new.append(c)
        else:
            new = [repr(float(x)) for x in m @ v]
        lines[i] = f"{hit.group(1)}{new[0]}{hit.group(3)}{new[1]}{hit.group(5)}{new[2]}{hit.group(7)}"
    return "\n".join(lines)


def frame_time_text(step: Fraction) -> str:
    """Seconds per frame as text: the exact decimal when it has one of 17 digits or fewer,
    else the shortest text of the nearest double (1/30 s: 0.03333333333333333)."""
    step = Fraction(step)
    d = step.denominator
    twos = fives = 0
    while d % 2 == 0:
        d //= 2
        twos += 1
    while d % 5 == 0:
        d //= 5
        fives += 1
    if d == 1:
        places = max(twos, fives)
        digits = str(step.numerator * 10 ** places // step.denominator)
        if len(digits.lstrip("0")) <= 17:
            if places == 0:
                return digits
            digits = digits.rjust(places + 1, "0")
            text = digits[:-places] + "." + digits[-places:]
            return text.rstrip("0").rstrip(".")
    return repr(float(step))


class BvhSink(TableSink):
    """Writes frames under the hierarchy of ``source`` (a rotcli.io.bvh.BvhSource).

    ``offsets``: a 3x3 map of every OFFSET (--axes, --pre: :func:`move_offsets`).  ``frames``: the frame count for the header; None takes the row count of the one table
    written.  ``frame_time``: the 'Frame Time:' text (default: the input's).
    """

    def __init__(self, path, opts, inputs, source, *, frames: int | None = None,
                 frame_time: str | None = None, offsets=None):
        require_skeleton(source, path)
        super().__init__(path, dataclasses.replace(opts, format="txt", delimiter=" "), inputs)
        self.hierarchy = source.hierarchy_text if offsets is None else move_offsets(source.hierarchy_text, offsets)
        self.channels = list(source.channel_columns)
        self.frames = frames
        self.frame_time = frame_time or source.frame_time_text
        self._tables = 0
        self.source = source
        if opts.float_format is None and hasattr(source, "channel_text"):
            source.keep_text = True  # before the frames are read

    def _header(self, names) -> bytes:
        return (f"{self.hierarchy}\nMOTION\nFrames: {self.frames}\nFrame Time: {self.frame_time}\n"
                .encode("utf-8"))

    def write(self, table) -> None:
        import pyarrow as pa
        import pyarrow.compute as pc

        if self.frames is None:
            self.frames = table.num_rows
        elif self._tables and self.frames == self.rows and table.num_rows:
            raise RotcliError(f"{self.name}: internal error: more frames than the {self.frames} announced")
        self._tables += 1
        missing = [c for c in self.channels if c not in table.column_names]
        if missing:
            raise RotcliError(f"{self.name}: internal error: no column {missing[0]!r} for the BVH frames")
        t = table.select(self.channels)
        for name, col in zip(self.channels, t.columns):
            bad = col.is_null()
            if pa.types.is_floating(col.type):
                bad = pc.or_(bad, pc.invert(pc.is_finite(col)))
            if pc.any(bad).as_py():
                i = int(pc.index(bad, True).as_py())
                raise RotcliError(
                    f"{self.name}: frame {self.rows + i}: {name} is not a number; BVH frames cannot "
                    "hold missing values (a row that is not a rotation, or a --max-gap gap)"
                )
        super().write(self._as_given(t, table))
        if self.rows > self.frames:
            raise RotcliError(f"{self.name}: internal error: more frames than the {self.frames} announced")

    def _as_given(self, t, table):
        """Float channels as text: the input's own where the value equals the input's at the
        row's frame, else the shortest text of the double (what the CSV writer writes)."""
        import pyarrow as pa
        import pyarrow.compute as pc

        if not getattr(self.source, "keep_text", False) or "frame" not in table.column_names:
            return t
        fc = table.column("frame")
        if not pa.types.is_integer(fc.type) or fc.null_count or not t.num_rows:
            return t
        frames = fc.to_numpy().astype(np.int64)
        cols = []
        for name, col in zip(t.column_names, t.columns):
            text = self.source.channel_text(name, frames) if pa.types.is_floating(col.type) else None
            if text is not None:
                vals = col.combine_chunks().cast(pa.float64())
                same = pc.fill_null(pc.equal(pc.cast(text, pa.float64()), vals), False)
                col = pc.if_else(same, text, pc.cast(vals, pa.string()))
            cols.append(col)
        self.source.release_text(int(frames.min()))
        return pa.table(cols, names=t.column_names)

    def _finish(self):
        if self.frames is None:  # nothing written: a BVH with no frames
            self.frames = 0
            self._out.write(self._header(self.channels))
        elif self.rows != self.frames:
            raise RotcliError(f"{self.name}: internal error: {self.rows} frames written, "
                              f"{self.frames} announced")
        super()._finish()
