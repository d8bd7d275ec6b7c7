"""The skeleton options on whole files (issue 28, docs/skeleton.md): the runs of ``convert``
and ``resample`` that cannot stream as a table does.

- a table with ``--skeleton T.bvh``: read whole, its joints matched to T's by group prefix
  (rotcli.skeleton.tables.from_table), written as BVH, or as a table of local (``--local``: the
  table held world rotations) or world (``--global``: it held local ones) rotations;
- BVH output with ``--bvh-order`` or ``--position-scale``/``--position-unit``: the verb writes
  a temporary BVH, which is rewritten (channels.rewrite_orders, scale_positions) into OUTPUT;
- ``resample --global``: the BVH is resampled as a BVH (each joint's local rotation, squad or
  slerp, so bones keep their lengths), then converted to world rotations;
- ``resample`` of a table with ``--skeleton``: the table is resampled, then converted.

Everything else streams (rotcli/skeleton/sources.py): :func:`route` returns None for it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import tempfile

import numpy as np

from ..conversion.files import ConvertJob, FileResult, Notes, convert_file
from ..conversion.tables import convert
from ..errors import RotcliError, RotcliUsageError
from ..io import infer_types, open_output, open_table
from ..io.options import format_from_path, normalise_format, output_layout
from ..reference.convert import quat_multiply
from ..specs import parse_spec
from .channels import BVH_UNIT, rewrite_orders, scale_positions
from .hierarchy import _listing, read_bvh
from .kinematics import _axis_quats
from .tables import _match, from_table, to_table

_POSES = ("tum", "kitti", "euroc")


def _formats(input, output, job) -> tuple:
    fmt = normalise_format(job.read.format, "--input-format") or format_from_path(input if isinstance(input, str)
                                                                                 else None)
    return fmt, output_layout(output, job.write.format)


def check(opts, fmt, layout) -> None:
    """Usage errors of the skeleton options against the input format and output layout."""
    bvh_in = fmt == "bvh"
    if opts.skeleton and bvh_in:
        raise RotcliUsageError("--skeleton gives the hierarchy of a table; a BVH input has its own (leave "
                               "--skeleton out)", option="--skeleton")
    if opts.local and not opts.skeleton:
        why = "a BVH holds local rotations already" if bvh_in else "the hierarchy the world rotations belong to"
        raise RotcliUsageError(f"--local needs --skeleton FILE.bvh ({why})", option="--local")
    if opts.world and not bvh_in and not opts.skeleton:
        raise RotcliUsageError("--global needs a BVH input, or --skeleton FILE.bvh for a table of local joint "
                               "rotations (the hierarchy to compose them along)", option="--global")
    if opts.bvh_order and layout != "bvh":
        raise RotcliUsageError("--bvh-order applies to BVH output (-o FILE.bvh); a table's Euler order is "
                               "--to euler:SEQ:deg", option="--bvh-order")
    if layout == "bvh" and opts.world:
        raise RotcliUsageError("--global writes world rotations as a table (.csv, .parquet, ...); a BVH holds "
                               "local ones (leave --global out)", option="--global")
    if layout == "bvh" and opts.positions:
        raise RotcliUsageError("--positions applies to table output; a BVH's positions are its OFFSETs and "
                               "channels", option="--positions")


def route(opts, verb, input, output, job, *, on_note=None, progress=None, again=None):
    """The run's FileResult where it goes through a whole file or a temporary one, else None."""
    fmt, layout = _formats(input, output, job)
    check(opts, fmt, layout)
    if opts.skeleton:
        for option, value in (("-c/--columns", job.columns), ("--out-columns", job.out_columns),
                              ("--axes/--pre/--post/--invert", job.frame), ("--relative-to", job.relative_to)):
            if value:
                raise RotcliUsageError(f"{option} does not apply with --skeleton: the table's joints are matched "
                                       "to the template's by their column prefix, as they are",
                                       option=option.split("/")[-1])
        if verb == "convert":
            return _table_with_template(input, output, job, opts, on_note)
        return _resample_then(input, output, job, opts, on_note, progress, again)
    if fmt == "bvh" and verb == "resample" and opts.world:
        if job.times:
            raise RotcliUsageError("resample --global resamples the BVH first, onto even frames: give --rate or "
                                   "--step, not --times", option="--times")
        return _bvh_then_world(input, output, job, opts, on_note, progress, again)
    if fmt == "bvh" and layout == "bvh" and (opts.bvh_order or opts.scaled):
        return _rewrite_bvh(input, output, job, opts, on_note, progress, again)
    return None


