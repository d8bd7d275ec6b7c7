"""``plot`` from a file to a file: :class:`PlotJob` (what to draw, checked once) and
:func:`plot_file` (read INPUT and the files to compare, draw, write PNG, SVG or PDF).

The CLI's ``rotcli plot`` is one call of :func:`plot_file`.
"""

from __future__ import annotations

import contextlib
import os
from dataclasses import dataclass, field, replace
from typing import Sequence

from ..conversion.arrays import Backend  # the engine's Backend, as conversion uses it
from ..conversion.files import Notes
from ..errors import RotcliUsageError
from ..io import ReadOptions, split_columns
from ..io.atomic import AtomicFile
from ..skeleton.files import WorldTable
from ..skeleton.options import SkeletonOptions
from ..specs import Spec, parse_spec
from .data import compare_source, parse_shown, prepare
from .figure import FORMATS, import_matplotlib, render


@dataclass(frozen=True)
class PlotJob:
    """What ``rotcli plot`` draws; each field is one of its options, checked when the job is made.

    Parameters
    ----------
    time : str, optional
        The time column, or ``'SECS+NSECS'`` (``--time``; default: found by name, else the x
        axis is the row number).
    time_unit : {'s', 'ms', 'us', 'ns'}, optional
        The time column's unit (``--time-unit``; default: from its name, then its values).
    from_spec : Spec or str, optional
        The input representation (``--from``; default: found from the column names).
    columns : sequence, optional
        One entry per rotation group, ``'a,b,c'`` or a sequence of names, in ``from_spec``
        order (``-c``); needs ``from_spec``.
    shown : str, optional
        ``--as``: a spec (``'euler:ZYX:deg'``), ``'speed'`` or ``'rates'``/``'rates:world'``
        (default: the file's own representation).
    compare : sequence of str, optional
        Files drawn over INPUT as dots, ``'FILE[:FORMAT]'`` each (``--compare``).
    unwrap : bool, optional
        Unwrap Euler angles (default True; ``--no-unwrap`` is False).
    world : bool, optional
        A BVH input: draw each joint's world rotation (``--global``).
    joints : str or sequence of str, optional
        With ``world``: only these joints (``--joints``).
    device, precision : str, optional
        The OpenCL device and precision (``--device``, ``--precision``).
    read : rotcli.io.ReadOptions, optional
        How INPUT is read.
    overwrite : bool, optional
        Replace an existing output file (``--overwrite``).
    quiet : bool, optional
        No notes.

    Attributes
    ----------
    view : None, 'speed', Spec or RatesView
        ``shown`` parsed.

    Raises
    ------
    rotcli.errors.RotcliUsageError
        An option that does not parse or does not fit the others; ``.option`` names it.

    Examples
    --------
    >>> import rotcli
    >>> job = rotcli.PlotJob(shown="euler:ZYX:deg", time="t")
    >>> str(job.view), job.unwrap
    ('euler:ZYX:deg', True)
    >>> rotcli.PlotJob(joints="LeftKnee")
    Traceback (most recent call last):
    ...
    rotcli.errors.RotcliUsageError: --joints applies with --global
    """

    time: str | None = None
    time_unit: str | None = None
    from_spec: Spec | str | None = None
    columns: Sequence = ()
    shown: str | None = None
    compare: Sequence[str] = ()
    unwrap: bool = True
    world: bool = False
    joints: Sequence[str] | str | None = None
    device: str | None = None
    precision: str = "auto"
    read: ReadOptions = field(default_factory=ReadOptions)
    overwrite: bool = False
    quiet: bool = False
    view: object = field(init=False, default=None, compare=False, repr=False)

    def __post_init__(self):
        put = object.__setattr__
        if self.from_spec is not None and not isinstance(self.from_spec, Spec):
            put(self, "from_spec", parse_spec(str(self.from_spec), "--from"))
        compare = (self.compare,) if isinstance(self.compare, str) else tuple(self.compare or ())
        put(self, "compare", compare)
        put(self, "view", parse_shown(self.shown))
        texts = [v if isinstance(v, str) else ",".join(str(c) for c in v) for v in self.columns or ()]
        put(self, "columns", tuple(tuple(g) for g in split_columns(texts, "--columns")))
        if self.columns and self.from_spec is None:
            raise RotcliUsageError("-c/--columns needs --from to say what the columns hold", option="--from")
        if self.joints and not self.world:
            raise RotcliUsageError("--joints applies with --global", option="--joints")


