"""The skeleton options of ``convert`` and ``resample`` (issue 28, docs/skeleton.md), checked
once: ``--global``/``--local``, ``--positions``, ``--end-sites``, ``--joints``, ``--skeleton``,
``--bvh-order``, ``--position-scale``/``--position-unit``.

A job (rotcli.conversion.files.RotationOptions) carries a :class:`SkeletonOptions` as its
``skeleton`` field; the verbs call its two methods and know nothing else of skeletons:
:meth:`SkeletonOptions.route` (the runs that go through a whole BVH or a temporary file) and
:meth:`SkeletonOptions.source` (the streaming ones: a BVH read as world rotations, positions
scaled batch by batch).  The work is in rotcli/skeleton/files.py and sources.py.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import RotcliUsageError
from .channels import UNITS, scale_factor
from .hierarchy import Skeleton


@dataclass(frozen=True)
class SkeletonOptions:
    """``world`` (--global), ``local`` (--local), ``positions``, ``end_sites``, ``joints``
    ('A,B' or names), ``skeleton`` (the template BVH of a table), ``bvh_order`` ('SEQ' or
    'JOINT=SEQ' each), ``position_scale`` (a factor) or ``position_unit`` ('[FROM:]TO')."""

    world: bool = False
    local: bool = False
    positions: bool = False
    end_sites: bool = False
    joints: object = None
    skeleton: str | None = None
    bvh_order: tuple = ()
    position_scale: object = None
    position_unit: str | None = None

    def __post_init__(self):
        put = object.__setattr__
        if self.world and self.local:
            raise RotcliUsageError("--global and --local: give one (the space of the output's rotations)",
                                   option="--local")
        if self.end_sites and not self.positions:
            raise RotcliUsageError("End Sites have no rotation of their own, only a position: --end-sites needs "
                                   "--positions", option="--end-sites")
        joints = self.joints.split(",") if isinstance(self.joints, str) else self.joints
        joints = tuple(j.strip() for j in joints if j.strip()) if joints else None
        put(self, "joints", joints)
        if (self.positions or joints) and not (self.world or self.local):
            what = "--positions" if self.positions else "--joints"
            raise RotcliUsageError(f"{what} applies to a table of joints: give --global (world rotations of a "
                                   "BVH) or --local", option=what)
        put(self, "bvh_order", tuple(self.bvh_order or ()))
        if self.position_scale is not None and self.position_unit is not None:
            raise RotcliUsageError("give --position-scale or --position-unit, not both", option="--position-scale")
        if self.position_scale is not None:
            put(self, "position_scale", scale_factor(self.position_scale))
        if self.position_unit is not None:
            self.units()  # checked here, the input's unit filled in later

    @property
    def active(self) -> bool:
        return bool(self.world or self.local or self.skeleton or self.bvh_order or self.scaled)

    @property
    def scaled(self) -> bool:
        return self.position_scale is not None or self.position_unit is not None

    def units(self) -> tuple:
        """(FROM or None, TO) of --position-unit."""
        text = str(self.position_unit).strip()
        src, _, dst = text.rpartition(":")
        for u in (src, dst) if src else (dst,):
            if u not in UNITS:
                raise RotcliUsageError(f"--position-unit {text!r}: give TO or FROM:TO, each one of "
                                       f"{', '.join(UNITS)} (e.g. m, or mm:m)", option="--position-unit")
        return (src or None), dst

    def factor(self, own_unit: str | None, what: str) -> float | None:
        """The factor positions are multiplied by (None: not scaled); ``own_unit``: the input's
        unit where its format says (BVH: cm, TUM/KITTI/EuRoC: m), else FROM must be given."""
        if self.position_scale is not None:
            return float(self.position_scale)
        if self.position_unit is None:
            return None
        src, dst = self.units()
        src = src or own_unit
        if src is None:
            raise RotcliUsageError(f"--position-unit {self.position_unit}: {what} does not record its position unit; "
                                   f"give it as FROM:TO (e.g. mm:{dst})", option="--position-unit")
        return scale_factor(unit=dst, from_unit=src)

    def route(self, verb: str, input, output, job, *, on_note=None, progress=None, again=None):
        """The whole run where it needs one (a FileResult), else None: the verb goes on, with
        :meth:`source` wrapping its input.  ``again``: the verb's own file function."""
        from .files import route

        return route(self, verb, input, output, job, on_note=on_note, progress=progress, again=again)

    def source(self, src, job, plan, tell=None):
        """(source, job) for a streaming run: ``src`` itself, or wrapped (rotcli/skeleton/sources.py)."""
        from .sources import wrap

        return wrap(self, src, job, plan, tell)


def skeleton_report(src) -> dict | None:
    """`rotcli info` of a BVH: its joints and End Sites (name, parent, channels, OFFSET); None
    for another input."""
    if getattr(src, "hierarchy_text", None) is None:
        return None

    skel = Skeleton.from_source(src)
    nodes = [{"name": n.name, "parent": skel.nodes[n.parent].name if n.parent >= 0 else None,
              "end_site": n.end, "channels": list(n.channels), "offset": list(n.offset)} for n in skel.nodes]
    return {"joints": len(skel.joints), "end_sites": len(skel.end_sites), "depth": len(skel.levels),
            "nodes": nodes}


def format_skeleton(s: dict) -> list:
    """The lines of :func:`skeleton_report` for `rotcli info` (indented by depth)."""
    lines = [f"skeleton: {s['joints']} joints, {s['end_sites']} End Sites, {s['depth']} levels "
             "(names for --joints; End Sites with --positions --end-sites):"]
    depth = {}
    for n in s["nodes"]:
        d = 0 if n["parent"] is None else depth[n["parent"]] + 1
        depth[n["name"]] = d
        what = "End Site" if n["end_site"] else " ".join(c.replace("rotation", "rot").replace("position", "pos")
                                                        for c in n["channels"]) or "no channels"
        lines.append(f"  {'  ' * d}{n['name']}  ({what})")
    return lines