@contextlib.contextmanager
def _stage(name, on_note, input):
    """A temporary file for the first of two runs: (its path, the notes, their relay).  Its
    notes, and the errors raised while it exists, name ``input`` instead of the temporary path."""
    with tempfile.TemporaryDirectory(prefix="rotcli-skel-") as d:
        tmp = os.path.join(d, name)
        say, relay = _notes(on_note, tmp, input)
        try:
            yield tmp, say, relay
        except RotcliError as exc:
            if exc.args and isinstance(exc.args[0], str):
                exc.args = (exc.args[0].replace(tmp, str(input)),) + exc.args[1:]
            raise


def _notes(on_note, tmp, name):
    say = Notes(on_note)
    return say, (lambda line: say(line.replace(tmp, str(name))))


def _without(job, **fields):
    return dataclasses.replace(job, skeleton=None, **fields)


def _rewrite_bvh(input, output, job, opts, on_note, progress, again):
    """BVH -> temporary BVH (the verb, every other option) -> orders and units -> OUTPUT."""
    with _stage("stage.bvh", on_note, input) as (tmp, say, relay):
        again(input, tmp, _without(job, write=dataclasses.replace(job.write, format="bvh", overwrite=True)),
              on_note=relay, progress=progress)
        b = read_bvh(tmp, job.read.chunk_rows)
        b = _reshape(b, opts, near=None)
        for line in b.notes:
            relay(line)
        write_bvh_to(b, output, job, [input])
    return FileResult(tuple(say.lines))


def _reshape(b, opts, near):
    notes = list(b.notes)
    if opts.bvh_order:
        b = rewrite_orders(b, list(opts.bvh_order), near=near)
        notes += b.notes
    factor = opts.factor(BVH_UNIT, "BVH")
    if factor is not None:
        b = scale_positions(b, factor)
    b.notes = notes
    return b


def write_bvh_to(b, output, job, inputs) -> None:
    """``b`` into OUTPUT (a path, '-' or None: stdout) with the job's write options."""
    import pyarrow as pa

    from ..io.bvh_writer import BvhSink
    from .writing import _Template

    cols = b.skeleton.channel_columns
    table = pa.table([pa.array(b.values[:, k]) for k in range(len(cols))], names=cols)
    with BvhSink(output, dataclasses.replace(job.write, format="bvh"), inputs, _Template(b), frames=b.frames) as sink:
        sink.write(table)


def _bvh_then_world(input, output, job, opts, on_note, progress, again):
    """resample --global: the BVH resampled as a BVH, then its world rotations (convert)."""
    with _stage("stage.bvh", on_note, input) as (tmp, say, relay):
        inner = _without(job, to_spec=None, position=(), unwrap=None, **_WORLD_STAGE_OFF,
                         write=dataclasses.replace(job.write, format="bvh", overwrite=True))
        again(input, tmp, inner, on_note=relay, progress=progress)
        world = {name: getattr(job, name) for name in _WORLD_STAGE_OFF}
        convert_file(tmp, output, _convert_job(job, opts, to=job.to_spec or "quat", **world), on_note=relay)
    return FileResult(tuple(say.lines))


# resample --global: the frame options and the rates act on the world rotations, as in convert --global, so
# they run in the convert stage after forward kinematics, not on the resampled BVH's local channels
_WORLD_STAGE_OFF = {"axes": None, "pre": (), "post": (), "invert": False, "relative_to": None,
                    "drop_reference": False, "angvel": None, "angacc": None, "out_columns": (), "clean": None}


def _convert_job(job, opts, *, to, time=None, read=None, **world):
    return ConvertJob(to_spec=to, device=job.device, precision=job.precision, unwrap=job.unwrap, quiet=job.quiet,
                      write=job.write, read=read or dataclasses.replace(job.read, format=None), time=time,
                      position=job.position if opts.skeleton else (), skeleton=opts,
                      from_spec=job.from_spec if opts.skeleton else None, **world)


