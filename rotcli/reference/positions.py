"""Positions follow the frame (docs/frames.md, "Positions").

A pose is a rotation R and a position t (x_world = R x_body + t).  Each frame option maps
both, so that the pose stays the same pose in the new description:

- ``--axes``: t' = P t (P itself, also when det P = -1; R' = P R P^T);
- ``--pre``: t' = PRE t (R' = PRE R);
- ``--post``: t unchanged (R' = R POST: the body frame turns about its own origin);
- ``--relative-to REF``: t' = R_ref^-1 (t - t_ref), the position in the reference's frame
  (R' = R_ref^-1 R); the reference must have a position too (a usage error otherwise);
- ``--invert`` (last): t' = -R1^T t1, with (R1, t1) the pose after everything else.

Positions are mapped with the rotations, in NumPy double precision, from the same per-row
input (the rotation as read, before the frame), by :func:`move_positions`; the conversion
and resample tables call it where they apply the frame to the rotations.  ``frame`` is a
:class:`rotcli.frames.Frame` (its ``left``, ``right``, ``invert`` and ``position_matrix``),
as for :func:`rotcli.reference.convert.convert`.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from ..errors import RotcliUsageError
from .convert import quat_multiply, conj_times, to_quat


def needs_rotations(frame, reference) -> bool:
    """Whether a position depends on its row's rotation (--invert, --relative-to)."""
    return reference is not None or (frame is not None and frame.invert)


def moves(frame, reference) -> bool:
    return reference is not None or (frame is not None and frame.moves_positions)


def quats_of(values: np.ndarray, spec) -> np.ndarray:
    """(n, k) rotations in ``spec`` -> (n, 4) unit quaternions (wxyz), NaN where not a rotation."""
    q, bad = to_quat(np.ascontiguousarray(values, dtype=np.float64), spec)
    q = np.array(q, dtype=np.float64)
    q[bad] = np.nan
    return q


def rotate(q: np.ndarray, v: np.ndarray, inverse: bool = False) -> np.ndarray:
    """Rotate (n, 3) vectors by (n, 4) unit quaternions (wxyz), or by their inverses."""
    w = q[:, :1]
    u = -q[:, 1:] if inverse else q[:, 1:]
    c = np.cross(u, v)
    return v + 2.0 * (w * c + np.cross(u, c))


def map3(m: np.ndarray, t: np.ndarray) -> np.ndarray:
    """t -> m t for (n, 3) rows; a signed permutation moves the values exactly (a NaN stays in its
    own coordinate)."""
    if np.all(np.isin(m, (-1.0, 0.0, 1.0))) and np.all(np.abs(m).sum(axis=1) == 1):
        idx = np.abs(m).argmax(axis=1)
        return t[:, idx] * m[np.arange(3), idx]
    return t @ m.T


def _before_invert(frame, q: np.ndarray) -> np.ndarray:
    if frame is None:
        return q
    return quat_multiply(quat_multiply(np.asarray(frame.left, dtype=np.float64), q),
                         np.asarray(frame.right, dtype=np.float64))


def move_positions(frame, positions: Sequence, values: dict, quat: Callable | None, reference: int | None) -> dict:
    """Every position triple's new values: {column: (n,) float64}.

    ``positions``: (group index or None, (x, y, z)) per triple; ``values``: {column: (n,)
    float64} as read; ``quat(gi)``: the (n, 4) unit quaternions of group ``gi`` as read
    (before the frame), asked only with --invert or --relative-to; ``reference``: the
    --relative-to group's index (or None)."""
    m = frame.position_matrix if frame is not None else np.eye(3)
    invert = frame is not None and frame.invert
    own = {gi: cols for gi, cols in positions if gi is not None}
    ref_t = ref_q = None
    if reference is not None and reference in own:
        ref_t = map3(m, np.column_stack([values[c] for c in own[reference]]))
        ref_q = _before_invert(frame, quat(reference))
    out = {}
    for gi, cols in positions:
        t = map3(m, np.column_stack([values[c] for c in cols]))
        q = None
        if gi is not None and reference is not None and gi != reference:
            t = rotate(ref_q, t - ref_t, inverse=True)
            if invert:
                q = conj_times(ref_q, _before_invert(frame, quat(gi)))
        elif invert and gi is not None:
            q = _before_invert(frame, quat(gi))
        if q is not None:
            t = -rotate(q, t, inverse=True)
        for j, c in enumerate(cols):
            out[c] = np.ascontiguousarray(t[:, j])
    return out


def check_positions(positions: Sequence, reference: int | None, labels: Sequence[str]) -> None:
    """--relative-to with positions: the reference needs its own (usage error naming it)."""
    if reference is None:
        return
    groups = {gi for gi, _ in positions if gi is not None}
    if groups and reference not in groups:
        others = ", ".join(",".join(cols) for gi, cols in positions if gi is not None)
        raise RotcliUsageError(
            f"--relative-to {labels[reference]}: the positions {others} cannot be put in the reference's "
            "frame: it has no position of its own; give its columns with --position (one per group, in "
            "group order, '-' for a group without), or leave the others' out",
            option="--relative-to",
        )
