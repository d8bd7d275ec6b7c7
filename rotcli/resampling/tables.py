"""Resample at table level: the rotation groups of an Arrow table or DataFrame, the
other columns (interpolated or held), tracks (``by``), and the output layout."""

from __future__ import annotations

import warnings


import numpy as np

from ..conversion.relative import check_relative, reference_index, finish_relative
from ..conversion.tables import position_plan
from ..errors import RotcliError, RotcliUsageError
from ..io.arrays import arrow_array, float_column_to_numpy, int_column_to_numpy, take_rows
from ..io.tablekinds import arrow_table
from ..io.timecols import exact_decimal_time, output_columns, parse_time_option, resolve
from ..reference import resample as ref
from ..reference.positions import move_positions
from ..reference.unwrap import Unwrapper, check_unwrap_spec
from ..specs import parse_spec
from ..timebase import (
    DEDUPE, TimeError, as_time_array, check_choice, check_samples, check_time_base, order_track, relative, seconds,
    time_base, ts_unit, unit_seconds,
)
from .arrays import EXTRAPOLATE, METHODS, _converter, _from_quat, _resample_sorted_track
from .columns import keys_as_given, long_gap, plan_columns, resample_other
from .groupplan import output_layout, plan_groups
from .table_options import TableResample
from .tracks import _track_label, _tracks


def _float_kind(arrow_type) -> bool:
    import pyarrow as pa

    return pa.types.is_floating(arrow_type)


def _time_column(table, name):
    """(numpy times int64/float64, arrow type) of the time column; RotcliError if unusable."""
    import pyarrow as pa

    if name not in table.column_names:
        raise RotcliUsageError(f"time column {name!r} is not in the table (columns: {', '.join(table.column_names)})", option="--time")
    col = table.column(name)
    typ = col.type
    if pa.types.is_timestamp(typ) or pa.types.is_duration(typ):
        if col.null_count:
            i = int(np.flatnonzero(col.is_null().to_numpy(zero_copy_only=False))[0])
            raise TimeError(f"time column {name!r}: row {i + 1} has no time", i)
        return int_column_to_numpy(col.cast(pa.int64())), typ
    if pa.types.is_integer(typ):
        if col.null_count:
            i = int(np.flatnonzero(col.is_null().to_numpy(zero_copy_only=False))[0])
            raise TimeError(f"time column {name!r}: row {i + 1} has no time", i)
        return int_column_to_numpy(col), typ
    if pa.types.is_floating(typ):  # through the buffers: to_numpy imports pandas (0.4 s, #29)
        return float_column_to_numpy(col if typ == pa.float64() else col.cast(pa.float64())), typ
    raise TimeError(
        f"time column {name!r} is not numeric (type {typ}); give a column of numbers "
        "(seconds, nanoseconds, ...) with --time"
    )


def require_rows(table, where: str) -> None:
    """A table without rows cannot be resampled (was an IndexError, issue 30)."""
    if table.num_rows == 0:
        raise RotcliError(f"{where}no data rows to resample (the input holds a header only)")


