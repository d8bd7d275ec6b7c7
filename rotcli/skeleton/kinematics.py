"""Forward kinematics (local -> world) and its inverse on a :class:`Skeleton` (docs/skeleton.md).

BVH convention (rotcli.io.bvh): a node's local rotation is the product of its rotation
channels in channel order, each about its own axis, angles in degrees (intrinsic Euler
angles in channel order; a hinge with one or two channels is the product of those); its
local translation is its position channels where it has them, per axis, else its OFFSET.
World, parents first::

    W_root = L_root                 p_root = t_root
    W_j    = W_parent(j) L_j        p_j    = p_parent(j) + W_parent(j) t_j

The NumPy code here is the reference; ``device`` other than ``numpy`` runs the same
arithmetic in ``kernels/fk.cl`` (rotcli.engine.fk), one work-item per frame.
Quaternions are wxyz, unit, in arrays of shape (frames, nodes, 4).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..engine.backend import Backend
from ..errors import RotcliUsageError
from ..reference.convert import from_quat, quat_multiply
from ..specs import parse_spec
from .hierarchy import Bvh, Skeleton

_AXIS = {"X": 0, "Y": 1, "Z": 2}
DEFAULT_CHUNK_FRAMES = 65536
TABLE_WIDTH = 10  # ints per node in the joint table: parent, 3 rotation channels, 3 axes, 3 position channels


def node_table(skel: Skeleton) -> tuple:
    """(int32 (nodes, 10): parent, rotation channel columns (-1 absent), their axes (0..2),
    X/Y/Z position channel columns (-1: the OFFSET's); float64 (nodes, 3) OFFSETs)."""
    itab = np.full((len(skel.nodes), TABLE_WIDTH), -1, dtype=np.int32)
    offs = np.zeros((len(skel.nodes), 3), dtype=np.float64)
    for i, n in enumerate(skel.nodes):
        itab[i, 0] = n.parent
        rot = [(n.first + k, _AXIS[c[0]]) for k, c in enumerate(n.channels) if c.endswith("rotation")]
        for k, (col, ax) in enumerate(rot):
            itab[i, 1 + k], itab[i, 4 + k] = col, ax
        for k, a in enumerate("XYZ"):
            itab[i, 7 + k] = n.channel_index(f"{a}position")
        offs[i] = n.offset
    return itab, offs


def _axis_quats(angles_deg: np.ndarray, axis: int) -> np.ndarray:
    half = np.deg2rad(angles_deg) * 0.5
    q = np.zeros(angles_deg.shape + (4,))
    q[..., 0] = np.cos(half)
    q[..., 1 + axis] = np.sin(half)
    return q


def local_rotations(skel: Skeleton, values: np.ndarray) -> np.ndarray:
    """(frames, nodes, 4): each node's rotation from its channels (identity for End Sites)."""
    values = _values(skel, values)
    n = values.shape[0]
    q = np.zeros((n, len(skel.nodes), 4))
    q[..., 0] = 1.0
    itab, _ = node_table(skel)
    for i in range(len(skel.nodes)):
        for k in range(3):
            col = itab[i, 1 + k]
            if col >= 0:
                q[:, i] = quat_multiply(q[:, i], _axis_quats(values[:, col], int(itab[i, 4 + k])))
    return q


def local_translations(skel: Skeleton, values: np.ndarray) -> np.ndarray:
    """(frames, nodes, 3): position channels where a node has them, else its OFFSET."""
    values = _values(skel, values)
    itab, offs = node_table(skel)
    t = np.broadcast_to(offs, (values.shape[0],) + offs.shape).copy()
    for i in range(len(skel.nodes)):
        for k in range(3):
            col = itab[i, 7 + k]
            if col >= 0:
                t[:, i, k] = values[:, col]
    return t


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Vectors v (..., 3) rotated by unit quaternions q (..., 4)."""
    w, u = q[..., :1], q[..., 1:]
    c = np.cross(u, v)
    return v + 2.0 * (w * c + np.cross(u, c))


def forward_numpy(skel: Skeleton, values: np.ndarray) -> tuple:
    """World rotations (frames, nodes, 4) and positions (frames, nodes, 3): one vectorised step
    per tree level (every node of a level at once, over all frames)."""
    lq = local_rotations(skel, values)
    lt = local_translations(skel, values)
    wq = np.empty_like(lq)
    wp = np.empty_like(lt)
    for level in skel.levels:
        par = skel.parents[level]
        if par[0] < 0:
            wq[:, level], wp[:, level] = lq[:, level], lt[:, level]
            continue
        pq = wq[:, par]
        wq[:, level] = quat_multiply(pq, lq[:, level])
        wp[:, level] = wp[:, par] + rotate(pq, lt[:, level])
    return wq, wp


@dataclasses.dataclass
class World:
    """World rotations and positions of some nodes: ``names`` (m), ``rotations`` (frames, m, 4)
    unit quaternions wxyz, ``positions`` (frames, m, 3) in the file's units, or None."""

    names: list
    rotations: np.ndarray
    positions: np.ndarray | None

    def rotations_as(self, to: str, device: str | None = "numpy", precision: str = "double") -> np.ndarray:
        """The rotations in spec ``to`` (any rotcli spec), (frames, m, k), through rotcli.convert,
        one joint after another (each joint a track: ``--sign continuous`` keeps to its frames)."""
        from ..conversion.tables import convert

        n, m = self.rotations.shape[:2]
        k = parse_spec(to, "to").ncols
        out = np.empty((n, m, k), dtype=np.float64 if precision != "single" else np.float32)
        for j in range(m):
            out[:, j] = convert(np.ascontiguousarray(self.rotations[:, j]), "quat", to, device=device,
                                precision=precision)
        return out


def _values(skel: Skeleton, values) -> np.ndarray:
    values = np.asarray(values, dtype=np.float64)
    if values.ndim == 1:
        values = values[None, :]
    if values.ndim != 2 or values.shape[1] != skel.nchannels:
        raise RotcliUsageError(f"frames of {values.shape[-1] if values.ndim else 0} values, but the skeleton has "
                               f"{skel.nchannels} channels", option="--skeleton")
    return values


def _resolve(motion, values):
    if isinstance(motion, Bvh):
        return motion.skeleton, motion.values if values is None else values
    if values is None:
        raise TypeError("forward(skeleton, values): the frames are needed with a bare Skeleton")
    return motion, values


def forward(motion, values=None, *, joints=None, end_sites: bool = False, positions: bool = True,
            device: str | None = "numpy", precision: str = "double",
            chunk_frames: int = DEFAULT_CHUNK_FRAMES) -> World:
    """World rotations (and positions) of every joint, each frame.

    Parameters
    ----------
    motion : Bvh or Skeleton
        A :class:`rotcli.Bvh` (its frames are used), or a :class:`Skeleton` with ``values``.
    values : array (frames, channels), optional
        Channel values in the skeleton's order (degrees, file units).
    joints : list of str, optional
        Joint (or End Site, ``<joint>_End``) names to keep, in this order; default all joints.
    end_sites : bool
        Add the End Sites (their positions; their rotation is their parent's).  Needs ``positions``.
    positions : bool
        Compute world positions (else ``World.positions`` is None).
    device, precision : str
        As rotcli.convert: ``numpy`` is the NumPy reference, anything else the OpenCL kernel
        (kernels/fk.cl) on the chosen device, which falls back to NumPy as conversions do.
    chunk_frames : int
        Frames per kernel dispatch.

    Returns
    -------
    World

    Examples
    --------
    >>> import rotcli
    >>> b = rotcli.read_bvh("tests/data/bvh_mocapbank_20tab_test.bvh")
    >>> w = rotcli.forward_kinematics(b, joints=["Hips", "LeftAnkle"])
    >>> w.rotations.shape, w.positions.shape
    ((455, 2, 4), (455, 2, 3))
    >>> bool(abs(w.positions[0, 0] - b.values[0, :3]).max() == 0)   # the root at its position channels
    True
    """
    skel, values = _resolve(motion, values)
    if end_sites and not positions:
        raise RotcliUsageError("End Sites have no rotation of their own, only a position: --end-sites needs "
                               "--positions", option="--end-sites")
    values = _values(skel, values)
    picked = skel.select(joints, end_sites)
    if int(chunk_frames) < 1:
        raise RotcliUsageError("chunk_frames must be 1 or more", option="--chunk-rows")
    wq, wp = _forward_any(skel, values, device, precision, int(chunk_frames))
    names = [skel.nodes[i].name for i in picked]
    return World(names, wq[:, picked], wp[:, picked] if positions else None)


def _forward_any(skel, values, device, precision, chunk):
    if not Backend(device).is_numpy:
        from ..conversion.arrays import Converter

        conv = Converter(device, precision)

        def on(ctx):
            from ..engine.fk import forward_cl

            itab, offs = node_table(skel)
            return forward_cl(ctx, values, itab, offs, chunk_frames=chunk)

        got = conv.on_device(on)  # a kernel that does not build: NumPy with a note, as every verb
        if got is not None:
            return got
        if conv.precision == "single":
            values = values.astype(np.float32).astype(np.float64)
    n = values.shape[0]
    if n <= chunk:
        return forward_numpy(skel, values)
    parts = [forward_numpy(skel, values[s:s + chunk]) for s in range(0, n, chunk)]
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def euler_spec_of(node) -> tuple:
    """(euler spec in degrees of the node's rotation channels, padded with its absent axes
    (a hinge 'Z' is euler:ZXY:deg with X = Y = 0), number of channels)."""
    axes = node.rotation_axes
    rest = "".join(a for a in "XYZ" if a not in axes)
    return parse_spec(f"euler:{axes + rest}:deg"), len(axes)


def angles_of(node, q: np.ndarray, unwrap: bool = True, name: str = "", near=None) -> np.ndarray:
    """(frames, k) channel angles (degrees) of local rotations ``q`` for a node's k rotation
    channels; unwrapped for continuity (rotcli.reference.unwrap) unless ``unwrap`` is False,
    the first frame nearest to ``near`` (k angles in channel order: a template's frame) when
    given.  A hinge whose rotation turns about an axis it has no channel for is an error."""
    spec, k = euler_spec_of(node)
    ang, _ = from_quat(np.ascontiguousarray(q, dtype=np.float64), spec)
    if k < 3:
        return _hinge_angles(node, ang, k, unwrap, name, near)
    if unwrap:
        from ..reference.unwrap import Unwrapper

        unw = Unwrapper(spec)
        if near is not None:
            unw(np.asarray(near, dtype=np.float64).reshape(1, 3))  # the first frame follows a row at ``near``
        ang = unw(ang)
    return ang[:, :k]


def _wrap(a):
    return a - 360.0 * np.round(a / 360.0)


def _hinge_angles(node, ang, k, unwrap, name, near):
    """A hinge's angles from the padded Euler triple: of the two Tait-Bryan solutions
    (a, b, c) and (a + 180, 180 - b, c + 180) the one whose absent angles are 0; then each
    angle continuous by whole turns only (the other solution would bring the absent axes in)."""
    flip = np.abs(_wrap(ang[:, 2])) > 90.0
    ang = ang.copy()
    ang[flip] = np.column_stack([ang[flip, 0] + 180.0, 180.0 - ang[flip, 1], ang[flip, 2] + 180.0])
    ang = _wrap(ang)
    off = np.abs(ang[:, k:])
    if off.size and float(off.max()) > 1e-6:
        f = int(np.argmax(off.max(axis=1)))
        raise RotcliUsageError(
            f"joint {name or node.name} has only the rotation channel(s) {', '.join(node.rotation_axes)}, but "
            f"its rotation at frame {f} also turns {float(off[f].max()):.6g} degrees about another axis; "
            "it cannot be written in these channels", option="--skeleton")
    ang = ang[:, :k]
    if unwrap and ang.shape[0]:
        start = ang[:1] if near is None else np.asarray(near, dtype=np.float64).reshape(1, k)
        ang = np.unwrap(np.concatenate([start, ang]), period=360.0, axis=0)[1:]
    return ang


def inverse(motion, rotations, positions=None, *, fill=None, unwrap: bool = True, near=None) -> np.ndarray:
    """Channel values (frames, channels) from world rotations: the inverse of :func:`forward`.

    Parameters
    ----------
    motion : Bvh or Skeleton
        The skeleton (a Bvh: its first frame fills the position channels when ``positions`` is None).
    rotations : array (frames, joints, 4)
        World rotations of every joint (wxyz, the skeleton's joint order).
    positions : array (frames, joints, 3), optional
        World positions; position channels become p_parent^-1 applied to p (the root's are p).
    fill : array (channels,), optional
        Values for the position channels when ``positions`` is None (default: the Bvh's first frame).
    unwrap : bool
        Unwrap each joint's angles over the frames (continuous, not in -180..180), the first
        frame nearest to ``near``.
    near : array (channels,), optional
        A frame the first output frame's angles stay nearest to (default: a Bvh's first frame),
        so that whole turns of the input (a root at 270 degrees) come back as written.

    Returns
    -------
    ndarray (frames, channels)
        float64 channel values in the skeleton's channel order (degrees, file units).

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> b = rotcli.read_bvh("tests/data/bvh_mixamo_20tab_test_freebvh.bvh")
    >>> w = rotcli.forward_kinematics(b)
    >>> v = rotcli.inverse_kinematics(b, w.rotations, w.positions)
    >>> d = v - b.values                      # the same angles, up to whole turns
    >>> bool(np.abs(d - 360 * np.round(d / 360)).max() < 1e-9)
    True
    """
    skel = motion.skeleton if isinstance(motion, Bvh) else motion
    rot = np.asarray(rotations, dtype=np.float64)
    nj = len(skel.joints)
    if rot.ndim != 3 or rot.shape[1:] != (nj, 4):
        raise RotcliUsageError(f"world rotations of shape {rot.shape}: the skeleton has {nj} joints, so "
                               f"(frames, {nj}, 4) quaternions are needed (is it the right template?)",
                               option="--skeleton")
    n = rot.shape[0]
    if positions is not None:
        positions = np.asarray(positions, dtype=np.float64)
        if positions.shape != (n, nj, 3):
            raise RotcliUsageError(f"world positions of shape {positions.shape}; ({n}, {nj}, 3) needed",
                                   option="--skeleton")
    if isinstance(motion, Bvh) and motion.frames:
        fill = motion.values[0] if fill is None and positions is None else fill
        near = motion.values[0] if near is None else near
    if near is not None:
        near = np.asarray(near, dtype=np.float64)
    out = np.zeros((n, skel.nchannels))
    if fill is not None:
        out[:] = np.asarray(fill, dtype=np.float64)
    col = {node: k for k, node in enumerate(skel.joints)}
    for k, i in enumerate(skel.joints):
        node = skel.nodes[i]
        p = node.parent
        q = rot[:, k] if p < 0 else quat_multiply(rot[:, col[p]] * [1, -1, -1, -1], rot[:, k])
        if node.rotation_axes:
            cols = [c for c in range(node.first, node.first + len(node.channels))
                    if node.channels[c - node.first].endswith("rotation")]
            out[:, cols] = angles_of(node, q, unwrap, near=None if near is None else near[cols])
        if positions is not None and any(c.endswith("position") for c in node.channels):
            t = positions[:, k] if p < 0 else rotate(rot[:, col[p]] * [1, -1, -1, -1],
                                                    positions[:, k] - positions[:, col[p]])
            for a in range(3):
                c = node.channel_index(f"{'XYZ'[a]}position")
                if c >= 0:
                    out[:, c] = t[:, a]
    return out
