"""Inputs seen through the skeleton options while a verb streams them (docs/skeleton.md):

- :class:`WorldSource`: a BVH read as a table of world rotations (``<joint>_qw..qz``) and,
  with ``--positions``, world positions (``<joint>_px, _py, _pz``), forward kinematics run on
  each batch of frames (a frame needs no other frame, so any chunking gives the same rows);
- :class:`ScaledSource`: the position columns of an input multiplied by the
  ``--position-scale`` factor (BVH position channels, TUM/KITTI/EuRoC positions, ``--position``).

Both hand every other attribute on to the source they wrap, so the verb reads them as it
reads any table.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..engine.backend import Backend
from ..errors import RotcliUsageError
from ..io.position_units import declared_position_unit, scale_positions
from .channels import BVH_UNIT, POSE_UNIT, scale_positions as scale_bvh_positions
from .hierarchy import Bvh, Skeleton
from .kinematics import forward

_POSE_FORMATS = ("tum", "kitti", "euroc")


class _Wrapped:
    """Hands unknown attributes on to the wrapped source; ``read_all`` over :meth:`batches`."""

    guard = None  # resample's rotcli.io.budget.WholeFile

    def __init__(self, inner):
        self.inner = inner

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return self.inner.__exit__(*exc)

    def read_all(self, numeric=(), on_rows=None):
        import pyarrow as pa

        parts = []
        for batch in self.batches(numeric):
            parts.append(batch)
            if self.guard is not None:
                self.guard(batch)
            if on_rows is not None:
                on_rows(batch.num_rows)
        return pa.concat_tables(parts) if parts else self.empty_table(numeric)


def _bvh_values(src, batch) -> np.ndarray:
    values = np.empty((batch.num_rows, len(src.channel_columns)), dtype=np.float64)
    for k, name in enumerate(src.channel_columns):
        values[:, k] = batch.column(name).to_numpy()
    return values


class WorldSource(_Wrapped):
    """A BVH (rotcli.io.bvh.BvhSource) as world rotations and positions; see the module docstring."""

    hierarchy_text = None  # a table now: not written back as BVH, nor its channels moved as a BVH's
    time_column = "time"

    def __init__(self, inner, opts, *, factor=None, device=None, precision="auto", tell=None):
        super().__init__(inner)
        skel = Skeleton.from_source(inner)
        if factor is not None and factor != 1.0:
            skel = scale_bvh_positions(Bvh(skel, np.empty((0, skel.nchannels)), 1, "1"), factor).skeleton
        self.skel, self.factor, self.opts = skel, factor, opts
        self.picked = skel.select(opts.joints, opts.end_sites)
        ends = [skel.nodes[i].name for i in self.picked if skel.nodes[i].end]
        if ends and not opts.positions:
            raise RotcliUsageError(f"--joints {ends[0]}: an End Site has no rotation of its own, only a position: "
                                   "give --positions", option="--joints")
        self.rot_names = [skel.nodes[i].name for i in self.picked if not skel.nodes[i].end]
        self.groups = [tuple(f"{j}_q{a}" for a in "wxyz") for j in self.rot_names]
        pos = [tuple(f"{skel.nodes[i].name}_p{a}" for a in "xyz") for i in self.picked] if opts.positions else []
        self.position_triples = pos
        self.columns = ["time", "frame"] + [c for g in self.groups + pos for c in g]
        self.channel_columns = ()
        self.renamed = {}
        self.device, self.precision = _fk_device(device, getattr(inner, "frames", None)), precision
        if tell is not None:
            tell(f"{inner.name}: world rotations of {len(self.rot_names)} joint(s)"
                 + (f" and positions of {len(pos)} node(s)" if pos else "") + " (forward kinematics, --global)")

    def known_positions(self, groups, frame, relative_to) -> list:
        """--positions under a frame or --relative-to: (group index, (x, y, z)) per node, so that
        the world positions follow the frame as the world rotations do (rotcli/reference/positions.py).
        A joint's triple goes with its own rotation group; an End Site's with its parent's, whose
        world rotation it shares.  --invert and --relative-to need that rotation: an End Site whose
        parent joint is not written is a usage error then."""
        index = {g.columns[0]: gi for gi, g in enumerate(groups)}
        pairs = []
        for i, cols in zip(self.picked, self.position_triples):
            node = i if not self.skel.nodes[i].end else self.skel.nodes[i].parent
            gi = index.get(f"{self.skel.nodes[node].name}_qw")
            if gi is None and (relative_to is not None or (frame is not None and frame.invert)):
                option = "--relative-to" if relative_to is not None else "--invert"
                raise RotcliUsageError(
                    f"{option} with --positions: {self.skel.nodes[i].name} turns with joint "
                    f"{self.skel.nodes[node].name}, which is not written; add it to --joints", option=option)
            pairs.append((gi, cols))
        return pairs

    def keep_header_text(self, wopts) -> None:
        """The columns are new: no header text of the input's."""

    def describe(self) -> str:
        return f"{self.inner.name}: BVH as world rotations"

    def empty_table(self, numeric=()):
        import pyarrow as pa

        return pa.table([pa.array([], pa.float64()) for _ in self.columns], names=self.columns)

    def batches(self, numeric=()):
        import pyarrow as pa

        pos_cols = [k for k, c in enumerate(self.inner.channel_columns) if c.endswith("position")]
        for batch in self.inner.batches(numeric=self.inner.channel_columns):
            values = _bvh_values(self.inner, batch)
            if self.factor is not None:
                values[:, pos_cols] *= self.factor
            w = forward(self.skel, values, joints=[self.skel.nodes[i].name for i in self.picked],
                        positions=self.opts.positions, device=self.device, precision=self.precision,
                        chunk_frames=max(1, batch.num_rows))
            cols = [batch.column("time"), batch.column("frame")]
            keep = [k for k, i in enumerate(self.picked) if not self.skel.nodes[i].end]
            cols += [pa.array(np.ascontiguousarray(w.rotations[:, k, a])) for k in keep for a in range(4)]
            if self.opts.positions:
                cols += [pa.array(np.ascontiguousarray(w.positions[:, k, a]))
                         for k in range(len(self.picked)) for a in range(3)]
            yield pa.table(cols, names=self.columns)


