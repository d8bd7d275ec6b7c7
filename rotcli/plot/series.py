"""What a plot shows of a rotation track, computed with NumPy only (no matplotlib).

Unwrapped Euler angles, the angular speed between consecutive rows, and the rows worth a
mark: NaN rows, Euler rows at gimbal lock, quaternion sign flips and gaps in time.
"""

from __future__ import annotations

import math

import numpy as np

GAP_FACTOR = 10.0  # a step longer than this many median steps is a gap: a band, and the speed line
# breaks there.  `info` also counts shorter gaps (over 1.5 steps: one dropped frame) and reports
# this count beside them; marking those here would break the line at every dropped frame
# (rotcli/io/inspect.py, GAP_STEPS and LONG_GAP_STEPS)


def unwrap_angles(values: np.ndarray, degrees: bool) -> np.ndarray:
    """Each column unwrapped (no jump of more than half a turn between finite neighbours).

    NaN rows stay NaN and do not break the unwrapping of the rows around them (np.unwrap
    alone would turn every value after the first NaN into NaN)."""
    out = np.array(values, dtype=float, copy=True)
    period = 360.0 if degrees else 2.0 * math.pi
    for j in range(out.shape[1]):
        col = out[:, j]
        ok = np.isfinite(col)
        if np.count_nonzero(ok) > 1:
            col[ok] = np.unwrap(col[ok], period=period)
    return out


def angular_speed(q: np.ndarray, x: np.ndarray, valid: np.ndarray | None = None):
    """(midpoints of x, speed in degrees per unit of x) between consecutive rows.

    ``q``: (n, 4) unit quaternions (any component order, any signs).  The rotation angle
    between rows i and i+1 is 4 atan2(|q1 - s q0|, |q1 + s q0|), s the sign of their dot
    product (|q1 - q0| = 2 sin(angle/4) on the unit sphere): the shorter way round, and
    exact for tiny angles, where 2 arccos(|dot|) is 0 below ~1e-8 rad.  Pairs with an
    invalid row, or a step in x that is not positive and finite, give NaN."""
    q = np.asarray(q, dtype=float)
    x = np.asarray(x, dtype=float)
    n = q.shape[0]
    if n < 2:
        return np.empty(0), np.empty(0)
    c = np.ascontiguousarray(q.T)  # passes over contiguous columns, into reused buffers
    m = n - 1
    dot, tmp, a0, d2, a2 = (np.empty(m) for _ in range(5))
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        np.multiply(c[0, :-1], c[0, 1:], out=dot)
        for k in range(1, 4):
            np.multiply(c[k, :-1], c[k, 1:], out=tmp)
            dot += tmp
        s = np.sign(dot, out=dot)
        s[s == 0] = 1.0
        d2[:] = 0.0
        a2[:] = 0.0
        for k in range(4):
            np.multiply(s, c[k, :-1], out=a0)  # the previous row, in the next one's hemisphere
            np.subtract(c[k, 1:], a0, out=tmp)
            tmp *= tmp
            d2 += tmp
            np.add(c[k, 1:], a0, out=tmp)
            tmp *= tmp
            a2 += tmp
        np.sqrt(d2, out=d2)
        np.sqrt(a2, out=a2)
        angle = np.arctan2(d2, a2, out=d2)
        angle *= 4.0 * 180.0 / math.pi
        dx = np.diff(x)
        speed = np.divide(angle, dx, out=angle)
    bad = ~(np.isfinite(dx) & (dx > 0))
    if valid is not None:
        bad |= ~(valid[:-1] & valid[1:])
    speed[bad] = np.nan
    return 0.5 * (x[:-1] + x[1:]), speed


def sign_flips(q: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Rows (0-based) whose quaternion has a negative dot product with the previous row's."""
    q = np.asarray(q, dtype=float)
    if q.shape[0] < 2:
        return np.empty(0, dtype=np.int64)
    with np.errstate(invalid="ignore"):
        dots = np.einsum("ij,ij->i", q[:-1], q[1:])
    flip = (dots < 0) & valid[:-1] & valid[1:]
    return np.flatnonzero(flip) + 1


def gaps(x: np.ndarray, factor: float = GAP_FACTOR) -> np.ndarray:
    """Rows i (0-based) where the step x[i+1] - x[i] is longer than ``factor`` median steps
    (the median of the positive finite steps)."""
    x = np.asarray(x, dtype=float)
    if x.shape[0] < 3:
        return np.empty(0, dtype=np.int64)
    dx = np.diff(x)
    pos = dx[np.isfinite(dx) & (dx > 0)]
    if pos.size == 0:
        return np.empty(0, dtype=np.int64)
    med = float(np.median(pos))
    with np.errstate(invalid="ignore"):
        return np.flatnonzero(dx > factor * med)


def finite_or_nan(values: np.ndarray) -> np.ndarray:
    """+-inf (a Gibbs vector at 180 degrees) drawn as a break in the line, like NaN."""
    values = np.asarray(values, dtype=float)
    bad = np.isinf(values)
    if bad.any():
        values = values.copy()
        values[bad] = np.nan
    return values


class RatesView:
    """``--as rates[:body|world]``: the angular velocity components, in deg/s (deg/row
    without a time column), from rotcli's group differences (docs/rates.md)."""

    kind = "rates"
    degrees = True

    def __init__(self, frame: str = "body"):
        self.frame = frame
        self.text = f"rates:{frame}"

    def default_suffixes(self):
        return ("wx", "wy", "wz")

    def __eq__(self, other):
        return isinstance(other, RatesView) and other.frame == self.frame

    def __hash__(self):
        return hash(self.text)


def angular_velocity_rows(q: np.ndarray, x: np.ndarray, valid: np.ndarray, frame: str) -> np.ndarray:
    """(n, 3) angular velocity in degrees per unit of ``x`` (second-order differences on the
    group, one-sided at ends, NaN rows and steps over GAP_FACTOR median steps)."""
    from ..reference import rates as ref

    n = q.shape[0]
    if n == 0:
        return np.empty((0, 3))
    dt = np.zeros(n)
    d = np.diff(np.asarray(x, dtype=np.float64))
    dt[: n - 1] = d
    ok = valid & np.isfinite(x)
    good = d[np.isfinite(d) & (d > 0)]
    gap = GAP_FACTOR * float(np.median(good)) if good.size else None
    with np.errstate(invalid="ignore"):
        conn = ref.connected_steps(d, ok, gap)  # no step that is not positive, nor a gap
    left, right = ref.run_reach(conn, n)
    lo, hi = ref.windows(left, right, 1)
    with np.errstate(invalid="ignore"):
        w = ref.differentiate(np.where(ok[:, None], q, np.nan), dt, lo, hi, 1, frame)
    return np.degrees(w)
