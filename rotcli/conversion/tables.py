"""Converting the rotation groups of a table (pyarrow Table or pandas DataFrame).

:class:`TableConverter` turns one input batch into one output batch: every group's
columns are replaced, where they stood, by the output columns; every other column passes
through untouched (same Arrow array, so its values are exactly as read).  It carries the
sign and row counts of each group across batches, so the CLI can stream a file through it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Sequence

import numpy as np

from ..errors import RotcliUsageError
from ..io.arrays import float_column_to_numpy, numpy_to_arrow
from ..io.columns import check_out_columns, check_out_names, TableColumns, find_groups
from ..io.groups import RotationGroup
from ..io.tablekinds import arrow_table, is_table
from ..specs import Spec, parse_spec
from .arrays import Converter, Track, convert_array
from .relative import check_relative, reference_index, convert_batch_relative
from .scratch import Scratch

_QUAT = parse_spec("quat")

if TYPE_CHECKING:
    from ..reference.unwrap import Unwrapper


@dataclass
class GroupPlan:
    columns: tuple[str, ...]  # input columns, in the order of the input spec
    src: Spec
    out_names: tuple[str, ...]
    track: Track
    angle_max: float = 0.0  # largest |angle| seen, for Euler input in radians
    dst: Spec | None = None  # the output spec of this group
    unwrap: Unwrapper | None = None  # continuous angles across batches (--unwrap)
    out_track: Track | None = None  # the output pass of cleaned rotations (rotcli.clean)
    scratch: Scratch = field(default_factory=Scratch)  # rows and outputs reused across chunks (#29)


def _unwrapper(dst: Spec):
    from ..reference.unwrap import Unwrapper  # only when asked for: not on every run's path

    return Unwrapper(dst)


def default_out_names(prefix: str, dst: Spec) -> tuple[str, ...]:
    return tuple(prefix + s for s in dst.default_suffixes())


class TableConverter:
    """Plans and runs the conversion of every group of a table, batch by batch."""

    def __init__(
        self,
        input_columns: Sequence[str],
        groups: Sequence[RotationGroup],
        dst: Spec,
        out_columns: Sequence[Sequence[str]] | None = None,
        converter: Converter | None = None,
        sign: str | None = None,
        strict: bool = False,
        keep_input: bool = False,
        source_name: str = "",
        unwrap: bool = False,
        frame=None,
        relative_to: str | None = None,
        drop_reference: bool = False,
        positions: Sequence = (),
    ):
        """``groups``: a :class:`rotcli.io.RotationGroup` per group (columns, input spec,
        prefix), in order.  ``converter``
        may be set later (before the first batch); None then means the default device.

        ``dst``: the output spec of every group; None keeps each group's own spec and its
        column names (BVH output: each joint in its own channel order).  ``unwrap``: each
        row's angles the equivalent closest to the previous row's (rotcli.reference.unwrap).
        ``frame``: a :class:`rotcli.Frame`; ``relative_to``: the reference group's prefix
        or first column (:mod:`rotcli.conversion.relative`), dropped from the output with
        ``drop_reference``.  ``positions``: (group index or None, (x, y, z)) per position triple,
        moved with the frame as the rotations are (:mod:`rotcli.reference.positions`).
        """
        self.converter = converter
        self.frame = frame
        self.reference = None
        check_relative(relative_to, drop_reference)
        if relative_to is not None:
            self.reference = reference_index(groups, relative_to)
        self.drop_reference = bool(drop_reference)
        self.dst = dst
        self.sign = sign
        self.strict = strict
        self.keep_input = keep_input
        self.source_name = source_name
        check_out_columns(out_columns or None, len(groups), "; give it once per group, in the order of --columns")
        self.plans: list[GroupPlan] = []
        for gi, group in enumerate(groups):
            cols, src, prefix = group.columns, group.spec, group.prefix
            gdst = dst or src
            if out_columns:
                names = tuple(out_columns[gi])
                check_out_names(names, gdst, suffixes=True)
            else:
                # the input's own names where the output has its layout (as resample does:
                # --axes/--pre/--sign with quat:xyzw in and out keeps head_rot_x..w, issue 33)
                same = dst is None or dst == src or dst.text == src.text
                names = tuple(cols) if same else default_out_names(prefix, dst)
            self.plans.append(GroupPlan(tuple(cols), src, names, Track(), dst=gdst,
                                        unwrap=_unwrapper(gdst) if unwrap else None))
        self.input_columns = list(input_columns)
        self.output_columns = self._layout()
        self.positions = position_plan(positions, frame, self.reference, [",".join(p.columns) for p in self.plans],
                                        self.input_columns, self.numeric_columns)

    def _layout(self) -> list[str]:
        """Output column order: each group's outputs stand where its first input column
        stood (with --keep-input: right after its last input column)."""
        position = {c: i for i, c in enumerate(self.input_columns)}
        owner = {}
        for gi, p in enumerate(self.plans):
            for c in p.columns:
                if c not in position:
                    raise RotcliUsageError(f"column {c!r} is not in the input", option="--columns")
                if c in owner:
                    raise RotcliUsageError(
                        f"column {c!r} is in two rotation groups; each column may belong to one group",
                        option="--columns",
                    )
                owner[c] = gi
        anchor = {
            gi: (max if self.keep_input else min)(position[c] for c in p.columns)
            for gi, p in enumerate(self.plans)
        }
        out: list[str] = []
        dropped = self.reference if self.drop_reference else None
        for i, c in enumerate(self.input_columns):
            gi = owner.get(c)
            if gi is None or self.keep_input:
                out.append(c)
            if gi is not None and anchor[gi] == i and gi != dropped:
                out.extend(self.plans[gi].out_names)
        seen = set()
        for name in out:
            if name in seen:
                raise RotcliUsageError(
                    f"output column {name!r} would appear twice (it is also an input or another "
                    "group's output); choose names with --out-columns",
                    option="--out-columns",
                )
            seen.add(name)
        return out

    @property
    def numeric_columns(self) -> list[str]:
        """The columns read as float64: rotations, and positions that the frame moves."""
        return [c for p in self.plans for c in p.columns] + [c for _, t in getattr(self, "positions", ()) for c in t]

    def frame_quats(self, batch) -> list:
        """Each group's rotations of ``batch`` after the frame (--axes/--pre/--post/--invert) as
        (n, 4) float64 quaternions w,x,y,z, rows that are not rotations NaN (counted, and
        --strict, as :meth:`convert_batch` does): the input of the clean stage (rotcli.clean)."""
        if self.converter is None:
            self.converter = Converter()
        out = []
        for p in self.plans:
            a, where = self.group_input(batch, p)
            res = self.converter.convert_chunk(a, p.src, _QUAT, sign=self.sign, strict=self.strict, track=p.track,
                                               where=where, frame=self.frame)
            out.append(np.asarray(res.values, dtype=np.float64))
        return out

    def _from_quats(self, p: GroupPlan, q):
        """The output spec's values of the cleaned quaternions ``q`` (the frame already applied)."""
        if p.dst.kind == "quat" and (self.sign or "keep") == "keep":  # as resample writes them (not normalised twice)
            return np.ascontiguousarray(q if p.dst.layout == "wxyz" else q[:, [1, 2, 3, 0]], dtype=self.converter.dtype)
        if p.out_track is None:
            p.out_track = Track()
        track = p.out_track
        before = track.n_gimbal
        res = self.converter.convert_chunk(np.ascontiguousarray(q), _QUAT, p.dst, sign=self.sign or "keep",
                                           track=track)
        p.track.n_gimbal += track.n_gimbal - before
        return res.values

    def convert_batch(self, batch, quats=None):
        """Input pyarrow Table (rotation columns float64) -> output pyarrow Table.  ``quats``:
        each group's cleaned rotations of the batch (from :meth:`frame_quats`), converted to
        the output spec instead of the input columns."""
        import pyarrow as pa

        if self.converter is None:
            self.converter = Converter()
        produced = {}
        rel = None
        if self.reference is not None:  # {group index: values}, the dropped reference absent

            rel = convert_batch_relative(self, batch, self.reference, self.drop_reference)
        for gi, p in enumerate(self.plans):
            a = None
            if rel is not None:
                if gi not in rel:
                    continue
                vals = rel[gi]
            elif quats is not None:
                vals = self._from_quats(p, quats[gi])
            else:
                a, where = self.group_input(batch, p)
                gimbal = p.track.n_gimbal
                out, status = p.scratch.outputs(a, p.dst.ncols, self.converter.dtype)
                res = self.converter.convert_chunk(
                    a, p.src, p.dst, sign=self.sign, strict=self.strict, track=p.track, where=where,
                    frame=self.frame, out=out, status=status,
                )
                vals = res.values
            if p.unwrap is not None:
                ok = None
                if a is not None and self.frame is None and p.dst == p.src and p.src.kind == "euler":
                    # the same angles in: they stay as given (exactly) unless a turn or the
                    # second solution is needed to continue the previous row (and no third
                    # angle was set to 0 at gimbal lock)
                    ok = np.isfinite(vals).all(axis=1)
                    vals = np.where(ok[:, None], a, vals)
                    p.track.n_gimbal = gimbal
                vals = p.unwrap(vals, ok)
            for j, name in enumerate(p.out_names):
                col = vals[:, j]  # copied out: vals may be the group's scratch, reused next chunk
                produced[name] = numpy_to_arrow(col.copy() if col.flags.c_contiguous else col)
        if self.positions:  # the same frame on the positions (rotcli/frames/positions.py)
            from ..reference.positions import move_positions

            moved = move_positions(self.frame, self.positions, {c: _float_column(batch, c) for _, t in self.positions
                                                                for c in t}, lambda gi: self._quats(batch, gi),
                                   self.reference)
            produced.update((c, numpy_to_arrow(v)) for c, v in moved.items())
        arrays = []
        for name in self.output_columns:
            arrays.append(produced[name] if name in produced else batch.column(name))
        return pa.table(arrays, names=self.output_columns)

    def _quats(self, batch, gi: int):
        from ..reference.positions import quats_of

        p = self.plans[gi]
        return quats_of(np.column_stack([_float_column(batch, c) for c in p.columns]), p.src)

    def group_input(self, batch, p: GroupPlan):
        """(the group's (n, k) float64 values, the prefix of its messages)."""
        # float64 whatever the precision: the Converter casts, after bringing the
        # scale-free kinds (quaternions, matrices) into single precision's range
        a = p.scratch.rows(batch.num_rows, len(p.columns))
        if a is None:
            a = np.empty((batch.num_rows, len(p.columns)), dtype=np.float64)
        for j, c in enumerate(p.columns):
            a[:, j] = _float_column(batch, c)
        where = f"{self.source_name}: " if self.source_name else ""
        if len(self.plans) > 1:
            where += f"group {','.join(p.columns)}: "
        if p.src.kind == "euler" and not p.src.degrees and a.size:
            with np.errstate(invalid="ignore"):
                big = np.nanmax(np.where(np.isfinite(a), np.abs(a), 0.0))
            p.angle_max = max(p.angle_max, float(big))
        return a, where

    # ---------------------------------------------------------------- reporting
    def summary_lines(self) -> list[str]:
        """Warnings for stderr: NaN rows and gimbal lock, per group."""
        lines = []
        src = f"{self.source_name}: " if self.source_name else ""
        for p in self.plans:
            t = p.track
            g = ",".join(p.columns)
            if t.n_invalid:
                rows = ", ".join(str(r) for r in t.first_invalid)
                more = ", ..." if t.n_invalid > len(t.first_invalid) else ""
                lines.append(
                    f"warning: {src}{t.n_invalid} row(s) of {g} are not rotations (NaN, zero or "
                    f"degenerate) and were written as NaN (rows {rows}{more}); --strict makes this an error"
                )
            if p.angle_max > 2 * np.pi:
                lines.append(
                    f"warning: {src}Euler angles in {g} reach {p.angle_max:.4g}, beyond 2*pi, but "
                    f"{p.src.text} means radians: if they are degrees use --from {p.src.text}:deg"
                )
            if t.n_gimbal:
                lines.append(
                    f"warning: {src}{t.n_gimbal} row(s) of {g} are at gimbal lock for {p.dst.text}; "
                    "their third angle was set to 0"
                )
        return lines