def _fk_device(device, frames):
    """The forward kinematics' engine, chosen once from the input (never from its chunking):
    the one named, else NumPy for a file under the small-job size (no OpenCL start for a small
    file, as conversions), else the default device (:meth:`rotcli.Backend.sized`)."""
    return Backend(device).sized(frames).device


class ScaledSource(_Wrapped):
    """``columns()`` (called when the first batch is read: the output plan has found them by
    then) multiplied by ``factor``."""

    positions_scaled = True  # the user's --position-scale/--position-unit: no automatic metres (io/poses.py)

    def __init__(self, inner, columns, factor):
        super().__init__(inner)
        self._columns, self.factor, self.scaled = columns, factor, None

    def batches(self, numeric=()):
        if self.scaled is None:
            self.scaled = list(dict.fromkeys(self._columns()))
        numeric = list(dict.fromkeys(list(numeric) + self.scaled))
        for batch in self.inner.batches(numeric=numeric):
            for c in self.scaled:
                i = batch.schema.get_field_index(c)
                batch = batch.set_column(i, c, scale_positions(batch.column(i), self.factor))
            yield batch


def input_format(src) -> str:
    return "bvh" if getattr(src, "hierarchy_text", None) is not None else str(getattr(src, "format", "") or "")


def wrap(opts, src, job, plan, tell=None):
    """(source, job) that the verb streams: see the module docstring."""
    fmt = input_format(src)
    if opts.world:
        if fmt != "bvh":  # a table with --skeleton went another way (rotcli/skeleton/files.py)
            raise RotcliUsageError(f"{src.name}: --global needs a BVH input, or a table with --skeleton FILE.bvh "
                                   "(its hierarchy)", option="--global")
        world = WorldSource(src, opts, factor=opts.factor(BVH_UNIT, "BVH"), device=job.device,
                            precision=job.precision, tell=tell)
        job = dataclasses.replace(job, skeleton=None, from_spec="quat", columns=[",".join(g) for g in world.groups])
        return world, job
    if not opts.scaled:
        return src, job
    own = BVH_UNIT if fmt == "bvh" else POSE_UNIT if fmt in _POSE_FORMATS else declared_position_unit(src)
    if plan.layout in _POSE_FORMATS and own is None and opts.position_scale is None:
        own = None  # a table into poses: FROM must be said
    factor = opts.factor(own, f"{src.name} ({fmt or 'a table'})")
    if plan.layout == "euroc" and opts.position_unit is not None and opts.units()[1] != POSE_UNIT:
        raise RotcliUsageError(f"--position-unit {opts.position_unit}: EuRoC output holds metres (its header "
                               "says [m]); write another format for other units", option="--position-unit")

    def columns():
        cols = [c for p in job.position if p.strip() != "-" for c in p.split(",")]
        if fmt == "bvh":
            cols += [c for c in src.channel_columns if c.endswith("position")]
        cols += list(getattr(src, "position_columns", None) or ())
        if plan.pose is not None:
            cols += list(plan.pose.positions)
        if not cols:
            raise RotcliUsageError(f"{src.name}: --position-scale/--position-unit: no position columns (a BVH's "
                                   "position channels, TUM/KITTI/EuRoC positions); give --position X,Y,Z",
                                   option="--position")
        return [c.strip() for c in cols]

    return ScaledSource(src, columns, factor), job
