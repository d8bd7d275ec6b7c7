"""Angular rates of sampled rotations, whole or streamed in chunks, on one device.

The math is :mod:`rotcli.reference.rates` (docs/rates.md); the OpenCL dispatch is
:mod:`rotcli.engine.rates`.  :class:`RateStream` takes chunks that overlap by the rows
a stencil reaches (3 a side), so its output is byte-identical for every chunk size.
"""

from __future__ import annotations

import math

import numpy as np

from ..conversion.arrays import Converter
from ..engine.backend import Backend
from ..errors import RotcliUsageError
from ..reference import rates as ref
from ..resampling.arrays import rotation_rows
from ..specs import Spec, parse_spec
from ..timebase import TimeError, as_time_array, check_choice, fmt_t, unit_seconds

FRAMES = ref.FRAMES
UNITS = ("rad", "deg")
_QUAT = parse_spec("quat")
_converters: dict = {}


def get_converter(device=None, precision: str = "auto", converter=None) -> Converter:
    """``converter``, else one Converter per (device, precision) for the process."""
    if converter is not None:
        return converter
    backend = Backend.of(device, precision)
    if backend.key not in _converters:
        _converters[backend.key] = Converter(backend)
    return _converters[backend.key]


def unit_factor(unit: str) -> float:
    check_choice(unit, UNITS, "unit")
    return 180.0 / math.pi if unit == "deg" else 1.0


def time_scale(times, time_unit: str, where: str = ""):
    """(times as int64 or float64, seconds per unit): datetime64 in its own unit."""
    t, dt_type = as_time_array(times, f"{where}times")
    if dt_type is not None:
        unit, count = np.datetime_data(dt_type)
        return t, float(np.timedelta64(count, unit) / np.timedelta64(1, "s"))
    return t, float(unit_seconds(time_unit))


def row_steps(t: np.ndarray, scale: float, first_row: int = 0, where: str = "") -> np.ndarray:
    """(n,) float64 steps in seconds, dt[i] = t[i+1] - t[i] (exact integer differences for
    integer times; the last is 0); a step that is not positive between two finite times
    is an error naming the row (1-based, counted from ``first_row``)."""
    n = t.shape[0]
    if t.dtype.kind == "i":
        d = np.diff(t).astype(np.float64)
    else:
        d = np.diff(t)
    with np.errstate(invalid="ignore"):
        bad = np.isfinite(d) & (d <= 0)
    if bad.any():
        j = int(np.flatnonzero(bad)[0]) + 1
        raise TimeError(
            f"{where}times: row {first_row + j + 1} has time {fmt_t(t[j])}, not after the row before "
            f"({fmt_t(t[j - 1])}); rates need strictly increasing times (sort the track first)", j)
    dt = np.zeros(n, dtype=np.float64)
    dt[: n - 1] = d * scale
    return dt


def to_quats(rotations, spec: Spec, conv: Converter, where: str = ""):
    """(valid mask, (n, 4) unit quaternions in the converter's dtype, NaN where invalid)."""
    if hasattr(rotations, "as_quat") and not isinstance(rotations, np.ndarray):
        rotations = rotations.as_quat(scalar_first=True)
        spec = _QUAT
    vals = rotation_rows(rotations, spec, where)
    res = conv.convert_array(vals, spec, _QUAT)
    q = np.asarray(res.values)
    return ~res.invalid, q


def derive(q: np.ndarray, valid: np.ndarray, dt: np.ndarray, order: int, frame: str,
           max_gap: float | None, conv: Converter) -> np.ndarray:
    """(n, 3) rates of unit quaternions ``q`` (conv dtype) with steps ``dt`` (seconds)."""
    n = q.shape[0]
    if n == 0:
        return np.empty((0, 3), dtype=conv.dtype)
    conn = ref.connected_steps(dt[: n - 1], valid, max_gap)
    left, right = ref.run_reach(conn, n)
    lo, hi = ref.windows(left, right, order)
    got = conv.on_device(lambda ctx: engine_rates().derive_cl(ctx, q, dt, lo, hi, order, frame))
    if got is not None:
        return got
    with np.errstate(invalid="ignore"):
        return ref.differentiate(q.astype(conv.dtype, copy=False), dt.astype(conv.dtype), lo, hi, order, frame)


def check_options(order: int, frame: str, max_gap):
    if order not in (1, 2):
        raise ValueError("order must be 1 (velocity) or 2 (acceleration)")
    check_choice(frame, FRAMES, "frame")
    if max_gap is not None and not float(max_gap) > 0:
        raise RotcliUsageError(f"--max-gap {max_gap!r}: must be a positive time", option="--max-gap")


