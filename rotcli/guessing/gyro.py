"""Orientation against a gyro: each candidate's angular velocity against the gyro columns.

For a candidate's quaternions q at the track's times, the body rate w_b comes from
:func:`rotcli.rates.angular_velocity` (group differences, second order on uneven steps) and
the world rate is w_w = R(q) w_b.  The gyro sample stamped t belongs to the track at t + d
(d: the offset); the track's rates are interpolated linearly there, so each gyro sample is
compared as recorded (interpolating the gyro instead would average its noise between
samples, and pull a fitted offset towards half a step).  For each frame and each gyro unit
(s = 1 for rad/s, 180/pi for deg/s) the model is

    g = s w + b            (b: a constant bias, fitted by least squares: the mean of g - s w)

and the residual is the RMS length of g - s w - b in the gyro's own units.  The gyro is the
same for every candidate, so residuals compare across candidates, frames and units.

With ``estimate_offset`` the offset is the shift that best correlates the track's angular
speed with the gyro's, as compare's offset: every candidate screened on the correlation's grid
in one pass (:func:`coarse_offsets`), the best correlated searched exactly
(:func:`speed_offset`: :func:`rotcli.comparison.sync.best_shift`), the leaders again with
|g - b| once their bias is known and then by least squares (:func:`refine_offset`;
rotcli.guessing.ranking.rank_gyro runs these steps).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..comparison.sync import best_shift, golden, median_step, moving_mean, smoothed_speed
from ..rates import angular_velocity
from ..reference.convert import quat_to_rotmat
from ..errors import RotcliError

UNITS = (("rad/s", 1.0), ("deg/s", 180.0 / np.pi))
FRAMES = ("body", "world")
SPEED_WINDOW = 0.1  # seconds: the smoothing of the speeds compared for the offset (as compare)


@dataclass(frozen=True)
class GyroFit:
    """One candidate in one frame and gyro unit: residual and bias (gyro units), offset (s),
    the least-squares scale of the gyro against s w (1 when they belong together), rows used."""

    group: int
    frame: str
    unit: str
    residual: float
    bias: tuple
    offset: float
    scale: float
    rows: int


@dataclass(frozen=True)
class Gyro:
    """The gyro samples: times (float64 s, the track's origin) and (m, 3) values, finite rows."""

    seconds: np.ndarray
    values: np.ndarray

    def within(self, t: np.ndarray, segment, margin: float) -> "Gyro":
        """The samples within ``margin`` s of the evaluated rows' blocks (all, without blocks)."""
        if segment is None:
            return self
        keep = np.zeros(self.seconds.shape[0], dtype=bool)
        for k in np.unique(segment):
            rows = t[segment == k]
            keep |= (self.seconds >= rows[0] - margin) & (self.seconds <= rows[-1] + margin)
        return Gyro(self.seconds[keep], self.values[keep])


def track_at(t: np.ndarray, w: np.ndarray, tau: np.ndarray, segment) -> np.ndarray:
    """The track's rates ``w`` (at ``t``) interpolated linearly at the times ``tau``; NaN outside
    the track, and between two blocks (``segment``)."""
    out = np.empty((tau.shape[0], 3))
    for k in range(3):
        out[:, k] = np.interp(tau, t, w[:, k], left=np.nan, right=np.nan)
    if segment is not None:
        i = np.clip(np.searchsorted(t, tau, side="right") - 1, 0, t.shape[0] - 2)
        out[(segment[i] != segment[i + 1]) & (tau != t[i])] = np.nan
    return out


def rates(seconds: np.ndarray, q: np.ndarray, segment: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """(body, world) angular velocity (rad/s) of the track, each segment on its own."""
    track, gap = segment, None
    if segment is not None:  # blocks apart by more than any step within them: one call, cut at the joins
        steps = np.diff(seconds)
        join = np.diff(segment) != 0
        if join.any() and (~join).any() and steps[join].min() > steps[~join].max():
            track, gap = None, 0.5 * (steps[join].min() + steps[~join].max())
    w_b = angular_velocity(seconds, q, "quat", frame="body", track=track, max_gap=gap, device="numpy")
    with np.errstate(invalid="ignore"):
        w_w = np.einsum("nij,nj->ni", quat_to_rotmat(np.nan_to_num(q)), w_b)
    w_w[~np.isfinite(q).all(axis=1)] = np.nan
    return w_b, w_w


def _fit(g: np.ndarray, w: np.ndarray, s: float):
    """(residual, bias, scale, rows) of g = s w + b on the rows where both are finite."""
    ok = np.isfinite(g).all(axis=1) & np.isfinite(w).all(axis=1)
    n = int(np.count_nonzero(ok))
    if n < 3:
        return np.inf, (np.nan,) * 3, np.nan, n
    gg, sw = g[ok], s * w[ok]
    r = gg - sw
    b = r.mean(axis=0)
    e = r - b
    res = float(np.sqrt(np.mean(np.einsum("ij,ij->i", e, e))))
    dw = sw - sw.mean(axis=0)
    den = float(np.einsum("ij,ij->", dw, dw))
    scale = float(np.einsum("ij,ij->", gg - gg.mean(axis=0), dw) / den) if den > 0 else np.nan
    return res, tuple(float(v) for v in b), scale, n


def _gyro_speed(gyro: Gyro, bias=(0.0, 0.0, 0.0)):
    """(times, speed |g - bias|) of the gyro, smoothed as compare smooths a track's speed (a
    moving mean over about 0.1 s, twice: triangle weights), thinned."""
    k = max(1, int(round(SPEED_WINDOW / median_step(gyro.seconds))))
    sg = np.linalg.norm(gyro.values - np.asarray(bias), axis=1)
    if sg.shape[0] < 2 * k + 1:
        k = 1
    return _thin(moving_mean(moving_mean(gyro.seconds, k), k), moving_mean(moving_mean(sg, k), k))


def speed_offset(seconds, q, gyro: Gyro, bias=(0.0, 0.0, 0.0), offset_range: float = 1.0) -> float:
    """The shift of the gyro's times (s) that best correlates its speed |g - bias| with the
    track's (:func:`rotcli.comparison.sync.best_shift`; 0 where either does not move)."""
    mr, sr = _thin(*smoothed_speed(seconds, q, SPEED_WINDOW))
    me, se = _gyro_speed(gyro, bias)
    if not (np.nanstd(sr) > 0 and np.std(se) > 0):
        return 0.0  # a still track or gyro: no shift is better than another
    return best_shift(mr, sr, me, se, offset_range).offset


def _thin(m, v, most: int = 5000):
    """Every k-th value of a smoothed speed: k steps make at least a fifth of the 0.1 s window
    (speeds smoothed over 0.1 s need no finer grid), and at most ``most`` values are kept (the
    correlation of a few thousand is as sharp; the golden-section search and the
    least-squares refinement then work below the grid step)."""
    ok = np.isfinite(v)
    m, v = m[ok], v[ok]
    if m.shape[0] < 50:
        return m, v
    stride = max(1, int(SPEED_WINDOW / 5 / median_step(m)), -(-m.shape[0] // most))
    return m[::stride], v[::stride]


def fit_candidate(group: int, seconds, q, segment, gyro: Gyro, offset: float = 0.0, w=None) -> list[GyroFit]:
    """The four fits (body/world x rad/s, deg/s) of one candidate's quaternions ``q`` with the
    gyro shifted by ``offset`` s (``w``: its rates by frame, when already known)."""
    w = w or dict(zip(FRAMES, rates(seconds, q, segment)))
    tau = gyro.seconds + offset
    at = {f: track_at(seconds, w[f], tau, segment) for f in FRAMES}
    return [GyroFit(group, f, u, *_one(gyro.values, at[f], s, offset)) for f in FRAMES for u, s in UNITS]


def refine_offset(group: int, seconds, q, segment, gyro: Gyro, start: float, frame: str, unit: str):
    """The four fits at the offset within one track step of ``start`` that minimises the
    residual of ``frame``/``unit`` (golden-section search): the least-squares offset, finer
    than the speed correlation that found ``start``."""
    w = dict(zip(FRAMES, rates(seconds, q, segment)))
    s = dict(UNITS)[unit]
    step = median_step(seconds)

    def cost(d):
        return _fit(gyro.values, track_at(seconds, w[frame], gyro.seconds + d, segment), s)[0]

    d = golden(cost, start - step, start + step, tol=1e-4 * step)
    if not cost(d) <= cost(start):
        d = start
    return fit_candidate(group, seconds, q, segment, gyro, float(d), w)


def coarse_offsets(seconds, quats: list, gyro: Gyro, offset_range: float = 1.0):
    """(offset, correlation) per candidate on the grid of one thinned step, all candidates in
    one pass of matrix products: the gyro's speed at every shift is the same for all of them.
    It ranks the candidates whose offset is then refined (:func:`speed_offset`)."""
    me, se = _gyro_speed(gyro)
    speeds = [_thin(*smoothed_speed(seconds, q, SPEED_WINDOW)) for q in quats]
    mr = speeds[0][0]
    s = np.stack([np.interp(mr, m, v) for m, v in speeds])  # (C, m)
    step = median_step(mr)
    n = int(np.ceil(offset_range / step))
    grid = np.arange(-n, n + 1) * step
    x = mr[None, :] - grid[:, None]
    mask = (x >= me[0]) & (x <= me[-1])
    e = np.where(mask, np.interp(x, me, se), 0.0)
    mf = mask.astype(np.float64)
    cnt = np.maximum(mf.sum(axis=1), 1.0)[:, None]
    sm, s2m, es = mf @ s.T, mf @ (s * s).T, e @ s.T
    se1, se2 = e.sum(axis=1)[:, None], (e * e).sum(axis=1)[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = (es - se1 * sm / cnt) / np.sqrt((se2 - se1 * se1 / cnt) * (s2m - sm * sm / cnt))
    corr[~np.isfinite(corr)] = -np.inf
    corr[mf.sum(axis=1) < max(3, mr.shape[0] // 4)] = -np.inf
    best = np.argmax(corr, axis=0)
    return grid[best], corr[best, np.arange(s.shape[0])]


def _one(g, w, s, d):
    res, b, scale, n = _fit(g, w, s)
    return res, b, float(d), scale, n


def make_gyro(seconds: np.ndarray, values: np.ndarray, name: str) -> Gyro:
    """The finite gyro rows, checked: at least 3 and increasing times."""
    ok = np.isfinite(values).all(axis=1) & np.isfinite(seconds)
    if np.count_nonzero(ok) < 3:
        raise RotcliError(f"{name}: the gyro columns have {np.count_nonzero(ok)} rows with three numbers; "
                          "guess needs at least 3")
    t, v = seconds[ok], values[ok]
    if np.any(np.diff(t) <= 0):
        i = int(np.flatnonzero(np.diff(t) <= 0)[0])
        raise RotcliError(f"{name}: the gyro's times do not increase at its row {i + 2} of those with values; "
                          "sort the file first")
    return Gyro(t, v)
