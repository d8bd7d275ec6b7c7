"""BVH -> table (local or world rotations, world positions) and a table back to BVH with a
template skeleton (docs/skeleton.md).

Table columns, per joint J: rotations as ``J_<suffix>`` in an output spec's names
(``J_qw, J_qx, J_qy, J_qz`` for quat, rotcli's default names) or, for ``'bvh'``, the joint's
own channels (``J_Zrotation, J_Xrotation, J_Yrotation``; bvh2csv's ``J.z, J.x, J.y`` are read
too); world positions as ``J_px, J_py, J_pz`` (read back as world positions in either space) or
position channels by their BVH names (``J_Xposition``: the channel values); End Sites as
``J_End_px..`` (read back: ignored, they follow from the rest).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..errors import RotcliError, RotcliUsageError
from ..reference.convert import quat_multiply, to_quat
from ..specs import parse_spec
from .hierarchy import Bvh, _listing, Node
from .kinematics import angles_of, forward, local_rotations, local_translations, rotate

_CONJ = np.array([1.0, -1.0, -1.0, -1.0])


def to_table(bvh: Bvh, *, to: str = "bvh", space: str = "local", positions: bool = False,
             end_sites: bool = False, joints=None, device: str | None = "numpy", precision: str = "double"):
    """A pyarrow Table: ``time``, ``frame``, each joint's rotation (local or world) in ``to``,
    and with ``positions`` each node's world position (``<joint>_px, _py, _pz``).

    ``to``: any rotcli spec, or ``'bvh'``: Euler angles in degrees in each joint's own channel
    order (a local hinge: its own channels; a world rotation: three).

    Parameters
    ----------
    bvh : Bvh
    to : str, optional
        The rotations' spec, or 'bvh'.
    space : {'local', 'global'}, optional
        Each joint's rotation relative to its parent, or in the world.
    positions, end_sites : bool, optional
        Each joint's world position (and each End Site's).
    joints : list of str, optional
        Only these joints (default: all).
    device, precision : str, optional
        Where forward kinematics runs (default: NumPy, double).

    Returns
    -------
    pyarrow.Table

    Examples
    --------
    >>> import rotcli
    >>> b = rotcli.read_bvh("tests/data/bvh_mocapbank_20tab_test.bvh")
    >>> t = rotcli.bvh_to_table(b, to="quat", space="global", positions=True, joints=["Hips", "Chest"])
    >>> t.column_names[2:]
    ['Hips_qw', 'Hips_qx', 'Hips_qy', 'Hips_qz', 'Chest_qw', 'Chest_qx', 'Chest_qy', 'Chest_qz', 'Hips_px', 'Hips_py', 'Hips_pz', 'Chest_px', 'Chest_py', 'Chest_pz']
    """
    import pyarrow as pa

    from ..conversion.tables import convert, default_out_names

    _space(space)
    skel = bvh.skeleton
    w = forward(bvh, joints=joints, end_sites=end_sites, positions=positions, device=device,
                precision=precision)
    rot = w.rotations if space == "global" else local_rotations(skel, bvh.values)[:, skel.select(joints, end_sites)]
    names, cols = ["time", "frame"], [bvh.times(), np.arange(bvh.frames, dtype=np.int64)]
    for k, name in enumerate(w.names):
        node = skel.nodes[skel.index(name)]
        if node.end:
            continue
        if to == "bvh":
            axes = node.rotation_axes if space == "local" else _padded(node.rotation_axes)
            if not axes:
                continue
            if space == "local":  # the channels themselves
                vals = bvh.values[:, node.channels_of_rotation()]
            else:
                vals = angles_of(_three(node, axes), rot[:, k], unwrap=True)
            out = [f"{name}_{a}rotation" for a in axes]
        else:
            spec = parse_spec(to, "to")
            vals = convert(np.ascontiguousarray(rot[:, k]), "quat", spec, device=device, precision=precision)
            out = list(default_out_names(f"{name}_", spec))
        names += out
        cols += [np.asarray(vals[:, i], dtype=np.float64) for i in range(len(out))]
    if positions:
        for k, name in enumerate(w.names):
            names += [f"{name}_p{a}" for a in "xyz"]
            cols += [w.positions[:, k, a] for a in range(3)]
    return pa.table([pa.array(c) for c in cols], names=names)


def _space(space):
    if space not in ("local", "global"):
        raise RotcliUsageError(f"space {space!r}: use 'local' or 'global'", option="--global")


def _padded(axes: str) -> str:
    return axes + "".join(a for a in "XYZ" if a not in axes)


def _three(node, axes):
    return Node(node.name, node.parent, node.offset, tuple(f"{a}rotation" for a in axes), 0, False, 0, 0)


def _columns(table) -> dict:
    """{name: float64 array} of a pandas DataFrame, pyarrow Table or dict of arrays."""
    if hasattr(table, "column_names"):  # pyarrow
        return {n: table.column(n).to_numpy() for n in table.column_names}
    return {str(n): np.asarray(table[n]) for n in table.keys()}


def _match(skel, cols: dict, from_: str, time: str | None, label: str) -> tuple:
    """({node: (spec or axes, column names)}, {node: position columns}) of a table's columns."""
    rot, pos, used = {}, {}, {time, "frame"}
    spec = None if from_ == "bvh" else parse_spec(from_, "from_")
    for i, node in sorted(enumerate(skel.nodes), key=lambda x: -len(x[1].name)):
        j = node.name
        for sep in ("_", "."):
            p = [c for c in (f"{j}{sep}p{a}" for a in "xyz") if c in cols and c not in used]
            if len(p) == 3:  # world positions, as to_table writes them
                pos[i] = ("world", p)
                used.update(p)
            p = [c if c in cols and c not in used else None for c in (f"{j}{sep}{a}position" for a in "XYZ")]
            if any(p) and i not in pos:  # position channels by their BVH names: the channel values
                pos[i] = ("channel", p)
                used.update(c for c in p if c)
            if node.end:
                continue
            if spec is not None:
                names = [f"{j}{sep}{s}" for s in spec.default_suffixes()]
                if all(c in cols and c not in used for c in names):
                    rot[i] = (spec, names)
                    used.update(names)
                continue
            found = [c for c in cols if c not in used and _axis_of(c, j, sep)]
            if found:
                rot[i] = ("".join(_axis_of(c, j, sep) for c in found), found)
                used.update(found)
    left = [c for c in cols if c not in used]
    if left:
        raise RotcliUsageError(f"{label}: column {left[0]!r} matches no joint of the template (as "
                               f"<joint>_<{'|'.join(spec.default_suffixes()) if spec else 'Xrotation|...'}>; joints: "
                               f"{_listing(skel.joint_names)}); is it the right template?", option="--skeleton")
    return rot, pos


