"""Rewriting a BVH's channels: another Euler order per joint, positions in other units
(docs/skeleton.md).  Both return a new :class:`Bvh` whose HIERARCHY text is the input's
with only the CHANNELS or OFFSET words changed (whitespace kept)."""

from __future__ import annotations

import math
from decimal import Decimal

import numpy as np

from ..errors import RotcliUsageError
from ..io.position_units import POSITION_UNITS
from .hierarchy import Bvh, Node, Skeleton, replace_tokens
from .kinematics import angles_of, local_rotations

UNITS = POSITION_UNITS  # mm, cm, m, in -> metres (rotcli/io/poses.py)
POSE_UNIT = "m"  # TUM, KITTI and EuRoC positions are metres (their documentation; EuRoC's header says [m])
BVH_UNIT = "cm"  # BVH does not say; most exports (Mixamo, mocapbank, CMU's conversions) are centimetres


def parse_orders(orders, skel: Skeleton) -> dict:
    """``'ZXY'`` (every joint with three rotation channels) or ``['Hips=ZXY', 'Knee=XYZ', ...]``
    (per joint; a hinge named so becomes three channels) -> {node index: order}."""
    items = [orders] if isinstance(orders, str) else list(orders)
    out: dict = {}
    for item in items:
        name, _, seq = item.rpartition("=")
        seq = seq.strip().upper()
        if sorted(seq) != ["X", "Y", "Z"]:
            raise RotcliUsageError(f"--bvh-order {item!r}: an order is X, Y and Z once each (ZXY, YXZ, ...)",
                                   option="--bvh-order")
        if name:
            i = skel.index(name)
            if skel.nodes[i].end or not skel.nodes[i].rotation_axes:
                raise RotcliUsageError(f"--bvh-order {item!r}: joint {name} has no rotation channels",
                                       option="--bvh-order")
            out[i] = seq
        else:
            for i in skel.joints:
                if len(skel.nodes[i].rotation_axes) == 3:
                    out[i] = seq
    return out


def rewrite_orders(bvh: Bvh, orders, unwrap: bool = True, near=None) -> Bvh:
    """The same motion with rotation channels in other orders (the rotations unchanged).

    Parameters
    ----------
    bvh : Bvh
    orders : str or list of str
        ``'ZXY'`` for every joint with three rotation channels (hinges keep theirs), or
        ``['JOINT=SEQ', ...]`` per joint (a hinge named so gets three channels in SEQ).
    unwrap : bool
        Each joint's new angles continuous over the frames (rotcli.reference.unwrap).
    near : array (channels,), optional
        A frame in the output's channel layout that the first frame's angles stay nearest to
        (the original's first frame when rewriting back: whole turns and the Euler branch
        come back as written); default: the conversion's own angles at the first frame.

    Returns
    -------
    Bvh
        A new Bvh (the input is unchanged).

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> b = rotcli.read_bvh("tests/data/bvh_mocapbank_20tab_test.bvh")
    >>> z = rotcli.rewrite_bvh_orders(b, "XYZ")
    >>> z.skeleton.nodes[0].channels[3:]
    ('Xrotation', 'Yrotation', 'Zrotation')
    >>> back = rotcli.rewrite_bvh_orders(z, "ZXY")
    >>> back.skeleton.hierarchy_text == b.skeleton.hierarchy_text
    True
    """
    skel = bvh.skeleton
    want = parse_orders(orders, skel)
    lq = local_rotations(skel, bvh.values)
    lines = skel.hierarchy_text.split("\n")
    cols: list = []  # per node, the new channel list and its values
    notes = []
    at_out = 0
    for i, node in enumerate(skel.nodes):
        vals = bvh.values[:, node.first:node.first + len(node.channels)]
        seq = want.get(i)
        if seq is None or node.rotation_axes == seq:
            cols.append(vals)
            at_out += len(node.channels)
            continue
        chans = [c for c in node.channels if not c.endswith("rotation")]
        at = next(k for k, c in enumerate(node.channels) if c.endswith("rotation"))
        at -= sum(1 for c in node.channels[:at] if c.endswith("rotation"))
        new = chans[:at] + [f"{a}rotation" for a in seq] + chans[at:]
        probe = Node(node.name, node.parent, node.offset, tuple(new), at_out, False, 0, 0)
        seed = None if near is None else np.asarray(near, dtype=np.float64)[probe.channels_of_rotation()]
        ang = angles_of(probe, lq[:, i], unwrap, near=seed)
        at_out += len(new)
        out = np.empty((bvh.frames, len(new)))
        r = 0
        for k, c in enumerate(new):
            if c.endswith("rotation"):
                out[:, k] = ang[:, r]
                r += 1
            else:
                out[:, k] = vals[:, node.channels.index(c)]
        cols.append(out)
        if len(node.rotation_axes) < 3:
            notes.append(f"joint {node.name}: {len(node.rotation_axes)} rotation channel(s) became 3 ({seq})")
        lines[node.channels_line] = replace_tokens(lines[node.channels_line], "CHANNELS", [str(len(new))] + new)
    values = np.concatenate(cols, axis=1) if cols else bvh.values.copy()
    text = "\n".join(lines)
    return Bvh(Skeleton.from_text(text), values, bvh.frame_time, bvh.frame_time_text, notes)


