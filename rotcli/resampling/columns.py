"""Resampling the columns that are not rotations: which hold angles (interpolated on the
circle), which are counters (interpolated and rounded), and the long-gap warning."""

from __future__ import annotations

import math
import re

import numpy as np

_ANGLE_WORDS = {"roll", "pitch", "yaw", "heading", "azimuth", "bank", "bearing", "course", "angle", "euler",
                "elevation", "tilt"}
_NOT_ANGLE = {"rate", "rates", "velocity", "vel", "speed", "acc", "accel", "acceleration", "gyro", "dps",
              "std", "var", "cov", "error", "err", "accuracy", "sigma", "omega"}


def _words(name: str) -> list[str]:
    n = re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", str(name))
    return [w for w in re.split(r"[\s_.\-:\[\]()]+", n.lower()) if w]


def angle_unit(name: str, values: np.ndarray) -> float | None:
    """The period (360 or 2*pi) of a float column that holds angles, else None.

    Angles by name (roll, pitch, yaw, heading, azimuth, angle, ...) or by a unit of deg/rad in
    the name; not rates (yaw_rate, 'deg/s') or error columns.  The unit: deg/rad from the name,
    else degrees when a value is beyond 2*pi.
    """
    low = str(name).lower()
    if re.search(r"(deg|rad)\w*\s*/\s*s|/s\b|per.?sec", low):
        return None
    w = _words(name)
    if any(x in _NOT_ANGLE for x in w):
        return None
    deg = any(x in ("deg", "degree", "degrees", "°") for x in w) or "°" in low
    rad = any(x in ("rad", "radian", "radians") for x in w)
    if not (deg or rad or any(x in _ANGLE_WORDS for x in w)):
        return None
    if deg:
        return 360.0
    if rad:
        return 2 * math.pi
    fin = values[np.isfinite(values)]
    top = float(np.abs(fin).max()) if fin.size else 0.0
    if top > 2 * math.pi + 1e-6:
        return 360.0
    # radians only when the column reaches near the wrap: small degrees (a 4 degree step read
    # as radians would look like a wrap) and small radians never wrap, so stay linear
    lo, hi = (float(fin.min()), float(fin.max())) if fin.size else (0.0, 0.0)
    wrapped = (lo >= -math.pi - 1e-6 and hi <= math.pi + 1e-6) or (lo >= -1e-6 and hi <= 2 * math.pi + 1e-6)
    return 2 * math.pi if wrapped and top > 0.9 * math.pi else None


def circular(v: np.ndarray, idx, frac, period: float) -> np.ndarray:
    """Interpolate angles along the shorter arc; keys come out exactly, the rest in the
    column's own range (0..360 when it never goes negative, -180..180 when it stays there)."""
    a, b = v[idx], v[idx + 1]
    half = period / 2
    with np.errstate(invalid="ignore"):
        d = np.mod(b - a + half, period) - half
        r = a + frac * d
        fin = v[np.isfinite(v)]
        lo, hi = (float(fin.min()), float(fin.max())) if fin.size else (0.0, 0.0)
        if lo >= 0 and hi < period:
            r = np.mod(r, period)
        elif lo >= -half - 1e-9 and hi <= half + 1e-9:
            r = np.mod(r + half, period) - half
        # else an unwrapped angle (yaw summed past 360): no wrap happens in it, none is added
    return np.where(frac == 0, a, np.where(frac == 1, b, r))


def is_counter(v: np.ndarray) -> bool:
    """An integer column that increases within the track (frame counter, second timestamp)."""
    if v.shape[0] < 2:
        return False
    d = np.diff(v)
    return bool((d >= 0).all() and (d > 0).any())


def counter(v: np.ndarray, idx, frac) -> np.ndarray:
    """Linear interpolation rounded to the nearest integer, half up, in int64 (a half that float
    rounding made 0.49999999999999994 is still a half)."""
    a, b = v[idx], v[idx + 1]
    step = np.floor(frac * (b - a).astype(np.float64) + (0.5 + 1e-6)).astype(np.int64)
    return np.where(frac == 1, b, a + step)


def long_gap(rel_k: np.ndarray, rel_n: np.ndarray, seconds_per_unit: float, factor: float = 10.0):
    """(largest gap, its position, median step, output samples inside long gaps) or None when no
    step between keys is over ``factor`` times the median."""
    if rel_k.shape[0] < 3:
        return None
    d = np.diff(rel_k)
    pos = d[d > 0]
    if pos.size == 0:
        return None
    med = float(np.median(pos))
    k = int(np.argmax(d))
    if not d[k] > factor * med:
        return None
    long_ = np.flatnonzero(d > factor * med)
    at = np.searchsorted(rel_k, rel_n, side="right") - 1
    inside = np.isin(at, long_) & (rel_n > rel_k[np.clip(at, 0, None)])
    return float(d[k]) * seconds_per_unit, k, med * seconds_per_unit, int(inside.sum())