def _resample_then(input, output, job, opts, on_note, progress, again):
    """resample of a table with --skeleton: the table resampled (its own representation), then
    converted under the template."""
    with _stage("stage.parquet", on_note, input) as (tmp, say, relay):
        inner = _without(job, to_spec=None, out_columns=(), unwrap=None,
                         write=dataclasses.replace(job.write, format="parquet", overwrite=True))
        again(input, tmp, inner, on_note=relay, progress=progress)
        cj = _convert_job(job, opts, to=job.to_spec, time=job.time,
                          read=dataclasses.replace(job.read, format="parquet"))
        convert_file(tmp, output, cj, on_note=relay)
    return FileResult(tuple(say.lines))


def _table_with_template(input, output, job, opts, on_note):
    say = Notes(on_note)
    template = read_bvh(opts.skeleton, job.read.chunk_rows)
    table, time, name = _read_table(input, job, template)
    b = _from_table(table, template, job, opts, time, name)
    if not job.quiet:
        for line in b.notes:
            say(line)
    fmt, layout = _formats(input, output, job)
    if layout == "bvh":
        for option, value in (("--to", job.to_spec), ("--joints", opts.joints), ("--keep-input",
                                                                                  getattr(job, "keep_input", False))):
            if value:
                raise RotcliUsageError(f"{option} does not apply to BVH output (the template's joints, each in "
                                       "its own channel order)", option=option)
        before = len(b.notes)
        b = _reshape(b, opts, near=None)
        if not job.quiet:
            for line in b.notes[before:]:
                say(line)
        write_bvh_to(b, output, job, [input, opts.skeleton])
    else:
        _write_joint_table(b, table, time, output, job, opts, layout, [input, opts.skeleton])
    return FileResult(tuple(say.lines))


def _read_table(input, job, template):
    """(the table, its time column or None, the input's name); text columns as numbers where they are."""
    from ..io.timecols import pick_time

    with open_table(input, job.read) as src:
        if getattr(src, "hierarchy_text", None) is not None:  # pragma: no cover - checked before
            raise RotcliUsageError("--skeleton is for a table", option="--skeleton")
        table = infer_types(src.read_all())
        name = src.name
    time = job.time
    if time is None:
        if "time" in table.column_names:
            time = "time"
        else:
            try:
                label, _, found = pick_time(table, None, name)
            except RotcliUsageError:  # none: the rows are the frames
                label, found = None, None
            time = label if found is not None and found.kind == "number" else None
    elif time not in table.column_names:
        raise RotcliUsageError(f"{name}: --time column {time!r} is not a column", option="--time")
    return table, time, name


_SPECS = ("quat", "quat:xyzw", "matrix", "rotvec", "rotvec:deg", "6d", "axisangle", "mrp", "gibbs")


def _from_spec(cols, skel, job, name) -> str:
    """--from, else the representation whose default column names a joint has, else 'bvh' axis columns."""
    if job.from_spec is not None:
        return job.from_spec.text

    for text in _SPECS + tuple(f"euler:{s}{u}" for s in ("ZXY", "ZYX", "XYZ", "YXZ", "XZY", "YZX")
                               for u in (":deg", "")):
        suffixes = parse_spec(text).default_suffixes()
        heads = [c[: -len(suffixes[0])] for c in cols if c.endswith("_" + suffixes[0])]
        if any(all(f"{h}{s}" in cols for s in suffixes) for h in heads):  # a group of these names
            return text
    return "bvh"


def _from_table(table, template, job, opts, time, name):
    skel = template.skeleton
    cols = {c: table.column(c).to_numpy() for c in table.column_names}
    if job.position:
        given = [p for p in job.position if p.strip() != "-"]
        if len(given) != 1:
            raise RotcliUsageError(f"--position with --skeleton: give the root's position columns once (X,Y,Z); "
                                   f"got {len(given)}", option="--position")
        xyz = [c.strip() for c in given[0].split(",")]
        root = skel.nodes[0].name
        for a, c in zip("xyz", xyz):
            if c not in cols:
                raise RotcliUsageError(f"{name}: --position column {c!r} is not a column", option="--position")
            cols[f"{root}_p{a}"] = cols.pop(c)
    for c, v in list(cols.items()):
        if c != time and v.dtype.kind not in "fiu":
            raise RotcliUsageError(f"{name}: column {c!r} is not numeric; a table for --skeleton holds joint "
                                   "rotations, positions, a time and a frame column", option="--skeleton")
        if c != time:
            cols[c] = np.asarray(v, dtype=np.float64)
    from_ = _from_spec(cols, skel, job, name)
    if from_ != "bvh":
        _channels_as(cols, skel, from_)
    space = "global" if opts.local else "local"
    if space == "global":  # a world rotation is relative to nothing: every joint must be there
        rot, _ = _match(skel, cols, from_, time, name)
        have = [i for i in skel.joints if skel.nodes[i].rotation_axes]
        missing = [skel.nodes[i].name for i in have if i not in rot]
        if missing:
            raise RotcliUsageError(
                f"{name}: world rotations of {len(have) - len(missing)} joint(s), but the template {opts.skeleton} "
                f"has {len(have)} joints with rotation channels (missing: {_listing(missing)}); a joint's local "
                "rotation needs its parent's world rotation: is it the right template?", option="--skeleton")
    unit = None
    if time is not None and job.time_unit not in (None, "s"):
        unit = {"ms": 1e-3, "us": 1e-6, "ns": 1e-9}[job.time_unit]
        cols[time] = np.asarray(cols[time], dtype=np.float64) * unit
    return from_table(cols, template, from_=from_, space=space, time=time, label=name,
                      unwrap=True if job.unwrap is None else bool(job.unwrap))


