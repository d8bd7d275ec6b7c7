"""Resampling the columns that are not rotations (docs/resampling.md, "Other columns"):
positions (always linear), angles (on the circle, their unit from the name, the file's
declared units, then the range), integer counters (interpolated and rounded), codes and
everything else (held), and the long-gap warning."""

from __future__ import annotations

import math
import re

import numpy as np

from ..timebase import median

_ANGLE_WORDS = {"roll", "pitch", "yaw", "heading", "azimuth", "bank", "bearing", "course", "angle", "euler",
                "elevation", "tilt"}
_NOT_ANGLE = {"rate", "rates", "velocity", "vel", "speed", "acc", "accel", "acceleration", "gyro", "dps",
              "std", "var", "cov", "error", "err", "accuracy", "sigma", "omega"}
_DEG = ("deg", "degree", "degrees", "°")
_RAD = ("rad", "radian", "radians")
# integer columns: counters by name (a word, or a word ending/starting so), never codes or ids
_COUNTER_WORDS = {"seq", "sequence", "frame", "frames", "counter", "count", "cnt", "index", "idx", "sample",
                  "samples", "tick", "ticks", "time", "timestamp", "stamp", "ts", "sec", "secs", "nsec", "nsecs",
                  "usec", "ms", "us", "ns", "epoch", "utc"}
_COUNTER_ENDS = ("counter", "count", "index", "stamp", "time")
_COUNTER_STARTS = ("frame", "seq", "time", "sample")
_NEVER_COUNTER = {"id", "ids", "uid", "uuid", "pid", "tid", "sid", "code", "codes", "mode", "state", "status",
                  "type", "kind", "flag", "flags", "label", "class", "category", "key"}


def _words(name: str) -> list[str]:
    n = re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", str(name))
    return [w for w in re.split(r"[\s_.\-:\[\]()/]+", n.lower()) if w]


def name_unit(name: str) -> str | None:
    """'deg' or 'rad' when the name carries the unit: a word (``_deg``, ``[deg]``, ``(rad)``,
    ``Deg`` in camelCase, ``°``) or an angle word with it as a suffix (``yawdeg``, ``headingrad``)."""
    w = _words(name)
    if "°" in str(name) or any(x in _DEG for x in w):
        return "deg"
    if any(x in _RAD for x in w):
        return "rad"
    for x in w:
        for unit, forms in (("deg", _DEG), ("rad", _RAD)):
            if any(x.endswith(f) and x[: -len(f)] in _ANGLE_WORDS for f in forms if f != "°"):
                return unit
    return None


def is_angle_name(name: str) -> bool:
    """Angles by name (roll, pitch, yaw, heading, azimuth, angle, ... or a deg/rad unit), not
    rates (``yaw_rate``, ``deg/s``) or error columns."""
    low = str(name).lower()
    if re.search(r"(deg|rad)\w*\s*/\s*s|/s\b|per.?sec", low):
        return False
    w = _words(name)
    if any(x in _NOT_ANGLE for x in w):
        return False
    return name_unit(name) is not None or any(x in _ANGLE_WORDS for x in w)


def _period(unit: str) -> float:
    return 360.0 if unit == "deg" else 2 * math.pi


def angle_rule(name: str, values: np.ndarray, declared: str | None = None, given: str | None = None):
    """(period or None, guess) of a float column: 360 or 2*pi for angles, None otherwise.

    The unit: ``given`` (--angle-unit: deg, rad or none), the name's, the file's declared
    ``declared`` (OpenSim ``inDegrees=yes``), then the range (a value beyond 2*pi: degrees).
    When none decides and a step between rows is over pi (only then does the unit change the
    answer), radians when the values lie in -pi..pi or 0..2pi (``guess`` is then 'rad', for the
    note), else degrees, which for values within 2*pi is linear interpolation (None).
    """
    if given == "none":
        return None, None
    if given is None and not is_angle_name(name):
        return None, None
    unit = given or name_unit(name) or declared
    if unit is not None:
        return _period(unit), None
    fin = values[np.isfinite(values)]
    if fin.size == 0:
        return None, None
    lo, hi = float(fin.min()), float(fin.max())
    if max(-lo, hi) > 2 * math.pi + 1e-6:
        return 360.0, None
    if fin.size < 2 or not (np.abs(np.diff(fin)) > math.pi).any():
        return None, None  # no step over pi: linear whatever the unit
    e = 1e-6
    if (lo >= -math.pi - e and hi <= math.pi + e) or (lo >= -e and hi <= 2 * math.pi + e):
        return 2 * math.pi, "rad"
    return None, None  # not a wrapped radian range: as degrees, which within 2*pi is linear


