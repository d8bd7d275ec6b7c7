"""Finding rotation column groups from column names (SPEC 2).

Recognised (case-insensitive, units in brackets such as 'q_RS_w []' ignored):
- quaternions: qw/qx/qy/qz, q_w.., q0..q3 (q0 = scalar), quat_*, quaternion_*, orientation.x,
  '<prefix> Rotation X/Y/Z/W' (OptiTrack Motive), X/Y/Z/W with a shared prefix; the components
  are mapped BY NAME, so shuffled orders (Sensor Logger: qx,qz,qw,qy) are fine;
- matrices: r11..r33, m00..m22, R_1_1, Mat[1][1]..Mat[3][3] (Xsens) named by (row, column),
  and the flat Rot[0]..Rot[8] of Qualisys, which is COLUMN-major; a headerless file of 12
  columns is read as KITTI's row-major 3x4 [R|t] (9 columns: a row-major matrix);
- rotcli's own output names: Euler 'Z1,Y2,X3' (sequence and case in the names, '_deg' for
  degrees), 6D r11 r21 r31 r12 r22 r32, rvx.. (rotvec), ax,ay,az,angle, mrpx.., gx..;
- PX4's q[0]..q[3] (w first), camelCase motionQuaternionX, attitude.quaternion.x, ROS
  field.orientation.x / .pose.pose.orientation.x, Quat_W / Quat_q0; untagged x,y,z,w only as
  four neighbours in the order x,y,z,w or w,x,y,z (bag2csv: after a position x,y,z block, the
  repeated names read as x.1, y.1, ...), never a position's x,y,z with a distant w;
- Euler angles euler_x.., 'Rotation X/Y/Z': their sequence and unit are not in the names, so
  they are used only with --from euler:SEQ[:deg]; roll/pitch/yaw name no axis at all (phones
  put pitch about X), so they are never mapped to axes: give them with -c in sequence order;
- BVH channels '<joint>_Zrotation', '<joint>_Xrotation', '<joint>_Yrotation' (rotcli.io.bvh, or a
  table it wrote): euler:<their order in the file, UPPERCASE>:deg, BVH's intrinsic convention.
Several groups per file (one per body or joint) are found by their shared prefix.
"""

from __future__ import annotations

import os
import re
from collections import OrderedDict
from dataclasses import dataclass
from typing import Sequence

from ..errors import RotcliError
from ..specs import Spec
from .groups import RotationGroup

_SEP = r"[\s_.\-:/]"
_QTAGS = {"q", "quat", "quaternion", "quaternions", "orientation", "orient", "ori", "rotation", "rot",
          "att", "attitude"}
_ETAGS = {"euler", "eul", "angle", "angles", "ang", "rot", "rotation", "att", "attitude", "ori",
          "orientation"}
_MTAGS = "r|m|rot|mat|matrix|rotmat|rotm|dcm|rotation|orientation|ori"
_UNIT = re.compile(r"\s*[\[(]\s*([a-z^/\s\-*0-9]*[a-z][a-z^/\s\-*0-9]*|)\s*[\])]\s*$", re.I)
_MAT2 = re.compile(r"^(?P<pre>.*?)(?P<tag>" + _MTAGS + r")" + _SEP + r"*\[?(?P<i>[0-3])\]?"
                   r"[\s_,\-]*\[?(?P<j>[0-3])\]?$", re.I)
_MATFLAT = re.compile(r"^(?P<pre>.*?)(?P<tag>" + _MTAGS + r")" + _SEP + r"*\[(?P<k>[0-8])\]$", re.I)
_EULSEQ = re.compile(r"^(?P<pre>.*?)(?P<c>[xyzXYZ])(?P<i>[123])(?P<deg>_deg)?$")
_OURS = {  # rotcli's default output names (specs.default_suffixes) for 3/4-column kinds
    "rotvec": (("rvx", "rvy", "rvz"), ("rvx_deg", "rvy_deg", "rvz_deg")),
    "axisangle": (("ax", "ay", "az", "angle"), ("ax", "ay", "az", "angle_deg")),
    "mrp": (("mrpx", "mrpy", "mrpz"), None),
    "gibbs": (("gx", "gy", "gz"), None),
}
_RPY = {"roll": "x", "bank": "x", "pitch": "y", "elevation": "y", "yaw": "z", "heading": "z",
        "azimuth": "z"}


@dataclass
class _Cand:
    kind: str  # quat, matrix, matflat, kitti, sixd, eulerseq, euleraxes, ours:<kind>
    key: tuple
    parts: dict  # component -> column name
    first: int  # index of the first column, for file order
    degrees: bool = False
    seq: str | None = None
    fromname: bool = True  # representation fully named by the columns
    pos: dict | None = None  # column name -> index in the file
    by_position: bool = False

    @property
    def columns(self):
        return tuple(self.parts.values())