def resample_table(data, time: str | None = None, new_times=None, new_times_ns=None, groups=None, *,
                   options: TableResample | None = None, **keywords):
    """Resample the rotation groups of a table (pandas, pyarrow, polars or any Arrow PyCapsule
    stream: rotcli.io.tablekinds) onto new times.

    The options are one :class:`rotcli.TableResample` (``options=``), or its fields given as
    keywords, which make one (``TableResample.of``); the keywords are described here.

    ``time``: the time column (numbers in ``time_unit``, or a timestamp type).  The output
    time base is ``new_times`` (values in the time column's units; the same for every
    track) or, without it, ``rate`` (Hz) / ``step`` (seconds) from ``start`` to ``end``
    (column units; default each track's first and last time), see :func:`time_base`.
    ``groups``: [(columns, spec)] or [(columns, spec, out_names)] per rotation group;
    None finds them from the column names (rotcli.io.discover_groups).
    ``to``: output spec for every group (default: each group's own spec, same column
    names); output names are ``out_columns[i]`` or the group's prefix + the spec's
    standard suffixes.
    ``max_gap``: seconds.  ``by``: column name(s); every distinct combination is a track
    of its own (output in order of first appearance).  ``sort``/``dedupe``/``extrapolate``
    /``method`` as in :func:`resample`.

    Other columns: floating point ones are interpolated linearly (NaN inside a
    ``max_gap`` gap and, with ``extrapolate="nan"``, outside the track); integer, boolean,
    text and every other type take the value of the nearest earlier row (the first row
    before the track starts).  The time column keeps its name and type: integer
    nanoseconds stay exact integers.  Returns the same container type as ``data``.
    ``row_offset``: rows before this table's first row in the file (for error messages).
    ``unwrap``: continuous Euler, rotation-vector or axis-angle output within each track
    (rotcli.reference.unwrap).
    ``time`` may also be ``"SECS+NSECS"`` (two integer columns, ROS stamps: exact int64 ns,
    written back as the two columns) or a column of ISO-8601 text (written back as text); both
    are in ns for ``start``/``end``/``new_times``.  Decimal text that a double would change
    (``1403715524.907143168``) is read as exact int64 ns and written back as decimal text.  Float columns holding angles (roll, pitch,
    yaw, heading, a deg/rad unit in the name) are interpolated on the circle, and integer
    columns that increase within a track (counters, a second timestamp) are interpolated and
    rounded.  Gaps over 10x the median step, without ``max_gap``, are filled with a warning
    (``on_warning(message)``; default: :func:`warnings.warn`).
    ``max_samples``: the most output rows (all tracks together) before anything is
    computed, default :data:`rotcli.timebase.MAX_SAMPLES` (1e9).
    ``frame`` (:class:`rotcli.Frame`), ``relative_to``, ``drop_reference``: as ``--axes``
    ``--pre`` ``--post`` ``--invert``, ``--relative-to`` and ``--drop-reference``, applied
    to the resampled rotations (docs/frames.md); ``positions``: (group index or None, (x, y, z))
    per position triple, moved with them (:mod:`rotcli.reference.positions`).
    ``new_times_ns``: the same times as exact int64 ns (``--times FILE``), used where the time
    column is decimal text read exactly as ns.
    ``linear``: columns always linear, as floats (positions); ``angle_units``: {column, or None
    for all: 'deg'|'rad'|'none'} (--angle-unit); ``declared_angle_unit``: the file's (OpenSim
    ``inDegrees=yes``: 'deg'); ``on_note(message)``: a guessed unit (docs/resampling.md; default: as ``on_warning``).
    ``clean``: :class:`rotcli.CleanOptions` on each new grid, after the frame (docs/clean.md).
    ``rates``: a :class:`rotcli.rates.resampled.CurveRates` (--angvel/--angacc: the curve's rates).

    Parameters
    ----------
    data : table
        pandas, pyarrow, polars or any Arrow PyCapsule stream.
    time : str
        The time column.
    new_times, rate, step, start, end, groups, to, out_columns, by, ...
        As described above: the fields of :class:`rotcli.TableResample`, as keywords.
    options : rotcli.TableResample, optional
        All of them as one value (then give none of the others).

    Returns
    -------
    table
        The same container type as ``data``: one row per output time and track.

    Examples
    --------
    >>> import pandas as pd, rotcli
    >>> df = pd.DataFrame({"t": [0.0, 1.0], "id": [7, 7], "qw": [1.0, 0.0], "qx": [0.0, 0.0],
    ...                    "qy": [0.0, 0.0], "qz": [0.0, 1.0]})       # 0 and 180 deg about z
    >>> out = rotcli.resample_table(df, "t", rate=4, method="slerp", device="numpy")
    >>> out.round(6)
          t  id        qw   qx   qy        qz
    0  0.00   7  1.000000  0.0  0.0  0.000000
    1  0.25   7  0.923880  0.0  0.0  0.382683
    2  0.50   7  0.707107  0.0  0.0  0.707107
    3  0.75   7  0.382683  0.0  0.0  0.923880
    4  1.00   7  0.000000  0.0  0.0  1.000000
    """
    import pyarrow as pa

    o = TableResample.of(options, time, new_times, new_times_ns, groups, keywords)
    time, time_unit, start, end, new_times = o.time, o.time_unit, o.start, o.end, o.new_times  # working values

    check_choice(o.method, METHODS, "--method")
    check_choice(o.extrapolate, EXTRAPOLATE, "--extrapolate")
    if o.dedupe is not None:
        check_choice(o.dedupe, DEDUPE, "--dedupe")
    unit = unit_seconds(time_unit)
    table, back = arrow_table(data, "resample_table")
    names = list(table.column_names)
    where = f"{o.source_name}: " if o.source_name else ""
    check_time_base(o.rate, o.step, None if new_times is None else "given")
    require_rows(table, where)
    dst = parse_spec(o.to, "--to") if o.to is not None else None
    plans = plan_groups(names, o.groups, dst, o.out_columns, time)
    if o.unwrap:
        for g in plans.groups:
            check_unwrap_spec(g.out_spec)
    plans.unwrap = bool(o.unwrap)
    if not plans.groups:
        raise RotcliUsageError("no rotation group to resample: give the columns with -c/--columns", option="--columns")
    plans.frame, plans.rates = o.frame, o.rates
    plans.clean = o.clean.for_grid(o.relative_to) if o.clean is not None else None  # rotcli.CleanOptions
    check_relative(o.relative_to, o.drop_reference)
    if o.relative_to is not None:
        plans.reference = reference_index(plans.groups, o.relative_to)
        plans.drop_reference = bool(o.drop_reference)
    by_cols = [o.by] if isinstance(o.by, str) else list(o.by or [])
    for c in by_cols:
        if c not in names:
            raise RotcliUsageError(f"--by column {c!r} is not in the table", option="--by")

    plans.positions = position_plan(o.positions, o.frame, plans.reference, [g.label for g in plans.groups],
                                     [n for n in names if n not in by_cols and n != time], plans.owned)

    tv = None
    if time not in names or pa.types.is_string(table.column(time).type):
        tv = resolve(parse_time_option(time, names, o.source_name or "input"), table.column)
        if tv is None:
            raise TimeError(f"time column {time!r} is not numeric (type string); give a column of numbers "
                            "(seconds, nanoseconds, ...) or ISO-8601 text with --time")
        if tv.kind == "number":  # decimal text beyond a double's digits: exact int64 ns

            tv, start, end, new_times = exact_decimal_time(tv, table.column(time), time_unit, start, end,
                                                           new_times, o.new_times_ns)
        table = table.append_column(time, pa.array(tv.values)) if time not in names else \
            table.set_column(names.index(time), time, pa.array(tv.values))
        if tv.kind != "number":  # secs+nsecs and ISO text are int64 ns
            unit, time_unit = unit_seconds("ns"), "ns"
    time_parts = set(tv.col.parts) if tv is not None else {time}
    warn = o.on_warning or _warn
    t_all, t_type = _time_column(table, time)
    is_ts = pa.types.is_timestamp(t_type) or pa.types.is_duration(t_type)
    plans.clean_scale = float(ts_unit(t_type) if is_ts else unit)
    plans.say = lambda line: (warn if line.startswith("warning") else (o.on_note or warn))(line)
    t_np_dtype = np.int64 if t_all.dtype.kind == "i" else np.float64
    gap_units = None
    if o.max_gap is not None:
        g = seconds(o.max_gap, "--max-gap")
        gap_units = float(g / (unit if not is_ts else ts_unit(t_type)))
    if o.rates is not None:
        o.rates.scale = float(ts_unit(t_type) if is_ts else unit)
    if new_times is not None:
        nt_given, _ = as_time_array(new_times, f"{where}new_times")
        if t_all.dtype.kind == "i" and nt_given.dtype.kind == "f":
            if np.all(np.isfinite(nt_given)) and np.all(nt_given == np.round(nt_given)):
                nt_given = nt_given.astype(np.int64)
            else:
                raise RotcliUsageError(
                    f"the time column {time!r} holds integers but the output times are not whole numbers; "
                    "give output times in the column's own units",
                    option="--times",
                )
    conv = _converter(o.device, o.precision, o.converter)
    kinds = {c: "float" if _float_kind(table.column(c).type) else "int" for c in names
             if c not in time_parts and c not in by_cols and c not in plans.owned
             and (_float_kind(table.column(c).type) or pa.types.is_integer(table.column(c).type))}
    always_linear = set(o.linear) | {c for _, triple in o.positions for c in triple}
    rules = plan_columns(kinds, lambda c: _float_values(table.column(c), None), always_linear,
                         o.declared_angle_unit, o.angle_units, where, o.on_note or warn)
    worst = None
    if by_cols and table.column(0).num_chunks > 1:
        # one chunk per column: a take per track on a many-chunk column costs the whole
        # column (1e5 tracks took over 10 minutes), on one chunk only the rows taken
        table = table.combine_chunks()
    tracks = _tracks(table, by_cols)
    pieces = []
    total = 0
    for rows in tracks:
        tt = t_all[rows]
        track_where = where + (_track_label(table, by_cols, rows[0]) if by_cols else "")
        order = order_track(tt, o.sort, o.dedupe, f"{track_where}time column {time!r}", rows=rows + 1 + o.row_offset)
        if order is not None:
            rows, tt = rows[order], tt[order]
        if new_times is not None:
            nt = nt_given
        else:
            nt = time_base(tt[0], tt[-1], rate=o.rate, step=o.step, start=start, end=end,
                           time_unit=t_type.unit if is_ts else time_unit, dtype=t_np_dtype,
                           max_samples=o.max_samples)
        total += np.shape(nt)[0]
        check_samples(total, lambda: f"{where}{len(tracks)} tracks", o.max_samples,
                      "--times" if new_times is not None else ("--rate" if o.rate is not None else "--step"))
        if gap_units is None and tt.shape[0] > 2:
            kind = "i" if tt.dtype.kind == "i" and np.asarray(nt).dtype.kind == "i" else "f"
            g = long_gap(relative(tt, tt[0], kind), lambda: relative(np.asarray(nt), tt[0], kind),
                         float(ts_unit(t_type) if is_ts else unit))
            if g is not None and g[3] and (worst is None or g[0] > worst[0][0]):
                worst = (g, track_where, int(rows[g[1]]) + 1 + o.row_offset, int(rows[g[1] + 1]) + 1 + o.row_offset)
        pieces.append(_resample_track(table, rows, tt, nt, plans, rules, time, by_cols, o.method,
                                      o.extrapolate, gap_units, conv, track_where, time_parts))
    if worst is not None:
        (gs, _, med, n_in), tw, r1, r2 = worst
        warn(f"warning: {tw}a gap of {gs:.6g} s between keys (rows {r1} and {r2}) is {gs / med:.0f}x the median "
             f"step ({med:.3g} s); {n_in} output row(s) inside gaps over 10x the median step are interpolated "
             f"across them; --max-gap {10 * med:.3g} leaves them NaN")
    out_names = output_layout(names, plans)
    if plans.clean is not None:  # --mark: each group's mark column after its outputs
        out_names = plans.clean.mark_layout(out_names, [(g.prefix, g.out_names) for g in plans.groups])
    if o.rates is not None:
        out_names = o.rates.layout(out_names, plans)
    cols = {}
    if tv is not None:
        nt_all = np.concatenate([p[time] for p in pieces])
        cols.update(output_columns(tv, nt_all, {c: table.column(c).type for c in tv.col.parts if c in names})
                    if tv.kind != "number" else {time: pa.array(nt_all)})
        out_names = [n for n in out_names if n != time or time in names]
    for name in out_names:
        if name in cols:
            continue
        parts = [p[name] for p in pieces]
        if isinstance(parts[0], np.ndarray):
            arr = arrow_array(parts[0] if len(parts) == 1 else np.concatenate(parts))
            if name == time:  # a cast only where the type differs: it imports pyarrow.compute
                arr = arr.cast(pa.int64()).cast(t_type) if is_ts else arr if arr.type == t_type else \
                    arr.cast(t_type, safe=False)
            elif name in names and pa.types.is_floating(table.column(name).type) and \
                    arr.type != table.column(name).type:
                arr = arr.cast(table.column(name).type, safe=False)
            cols[name] = arr
        else:
            cols[name] = pa.chunked_array([c for p in parts for c in p.chunks], type=table.column(name).type)
    return back(pa.table([cols[n] for n in out_names], names=out_names))