def _channels_as(cols, skel, from_) -> None:
    """A joint given by its own BVH channel columns (``Knee_Xrotation``: a hinge that a plain
    convert passes through) in a table of ``from_`` groups: its rotation in ``from_``'s names."""
    spec = parse_spec(from_)
    for i in skel.joints:
        node = skel.nodes[i]
        names = [f"{node.name}_{c}" for c in node.channels if c.endswith("rotation")]
        out = [f"{node.name}_{x}" for x in spec.default_suffixes()]
        if not names or not all(c in cols for c in names) or any(c in cols for c in out):
            continue
        q = np.zeros((len(cols[names[0]]), 4))
        q[:, 0] = 1.0
        for c in names:
            q = quat_multiply(q, _axis_quats(np.asarray(cols.pop(c), dtype=np.float64), "XYZ".index(c[-9])))
        vals = convert(q, "quat", spec, device="numpy")
        cols.update({c: np.ascontiguousarray(vals[:, k]) for k, c in enumerate(out)})


def _write_joint_table(b, table, time, output, job, opts, layout, inputs) -> None:
    if layout is not None:
        raise RotcliUsageError(f"--skeleton with {layout} output: write a table (.csv, .parquet, ...) or .bvh",
                               option="--skeleton")
    if job.to_spec is None:
        raise RotcliUsageError("--to SPEC is required: the output representation (e.g. quat, euler:ZYX:deg)",
                               option="--to")
    factor = opts.factor(BVH_UNIT, "BVH")
    if factor is not None:
        b = scale_positions(b, factor)
    device = job.backend.sized(b.frames).device  # the small-job rule, as every verb
    out = to_table(b, to=job.to_spec.text, space="global" if opts.world else "local", positions=opts.positions,
                   end_sites=opts.end_sites, joints=opts.joints, device=device, precision=job.precision)
    if time is not None:
        out = out.set_column(0, time, table.column(time))
    with open_output(output, job.write, inputs=inputs) as sink:
        sink.write(out)


class WorldTable:
    """``with WorldTable(bvh, opts, read, device, precision) as path``: the BVH's world rotations
    (quat, ``<joint>_qw..qz`` and ``time``) in a temporary Parquet file, for ``plot --global``;
    ``opts``: SkeletonOptions(world=True, joints=...)."""

    def __init__(self, input, opts, read, device=None, precision="auto"):
        self.input, self.read, self.device, self.precision = input, read, device, precision
        self.opts = opts
        self._dir = None

    def __enter__(self) -> str:
        fmt, _ = _formats(self.input, None, ConvertJob(read=self.read))
        if fmt != "bvh":
            raise RotcliUsageError(f"plot --global draws the world rotations of a BVH's joints; {self.input} is not "
                                   "a BVH (--input-format bvh if it is one)", option="--global")
        self._dir = tempfile.TemporaryDirectory(prefix="rotcli-plot-")
        path = os.path.join(self._dir.name, "world.parquet")
        job = ConvertJob(to_spec="quat", skeleton=self.opts, read=self.read, device=self.device,
                         precision=self.precision, quiet=True)
        convert_file(self.input, path, job)
        return path

    def __exit__(self, *exc):
        if self._dir is not None:
            self._dir.cleanup()