def _axis_of(col: str, joint: str, sep: str) -> str:
    if not col.startswith(joint + sep):
        return ""
    s = col[len(joint) + len(sep):]
    if s.upper() in ("X", "Y", "Z"):
        return s.upper()
    if s.lower() in ("xrotation", "yrotation", "zrotation"):
        return s[0].upper()
    return ""


def _quats(spec_or_axes, vals: np.ndarray, name: str, label: str) -> np.ndarray:
    if isinstance(spec_or_axes, str):
        axes = spec_or_axes
        if len(set(axes)) != len(axes):
            raise RotcliUsageError(f"{label}: joint {name} has the axis columns {axes}: an axis twice",
                                   option="--skeleton")
        spec = parse_spec(f"euler:{_padded(axes)}:deg")
        vals = np.concatenate([vals, np.zeros((vals.shape[0], 3 - len(axes)))], axis=1)
    else:
        spec = spec_or_axes
    q, bad = to_quat(np.ascontiguousarray(vals, dtype=np.float64), spec)
    if bad.any():
        raise RotcliError(f"{label}: row {int(np.argmax(bad))}: joint {name}'s columns are not a rotation "
                          f"({spec.text}); BVH frames cannot hold missing values")
    return q


def _frame_time(cols: dict, time: str | None, template: Bvh, n: int, label: str) -> str:
    t = cols.get(time) if time else None
    if t is None or n < 2:
        return template.frame_time_text
    t = np.asarray(t, dtype=np.float64)
    step = (t[-1] - t[0]) / (n - 1)
    if not (np.isfinite(step) and step > 0) or np.abs(np.diff(t) - step).max() > 1e-6 * step:
        raise RotcliError(f"{label}: the {time!r} column does not step evenly (BVH frames are one Frame Time "
                          "apart); resample the table first (rotcli resample --rate)")
    if abs(step - float(template.frame_time)) <= 1e-9 * step:
        return template.frame_time_text
    from ..io.bvh_writer import frame_time_text

    return frame_time_text(Fraction(repr(float(step))))


