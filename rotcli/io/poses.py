"""Trajectory files: TUM, KITTI and EuRoC poses, read and written.

- TUM (RGB-D benchmark, evo): ``timestamp tx ty tz qx qy qz qw``, space-separated, seconds,
  '#' comment lines.
- KITTI odometry: 12 numbers a line, the row-major 3x4 ``[R|t]``, no time (a separate times
  file holds one time in seconds per line).
- EuRoC MAV (ASL): CSV with the header ``#timestamp [ns],p_RS_R_x [m],...,q_RS_w [],...``,
  integer nanoseconds, scalar-first quaternions.

Reading (``--input-format tum|kitti|euroc``) gives the columns their names (``timestamp tx
ty tz qx qy qz qw``; ``r11 r12 r13 tx r21 ... tz``; EuRoC's own header) so rotations,
positions and times are found without --comment, --no-header or -c.  Writing takes one
rotation group (converted to the layout's representation by the command), the time and
the position columns of the table (:func:`plan_pose_output`), and writes them in the
layout (:class:`PoseSink`); positions and times that are text stay the same text.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import RotcliError, RotcliUsageError
from ..specs import parse_spec
from .atomic import error_for, classify
from .discover import _strip_unit
from .inspect import _time_values, _unit_scale
from .numeric import parse_float_column
from .options import POSE_LAYOUTS
from .position_units import POSITION_UNITS, declared_position_unit, scale_positions
from .reader import TableSource
from .streams import open_binary
from .textscan import delimiter_name
from .timecols import _combined, _is_iso, iso_to_ns, parse_time_option, resolve, time_candidates
from .timetext import ns_integers, seconds_text
from .writer import TableSink

TUM_NAMES = ("timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw")
KITTI_NAMES = ("r11", "r12", "r13", "tx", "r21", "r22", "r23", "ty", "r31", "r32", "r33", "tz")
EUROC_HEADER = ("#timestamp [ns]", "p_RS_R_x [m]", "p_RS_R_y [m]", "p_RS_R_z [m]",
                "q_RS_w []", "q_RS_x []", "q_RS_y []", "q_RS_z []")
# what each layout's rotation is computed as, and internal names for those columns
ROTATION = {"tum": "quat:xyzw", "kitti": "matrix:row", "euroc": "quat:wxyz"}
_OUT = {
    "tum": ("qx", "qy", "qz", "qw"),
    "kitti": ("r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33"),
    "euroc": ("qw", "qx", "qy", "qz"),
}
TIME_UNIT = {"tum": "s", "kitti": "s", "euroc": "ns"}


def rotation_names(layout: str) -> tuple[str, ...]:
    """The names the command gives the rotation output columns (not clashing with inputs)."""
    return tuple(f"__rotcli_pose_{c}" for c in _OUT[layout])


# ------------------------------------------------------------------ reading
class PoseSource(TableSource):
    """A TUM, KITTI or EuRoC file with its layout's column names (``layout``,
    ``time_column``, ``time_unit``, ``position_columns`` say what is where)."""

    def __init__(self, path: str, opts, layout: str):
        for option, value in (("--delimiter", opts.delimiter), ("--skip-rows", opts.skip_rows),
                              ("--comment", opts.comment), ("--no-header", opts.no_header)):
            if value:
                raise RotcliUsageError(f"{option} does not apply to --input-format {layout}; leave it out",
                                       option=option)
        if opts.times_file is not None and layout != "kitti":
            raise RotcliUsageError(f"--times-input is for KITTI poses, which have no time column; "
                                   f"a {layout.upper()} file has its own", option="--times-input")
        if layout == "euroc":
            inner = dataclasses.replace(opts, format="csv")
        else:
            inner = dataclasses.replace(opts, format="txt", comment="#" if layout == "tum" else None,
                                        no_header=True)
        super().__init__(path, inner)
        try:
            self._layout_columns(opts, layout)
        except BaseException:
            self.close()  # a file that is not in the layout: no open file left (a ResourceWarning)
            raise

    def _layout_columns(self, opts, layout: str) -> None:
        self.opts = opts
        self.layout = layout
        self.format = layout
        self._times = None
        self.time_unit = TIME_UNIT[layout]
        n = len(self.columns)
        if layout == "euroc":
            if n < 8 or "timestamp" not in self.columns[0].lower():
                raise RotcliError(
                    f"{self.name}: not a EuRoC pose file: its header should start with '#timestamp [ns], "
                    f"p_RS_R_x [m], ...' and name 8 or more columns (found {n}: "
                    f"{', '.join(self.columns[:4])}{', ...' if n > 4 else ''})")
            if self.header.delimiter != ",":  # a TUM file would have its seconds read as ns

                raise RotcliError(
                    f"{self.name}: not a EuRoC pose file: EuRoC is comma-separated with times in integer "
                    f"ns; this one is separated by {delimiter_name(self.header.delimiter)} (a TUM file? "
                    "--input-format tum)")
            self.time_column = self.columns[0]
            self.position_columns = tuple(self.columns[1:4])
            return
        want = TUM_NAMES if layout == "tum" else KITTI_NAMES
        if n != len(want):
            raise RotcliError(
                f"{self.name}: a {layout.upper()} file has {len(want)} numbers a line "
                f"({' '.join(want)}); this one has {n}")
        self.header.names = list(want)
        self.columns = list(want)
        self.position_columns = ("tx", "ty", "tz")
        self.time_column = "timestamp" if layout == "tum" else None
        if layout == "kitti" and opts.times_file is not None:
            self._times = _read_times(opts.times_file)
            self.time_column = "timestamp"
            self.columns = ["timestamp"] + self.columns

    def _raw_batches(self):
        if self._times is None:
            yield from super()._raw_batches()
            return
        import pyarrow as pa

        done = 0
        times = self._times
        for b in super()._raw_batches():
            n = b.num_rows
            if done + n > len(times):
                raise RotcliError(f"{self.name}: more poses than the {len(times)} times of "
                                  f"{self.opts.times_file}; the files do not belong together")
            t = times.slice(done, n)
            done += n
            yield pa.RecordBatch.from_arrays([t] + list(b.columns), names=self.columns)
        if done != len(times):
            raise RotcliError(f"{self.name}: {done} poses but {len(times)} times in {self.opts.times_file}; "
                              "the files do not belong together")


def _read_times(path: str):
    """The times file (one number a line, '#' comments and blank lines skipped) as text."""
    import pyarrow as pa

    raw, closable = open_binary(path)
    try:
        data = raw.read()
    except OSError as exc:
        raise error_for(path, exc) from None
    finally:
        if closable:
            raw.close()
    out = []
    for i, line in enumerate(data.decode("utf-8", errors="replace").splitlines()):
        t = line.strip()
        if not t or t.startswith("#"):
            continue
        if len(t.split()) != 1:
            raise RotcliError(f"{path}: line {i + 1}: a times file holds one time a line, found {t[:40]!r}")
        try:
            float(t)
        except ValueError:
            raise RotcliError(f"{path}: line {i + 1}: {t[:40]!r} is not a time") from None
        out.append(t)
    return pa.array(out, pa.string())


# ------------------------------------------------------------------ what goes where
_POS_PREFIX = {"", "t", "p", "pos", "position", "positions", "translation", "trans", "xyz", "loc", "location"}
_AXIS = re.compile(r"^(?P<pre>.*?)(?P<c>[xyz])$", re.I)


def find_positions(columns: Sequence[str], exclude: Sequence[str] = ()) -> list[tuple[str, str, str]]:
    """Triples of position columns found by name: x,y,z; tx..; p_*_x (EuRoC); pos_x;
    'Position X'; 'BODY X', Y, Z side by side (Qualisys names the body once, issue 30);
    units in brackets ignored."""
    found: dict = {}
    cols = [str(c) for c in columns]
    for i in range(len(cols) - 2):
        a, b, c = (_strip_unit(n)[0].strip() for n in cols[i:i + 3])
        if (a[-2:].lower() == " x" and b.lower() == "y" and c.lower() == "z"
                and not set(cols[i:i + 3]) & set(exclude)):
            found[a[:-1].lower()] = dict(zip("xyz", cols[i:i + 3]))
    for c in columns:
        if c in exclude:
            continue
        name, _ = _strip_unit(str(c))
        m = _AXIS.match(name.strip())
        if not m:
            continue
        pre = m.group("pre")
        key = re.sub(r"[\s_.\-:/]+$", "", pre).lower()
        ok = (key in _POS_PREFIX or key.endswith(("position", "translation", "_pos", " pos"))
              or re.match(r"^p[_\s]", pre.lower()) is not None)
        if ok:
            found.setdefault(pre.lower(), {})[m.group("c").lower()] = c
    return [(d["x"], d["y"], d["z"]) for d in found.values() if set(d) == {"x", "y", "z"}]


@dataclass
class PosePlan:
    layout: str
    time: str | None  # the time column (None: KITTI without times)
    time_unit: str
    positions: tuple[str, str, str]
    rotation: tuple[str, ...]  # the rotation output columns, in the layout's order
    times_output: str | None = None  # KITTI: where the times go
    source_name: str = "input"
    drop_gaps: bool = False  # resample --max-gap: rows without a rotation are left out (issue 30)
    position_factor: float = 1.0  # the input's declared unit -> metres (declared_position_unit)
    note: str | None = None  # what position_factor did, for the user


def plan_pose_output(source, layout: str, groups, *, time: str | None = None, time_unit: str | None = None,
                     position: Sequence[str] | None = None, times_output: str | None = None) -> PosePlan:
    """Which columns of ``source`` become the layout's time, position and rotation.

    ``groups``: the rotation groups found or given (exactly one is needed).
    """
    if layout not in POSE_LAYOUTS:
        raise RotcliUsageError(f"unknown pose layout {layout!r}")
    what = layout.upper() if layout != "euroc" else "EuRoC"
    if times_output and layout != "kitti":
        raise RotcliUsageError(f"--times-output is for KITTI output (its poses have no time); {what} "
                               "lines hold their time", option="--times-output")
    if len(groups) != 1:
        cols = "; ".join(",".join(g.columns) for g in groups[:4])
        raise RotcliUsageError(
            f"{source.name}: {what} output holds one pose a line, but there are {len(groups)} rotation "
            f"groups ({cols}{'; ...' if len(groups) > 4 else ''}); pick one with --from and -c",
            option="--columns")
    names = list(source.columns)
    rot_cols = set(groups[0].columns)
    if position:
        pos = tuple(position)
        if len(pos) != 3:
            raise RotcliUsageError(f"--position {','.join(pos)}: give three columns, x,y,z", option="--position")
        for c in pos:
            if c not in names:
                raise RotcliUsageError(f"{source.name}: --position column {c!r} is not a column", option="--position")
    elif getattr(source, "position_columns", None):
        pos = tuple(source.position_columns)
    else:
        found = find_positions(names, exclude=rot_cols)
        if not found and _headerless_kitti(names, groups[0].columns):
            found = [("3", "7", "11")]
        if len(found) != 1:
            why = ("none found (looked for x,y,z, tx,ty,tz, p_*_x, pos_x, 'Position X')" if not found else
                   "several found: " + "; ".join(",".join(t) for t in found))
            raise RotcliUsageError(f"{source.name}: {what} output needs the position columns: {why}; "
                                   "give --position X,Y,Z", option="--position")
        pos = found[0]

    if time is not None:  # a column, or SECS+NSECS (ROS): as resample and info take it
        tcol = parse_time_option(time, names, source.name).label
    else:
        tcol = getattr(source, "time_column", None)
        if tcol is None and getattr(source, "layout", None) != "kitti":
            cands = [tc.label for tc in time_candidates(names)
                     if not set(tc.parts) & (rot_cols | set(pos))]
            tcol = cands[0] if cands else None
    if tcol is None and (layout != "kitti" or times_output):
        hint = ""
        if getattr(source, "layout", None) == "kitti":
            hint = " (KITTI poses: give their times file with --times-input FILE)"
        elif _headerless_kitti(names, groups[0].columns):
            hint = " (KITTI poses: read them with --input-format kitti --times-input FILE)"
        raise RotcliUsageError(
            f"{source.name}: {what} {'output' if layout != 'kitti' else '--times-output'} needs a time "
            f"column and none was found{hint}; give --time COL", option="--time")
    for option, cols in (("--position", pos), ("--time", parse_time_option(tcol, names, source.name).parts
                                                 if tcol is not None else ())):
        clash = [c for c in cols if c in rot_cols]
        if clash:  # the rotation columns are replaced by the layout's own before writing
            raise RotcliUsageError(
                f"{source.name}: {option} {clash[0]!r} is one of the rotation columns "
                f"({', '.join(groups[0].columns)}); give another column", option=option)
    unit = time_unit or getattr(source, "time_unit", None)
    plan = PosePlan(layout, tcol, unit, pos, rotation_names(layout), times_output, source.name)

    declared = declared_position_unit(source)
    if declared not in (None, "m"):
        plan.position_factor = POSITION_UNITS[declared]
        keep = (f"; --position-unit {declared}:{declared} keeps {declared}" if layout != "euroc" else
                "; EuRoC's header says [m]")
        plan.note = (f"{source.name}: positions in {declared} (the exporter says so) and {what} holds metres: "
                     f"written x {plan.position_factor:g}{keep}")
    return plan


def _headerless_kitti(names, rot_cols) -> bool:
    return list(names) == [str(i) for i in range(12)] and tuple(rot_cols) == tuple(
        str(i) for i in (0, 1, 2, 4, 5, 6, 8, 9, 10))


def rotation_spec(layout: str):
    return parse_spec(ROTATION[layout])


# ------------------------------------------------------------------ writing
class PoseSink(TableSink):
    """Writes the table's poses in the plan's layout (tables pass through ``write`` in order)."""

    def __init__(self, path, opts, inputs, plan: PosePlan):
        self.plan = plan
        layout = plan.layout
        fmt, delim = ("csv", ",") if layout == "euroc" else ("txt", " ")
        super().__init__(path, dataclasses.replace(opts, format=fmt, delimiter=delim), inputs)
        self.notes: list[str] = []
        self._times_sink = None
        if plan.times_output:
            if plan.times_output == "-" and self.to_stdout:
                raise RotcliUsageError("--times-output - and the poses cannot both go to stdout; give -o FILE "
                                       "or --times-output FILE", option="--times-output")

            topts = dataclasses.replace(opts, format="txt", delimiter=" ")
            here = classify(path) if not self.to_stdout else None
            there = classify(plan.times_output) if plan.times_output != "-" else None
            if here is not None and there is not None and here.path == there.path and here.kind != "special":
                raise RotcliUsageError(f"--times-output {plan.times_output} is the poses' own output file "
                                       "(-o); give the times another name", option="--times-output")
            self._times_sink = _TimesSink(plan.times_output, topts, list(inputs))

    def _header(self, names) -> bytes:
        if self.plan.layout == "tum":
            return ("# " + " ".join(TUM_NAMES) + "\n").encode()
        if self.plan.layout == "euroc":
            return (",".join(EUROC_HEADER) + "\n").encode()
        return b""

    def __enter__(self):
        super().__enter__()
        if self._times_sink is not None:
            try:
                self._times_sink.__enter__()
            except BaseException:
                self._abort()
                raise
        return self

    def __exit__(self, exc_type, exc, tb):
        ts = self._times_sink
        if ts is None:
            return super().__exit__(exc_type, exc, tb)
        if exc_type is not None:
            ts._abort()
            return super().__exit__(exc_type, exc, tb)
        try:
            ts._finish()
        except BaseException:
            ts._abort()
            self._abort()
            raise
        try:
            super().__exit__(None, None, None)  # the poses: finished and renamed into place, or removed
        except BaseException:
            ts._abort()
            raise
        if ts._atomic is not None:
            ts._atomic.commit()
        return False

    def _time_unit(self, col) -> str:
        if self.plan.time_unit is None:
            vals = _time_values(col)
            unit, _ = _unit_scale(self.plan.time, vals) if vals is not None else ("s", 1.0)
            self.plan.time_unit = unit
            if unit != "s":
                self.notes.append(f"note: {self.name}: time column {self.plan.time!r} read as {unit} "
                                  "(from its name or size); give --time-unit if it is not")
        return self.plan.time_unit

    def _time(self, table):
        """(the time column, its unit): secs+nsecs pairs and ISO-8601 text as int64 ns."""
        import pyarrow as pa

        tc = parse_time_option(self.plan.time, table.column_names, self.plan.source_name)
        if tc.split:
            tv = resolve(tc, table.column)
            if tv is None:
                raise RotcliError(f"{self.plan.source_name}: time {tc.label}: the seconds and nanoseconds "
                                  "must be whole numbers on every line")
            return pa.array(tv.values), "ns"
        col = table.column(tc.parts[0])
        if _is_iso(_combined(col)):
            return pa.array(iso_to_ns(_combined(col), tc.parts[0])), "ns"
        return col, self._time_unit(col)

    def write(self, table) -> None:
        import pyarrow as pa

        p = self.plan
        where = self.name
        if p.drop_gaps:
            table = self._without_gaps(table)
        cols, names = [], []
        if p.time is not None and p.layout != "kitti":
            col, unit = self._time(table)
            if p.layout == "euroc":
                cols.append(ns_integers(col, unit, p.time, where, self.rows))
            else:
                cols.append(self._every_line(seconds_text(col, unit, p.time, where, self.rows), self.rows))
            names.append("t")
        pos = [self._position(table, c) for c in p.positions]
        rot = [table.column(c) for c in p.rotation]
        if p.layout == "kitti":
            cols += rot[0:3] + [pos[0]] + rot[3:6] + [pos[1]] + rot[6:9] + [pos[2]]
        else:
            cols += pos + rot
        names += [f"c{i}" for i in range(len(cols) - len(names))]
        super().write(pa.table(cols, names=names))
        if self._times_sink is not None:
            col, unit = self._time(table)
            row0 = self.rows - table.num_rows
            t = self._every_line(seconds_text(col, unit, p.time, where, row0), row0)
            self._times_sink.write(pa.table([t], names=["t"]))

    def _without_gaps(self, table):
        """The rows whose rotation is not NaN (samples inside a --max-gap gap): evo and most
        readers of these layouts cannot use 'nan' lines; KITTI's times file follows."""
        import pyarrow.compute as pc

        gap = pc.is_nan(pc.cast(table.column(self.plan.rotation[0]), "float64"))
        n = int(pc.sum(gap).as_py() or 0)
        if not n:
            return table
        self._gaps = getattr(self, "_gaps", 0) + n
        what = "EuRoC" if self.plan.layout == "euroc" else self.plan.layout.upper()
        self.notes[:] = [x for x in self.notes if "inside --max-gap gaps" not in x] + [
            f"note: {self.name}: {self._gaps} sample(s) inside --max-gap gaps left out ({what} lines "
            "hold a pose each; a plain table keeps them as NaN)"]
        return table.filter(pc.invert(gap))

    def _every_line(self, t, row0: int):
        """``t`` (the times of rows from ``row0``) with no missing or NaN time: a TUM line or a
        KITTI times line without one would be a short line that readers misparse."""
        import pyarrow as pa
        import pyarrow.compute as pc

        if isinstance(t, pa.ChunkedArray):
            t = t.combine_chunks()
        if pa.types.is_floating(t.type):
            bad = pc.is_null(t, nan_is_null=True)
        elif pa.types.is_string(t.type):  # text passed through: '' or a NaN token
            low = pc.utf8_lower(pc.utf8_trim_whitespace(t))
            bad = pc.fill_null(pc.is_in(low, value_set=pa.array(["", "nan", "-nan", "+nan"])), True)
        else:
            bad = pc.is_null(t)
        if pc.any(bad).as_py():
            i = int(np.flatnonzero(bad.to_numpy(zero_copy_only=False))[0])
            what = "TUM" if self.plan.layout == "tum" else "KITTI's times file"
            raise RotcliError(f"{self.plan.source_name}: row {row0 + i + 1}: column {self.plan.time!r} has no "
                              f"time; {what} needs one on every line")
        return t

    def _position(self, table, name):
        """Text positions stay the same text (they must read as numbers), unless they are
        scaled to metres (``position_factor``)."""
        import pyarrow as pa
        import pyarrow.compute as pc

        col = table.column(name)
        if pa.types.is_string(col.type) or pa.types.is_large_string(col.type):
            values = parse_float_column(col, name, self.plan.source_name, self.rows)
            if self.plan.position_factor == 1.0:
                return pc.utf8_trim_whitespace(col)
            col = values
        if self.plan.position_factor != 1.0:
            return scale_positions(col, self.plan.position_factor)
        return col


class _TimesSink(TableSink):
    """KITTI's times file: one time in seconds a line, no header."""

    def _header(self, names) -> bytes:
        return b""
