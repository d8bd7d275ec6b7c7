"""Which convention: candidates ranked by their residual against a gyro or a reference, and
the decision rule (docs/guess.md).

Decided only when both hold:

- the margin, the runner-up's residual over the winner's, is at least :data:`MIN_MARGIN`
  (the runner-up being the best entry that differs in convention, frame or unit; equivalent
  conventions are one entry);
- the winner explains the signal: its residual is at most :data:`MAX_SHARE` of what a fit
  that explains nothing leaves (the gyro's spread about its mean; for a reference, the
  error of the track held still).

Otherwise the answer is "undecided" with every entry within :data:`MIN_MARGIN` of the
winner listed as tied, and never one name.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import RotcliError
from .candidates import Candidate, candidate_quats, candidates_for, merge_equivalent
from .fused import device_fits
from .gyro import Gyro, coarse_offsets, fit_candidate, refine_offset, speed_offset, track_at

MIN_MARGIN = 1.5
MAX_SHARE = 0.5
MAX_ROWS = 20_000  # rows the candidates are evaluated on (blocks spread over the file)
BLOCKS = 8
SHORTLIST = 6  # candidates whose offset is searched exactly (the rest: the coarse grid's)


@dataclass
class Entry:
    """One ranked answer: a convention (its candidates, first = the one to use), a frame and
    gyro unit (gyro mode), residual, bias, offset, scale, rows."""

    candidates: list
    residual: float
    frame: str | None = None
    unit: str | None = None
    bias: tuple | None = None
    offset: float = 0.0
    scale: float | None = None
    rows: int = 0

    @property
    def options(self) -> list[str]:
        return self.candidates[0].options

    def as_dict(self) -> dict:
        d = {"options": self.options, "label": self.candidates[0].label, "residual": _num(self.residual),
             "same_as": [c.options for c in self.candidates[1:]], "rows": self.rows}
        if self.frame is not None:
            d.update(frame=self.frame, gyro_unit=self.unit, bias=[_num(b) for b in self.bias],
                     offset_s=_num(self.offset), scale=_num(self.scale))
        return d


def _num(x):
    return None if x is None or not np.isfinite(x) else float(x)


@dataclass
class Ranking:
    """The ranked entries, the decision, and why."""

    mode: str  # "gyro" or "ref"
    entries: list
    decided: bool
    margin: float
    baseline: float  # what explaining nothing leaves (gyro spread; reference: error held still)
    reason: str
    tied: list = field(default_factory=list)
    rows: int = 0

    @property
    def winner(self) -> Entry | None:
        return self.entries[0] if self.entries else None


def evaluation_rows(n: int, max_rows: int = MAX_ROWS, blocks: int = BLOCKS):
    """(row indices, block label per row): all rows, or ``blocks`` contiguous blocks spread
    evenly over the file (the rates are taken within each block)."""
    if n <= max_rows:
        return np.arange(n), None
    size = max_rows // blocks
    starts = np.linspace(0, n - size, blocks).astype(np.int64)
    rows = np.concatenate([np.arange(s, s + size) for s in starts])
    return rows, np.repeat(np.arange(blocks), size)


def conventions(values: dict, columns, rows, *, given=None, axes_presets=()):
    """[(candidates of one convention, their quaternions at ``rows``, valid mask)]: every
    candidate of ``columns`` converted once, equivalent ones merged."""
    cands = candidates_for(columns, axes_presets=axes_presets, given=given)
    picked = {c: np.asarray(v)[rows] for c, v in values.items()}
    quats = [candidate_quats(picked, c) for c in cands]
    return [([cands[i] for i in g], quats[g[0]][0], quats[g[0]][1]) for g in merge_equivalent([q for q, _ in quats])]


def rank_gyro(seconds, values: dict, columns, gyro: Gyro, *, given: Candidate | None = None, axes_presets=(),
              estimate_offset=False, offset_range=1.0, max_rows=MAX_ROWS, converter=None) -> Ranking:
    """Every convention of ``columns`` against the gyro, in both frames and units, ranked.

    ``converter`` on an OpenCL device: the fits are made on every row by kernels/guess.cl
    (rotcli.guessing.fused); else, and with ``estimate_offset`` for the offsets' search, in
    NumPy on :func:`evaluation_rows`."""
    rows, segment = evaluation_rows(seconds.shape[0], max_rows)
    t = seconds[rows]
    near = gyro.within(t, segment, offset_range if estimate_offset else 0.0)
    convs = conventions(values, columns, rows, given=given, axes_presets=axes_presets)
    usable = [k for k, (_, _, valid) in enumerate(convs) if np.count_nonzero(valid) >= 3]
    fits = everywhere = None
    if not estimate_offset:
        fits = everywhere = device_fits(converter, seconds, values, columns, convs, usable, gyro,
                                        dict.fromkeys(usable, 0.0))
    if fits is None:
        fits = _sampled_fits(convs, usable, t, segment, near, estimate_offset, offset_range)
        if estimate_offset:  # the offsets found on the evaluation rows, the fits again on every row
            everywhere = device_fits(converter, seconds, values, columns, convs, sorted({f.group for f in fits}),
                                     gyro, {f.group: f.offset for f in fits})
            fits = fits if everywhere is None else everywhere
    if everywhere is not None:
        t, segment, near, rows = seconds, None, gyro, np.arange(seconds.shape[0])
    fits = [f for f in fits if np.isfinite(f.residual)]
    if not fits:
        raise RotcliError("no candidate has 3 rows where the rotation and the gyro overlap in time; "
                          "check the time columns and --estimate-offset's range")
    fits.sort(key=lambda f: f.residual)
    entries = [Entry(convs[f.group][0], f.residual, f.frame, f.unit, f.bias, f.offset, f.scale, f.rows) for f in fits]
    return decide("gyro", entries, gyro_spread(near, entries[0], t, segment), rows.shape[0])


def _sampled_fits(convs, usable, t, segment, gyro, estimate_offset, offset_range):
    """The NumPy fits of the conventions ``usable`` on the evaluation rows ``t``, their
    offsets searched with ``estimate_offset`` (finite residuals only)."""
    offsets = dict.fromkeys(usable, 0.0)
    if estimate_offset and usable:
        coarse, corr = coarse_offsets(t, [convs[k][1] for k in usable], gyro, offset_range)
        offsets = dict(zip(usable, coarse))
        for j in np.argsort(-corr)[:SHORTLIST]:  # the best-correlated: the exact search of compare
            offsets[usable[j]] = speed_offset(t, convs[usable[j]][1], gyro, offset_range=offset_range)
    fits = []
    for k in usable:
        fits += fit_candidate(k, t, convs[k][1], segment, gyro, float(offsets[k]))
    fits = [f for f in fits if np.isfinite(f.residual)]
    if estimate_offset and fits:  # the leaders' offsets again, from |g - b| with their own bias
        fits = _refine_offsets(fits, convs, t, segment, gyro, offset_range)
    return fits


def _refine_offsets(fits, convs, t, segment, gyro, offset_range, leaders: int = 3):
    fits = sorted(fits, key=lambda f: f.residual)
    seen = []
    for f in fits:
        if f.group not in seen and np.all(np.isfinite(f.bias)):
            seen.append(f.group)
        if len(seen) == leaders:
            break
    out = [f for f in fits if f.group not in seen]
    for k in seen:
        old = [f for f in fits if f.group == k]
        best = min(old, key=lambda f: f.residual)
        q = convs[k][1]
        again = fit_candidate(k, t, q, segment, gyro, speed_offset(t, q, gyro, best.bias, offset_range))
        start = min([best] + again, key=lambda f: f.residual)
        new = refine_offset(k, t, q, segment, gyro, start.offset, start.frame, start.unit)
        out += new if min(f.residual for f in new) <= best.residual else old
    return out


def gyro_spread(gyro: Gyro, best: Entry, t, segment) -> float:
    """The gyro's spread about its mean on the samples the winner used."""
    inside = np.isfinite(track_at(t, np.zeros((t.shape[0], 3)), gyro.seconds + best.offset, segment)).all(axis=1)
    g = gyro.values[inside]
    if g.shape[0] == 0:
        return 0.0
    d = g - g.mean(axis=0)
    return float(np.sqrt(np.mean(np.einsum("ij,ij->i", d, d))))