def angle_unit(name: str, values: np.ndarray) -> float | None:
    """The period (360 or 2*pi) of a float column that holds angles, else None (see angle_rule)."""
    return angle_rule(name, values)[0]


def guess_note(where: str, name: str) -> str:
    return (f"note: {where}column {name!r}: no angle unit in its name or the file, and steps over pi "
            f"within -pi..pi or 0..2pi: taken as radians on the circle; if it holds degrees give "
            f"--angle-unit {name}=deg")


def int_rule(name: str, given: str | None = None) -> str:
    """How an integer column is resampled, by its name: 'angle' (whole degrees, on the circle),
    'code' (never a counter: ids, modes, states), 'counter' (seq, frame, PacketCounter, index,
    a timestamp; interpolated and rounded while it does not decrease) or 'other' (a counter
    only where it rises by a constant step in the track, else held)."""
    if given in ("deg", "rad", "none"):
        return "angle" if given == "deg" else "code"
    w = _words(name)
    if any(x in _NEVER_COUNTER for x in w):
        return "code"
    if is_angle_name(name):
        return "angle" if name_unit(name) != "rad" else "code"
    if any(x in _COUNTER_WORDS or x.endswith(_COUNTER_ENDS) or x.startswith(_COUNTER_STARTS) for x in w):
        return "counter"
    return "other"


def constant_step(v: np.ndarray) -> bool:
    """Rises by the same positive step from row to row (a counter whatever its name)."""
    if v.shape[0] < 2:
        return False
    d = np.diff(v)
    return bool(d[0] > 0 and (d == d[0]).all())


def wrap_like(r: np.ndarray, v: np.ndarray, period: float) -> np.ndarray:
    """``r`` brought into the range ``v`` keeps (0..period when it never goes negative,
    -period/2..period/2 when it stays there; an unwrapped column is left as it is)."""
    half = period / 2
    fin = v[np.isfinite(v)]
    lo, hi = (float(fin.min()), float(fin.max())) if fin.size else (0.0, 0.0)
    with np.errstate(invalid="ignore"):
        if lo >= 0 and hi < period:
            return np.mod(r, period)
        if lo >= -half - 1e-9 and hi <= half + 1e-9:
            return np.mod(r + half, period) - half
    return r


def circular(v: np.ndarray, idx, frac, period: float, rng=None) -> np.ndarray:
    """Interpolate angles along the shorter arc; keys come out exactly, the rest in the
    column's own range (0..360 when it never goes negative, -180..180 when it stays there;
    ``rng``: the values that range is taken from, default ``v``: streaming resample passes
    the whole track's)."""
    a, b = v[idx], v[idx + 1]
    half = period / 2
    with np.errstate(invalid="ignore"):
        d = np.mod(b - a + half, period) - half
        r = wrap_like(a + frac * d, v if rng is None else rng, period)
    return np.where(frac == 0, a, np.where(frac == 1, b, r))


def whole_degrees(v: np.ndarray, idx, frac) -> np.ndarray:
    """Integer degrees on the circle, rounded half up and back in the column's range (a 0..359
    heading never gives 360)."""
    r = np.floor(circular(v.astype(np.float64), idx, frac, 360.0) + 0.5)
    return wrap_like(r, v.astype(np.float64), 360.0).astype(np.int64)


def counter(v: np.ndarray, idx, frac) -> np.ndarray:
    """Linear interpolation rounded to the nearest integer, half up, in int64 (a half that float
    rounding made 0.49999999999999994 is still a half); a segment that decreases (a counter that
    wrapped around) holds its first value."""
    a, b = v[idx], v[idx + 1]
    step = np.floor(frac * (b - a).astype(np.float64) + (0.5 + 1e-6)).astype(np.int64)
    step = np.where(b < a, 0, step)
    return np.where(frac == 1, b, a + step)