class RateStream:
    """Angular velocity (``order=1``) or acceleration (``order=2``) of a stream of chunks.

    ``push(times, rotations)`` returns the rates of the rows whose whole stencil has
    arrived (all but the last 3 so far); ``finish()`` returns the rest.  Joined, they are
    byte-identical to one call on the whole track, whatever the chunk sizes.

    Parameters
    ----------
    order : {1, 2}
        Velocity or acceleration.
    frame, unit, spec, max_gap, time_unit, device, precision, converter
        As in :func:`rotcli.angular_velocity`; ``time_unit`` is the unit of the times pushed.
    where : str, optional
        A prefix for error messages (a file or group name).

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> from rotcli.rates import RateStream
    >>> t = np.arange(10) * 0.1
    >>> q = np.stack([np.cos(t / 2), np.sin(t / 2), 0 * t, 0 * t], axis=1)   # 1 rad/s about x
    >>> s = RateStream(device="numpy")
    >>> w = np.concatenate([s.push(t[:4], q[:4]), s.push(t[4:], q[4:]), s.finish()])
    >>> bool(np.allclose(w, [1.0, 0.0, 0.0], rtol=0, atol=1e-12))
    True
    """

    def __init__(self, order: int = 1, frame: str = "body", unit: str = "rad", spec="quat",
                 max_gap=None, time_unit: str = "s", device=None, precision: str = "auto",
                 converter=None, where: str = ""):
        check_options(order, frame, max_gap)
        self.order, self.frame, self.where = order, frame, where
        self.factor = unit_factor(unit)
        self.spec = spec if isinstance(spec, Spec) else parse_spec(spec, "spec")
        self.time_unit = time_unit
        self.conv = get_converter(device, precision, converter)
        self.max_gap = None if max_gap is None else float(max_gap)
        self._t = self._q = self._valid = None
        self._done = 0  # rows of the carry already returned
        self._first_row = 0  # row number (0-based) of the carry's first row
        self._scale = None

    def push(self, times, rotations) -> np.ndarray:
        return self._step(times, rotations, final=False)

    def push_unit(self, times, quats, valid) -> np.ndarray:
        """As :meth:`push`, for (n, 4) unit quaternions (wxyz, the converter's dtype) already
        converted, with their ``valid`` mask (the file-level rate columns)."""
        return self._step(times, (quats, valid), final=False)

    def finish(self) -> np.ndarray:
        return self._step(None, None, final=True)

    def _step(self, times, rotations, final: bool) -> np.ndarray:
        if times is not None:
            t, scale = time_scale(times, self.time_unit, self.where)
            if isinstance(rotations, tuple):
                q, valid = rotations
            else:
                valid, q = to_quats(rotations, self.spec, self.conv, self.where)
            if t.shape[0] != q.shape[0]:
                raise RotcliUsageError(f"{self.where}times has {t.shape[0]} values but rotations has {q.shape[0]} rows")
            self._scale = scale
            if t.dtype.kind == "f":
                valid = valid & np.isfinite(t)
            if self._t is not None:
                if self._t.dtype != t.dtype:
                    t = t.astype(np.float64)
                    self._t = self._t.astype(np.float64)
                t = np.concatenate([self._t, t])
                q = np.concatenate([self._q, q])
                valid = np.concatenate([self._valid, valid])
        elif self._t is None:
            return np.empty((0, 3), dtype=self.conv.dtype)
        else:
            t, q, valid = self._t, self._q, self._valid
        n = t.shape[0]
        end = n if final else max(self._done, n - ref.REACH)
        if end <= self._done and not final:
            self._t, self._q, self._valid = t, q, valid
            return np.empty((0, 3), dtype=self.conv.dtype)
        dt = row_steps(t, self._scale, self._first_row, self.where)
        gap = None if self.max_gap is None else self.max_gap * self._scale
        out = derive(q, valid, dt, self.order, self.frame, gap, self.conv)[self._done:end]
        keep = max(0, end - ref.REACH)
        self._t, self._q, self._valid = t[keep:], q[keep:], valid[keep:]
        self._first_row += keep
        self._done = end - keep
        return out * self.factor if self.factor != 1.0 else out


def engine_rates():
    """rotcli.engine.rates, imported on the device path only (kernels/rates.cl's calls)."""
    from ..engine import rates

    return rates