def _float_column(batch, name):
    return float_column_to_numpy(batch.column(name))


def position_plan(positions, frame, reference, labels, names, rotation_columns) -> list:
    """The position triples the frame moves ([] when it moves none); usage errors name --position."""
    from ..reference.positions import check_positions, moves

    out = []
    for gi, cols in positions or ():
        if len(cols) != 3:
            raise RotcliUsageError(f"--position {','.join(cols)}: give three columns, x,y,z", option="--position")
        for c in cols:
            if c not in names or c in rotation_columns:
                what = "is not a column" if c not in names else "is a rotation column"
                raise RotcliUsageError(f"--position column {c!r} {what}", option="--position")
        out.append((gi, tuple(cols)))
    if not moves(frame, reference):
        return []
    check_positions(out, reference, labels)
    return out


def convert_table(
    data,
    from_=None,
    to=None,
    *,
    columns: Sequence[Sequence[str]] | None = None,
    out_columns: Sequence[Sequence[str]] | None = None,
    keep_input: bool = False,
    device=None,
    precision="auto",
    sign=None,
    strict=False,
    converter: Converter | None = None,
    unwrap: bool = False,
    frame=None,
    relative_to: str | None = None,
    drop_reference: bool = False,
    positions=(),
):
    """Convert the rotation groups of a table, other columns unchanged and in place.

    Parameters
    ----------
    data : table
        A pandas DataFrame, a pyarrow Table, a polars DataFrame or any object with the Arrow
        PyCapsule stream interface (rotcli.io.tablekinds).
    from_, to : str or Spec
        The input spec (None: found from the column names, with the groups) and output spec.
    columns, out_columns : list of list of str, optional
        One list of column names per group, in the order of ``from_`` (default: found from
        the names, as the CLI does), and the output names (default: from the input's).
    keep_input : bool, optional
        Keep the input columns beside the output ones.
    device, precision, converter, sign, strict
        As in :func:`rotcli.convert`.
    unwrap : bool, optional
        Continuous Euler, rotation-vector or axis-angle output (rotcli.reference.unwrap).
    frame, relative_to, drop_reference
        As ``--axes/--pre/--post/--invert`` (:class:`rotcli.Frame`), ``--relative-to`` and
        ``--drop-reference`` (docs/frames.md).
    positions : sequence, optional
        (group index, (x, y, z)) per position triple, moved with the frame.

    Returns
    -------
    table
        The same container type as ``data``.

    Examples
    --------
    >>> import pandas as pd, rotcli
    >>> df = pd.DataFrame({"t": [0.0, 0.1], "qw": [1.0, 0.0], "qx": [0.0, 1.0], "qy": [0.0, 0.0],
    ...                    "qz": [0.0, 0.0]})
    >>> out = rotcli.convert_table(df, "quat", "euler:ZYX:deg", columns=[["qw", "qx", "qy", "qz"]])
    >>> out.round(6)
         t  Z1_deg  Y2_deg  X3_deg
    0  0.0     0.0     0.0     0.0
    1  0.1     0.0     0.0   180.0
    """
    import pyarrow as pa

    if to is None:
        raise RotcliUsageError("convert_table needs to= (the output spec)")
    dst = parse_spec(to, "to")
    table, back = arrow_table(data, "convert_table")
    names = list(table.column_names)
    src = parse_spec(from_, "from_") if from_ is not None else None
    if columns and src is None:
        raise RotcliUsageError("convert_table with columns= needs from_= as well")

    # the one group finder, with its checks (the names as its messages have always said them)
    groups = find_groups(TableColumns(names, "table" if columns else "input"), [list(c) for c in columns or ()],
                         src, tell=False)
    conv = converter or Converter(device, precision)
    tc = TableConverter(
        names,
        groups,
        dst,
        out_columns=out_columns,
        converter=conv,
        sign=sign,
        strict=strict,
        keep_input=keep_input,
        unwrap=unwrap,
        frame=frame,
        relative_to=relative_to,
        drop_reference=drop_reference,
        positions=positions,
    )
    if tc.positions:  # the positions as float64, as the CLI reads them
        table = infer_position_floats(table, [c for _, t in tc.positions for c in t])
    return back(tc.convert_batch(table))