@dataclass(frozen=True)
class PlotResult:
    """What :func:`plot_file` says: ``notes`` (one line each, in order), the ``path`` written,
    the names of the ``groups`` drawn and INPUT's ``rows``."""

    notes: tuple[str, ...] = ()
    path: str = ""
    groups: tuple[str, ...] = ()
    rows: int = 0


def plot_file(input, output, job: PlotJob, *, on_note=None) -> PlotResult:
    """Draw the rotation groups of ``input`` over time into a PNG, SVG or PDF file.

    Per group: the components (Euler angles unwrapped) and the angular speed in deg/s from
    consecutive rows, with marks for NaN rows, gimbal-lock rows, quaternion sign flips and
    gaps longer than 10 median steps; ``job.compare``'s files drawn over them as dots.

    Parameters
    ----------
    input : str
        A path in any input format (``job.read``); '-': stdin.
    output : str or None
        ``*.png``, ``*.svg`` or ``*.pdf``; None: INPUT's name with ``.png``, in the current folder.
    job : PlotJob
    on_note : callable, optional
        Hears each note as it arises (the CLI: stderr).

    Returns
    -------
    PlotResult
        The notes, the path written, the groups drawn and the row count.

    Raises
    ------
    rotcli.errors.RotcliUsageError
        An output name without a known extension, an existing output without
        ``job.overwrite``, an output that is an input.
    rotcli.RotcliError
        An input with no rows, no rotation group, or no matplotlib installed.

    Examples
    --------
    >>> import os, tempfile
    >>> import rotcli
    >>> tmp = tempfile.mkdtemp()
    >>> out = os.path.join(tmp, "track.svg")
    >>> res = rotcli.plot_file("sample_data/imu.csv", out, rotcli.PlotJob(shown="speed"))
    >>> res.groups, res.rows
    (('group 1',), 601)
    >>> open(out, "rb").read(5)
    b'<?xml'
    """
    import_matplotlib()  # before any work: say at once what to install
    path = output or _default_output(input)
    fmt = FORMATS.get(os.path.splitext(path)[1].lower())
    if fmt is None:
        raise RotcliUsageError(f"-o {path}: give a file name ending in .png, .svg or .pdf", option="--output")
    compared = [compare_source(c)[0] for c in job.compare]
    _check_output(path, job.overwrite, [input, *compared])
    if "-" in compared:
        raise RotcliUsageError("--compare -: stdin can only be INPUT", option="--compare")
    say = Notes(on_note)
    tell = say.if_not(job.quiet)
    world = SkeletonOptions(world=True, joints=job.joints) if job.world else None
    with WorldTable(input, world, job.read, job.device, job.precision) if world \
            else contextlib.nullcontext(input) as source:
        data = prepare(source, job.read if not world else replace(job.read, format="parquet"),
                       Backend(job.device, job.precision), col_groups=list(map(list, job.columns)),
                       from_spec=job.from_spec, shown=job.view, time_col=job.time, time_unit=job.time_unit,
                       compare=job.compare, unwrap=job.unwrap, on_note=tell)
        data.notes = [line.replace(source, input) for line in data.notes]
        data.source = input if world else data.source
    for line in data.notes if not job.quiet else ():
        say(line)

    with AtomicFile(path) as f:
        render(data, f, fmt)
    if not job.quiet:
        say(f"wrote {path} ({len(data.groups)} group{'s' if len(data.groups) != 1 else ''}, {data.rows:,d} rows)")
    return PlotResult(tuple(say.lines), path, tuple(g.name for g in data.groups), data.rows)


def _default_output(input: str) -> str:
    if input == "-":
        raise RotcliUsageError("reading stdin: give the output file with -o FILE.png", option="--output")
    base = os.path.basename(input)
    if base.lower().endswith(".gz"):
        base = base[:-3]
    return os.path.splitext(base)[0] + ".png"


def _check_output(path: str, overwrite: bool, inputs) -> None:
    """Refuse a directory, an input file, or an existing file without ``overwrite``."""
    if os.path.isdir(path):
        raise RotcliUsageError(f"output {path} is a directory; give a file name", option="--output")
    if not os.path.exists(path):
        return
    for src in inputs:
        if src not in (None, "-"):
            try:
                same = os.path.samefile(src, path)
            except OSError:
                same = False
            if same:
                raise RotcliUsageError(f"output {path} is an input file; write to another file", option="--output")
    if not overwrite:
        raise RotcliUsageError(f"output {path} exists; pass --overwrite to replace it", option="--overwrite")