def scale_factor(factor=None, unit=None, from_unit=None) -> float:
    """The factor of ``factor``, or of positions in ``from_unit`` written in ``unit``
    (mm, cm, m, in); a zero, negative or not finite factor is a usage error."""
    if unit is not None:
        for u, opt in ((unit, "--position-unit"), (from_unit, "--position-unit")):
            if u not in UNITS:
                raise RotcliUsageError(f"{opt} {u!r}: use one of {', '.join(UNITS)} (and say the file's own unit)",
                                       option=opt)
        if factor is not None:
            raise RotcliUsageError("give --position-scale or --position-unit, not both", option="--position-scale")
        return UNITS[from_unit] / UNITS[unit]
    try:
        f = float(factor)
    except (TypeError, ValueError):
        raise RotcliUsageError(f"--position-scale {factor!r}: give a positive number", option="--position-scale") \
            from None
    if not (math.isfinite(f) and f > 0):
        raise RotcliUsageError(f"--position-scale {factor!r}: the factor must be a positive number (a zero or "
                               "negative scale would collapse or mirror the skeleton)", option="--position-scale")
    return f


def scale_positions(bvh: Bvh, factor=None, *, unit: str | None = None, from_unit: str | None = None) -> Bvh:
    """OFFSETs (joints and End Sites) and position channels times a factor.

    ``factor`` (positive), or ``unit`` with the file's ``from_unit`` (mm, cm, m, in: BVH does not
    say its unit).  A zero OFFSET keeps its text; others are written as the shortest text of the
    double nearest to the exact decimal product (5.8867 cm is 0.058867 m).  Rotations are unchanged.

    Parameters
    ----------
    bvh : Bvh
    factor : float, optional
        Positive; or give ``unit`` and ``from_unit``.
    unit, from_unit : {'mm', 'cm', 'm', 'in'}, optional
        The output unit and the file's (BVH does not say its unit).

    Returns
    -------
    Bvh
        A new Bvh (the input is unchanged).

    Examples
    --------
    >>> import rotcli
    >>> b = rotcli.read_bvh("tests/data/bvh_mocapbank_20tab_test.bvh")
    >>> m = rotcli.scale_bvh_positions(b, unit="m", from_unit="cm")
    >>> m.skeleton.nodes[1].offset, b.skeleton.nodes[1].offset
    ((-0.001728, 0.10287, 0.001254), (-0.1728, 10.287, 0.1254))
    """
    f = scale_factor(factor, unit, from_unit)
    skel = bvh.skeleton
    lines = skel.hierarchy_text.split("\n")
    values = bvh.values.copy()
    for node in skel.nodes:
        if f != 1.0:
            words = lines[node.offset_line].split()
            at = [w.upper() for w in words].index("OFFSET") + 1
            new = [w if float(w) == 0 else repr(float(Decimal(w) * Decimal(repr(f)))) for w in words[at:at + 3]]
            lines[node.offset_line] = replace_tokens(lines[node.offset_line], "OFFSET", new)
        for k, c in enumerate(node.channels):
            if c.endswith("position"):
                values[:, node.first + k] *= f
    text = "\n".join(lines)
    return Bvh(Skeleton.from_text(text), values, bvh.frame_time, bvh.frame_time_text, [])