def infer_position_floats(table, names):
    import pyarrow as pa

    for c in names:
        i = table.column_names.index(c)
        if not pa.types.is_floating(table.column(i).type):
            table = table.set_column(i, c, table.column(i).cast(pa.float64()))
    return table


def convert(data, from_, to, *, device=None, precision="auto", sign=None, strict=False, converter=None,
            frame=None):
    """Convert rotations from one spec to another.

    Parameters
    ----------
    data : array_like or table
        An (n, k) array-like in the spec ``from_``, or a table (pandas, pyarrow, polars, any
        Arrow PyCapsule stream: rotcli.io.tablekinds) whose columns are the rotation columns
        in the order of ``from_``.  For tables with other columns use :func:`rotcli.convert_table`.
    from_, to : str or Spec
        The input and output specs (``'quat'``, ``'euler:ZYX:deg'``, ``'matrix'``, ...).
    device, precision : str, optional
        As ``--device`` / ``--precision``; ``converter`` reuses a :class:`rotcli.Converter`.
    sign : {None, 'keep', 'positive', 'continuous'}, optional
        Quaternion output signs: keep (the default for quaternion input), positive (w >= 0),
        continuous (the default otherwise: no flips between consecutive rows).
    strict : bool, optional
        Raise at the first row that is not a rotation.
    frame : rotcli.Frame, optional
        ``Frame.build(axes=..., pre=[...], post=[...], invert=...)`` (docs/frames.md),
        applied in the same pass.

    Returns
    -------
    ndarray or table
        (n, k') float64 in the spec ``to``; for a table, the same kind with the output spec's
        standard column names.

    Raises
    ------
    rotcli.errors.RotcliUsageError
        A spec that does not parse, or a table whose column count does not fit ``from_``.

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> q = [[np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)]]        # 90 deg about z, w first
    >>> np.round(rotcli.convert(q, "quat", "euler:ZYX:deg"), 6)
    array([[90.,  0.,  0.]])
    >>> np.round(rotcli.convert(q, "quat", "rotvec"), 6)
    array([[0.      , 0.      , 1.570796]])
    """
    src = parse_spec(from_, "from_")
    dst = parse_spec(to, "to")
    conv = converter or Converter(device, precision)
    if not is_table(data):
        return convert_array(data, src, dst, sign=sign, strict=strict, converter=conv, frame=frame)
    table, back = arrow_table(data, "convert")
    names = list(table.column_names)
    if len(names) != src.ncols:
        raise RotcliUsageError(
            f"{src.text} has {src.ncols} columns but the table has {len(names)}: {names}; "
            "use rotcli.convert_table(table, columns=[...]) to pick them"
        )
    return back(convert_table(table, from_=src, to=dst, columns=[names], converter=conv, sign=sign,
                              strict=strict, frame=frame))
