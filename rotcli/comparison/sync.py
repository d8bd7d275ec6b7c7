"""Time sync for compare: both tracks on one time axis, EST interpolated at REF's times.

Times
    Each track's times are in its own unit (``"s"``, ``"ms"``, ``"us"``, ``"ns"``), int64 or
    float64.  Both become float64 seconds from REF's first time: offsets within a track are
    taken in its own type (exact integer subtraction for integers; float subtraction of
    nearby values, exact by Sterbenz' lemma), and the difference of the two origins, plus
    any ``time_offset``, is an exact fraction rounded once.  Identical timestamps on both
    sides therefore give identical float64 values.

Which REF rows are used
    A REF time tau is used when EST has a key at tau, or keys ``t_i < tau < t_i+1`` with
    ``t_i+1 - t_i <= max_dt`` (default 1.5x EST's median step).  The others are left out and
    counted: ``outside`` (before EST's first or after its last key) and ``est_gap`` (inside a
    longer step of EST).  REF rows without a valid rotation are counted as ``ref_invalid``;
    EST rows without one are not keys (``est_invalid``).

Interpolation
    slerp between the bracketing keys (:func:`rotcli.reference.resample.resample_quat`,
    after :func:`align_keys`): a REF time on an EST key gets that key bit for bit.

Angular speed and the time offset
    The angular speed of a track is the rotation angle between keys k steps apart over their
    time step, at the step's midpoint, averaged over k such values (:func:`smoothed_speed`,
    k ~ 0.1 s / median step: a finite difference, to be replaced by the rates work of issue
    #24 when it lands).  :func:`estimate_offset` finds the shift d (added to EST's
    times) that maximises the Pearson correlation of REF's speed with EST's speed linearly
    interpolated at REF's midpoints minus d: on a grid of one sample step over
    ``[-offset_range, +offset_range]``, then refined below one sample by a golden-section
    search of that continuous correlation within one step either side of the grid's best.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..errors import RotcliError, RotcliUsageError
from ..reference.convert import STATUS_INVALID
from ..reference.convert import convert as convert_values
from ..reference.resample import align_keys, resample_quat, rotation_angle
from ..specs import parse_spec
from ..timebase import as_time_array, exact, order_track, unit_seconds

_QUAT = parse_spec("quat")
GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def to_quat(values, from_: str, name: str) -> tuple[np.ndarray, np.ndarray]:
    """((n, 4) unit quaternions wxyz, NaN where not a rotation; valid mask) of (n, k) values."""
    spec = parse_spec(from_, f"{name} from_")
    vals = np.asarray(values, dtype=np.float64)
    if vals.ndim != 2 or vals.shape[1] != spec.ncols:
        raise RotcliUsageError(f"{name}: {spec.text} has {spec.ncols} columns: expected shape (n, {spec.ncols}), "
                               f"got {vals.shape}")
    with np.errstate(all="ignore"):
        if spec.kind == "quat":
            q = vals if spec.layout == "wxyz" else vals[:, [3, 0, 1, 2]]
            nrm = np.sqrt(np.einsum("ij,ij->i", q, q))
            valid = np.isfinite(nrm) & (nrm > 0)
            q = q / np.where(valid, nrm, np.nan)[:, None]
        else:
            q, status = convert_values(np.ascontiguousarray(vals), spec, _QUAT)
            valid = ((status & STATUS_INVALID) == 0) & np.all(np.isfinite(vals), axis=1)
            q = q / np.sqrt(np.einsum("ij,ij->i", q, q))[:, None]
    q[~valid] = np.nan
    return q, valid


@dataclass(frozen=True)
class Track:
    """One side: times as given, float64 seconds from the common origin, quaternions."""

    times: np.ndarray  # as given (int64 or float64), strictly increasing
    seconds: np.ndarray  # float64 seconds from REF's first time
    quats: np.ndarray  # (n, 4) wxyz, NaN rows where not a rotation
    valid: np.ndarray  # rows with a rotation


def _times(times, n: int, name: str) -> np.ndarray:
    t, _ = as_time_array(times, f"{name} times")
    if t.shape[0] != n:
        raise RotcliUsageError(f"{name}: times has {t.shape[0]} values but rotations has {n} rows")
    if n < 2:
        raise RotcliError(f"{name} needs at least 2 rows with a time and a rotation, got {n}")
    order_track(t, name=f"{name} times")  # raises on NaN, decreasing or repeated times
    return t


def _offsets(t: np.ndarray) -> np.ndarray:
    """t - t[0] in t's own type, then float64 (exact for integers)."""
    if t.dtype.kind == "i":
        return (t - t[0]).astype(np.float64)
    return t - t[0]


