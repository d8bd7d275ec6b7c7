"""``--relative-to GROUP``: every other group G written as REF^-1 . G, row by row.

The order of operations is axes, then pre/post, then relative, then invert
(docs/frames.md).  With the frame constants L and R of :mod:`rotcli.frames`,

    (L r R)^-1 (L g R) = R^-1 (r^-1 g) R,

so a relative group needs only the per-row product ``r^-1 g`` of the *input* rotations
and then the constant map ``q -> R^-1 q R`` (conjugated for ``--invert``,
:meth:`rotcli.frames.Frame.then_relative`).  Every group is first turned into unit
quaternions (one kernel pass each); then one more pass per group writes the output: for a
relative group, a kernel that reads its quaternions and the reference's, and does the
product, the constant map and the output conversion together (kernels/convert.cl,
``convert_rel_OUT``; the NumPy reference: :func:`rotcli.reference.convert.conj_times`).
The reference group itself gets the whole frame and is not made relative to itself (or
is dropped).

A row where the reference is not a rotation (NaN) is NaN in every relative group.
"""

from __future__ import annotations

from typing import Sequence

from ..errors import RotcliUsageError
from ..io.groups import RotationGroup
from ..reference.sign import default_sign
from ..specs import parse_spec
from .arrays import Track

QUAT = parse_spec("quat")
_SEPARATORS = "_.:-/ "


def check_relative(relative_to, drop_reference) -> None:
    """The one check of ``--drop-reference``: it needs ``--relative-to``."""
    if drop_reference and relative_to is None:
        raise RotcliUsageError("--drop-reference needs --relative-to", option="--drop-reference")


def reference_index(groups: Sequence, name: str,
                    option: str = "--relative-to") -> int:
    """Index of the group called ``name``: by its prefix (with or without the trailing
    separator, 'Hips_' or 'Hips') or by its first column.  ``groups``: each a
    :class:`rotcli.io.RotationGroup`, or a (columns, prefix) pair."""
    groups = [(g.columns, g.prefix) if isinstance(g, RotationGroup) else g for g in groups]
    if len(groups) < 2:
        raise RotcliUsageError(
            f"{option} {name}: needs at least two rotation groups (found {len(groups)}); "
            "give each group with -c/--columns",
            option=option,
        )
    want = str(name)
    hits = []
    for gi, (cols, prefix) in enumerate(groups):
        p = str(prefix or "")
        names = {str(cols[0])}
        if p:
            names |= {p, p.rstrip(_SEPARATORS)}
        if want in names:
            hits.append(gi)
    if len(hits) == 1:
        return hits[0]
    listing = "; ".join(_label(cols, prefix) for cols, prefix in groups)
    if not hits:
        raise RotcliUsageError(
            f"{option} {name}: no rotation group is called that; name one by its prefix or its "
            f"first column: {listing}",
            option=option,
        )
    raise RotcliUsageError(
        f"{option} {name}: {len(hits)} groups match ({'; '.join(_label(*groups[i]) for i in hits)}); "
        "name the group by its first column",
        option=option,
    )


def _label(cols, prefix) -> str:
    p = str(prefix or "").rstrip(_SEPARATORS)
    return f"{p} (first column {cols[0]})" if p else f"first column {cols[0]}"


def relative_frame(frame):
    """The constant map of a relative group (None when it is the identity)."""
    if frame is None:
        return None
    rel = frame.then_relative()
    if not rel.invert and tuple(rel.right) == (1.0, 0.0, 0.0, 0.0):
        return None
    return rel


def convert_batch_relative(tc, batch, ref: int, drop_reference: bool) -> dict:
    """:class:`rotcli.conversion.tables.TableConverter`'s groups of one batch with
    ``--relative-to``: {group index: (n, k) values in the group's output spec} (no
    dropped reference).

    Pass 1 turns every group into quaternions (the strict check of each group's own rows
    happens here, with its own spec in the message); then the reference is written with
    the whole frame, and every other group as r^-1 g with :func:`relative_frame`, each
    by one more kernel pass (the output conversion it needs anyway) plus one product."""
    conv = tc.converter
    quats = []
    for gi, p in enumerate(tc.plans):
        a, where = tc.group_input(batch, p)
        dropped = gi == ref and drop_reference
        # the dropped reference counts its bad rows here; the others count them in pass 2
        track = p.track if dropped else Track(rows_done=p.track.rows_done)
        res = conv.convert_chunk(a, p.src, QUAT, sign="keep", strict=tc.strict, track=track, where=where)
        quats.append((res.values, where))
    produced = {}
    rq = quats[ref][0]
    rel_frame = relative_frame(tc.frame)
    for gi, p in enumerate(tc.plans):
        if gi == ref and drop_reference:
            continue
        q, where = quats[gi]
        frame = tc.frame if gi == ref else rel_frame
        sign = tc.sign or default_sign(p.src.is_quat)
        # r^-1 g in the output pass (kernels/convert.cl, convert_rel_OUT)
        res = conv.convert_chunk(q, QUAT, p.dst, sign=sign, strict=False, track=p.track, where=where,
                                 frame=frame, ref_quats=None if gi == ref else rq)
        produced[gi] = res.values
    return produced


def finish_relative(quats: list, ref: int, frame, dsts: list, from_quat, drop_reference: bool) -> list:
    """Resampled quaternions (wxyz, one (m, 4) array per group, on the same output times)
    -> each group's output in its spec (None for a dropped reference): the reference with
    the whole frame, the others as r^-1 g with :func:`relative_frame`.
    ``from_quat(q, dst, frame, ref_quats)`` does the output conversion (ref^-1 q in the
    same pass)."""
    rq = quats[ref]
    rel_frame = relative_frame(frame)
    out = []
    for gi, (q, dst) in enumerate(zip(quats, dsts)):
        if gi == ref:
            out.append(None if drop_reference else from_quat(q, dst, frame, None))
        else:
            out.append(from_quat(q, dst, rel_frame, rq))
    return out
