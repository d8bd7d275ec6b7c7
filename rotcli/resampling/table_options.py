"""How :func:`rotcli.resample_table` resamples a table, as one frozen value (issue 23: the
table-level resample took 28 parameters).  ``resample_table(data, time, ..., rate=...)``
builds one from its keywords (:meth:`TableResample.of`); rotcli.resample_file builds one from
its job and the file."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Callable, Sequence


@dataclass(frozen=True)
class TableResample:
    """The options of :func:`rotcli.resample_table`, one field per keyword (see its docstring).

    Attributes
    ----------
    time : str
        The time column (or ``'SECS+NSECS'``).
    new_times, new_times_ns, rate, step, start, end, time_unit
        The output time base: ``new_times`` (column units; ``new_times_ns`` the same as exact
        int64 ns) or ``rate`` (Hz) / ``step`` (s) from ``start`` to ``end``.
    groups, to, out_columns
        The rotation groups (None: found by name), the output spec and names.
    method, extrapolate, max_gap, by, sort, dedupe, max_samples, unwrap
        As in :func:`rotcli.resample`; ``by``: the track columns.
    device, precision, converter
        The engine: a :class:`rotcli.Backend` or device and precision, or an open
        :class:`rotcli.Converter`.
    source_name, row_offset
        For error messages: the file and the rows before this table.
    frame, relative_to, drop_reference, positions, linear, angle_units, declared_angle_unit
        The frame and reference, position triples, always-linear and angle columns.
    on_warning, on_note : callable or None
        Who hears warnings and notes (default: :func:`warnings.warn`).
    clean, rates
        A :class:`rotcli.CleanOptions` on each new grid; --angvel/--angacc's curve rates.

    Examples
    --------
    >>> import rotcli
    >>> opts = rotcli.TableResample("t", rate=4, method="slerp", device="numpy")
    >>> opts.rate, opts.extrapolate
    (4, 'error')
    """

    time: str
    new_times: Any = None
    new_times_ns: Any = None
    groups: Any = None
    rate: Any = None
    step: Any = None
    start: Any = None
    end: Any = None
    time_unit: str = "s"
    method: str = "squad"
    to: Any = None
    out_columns: Any = None
    extrapolate: str = "error"
    max_gap: Any = None
    by: str | Sequence[str] | None = None
    sort: bool = False
    dedupe: str | None = None
    device: Any = None
    precision: str = "auto"
    converter: Any = None
    source_name: str = ""
    row_offset: int = 0
    unwrap: bool = False
    on_warning: Callable | None = None
    max_samples: int | None = None
    frame: Any = None
    relative_to: Any = None
    drop_reference: bool = False
    positions: Sequence = ()
    linear: Sequence = ()
    angle_units: Any = None
    declared_angle_unit: str | None = None
    on_note: Callable | None = None
    clean: Any = None
    rates: Any = None

    @classmethod
    def of(cls, options: "TableResample | None", time, new_times, new_times_ns, groups,
           keywords: dict) -> "TableResample":
        """``options`` as given, or the one made of resample_table's keywords (the one place
        they become a value); both at once is a TypeError."""
        if options is None:
            if time is None:
                raise TypeError("resample_table() needs the time column (or options=TableResample(...))")
            return cls(time, new_times, new_times_ns, groups, **keywords)
        if not isinstance(options, cls):
            raise TypeError(f"resample_table(options=): a rotcli.TableResample, not {type(options).__name__}")
        given = [n for n, v in (("time", time), ("new_times", new_times), ("new_times_ns", new_times_ns),
                                ("groups", groups)) if v is not None] + sorted(keywords)
        if given:
            raise TypeError(f"resample_table(): give options= or the keywords, not both (got {', '.join(given)})")
        return options


FIELDS = tuple(f.name for f in fields(TableResample))