def make_tracks(ref_times, ref_rot, est_times, est_rot, *, ref_from="quat", est_from="quat",
                ref_time_unit="s", est_time_unit="s", time_offset=0.0) -> tuple[Track, Track]:
    """Both tracks in float64 seconds from REF's first time; EST shifted by ``time_offset`` s."""
    qr, vr = to_quat(ref_rot, ref_from, "REF")
    qe, ve = to_quat(est_rot, est_from, "EST")
    tr = _times(ref_times, qr.shape[0], "REF")
    te = _times(est_times, qe.shape[0], "EST")
    for name, v in (("REF", vr), ("EST", ve)):
        if np.count_nonzero(v) < 2:
            raise RotcliError(f"{name} needs at least 2 rows with a time and a valid rotation, "
                              f"got {np.count_nonzero(v)} of {v.shape[0]}")
    ur, ue = unit_seconds(ref_time_unit), unit_seconds(est_time_unit)
    shift = exact(time_offset, "time_offset")
    origin_gap = Fraction(te[0].item()) * ue - Fraction(tr[0].item()) * ur + shift
    sr = _offsets(tr) * float(ur)
    se = _offsets(te) * float(ue) + float(origin_gap)
    return Track(tr, sr, qr, vr), Track(te, se, qe, ve)


def median_step(seconds: np.ndarray) -> float:
    return float(np.median(np.diff(seconds)))


@dataclass(frozen=True)
class Synced:
    """REF rows used, EST interpolated there, and the counts of REF rows left out."""

    rows: np.ndarray  # indices into REF of the rows used
    est_quats: np.ndarray | None  # (m, 4) EST at those rows' times (wxyz); None: not interpolated
    left_out: dict
    max_dt: float
    key_t: np.ndarray  # EST's keys: seconds ...
    key_q: np.ndarray  # ... and quaternions in one hemisphere (align_keys)


def sync(ref: Track, est: Track, max_dt=None, interpolate: bool = True) -> Synced:
    """EST slerped at REF's times where EST has keys on both sides within ``max_dt`` s
    (``interpolate`` False: the rows and keys only, for rotcli.engine.compare)."""
    te = est.seconds[est.valid]
    qe = align_keys(est.quats[est.valid])
    if max_dt is None:
        max_dt = 1.5 * median_step(te)
    else:
        max_dt = float(exact(max_dt, "max_dt"))
        if not max_dt > 0:
            raise RotcliUsageError(f"max_dt {max_dt!r}: must be a positive number of seconds", option="--max-dt")
    tau = ref.seconds
    idx = np.searchsorted(te, tau, side="right") - 1
    inside = (idx >= 0) & ((idx < te.shape[0] - 1) | (tau == te[-1]))
    k = np.clip(idx, 0, te.shape[0] - 2)
    on_key = inside & (te[np.clip(idx, 0, te.shape[0] - 1)] == tau)
    short = inside & (te[k + 1] - te[k] <= max_dt)
    used = (on_key | short) & ref.valid
    rows = np.flatnonzero(used)
    if rows.shape[0] == 0 and np.any(inside & ref.valid):
        raise RotcliError(f"every REF time within EST's span falls between EST keys more than max_dt "
                          f"{max_dt:.6g} s apart; give a larger max_dt (--max-dt)")
    if rows.shape[0] == 0:
        raise RotcliError(
            f"no overlap in time: REF spans {ref.seconds[0]:.6g} to {ref.seconds[-1]:.6g} s, EST "
            f"{te[0]:.6g} to {te[-1]:.6g} s (from REF's first time) with steps up to max_dt {max_dt:.6g} s; "
            "check the time units and the time offset (--time-offset, --estimate-offset)"
        )
    est_q = resample_quat(te, qe, tau[rows], method="slerp", extrapolate="clamp") if interpolate else None
    left_out = {
        "ref_invalid": int(np.count_nonzero(~ref.valid)),
        "outside": int(np.count_nonzero(~inside & ref.valid)),
        "est_gap": int(np.count_nonzero(inside & ~(on_key | short) & ref.valid)),
        "est_invalid": int(np.count_nonzero(~est.valid)),
    }
    return Synced(rows, est_q, left_out, max_dt, te, qe)