def from_table(table, template: Bvh, *, from_: str = "bvh", space: str = "local", time: str | None = "time",
               unwrap: bool = True, label: str = "table") -> Bvh:
    """A table of joint rotations (and positions) back to BVH frames under ``template``'s HIERARCHY.

    Parameters
    ----------
    table : pyarrow.Table, pandas.DataFrame or dict of arrays
        Columns matched to joints by group prefix (module docstring); ``time`` and ``frame`` aside.
    template : Bvh
        The skeleton; joints the table lacks keep its first frame (a note names them).
    from_ : str
        The rotations' spec (``'quat'``, ``'euler:ZXY:deg'``, ...: rotcli's default column names),
        or ``'bvh'``: axis columns per joint, in the table's order (``Hips_Zrotation``, ``Hips.z``).
    space : 'local' or 'global'
        Rotations relative to the parent (as BVH holds them) or in the world.
    time : str or None
        The time column giving Frame Time (None or absent: the template's).
    unwrap : bool
        Continuous angles, the first frame nearest to the template's first frame.

    Returns
    -------
    Bvh
        ``template``'s skeleton with the table's frames (``notes``: the joints kept from it).

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> b = rotcli.read_bvh("tests/data/bvh_mocapbank_20tab_test.bvh")
    >>> t = rotcli.bvh_to_table(b, to="quat", space="global", positions=True)
    >>> back = rotcli.table_to_bvh(t, b, from_="quat", space="global")
    >>> back.skeleton.hierarchy_text == b.skeleton.hierarchy_text, back.frame_time_text
    (True, '0.033333')
    """
    _space(space)
    skel = template.skeleton
    if not template.frames:
        raise RotcliUsageError(f"{label}: the template has no frames (its first frame fills missing joints)",
                               option="--skeleton")
    cols = _columns(table)
    n = len(next(iter(cols.values()))) if cols else 0
    rot, pos = _match(skel, cols, from_, time, label)
    first = template.values[0]
    values = np.broadcast_to(first, (n, skel.nchannels)).copy()
    lq0 = local_rotations(skel, first)[0]
    lt0 = local_translations(skel, first)[0]
    wq = np.empty((n, len(skel.nodes), 4))
    wp = np.empty((n, len(skel.nodes), 3))
    for i, node in enumerate(skel.nodes):
        p = node.parent
        given = rot.get(i)
        if given is not None and space == "local" and given[0] == node.rotation_axes:
            for c, name in zip(node.channels_of_rotation(), given[1]):
                values[:, c] = cols[name]  # the table's own angles: exact
            lq = None
        else:
            q = None if given is None else _quats(given[0], np.column_stack([cols[c] for c in given[1]]),
                                                  node.name, label)
            if q is not None and space == "global":
                lq = q if p < 0 else quat_multiply(wq[:, p] * _CONJ, q)
            else:
                lq = np.broadcast_to(lq0[i], (n, 4)) if q is None else q
            if q is not None and node.rotation_axes:
                cs = node.channels_of_rotation()
                values[:, cs] = angles_of(node, lq, unwrap, near=first[cs])
        if lq is None:
            lq = local_rotations(skel, values)[:, i] if node.channels else np.broadcast_to(lq0[i], (n, 4))
        _place(i, node, lq, pos, cols, space, values, wq, wp, lt0)
    missing = [skel.nodes[i].name for i in skel.joints if i not in rot and skel.nodes[i].rotation_axes]
    notes = [f"{label}: {len(missing)} joint(s) not in the table keep the template's first frame: "
             f"{_listing(missing)}"] if missing else []
    text = _frame_time(cols, time, template, n, label)
    ft = template.frame_time if text == template.frame_time_text else Fraction(text)
    return Bvh(skel, values, ft, text, notes)


def _place(i, node, lq, pos, cols, space, values, wq, wp, lt0):
    """World rotation and position of node ``i``; its position channels from the table."""
    p = node.parent
    wq[:, i] = lq if p < 0 else quat_multiply(wq[:, p], lq)
    pcols = [node.channel_index(f"{a}position") for a in "XYZ"]
    kind, given = pos.get(i, (None, None))
    if kind == "world" and any(c >= 0 for c in pcols):
        v = np.column_stack([np.asarray(cols[c], dtype=np.float64) for c in given])
        if p >= 0:
            v = rotate(wq[:, p] * _CONJ, v - wp[:, p])
        for a, c in enumerate(pcols):
            if c >= 0:
                values[:, c] = v[:, a]
    elif kind == "channel":
        for a, (c, name) in enumerate(zip(pcols, given)):
            if name is not None and c < 0:
                raise RotcliUsageError(f"column {name!r}: joint {node.name} has no {'XYZ'[a]}position channel in "
                                       "the template", option="--skeleton")
            if name is not None:
                values[:, c] = np.asarray(cols[name], dtype=np.float64)
    t = np.broadcast_to(lt0[i], (lq.shape[0], 3)).copy()
    for a, c in enumerate(pcols):
        if c >= 0:
            t[:, a] = values[:, c]
    wp[:, i] = t if p < 0 else wp[:, p] + rotate(wq[:, p], t)