def plan_columns(kinds: dict, values, positions=(), declared=None, given=None, where="", note=None) -> dict:
    """{column: rule} for the columns that are not rotations or times: ``kinds`` maps each to
    'float' or 'int' (others are held and need no rule); ``values(c)`` gives a float column's
    values over the whole table (its unit is decided once, not per track); ``given``:
    {column or None (every angle column without a unit in its name): 'deg' | 'rad' | 'none'}
    from --angle-unit.  Rules: ('linear',),
    ('circle', period), ('degrees',) (whole degrees), ('counter',), ('steps',) (a counter where
    it rises by a constant step) or ('hold',)."""
    given = given or {}
    rules = {}
    for c, kind in kinds.items():
        g = given.get(c, given.get(None) if is_angle_name(c) and name_unit(c) is None else None)
        if c in positions:
            rules[c] = ("linear",)
        elif kind == "float":
            period, guess = angle_rule(c, values(c), declared, g)
            rules[c] = ("circle", period) if period is not None else ("linear",)
            if guess is not None and note is not None:
                note(guess_note(where, c))
        else:
            r = int_rule(c, g)
            rules[c] = {"angle": ("degrees",), "code": ("hold",), "counter": ("counter",)}.get(r, ("steps",))
    return rules


def resample_other(rule, v: np.ndarray, idx, frac):
    """One track's output of a float or integer column under its rule (plan_columns); None: held."""
    kind = rule[0]
    if kind == "steps":
        kind = "counter" if constant_step(v) else "hold"
    if kind == "hold":
        return None
    if kind == "counter":
        return counter(v, idx, frac)
    if kind == "degrees":
        return whole_degrees(v, idx, frac)
    v = v.astype(np.float64, copy=False)
    if kind == "circle":
        return circular(v, idx, frac, rule[1])
    a, b = v[idx], v[idx + 1]
    with np.errstate(invalid="ignore"):
        return np.where(frac == 0, a, np.where(frac == 1, b, a + frac * (b - a)))


def keys_as_given(out, vals, idx, frac, outside, tol=None):
    """Euler angles out in their own spec: an output time equal to a key's time takes the key's
    own angles (the same rotation; its angles are not recomputed, so -7.98 stays -7.98).
    ``tol`` (without --unwrap: scipy's ranges): only where the recomputed angles are within
    ``tol`` of the key's, so a key outside scipy's ranges, or at gimbal lock with its own
    split, keeps the ranges' form.  Returns (angles, the mask of rows that are a key's)."""
    key = np.where(frac >= 1.0, idx + 1, idx)
    at = ((frac == 0) | (frac == 1)) & ~outside
    at &= np.isfinite(vals[key]).all(axis=1) & np.isfinite(out).all(axis=1)
    if tol is not None:
        at &= (np.abs(out - vals[key]) <= tol).all(axis=1)
    if at.any():
        out = out.copy()
        out[at] = vals[key[at]]
    return out, at


def long_gap(rel_k: np.ndarray, rel_n, seconds_per_unit: float, factor: float = 10.0):
    """(largest gap, its position, median step, output samples inside long gaps) or None when no
    step between keys is over ``factor`` times the median.  ``rel_n``: the output times, or a
    function that makes them (called only when there is a long gap: #29)."""
    if rel_k.shape[0] < 3:
        return None
    d = np.diff(rel_k)
    pos = d[d > 0]
    if pos.size == 0:
        return None
    med = median(pos)
    k = int(np.argmax(d))
    if not d[k] > factor * med:
        return None
    long_ = np.flatnonzero(d > factor * med)
    if callable(rel_n):
        rel_n = rel_n()
    at = np.searchsorted(rel_k, rel_n, side="right") - 1
    inside = np.isin(at, long_) & (rel_n > rel_k[np.clip(at, 0, None)])
    return float(d[k]) * seconds_per_unit, k, med * seconds_per_unit, int(inside.sum())
