"""Candidates against a reference track in a known convention (``--ref FILE``).

Each candidate's track is slerped at the reference's times (:func:`rotcli.comparison.sync.sync`,
as compare does), aligned to it by one constant world rotation (``--align world``:
:func:`rotcli.comparison.align.align_rotations`), and scored by the RMS angle of what is left.
A world alignment absorbs a different world frame, not a wrong convention: the conjugate,
a wrong Euler sequence or a transposed matrix leave errors that no constant rotation removes.
The baseline (what explaining nothing leaves) is the same score of a track held still.
"""

from __future__ import annotations

import numpy as np

from ..comparison.align import align_rotations
from ..comparison.sync import estimate_offset as speed_offset
from ..comparison.sync import make_tracks, sync
from ..errors import RotcliError
from ..reference.resample import rotation_angle
from .candidates import Candidate
from .ranking import MAX_ROWS, Entry, conventions, decide, evaluation_rows


def _score(ref_seconds, ref_q, t, q, offset: float):
    ref, est = make_tracks(ref_seconds, ref_q, t, q, time_offset=offset)
    synced = sync(ref, est)
    rq = ref.quats[synced.rows]
    aligned = align_rotations(rq, synced.est_quats, "world").apply(synced.est_quats)
    err = rotation_angle(rq, aligned)
    return float(np.sqrt(np.mean(err * err))), rq


def _still(rq) -> float:
    """The score of a track that does not move (world alignment only)."""
    one = np.tile([1.0, 0.0, 0.0, 0.0], (rq.shape[0], 1))
    err = rotation_angle(rq, align_rotations(rq, one, "world").apply(one))
    return float(np.sqrt(np.mean(err * err)))


def rank_ref(seconds, values: dict, columns, ref_seconds, ref_q, *, given: Candidate | None = None,
             axes_presets=(), estimate_offset=False, offset_range=1.0, max_rows=MAX_ROWS):
    """Every convention of ``columns`` against the reference (seconds from the same origin, (m, 4)
    wxyz quaternions), ranked by the RMS angle after world alignment (radians)."""
    rows, _ = evaluation_rows(seconds.shape[0], max_rows)
    t = seconds[rows]
    entries, baseline = [], None
    for cands, q, valid in conventions(values, columns, rows, given=given, axes_presets=axes_presets):
        if np.count_nonzero(valid) < 3:
            continue
        d = 0.0
        if estimate_offset:
            ref, est = make_tracks(ref_seconds, ref_q, t, q)
            d = speed_offset(ref, est, offset_range).offset
        try:
            score, rq = _score(ref_seconds, ref_q, t, q, d)
        except RotcliError:
            continue  # no overlap at this candidate's offset
        entries.append(Entry(cands, score, offset=d, rows=int(rq.shape[0])))
        if baseline is None:
            baseline = _still(rq)
    if not entries:
        raise RotcliError("the rotation and the reference do not overlap in time (check the time columns, "
                          "their units, or --estimate-offset)")
    entries.sort(key=lambda e: e.residual)
    return decide("ref", entries, baseline, rows.shape[0])
