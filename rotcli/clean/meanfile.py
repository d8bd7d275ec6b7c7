"""``rotcli mean``: the chordal mean of each rotation group of a file, one row per track
(``--by``), with its spread on stderr (docs/clean.md).  :class:`MeanJob` (checked once)
and :func:`mean_file`.  The file is read whole (within the memory budget)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..conversion.arrays import open_converter
from ..conversion.files import FileResult, Notes, RotationOptions
from ..conversion.tables import default_out_names
from ..errors import RotcliError, RotcliUsageError
from ..io import find_groups, open_table, resolve_names
from ..io.columns import check_out_columns, check_out_names
from ..io.budget import WholeFile
from ..io.timecols import default_time_column, pick_time
from ..io.writer import open_output
from ..specs import parse_spec
from .means import rotation_mean
from .options import parse_tare

_QUAT = parse_spec("quat")


@dataclass(frozen=True)
class MeanJob(RotationOptions):
    """What ``rotcli mean`` does, checked once when it is made (frozen, picklable).

    Attributes
    ----------
    from_spec, to_spec, columns, out_columns, axes, pre, post, ...
        The shared rotation options (groups, frames, ``--to``), as in :class:`rotcli.ConvertJob`.
    by : tuple of str or None
        The track columns ('a,b' or names): one output row per track.
    window : str or None
        'START:END' in the time column's units: the rows averaged.
    weights : str or None
        A column of weights.
    time, time_unit : str or None
        The time column of ``window``.

    Examples
    --------
    >>> import rotcli
    >>> job = rotcli.MeanJob(to_spec="quat", by="subject,trial")
    >>> job.by, str(job.to_spec)
    (('subject', 'trial'), 'quat:wxyz')
    """

    by: Sequence[str] | str | None = None
    window: str | None = None
    weights: str | None = None
    time: str | None = None
    time_unit: str | None = None

    def __post_init__(self):
        super().__post_init__()
        if self.to_spec is None:
            raise RotcliUsageError("--to SPEC is required: the representation of the mean", option="--to")
        by = self.by.split(",") if isinstance(self.by, str) else self.by
        object.__setattr__(self, "by", tuple(c.strip() for c in by) if by else None)
        if self.window is not None:
            try:
                parse_tare(self.window)
            except RotcliUsageError:
                raise RotcliUsageError(f"--window {self.window}: give START:END (two times, START not after "
                                       "END, in the time column's units)", option="--window") from None


def _labels(table, by) -> tuple[np.ndarray, list]:
    """(a code per row, the first row of each code) of the --by columns' combinations."""
    if not by:
        return np.zeros(table.num_rows, dtype=np.int64), [0]
    keys = list(zip(*(table.column(c).to_pylist() for c in by)))
    codes, first, out = {}, [], np.empty(len(keys), dtype=np.int64)
    for i, k in enumerate(keys):
        if k not in codes:
            codes[k] = len(codes)
            first.append(i)
        out[i] = codes[k]
    return out, first


def mean_file(input, output, job: MeanJob, *, on_note=None) -> FileResult:
    """The chordal mean (scipy's ``Rotation.mean``) of every group of ``input``, one output
    row per track, written to ``output``; the spread (rms and max angle from the mean) of
    each is a note.

    Parameters
    ----------
    input, output : str
        Paths ('-': stdin, stdout) in any table format (``job.read``, ``job.write``).
    job : MeanJob
    on_note : callable, optional
        Hears each note as it arises (the CLI: stderr).

    Returns
    -------
    FileResult
        The notes, in order (each track's spread among them).

    Examples
    --------
    >>> import os, tempfile, rotcli
    >>> out = os.path.join(tempfile.mkdtemp(), "means.csv")
    >>> res = rotcli.mean_file("sample_data/trials.csv", out, rotcli.MeanJob(to_spec="quat", by="subject"))
    >>> [line[:10] for line in open(out).read().splitlines()]
    ['subject,qw', 's01,0.9763', 's02,0.9725']
    >>> res.notes[1]
    'sample_data/trials.csv: subject=s01: group qw,qx,qy,qz: mean of 300 row(s); spread rms 33.1263 deg, max 50.6141 deg'
    """
    import pyarrow as pa

    say = Notes(on_note)
    tell = say.if_not(job.quiet)
    dst = job.to_spec
    with open_table(input, job.read) as src:
        by = resolve_names(src, job.by, "--by") if job.by else []
        for c in by + ([job.weights] if job.weights else []):
            if c not in src.columns:
                raise RotcliUsageError(f"{src.name}: {'--weights' if c == job.weights else '--by'} column {c!r} is "
                                       "not a column", option="--weights" if c == job.weights else "--by")
        others = set(by) | ({job.weights} if job.weights else set())
        groups = find_groups(src, job.columns, job.from_spec, [c for c in src.columns if c not in others],
                             on_note=say, tell=not job.quiet)
        src.guard = WholeFile(src, "mean", "give the mean of parts of it (split by --by values or time)")
        numeric = [c for g in groups for c in g.columns] + ([job.weights] if job.weights else [])
        table = src.read_all(numeric=numeric)
        t = window = None
        if job.window is not None:
            window = parse_tare(job.window)[:2]
            label, _, values = pick_time(table, default_time_column(src, job.time), src.name, job.time_unit,
                                         getattr(src, "time_unit", None), tell)
            if values is None:
                raise RotcliError(f"{src.name}: --window needs a time column; give --time COL")
            t = values.values.astype(np.float64)
        w = table.column(job.weights).to_numpy(zero_copy_only=False).astype(np.float64) if job.weights else None
        labels, first = _labels(table, by)
        conv = open_converter(job.device, job.precision, tell, rows=table.num_rows)
        check_out_columns(job.out_columns or None, len(groups))
        out_names = job.out_columns or [None] * len(groups)
        cols = {c: table.column(c).take(pa.array(first)) for c in by}
        for g, names in zip(groups, out_names):
            vals = np.column_stack([table.column(c).to_numpy(zero_copy_only=False) for c in g.columns])
            q = np.asarray(conv.convert_array(vals.astype(np.float64), g.spec, _QUAT, frame=job.frame).values,
                           dtype=np.float64)
            res = []
            for code, row in enumerate(first):
                rows = labels == code if by else slice(None)
                track = ", ".join(f"{c}={table.column(c)[row].as_py()}" for c in by)
                try:
                    res.append((track,) + rotation_mean(q[rows], None if w is None else w[rows],
                                                        None if t is None else t[rows], window))
                except RotcliError as exc:
                    raise type(exc)(f"{src.name}: {('track ' + track + ': ') if by else ''}{exc}") from None
            means = np.array([r[1] for r in res])
            out = np.asarray(conv.convert_array(means, _QUAT, dst).values, dtype=np.float64)
            names = names or default_out_names(g.prefix, dst)
            check_out_names(names, dst, got=False)
            for j, name in enumerate(names):
                cols[name] = pa.array(out[:, j])
            for track, _, rms, mx, n in res:
                say(f"{src.name}: {(track + ': ') if by else ''}group {','.join(g.columns)}: mean of {n} row(s); "
                    f"spread rms {math.degrees(rms):.6g} deg, max {math.degrees(mx):.6g} deg")
        result = pa.table(list(cols.values()), names=list(cols))
        with open_output(output, dataclasses.replace(job.write), inputs=[input]) as sink:
            sink.write(result)
    return FileResult(tuple(say.lines))