def _strip_unit(name: str) -> tuple[str, bool]:
    n = name.strip()
    deg = False
    m = _UNIT.search(n)
    if m and not re.fullmatch(r"\s*[\[(]\s*\d[\d\s,]*[\])]\s*", m.group(0)):
        unit = m.group(1).strip().lower()
        deg = unit in ("deg", "degree", "degrees", "°")
        n = n[: m.start()].rstrip()
    return n, deg


_CAMEL = re.compile(r"(?<=[a-z0-9])(?=[A-Z])")


def _tokens(n: str) -> list[str]:
    """Lower-case name parts: separators and camelCase split ('motionQuaternionX' -> motion,
    quaternion, x), an index in brackets glued on ('q[0]' -> q0, PX4)."""
    n = re.sub(r"\[(\d)\]", r"\1", _CAMEL.sub("_", n))
    return [t for t in re.split(_SEP + "+", n.lower()) if t]


def _dedupe_base(c: str, index: dict) -> str:
    """'x.1' -> 'x' when 'x' is a column too (the reader's name for a repeated bare 'x'; a
    repeated 'qw' stays ambiguous and is refused by the reader)."""
    m = re.fullmatch(r"([xyzwXYZW])\.(\d+)", c)
    return m.group(1) if m and m.group(1) in index else c


def _prefix_ok(pre: str) -> bool:
    return pre == "" or bool(re.search(_SEP + "$", pre))


def derive_prefix(columns: Sequence[str]) -> str:
    """Common prefix of the names up to a separator, without a trailing rotation tag.

    'Hips_qw'.. -> 'Hips_', 'device02 Rotation X'.. -> 'device02 ', 'Rot[0]'.. -> '',
    'c1'..'c4' -> '' (a prefix ends at a separator, so names never get glued to a stray letter).
    """
    if len(columns) < 2:
        return ""
    p = os.path.commonprefix([str(c) for c in columns])
    core = re.sub(r"[\[(\s_.\-:/]+$", "", p)
    tags = sorted(_QTAGS | _ETAGS | set(_MTAGS.split("|")) | {"rv", "mrp", "g", "a"}, key=len, reverse=True)
    m = re.search(r"(^|" + _SEP + r")(" + "|".join(map(re.escape, tags)) + r")$", core, re.I)
    if m:
        p = core[: m.start(2)]
    if p and not re.search(_SEP + "$", p):
        cut = [k for k, ch in enumerate(p) if re.match(_SEP, ch)]
        p = p[: cut[-1] + 1] if cut else ""
    return p


# No exporter's rotation column name is longer than this.
_MAX_NAME = 256