def _segments(tt, nt, kind):
    """(idx, frac, outside) of output times in the track's rows (for the other columns)."""
    rel_k = relative(tt, tt[0], kind)
    rel_n = relative(nt, tt[0], kind)
    idx, frac = ref.find_segments(rel_k, rel_n)
    outside = (frac < 0) | (frac > 1)
    frac = np.clip(frac, 0.0, 1.0)
    prev = np.where(frac >= 1.0, idx + 1, idx)  # nearest earlier row (the last row at its own time)
    return idx, frac, prev, outside, rel_k


def _warn(msg):
    warnings.warn(msg, UserWarning, stacklevel=3)


def _resample_track(table, rows, tt, nt, plans, rules, time, by_cols, method, extrapolate,
                    gap, conv, where, time_parts=()):
    """One track: {output column name: numpy array or arrow array}."""
    res = {time: np.asarray(nt)}
    kind = "i" if (tt.dtype.kind == "i" and nt.dtype.kind == "i") else "f"
    relative = plans.reference is not None
    # the positions need the rotations before the frame with --invert or --relative-to
    need_q = bool(plans.positions) and (relative or plans.frame.invert)
    outs, inputs = [], []
    for g in plans.groups:
        vals = np.empty((rows.shape[0], len(g.columns)), dtype=np.float64)
        for j, c in enumerate(g.columns):
            vals[:, j] = _float_values(table.column(c), rows) if c is not None else 0.0
        gw = where + (f"group {g.label}: " if len(plans.groups) > 1 else "")
        outs.append(_resample_sorted_track(tt, vals, nt, g.spec, g.out_spec, method, extrapolate, gap, conv, gw,
                                           what="output time", frame=plans.frame,
                                           raw=relative or need_q or plans.clean is not None))
        inputs.append(vals)
    quats = list(outs)
    if plans.clean is not None:  # frame, then clean, then the output spec (docs/clean.md)
        outs, marks = plans.clean.on_grid(outs, nt, plans.clean_scale, conv, plans.frame, where, plans.say)
        outs = [_from_quat(q, g.out_spec, conv) for q, g in zip(outs, plans.groups)]
        if plans.clean.mark:
            res.update((f"{g.prefix}mark", m) for g, m in zip(plans.groups, marks))
    elif need_q and not relative:
        outs = [_from_quat(q, g.out_spec, conv, plans.frame) for q, g in zip(outs, plans.groups)]
    if relative:  # rotcli/conversion/relative.py: on the resampled rotations

        outs = finish_relative(outs, plans.reference, plans.frame, [g.out_spec for g in plans.groups],
                               lambda q, d, f, r: _from_quat(q, d, conv, f, r), plans.drop_reference)
    if plans.rates is not None:
        res.update(plans.rates.track(tt, nt, inputs, plans, conv, method, extrapolate, gap, where))
    others = [c for c in table.column_names if c != time and c not in plans.owned and c not in time_parts]
    if others or any(g.out_spec == g.spec and g.spec.kind == "euler" for g in plans.groups):
        idx, frac, prev, outside, rel_k = _segments(tt, nt, kind)  # 0.15 s at 1e6 samples: only when used
    for (src, gdst, out_names), out, vals in zip([(g.spec, g.out_spec, g.out_names) for g in plans.groups], outs, inputs):
        if out is None:  # the dropped reference
            continue
        given = None
        if gdst == src and src.kind == "euler" and plans.frame is None and not relative and plans.clean is None:
            out, given = keys_as_given(out, vals, idx, frac, outside,
                                None if plans.unwrap else 1e-12 * (360.0 if src.degrees else 6.3))
        if plans.unwrap:
            w = Unwrapper(gdst)
            if gdst == src and plans.frame is None and not relative:
                # continue from the input's own first angles (BVH: as the file has them)
                w(vals[np.isfinite(vals).all(axis=1)][:1])
            out = w(out, given)
        for j, name in enumerate(out_names):
            if name is not None:
                res[name] = np.ascontiguousarray(out[:, j])
    import pyarrow as pa

    for c in others:
        col = table.column(c)
        rule = rules.get(c)
        r = None
        if rule is not None and (rule == ("linear",) or col.null_count == 0 or _float_kind(col.type)):
            v = _float_values(col, rows) if rule == ("linear",) or _float_kind(col.type) else \
                col.take(pa.array(rows)).to_numpy(zero_copy_only=False).astype(np.int64)
            r = resample_other(rule, v, idx, frac)
        if r is not None:
            bad = outside.copy() if extrapolate == "nan" else np.zeros(r.shape[0], dtype=bool)
            if gap is not None:
                bad |= (np.diff(rel_k)[idx] > gap) & (frac > 0) & (frac < 1)
            if r.dtype.kind == "f":
                r[bad] = np.nan
                res[c] = r
            else:  # counters and whole degrees: integers of the column's type
                res[c] = pa.chunked_array([pa.array(r, mask=bad if bad.any() else None).cast(col.type, safe=False)])
        else:
            res[c] = col.take(pa.array(rows[prev]))
    if plans.positions:  # the frame on the resampled positions, as on the rotations

        pos = {c: np.asarray(res[c], dtype=np.float64) if isinstance(res[c], np.ndarray) else
               _float_values(res[c], None) for _, t in plans.positions for c in t}
        res.update(move_positions(plans.frame, plans.positions, pos, quats.__getitem__, plans.reference))
    return res


def _float_values(col, rows) -> np.ndarray:
    import pyarrow as pa

    if pa.types.is_floating(col.type):  # through the buffers: to_numpy imports pandas (#29)
        return float_column_to_numpy(take_rows(col, rows))
    if pa.types.is_signed_integer(col.type) and col.null_count == 0:  # as numpy rounds (Arrow's cast
        return int_column_to_numpy(take_rows(col, rows)).astype(np.float64)  # refuses beyond 2**53)
    arr = col.take(pa.array(rows)) if rows is not None else col
    try:
        out = arr.to_numpy(zero_copy_only=False)
    except Exception:  # pragma: no cover - exotic chunking
        out = np.asarray(arr.to_pylist(), dtype=np.float64)
    if out.dtype.kind != "f" or out.dtype != np.float64:
        if out.dtype == object:
            out = np.array([np.nan if v is None else v for v in out], dtype=np.float64)
        else:
            out = out.astype(np.float64)
    return out