def angular_speed(seconds: np.ndarray, quats: np.ndarray, span: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """(midpoints, rad/s): the angle between valid rows ``span`` apart over their time step.

    A finite difference, to be replaced by the rates package (issue #24) when it lands."""
    ok = np.all(np.isfinite(quats), axis=1)
    t, q = seconds[ok], quats[ok]
    k = int(span)
    return 0.5 * (t[:-k] + t[k:]), rotation_angle(q[:-k], q[k:]) / (t[k:] - t[:-k])


def _moving_mean(x: np.ndarray, k: int) -> np.ndarray:
    c = np.concatenate([[0.0], np.cumsum(x)])
    return (c[k:] - c[:-k]) / k


moving_mean = _moving_mean  # the mean of each k consecutive values (rotcli.guessing smooths a gyro's speed)


def smoothed_speed(seconds: np.ndarray, quats: np.ndarray, window: float) -> tuple[np.ndarray, np.ndarray]:
    """The speed over a baseline of k steps (k ~ ``window`` s / median step), then its moving
    mean over k values (with their times): a triangle-weighted speed over about 2 windows.

    The baseline divides the noise of a quantised track by k; the second average removes
    the side lobes of the first, so that the linear interpolation of the correlation has no
    bias that depends on where one track's samples fall between the other's (measured on
    TUM freiburg1_xyz resampled at twelve sub-sample phases: below 0.005 of a sample, where
    one-step speeds gave up to 0.29)."""
    ok = np.all(np.isfinite(quats), axis=1)
    k = max(1, int(round(window / median_step(seconds[ok]))))
    if np.count_nonzero(ok) < 2 * k + 1:
        k = 1
    m, v = angular_speed(seconds, quats, k)
    return _moving_mean(m, k), _moving_mean(v, k)


def _correlation(mr, sr, me, se, d: float, min_rows: int) -> float:
    """Pearson correlation of REF's speed with EST's at REF's midpoints, EST shifted by d."""
    x = mr - d  # EST's own clock
    ok = (x >= me[0]) & (x <= me[-1])
    if np.count_nonzero(ok) < min_rows:
        return -np.inf
    a = sr[ok]
    b = np.interp(x[ok], me, se)
    a = a - a.mean()
    b = b - b.mean()
    den = math.sqrt(float(a @ a) * float(b @ b))
    return float(a @ b) / den if den > 0 else -np.inf


@dataclass(frozen=True)
class OffsetEstimate:
    """The shift (seconds, added to EST's times), its correlation, and the search grid step."""

    offset: float
    correlation: float
    step: float


def estimate_offset(ref: Track, est: Track, offset_range: float = 1.0, window: float = 0.1) -> OffsetEstimate:
    """The shift of EST's times (seconds) in ``[-offset_range, offset_range]`` that best
    aligns the two angular-speed signals (module notes); relative to the tracks' own shift.
    ``window``: the smoothing of :func:`smoothed_speed`, in seconds."""
    rng = float(exact(offset_range, "offset_range"))
    if not rng > 0:
        raise RotcliUsageError(f"offset_range {offset_range!r}: must be a positive number of seconds",
                               option="--offset-range")
    mr, sr = smoothed_speed(ref.seconds, ref.quats, window)
    me, se = smoothed_speed(est.seconds, est.quats, window)
    return best_shift(mr, sr, me, se, rng)


def best_shift(mr, sr, me, se, rng: float) -> OffsetEstimate:
    """The shift d in ``[-rng, rng]`` s (added to EST's times ``me``) that maximises the
    correlation of the speeds ``sr`` at ``mr`` with ``se`` at ``me``: the grid and golden-section
    search of :func:`estimate_offset` (also rotcli.guessing's, with a gyro's speed as EST)."""
    fin_r, fin_e = np.isfinite(sr), np.isfinite(se)
    mr, sr, me, se = mr[fin_r], sr[fin_r], me[fin_e], se[fin_e]
    step = min(median_step(mr), median_step(me))
    n = int(math.ceil(rng / step))
    grid = np.arange(-n, n + 1, dtype=np.float64) * step
    min_rows = max(3, min(mr.shape[0], me.shape[0]) // 4)
    scores = np.array([_correlation(mr, sr, me, se, d, min_rows) for d in grid])
    if not np.isfinite(scores).any():
        raise RotcliError(f"estimate_offset: the tracks overlap by less than a quarter of the shorter one at "
                          f"every shift within +-{rng:g} s; give a time_offset (--time-offset) near the true one")
    best = int(np.argmax(scores))
    lo, hi = grid[max(best - 1, 0)], grid[min(best + 1, grid.shape[0] - 1)]
    d = _golden(lambda x: -_correlation(mr, sr, me, se, x, min_rows), lo, hi, tol=1e-6 * step)
    c = _correlation(mr, sr, me, se, d, min_rows)
    if c < scores[best]:  # the refinement never does worse than the grid
        d, c = float(grid[best]), float(scores[best])
    return OffsetEstimate(float(d), float(c), step)


def _golden(f, lo: float, hi: float, tol: float) -> float:
    """Minimum of f on [lo, hi] by golden-section search, to ``tol``."""
    a, b = lo, hi
    c, d = b - GOLDEN * (b - a), a + GOLDEN * (b - a)
    fc, fd = f(c), f(d)
    while b - a > tol:
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - GOLDEN * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + GOLDEN * (b - a)
            fd = f(d)
    return 0.5 * (a + b)


golden = _golden  # the minimum of a function of one variable (rotcli.guessing's offset refinement)