def _candidates(columns: Sequence[str]) -> list[_Cand]:
    cols = [str(c) for c in columns]
    index = {c: i for i, c in enumerate(cols)}
    quat: "OrderedDict[tuple, dict]" = OrderedDict()
    mat2: "OrderedDict[tuple, dict]" = OrderedDict()
    matflat: "OrderedDict[tuple, dict]" = OrderedDict()
    rpy: "OrderedDict[tuple, dict]" = OrderedDict()
    axes: "OrderedDict[tuple, dict]" = OrderedDict()
    seqs: "OrderedDict[tuple, dict]" = OrderedDict()
    degs: dict = {}
    bare: dict = {}  # untagged key -> [(index, component, column)]: x,y,z,w blocks by position
    for c in cols:
        if len(c) > _MAX_NAME:
            continue  # a 10 MB "name" (a file without line ends) cost 2.5 s of regexes
        n, deg = _strip_unit(_dedupe_base(c, index))
        if not n:
            continue
        low = n.lower()
        toks = _tokens(n)
        if not toks:
            continue
        last = toks[-1]
        # quaternion components
        comp = None
        m = re.fullmatch(r"(q|quat|quaternion|orientation)([wxyz0-3])", last)
        if m:
            comp, key = m.group(2), tuple(toks[:-1]) + ("q*",)
        elif last in ("w", "x", "y", "z", "q0", "q1", "q2", "q3"):
            tagged = any(t in _QTAGS for t in toks[:-1])
            comp = last[-1]
            key = tuple(toks[:-1]) + (("tag",) if tagged else ("bare",))
        if comp is not None:
            comp = {"0": "w", "1": "x", "2": "y", "3": "z"}.get(comp, comp)
            if key[-1] == "bare":
                bare.setdefault(key, []).append((index[c], comp, c))
            else:
                quat.setdefault(key, {}).setdefault(comp, []).append(c)
        # Euler axes named by the axis (euler_x, Rotation X, Xrotation)
        ax = None
        if last in ("x", "y", "z") and any(t in _ETAGS for t in toks[:-1]):
            ax, key = last, tuple(toks[:-1])
        else:
            m = re.fullmatch(r"([xyz])(rotation|rot)", last)
            if m:
                ax, key = m.group(1), tuple(toks[:-1]) + ("xrot",)
        if ax is not None:
            axes.setdefault(key, {}).setdefault(ax, []).append(c)
            degs[c] = deg
        if last in _RPY:
            rpy.setdefault(tuple(toks[:-1]), {}).setdefault(_RPY[last], []).append(c)
            degs[c] = deg
        # matrices
        m = _MAT2.match(low)
        if m and _prefix_ok(m.group("pre")):
            mat2.setdefault((m.group("pre"), m.group("tag")), {}).setdefault(
                (int(m.group("i")), int(m.group("j"))), []).append(c)
        m = _MATFLAT.match(low)
        if m and _prefix_ok(m.group("pre")):
            matflat.setdefault((m.group("pre"), m.group("tag")), {}).setdefault(int(m.group("k")), []).append(c)
        m = _EULSEQ.match(n)
        if m and _prefix_ok(m.group("pre")):
            seqs.setdefault((m.group("pre"), bool(m.group("deg"))), {}).setdefault(int(m.group("i")), []).append(
                (m.group("c"), c))

    out: list[_Cand] = []

    def unique(parts: dict) -> bool:
        return all(len(v) == 1 for v in parts.values())

    for key, parts in quat.items():
        if set(parts) == set("wxyz") and unique(parts):
            p = {k: parts[k][0] for k in "wxyz"}
            out.append(_Cand("quat", key, p, min(index[v] for v in p.values())))
    # Untagged x,y,z,w: only four neighbours in the order x,y,z,w or w,x,y,z (a position x,y,z
    # block before it, bag2csv's repeated names), never a position's x,y,z with a distant w.
    for key, items in bare.items():
        items.sort()
        k = 0
        while k + 4 <= len(items):
            win = items[k:k + 4]
            comps = "".join(it[1] for it in win)
            if comps in ("xyzw", "wxyz") and win[-1][0] - win[0][0] == 3:
                p = {it[1]: it[2] for it in sorted(win, key=lambda it: "wxyz".index(it[1]))}
                out.append(_Cand("quat", key + (win[0][0],), p, win[0][0], by_position=True))
                k += 4
            else:
                k += 1
    for key, parts in mat2.items():
        if not unique(parts):
            continue
        idx = set(parts)
        base = 0 if any(0 in ij for ij in idx) else 1
        full = {(i, j) for i in range(base, base + 3) for j in range(base, base + 3)}
        six = {(i, j) for j in range(base, base + 2) for i in range(base, base + 3)}
        if full <= idx:
            p = {(i - base, j - base): parts[(i, j)][0] for (i, j) in sorted(full)}
            out.append(_Cand("matrix", key, p, min(index[v] for v in p.values())))
        elif idx == six and base == 1:
            p = {(i - 1, j - 1): parts[(i, j)][0] for j in (1, 2) for i in (1, 2, 3)}
            out.append(_Cand("sixd", key, p, min(index[v] for v in p.values())))
    for key, parts in matflat.items():
        if set(parts) == set(range(9)) and unique(parts):
            p = {(k % 3, k // 3): parts[k][0] for k in range(9)}  # Qualisys: column-major
            out.append(_Cand("matflat", key, p, min(index[v] for v in p.values())))
    for key, parts in seqs.items():
        if set(parts) == {1, 2, 3} and unique(parts):
            letters = "".join(parts[i][0][0] for i in (1, 2, 3))
            low = letters.lower()
            if (letters.isupper() or letters.islower()) and low[0] != low[1] and low[1] != low[2]:
                p = {i: parts[i][0][1] for i in (1, 2, 3)}
                out.append(_Cand("eulerseq", key, p, min(index[v] for v in p.values()),
                                 degrees=key[1], seq=letters))
    for kind, (plain, deg) in _OURS.items():
        for names, isdeg in ((plain, False), (deg, True)):
            if names is None:
                continue
            by_pre: dict = {}
            for c in cols:
                for s in names:
                    if c.endswith(s) and _prefix_ok(c[: len(c) - len(s)]):
                        by_pre.setdefault(c[: len(c) - len(s)], {})[s] = c
            for pre, found in by_pre.items():
                if set(found) == set(names):
                    p = {i: found[s] for i, s in enumerate(names)}
                    if kind == "axisangle" and not isdeg and (pre + "angle_deg") in index:
                        continue
                    out.append(_Cand("ours:" + kind, (pre,), p, min(index[v] for v in p.values()),
                                     degrees=isdeg))
    for src, kind in ((rpy, "rpy"), (axes, "euleraxes")):
        for key, parts in src.items():
            if set(parts) == set("xyz") and unique(parts):
                p = {a: parts[a][0] for a in "xyz"}
                if kind == "euleraxes" and any(p2.kind == "quat" and set(p.values()) <= set(p2.parts.values())
                                               for p2 in out):
                    continue
                order = _bvh_order(p, cols, index) if kind == "euleraxes" else None
                if order is not None:
                    out.append(_Cand("bvh", key, p, min(index[v] for v in p.values()), degrees=True, seq=order))
                    continue
                d = all(degs.get(v, False) for v in p.values())
                out.append(_Cand(kind, key, p, min(index[v] for v in p.values()), degrees=d,
                                 fromname=False))
    # Headerless KITTI-style files.
    if cols and all(c == str(k) for k, c in enumerate(cols)) and len(cols) in (9, 12):
        w = 4 if len(cols) == 12 else 3
        p = {(i, j): cols[i * w + j] for i in range(3) for j in range(3)}
        out.append(_Cand("kitti" if w == 4 else "matrix", ("headerless",), p, 0))
    for c in out:
        c.pos = index
    out.sort(key=lambda c: c.first)
    return out


def _bvh_order(parts: dict, cols: list, index: dict) -> str | None:
    """'ZXY' when parts are BVH channel columns '<joint>_Zrotation', '<joint>_Xrotation', ..

    (exact BVH spelling, one shared prefix, nothing between them but that joint's own channels),
    in their file order; else None.
    """
    names = {a: parts[a] for a in "xyz"}
    pre = {n[: -len("Xrotation")] for n in names.values()}
    if len(pre) != 1 or any(not n.endswith(a.upper() + "rotation") for a, n in names.items()):
        return None
    pre = pre.pop()
    if not pre.endswith("_"):
        return None
    at = sorted((index[n], a) for a, n in names.items())
    between = cols[at[0][0]: at[-1][0] + 1]
    own = {pre + ax + kind for ax in "XYZ" for kind in ("position", "rotation")}
    if any(c not in own for c in between):
        return None
    return "".join(a.upper() for _, a in at)


_FAMILY = {"quat": "quat", "matrix": "matrix", "matflat": "matrix", "kitti": "matrix", "sixd": "6d",
           "eulerseq": "euler", "rpy": "euler", "euleraxes": "euler", "bvh": "euler", "ours:rotvec": "rotvec",
           "ours:axisangle": "axisangle", "ours:mrp": "mrp", "ours:gibbs": "gibbs"}
_PRIORITY = {"quat": 0, "matrix": 1, "6d": 2, "rotvec": 3, "axisangle": 3, "mrp": 3, "gibbs": 3, "euler": 3}


def _natural_spec(c: _Cand) -> Spec | None:
    """The spec the names alone say, or None (Euler by roll/pitch/yaw or axis names)."""
    k = c.kind
    if k == "quat":
        order = sorted(c.parts, key=lambda comp: c.pos[c.parts[comp]])
        return Spec("quat", "xyzw" if order[-1] == "w" else "wxyz")
    if k in ("matrix", "kitti"):
        return Spec("matrix", "row")
    if k == "matflat":
        return Spec("matrix", "col")
    if k == "sixd":
        return Spec("6d")
    if k in ("eulerseq", "bvh"):
        return Spec("euler", c.seq, c.degrees)
    if k.startswith("ours:"):
        kind = k[5:]
        return Spec(kind, None, c.degrees if kind in ("rotvec", "axisangle") else False)
    return None


def _ordered(c: _Cand, spec: Spec) -> tuple[str, ...] | None:
    """The candidate's columns in ``spec``'s column order, or None if they cannot be."""
    fam = _FAMILY[c.kind]
    if fam != spec.kind:
        return None
    if fam == "quat":
        return tuple(c.parts[ch] for ch in spec.layout)
    if fam == "matrix":
        if spec.layout == "row":
            return tuple(c.parts[(i, j)] for i in range(3) for j in range(3))
        return tuple(c.parts[(i, j)] for j in range(3) for i in range(3))
    if fam == "6d":
        return tuple(c.parts[(i, j)] for j in range(2) for i in range(3))
    if fam == "euler":
        if c.kind == "rpy":
            return None  # roll/pitch/yaw name no axis: phones put pitch about X (see _rpy_refusal)
        if c.kind == "eulerseq":
            return tuple(c.parts[i] for i in (1, 2, 3))
        return tuple(c.parts[ch] for ch in spec.layout.lower())
    return tuple(c.parts[i] for i in range(spec.ncols))


def _label(c: _Cand) -> str:
    s = _natural_spec(c)
    what = s.text if s is not None else "euler:? (" + ",".join(c.parts[a] for a in "xyz") + ")"
    return f"{what} [{', '.join(c.columns)}]"


def _headerless(columns) -> bool:
    return bool(columns) and all(str(c) == str(k) for k, c in enumerate(columns))


def discover_groups(columns: Sequence[str], from_spec: Spec | None = None, source_name: str = "input") -> list[RotationGroup]:
    """The rotation groups in ``columns``; see the module docstring for what is recognised."""
    cands = _candidates(columns)
    hint = "pass -c/--columns (one group's columns, in --from order) and --from"
    if from_spec is not None:
        groups = []
        for c in cands:
            cols = _ordered(c, from_spec)
            if cols is not None:
                groups.append(RotationGroup(cols, from_spec, derive_prefix(list(c.columns)), c.by_position))
        groups = _no_overlap(groups)
        rpy = [c for c in cands if c.kind == "rpy"]
        if not groups and rpy and from_spec.kind == "euler":
            raise RotcliError(_rpy_refusal(rpy[0], from_spec, source_name))
        if not groups and _headerless(columns) and len(columns) == from_spec.ncols:
            groups = [RotationGroup(tuple(columns), from_spec, "")]
        if not groups:
            found = "; ".join(_label(c) for c in cands) or "none"
            raise RotcliError(
                f"{source_name}: no {from_spec.kind} columns found for --from {from_spec.text} "
                f"(rotation-like columns found: {found}; columns: {_list(columns)}); {hint}"
            )
        return groups
    if not cands:
        raise RotcliError(
            f"{source_name}: no rotation columns recognised among {_list(columns)}; {hint}"
        )
    named = [c for c in cands if _natural_spec(c) is not None]
    if not named:
        labels = "; ".join(_label(c) for c in cands)
        raise RotcliError(
            f"{source_name}: found Euler angle columns {labels}, but their sequence and unit are not in "
            "the names; pass --from euler:SEQ or euler:SEQ:deg (e.g. euler:ZYX for yaw, pitch, roll)"
        )
    best = min(_PRIORITY[_FAMILY[c.kind]] for c in named)
    top = [c for c in named if _PRIORITY[_FAMILY[c.kind]] == best]
    fams = {_FAMILY[c.kind] for c in top}
    if len(fams) > 1:
        raise RotcliError(
            f"{source_name}: the columns could hold several representations: "
            + "; ".join(_label(c) for c in top) + f"; {hint}"
        )
    groups = [RotationGroup(_ordered(c, _natural_spec(c)), _natural_spec(c), derive_prefix(list(c.columns)), c.by_position)
              for c in top]
    # Each group keeps its own spec (two Euler groups named Z1,Y2,X3 and x1,y2,z3 are two
    # sequences): forcing one spec on all would read some of them in the wrong order.
    overlapped = _no_overlap(groups)
    if len(overlapped) != len(groups):
        raise RotcliError(
            f"{source_name}: rotation column groups overlap: "
            + "; ".join(f"{g.spec.text} [{', '.join(g.columns)}]" for g in groups) + f"; {hint}"
        )
    return groups


def _rpy_refusal(c: _Cand, spec: Spec, source_name: str) -> str:
    names = [c.parts[a] for a in "xyz"]
    order = ",".join(f"ANGLE_ABOUT_{a.upper()}" for a in spec.layout)
    return (f"{source_name}: the columns {', '.join(names)} do not say which axis each angle turns about "
            "(iOS CoreMotion puts pitch about X and roll about Y, aircraft put roll about X), so rotcli "
            f"does not guess; give them with -c in the order of {spec.text}: -c {order} (iOS CoreMotion "
            "angles, as Sensor Logger on iOS writes them: --from euler:ZXY -c yaw,pitch,roll)")


def _no_overlap(groups: list[RotationGroup]) -> list[RotationGroup]:
    used: set = set()
    out = []
    for g in groups:
        if used.isdisjoint(g.columns):
            out.append(g)
            used.update(g.columns)
    return out


def _list(columns, limit: int = 12) -> str:
    cols = [str(c) if len(str(c)) <= 60 else str(c)[:57] + "..." for c in columns]
    s = ", ".join(cols[:limit])
    return s + (f", ... ({len(cols)} in all)" if len(cols) > limit else "")