def decide(mode: str, entries: list, baseline: float, rows: int) -> Ranking:
    """The decision rule of the module notes."""
    best = entries[0]
    second = entries[1] if len(entries) > 1 else None
    if second is None:
        margin = np.inf
    elif best.residual > 0:
        margin = second.residual / best.residual
    else:
        margin = np.inf if second.residual > 0 else 1.0
    share = best.residual / baseline if baseline > 0 else np.inf
    tied = [e for e in entries if e.residual <= best.residual * MIN_MARGIN] if entries else []
    what = "the gyro's spread" if mode == "gyro" else "the error of a still track"
    if not baseline > 0:
        reason = ("the gyro reads the same in every row: nothing to compare with" if mode == "gyro" else
                  "the reference does not move: nothing to compare with")
        return Ranking(mode, entries, False, margin, baseline, reason, tied, rows)
    if not share <= MAX_SHARE:
        reason = (f"the best fit leaves {share:.0%} of {what} ({_g(best.residual)} of {_g(baseline)}): "
                  "the track barely moves, or the rotation and the "
                  + ("gyro" if mode == "gyro" else "reference") + " do not belong together")
        return Ranking(mode, entries, False, margin, baseline, reason, tied, rows)
    if margin < MIN_MARGIN:
        reason = (f"margin {margin:.3g} over the runner-up is below {MIN_MARGIN}: "
                  f"{len(tied)} answers fit about as well")
        return Ranking(mode, entries, False, margin, baseline, reason, tied, rows)
    return Ranking(mode, entries, True, margin, baseline, f"margin {margin:.3g} over the runner-up", [best], rows)


def _g(x: float) -> str:
    return f"{x:.4g}"
