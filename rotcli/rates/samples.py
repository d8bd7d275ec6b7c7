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


def row_steps(t: np.ndarray, scale: float, first_row: int = 0, where: str = "", out=None) -> np.ndarray:
    """(n,) float64 steps in seconds, dt[i] = t[i+1] - t[i] (exact integer differences for
    integer times; the last is 0); a step that is not positive between two finite times
    is an error naming the row (1-based, counted from ``first_row``).  ``out``: an (n,)
    float64 array to write them into (a stream's reused buffer)."""
    n = t.shape[0]
    dt = np.empty(n, dtype=np.float64) if out is None else out
    d = dt[: max(n - 1, 0)]
    # the integer difference is exact and rounded to float64 once, as np.diff(t).astype(float)
    np.subtract(t[1:], t[:-1], out=d)
    with np.errstate(invalid="ignore"):
        bad = np.isfinite(d) & (d <= 0)
    if bad.any():
        j = int(np.flatnonzero(bad)[0]) + 1
        raise TimeError(
            f"{where}times: row {first_row + j + 1} has time {fmt_t(t[j])}, not after the row before "
            f"({fmt_t(t[j - 1])}); rates need strictly increasing times (sort the track first)", j)
    np.multiply(d, scale, out=d)
    if n:
        dt[n - 1] = 0.0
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
           max_gap: float | None, conv: Converter, out=None) -> np.ndarray:
    """(n, 3) rates of unit quaternions ``q`` (conv dtype) with steps ``dt`` (seconds);
    ``out``: an (n, 3) array of the converter's dtype the device may write them into."""
    n = q.shape[0]
    if n == 0:
        return np.empty((0, 3), dtype=conv.dtype)
    conn = ref.connected_steps(dt[: n - 1], valid, max_gap)
    left, right = ref.run_reach(conn, n)
    lo, hi = ref.windows(left, right, order)
    got = conv.on_device(lambda ctx: engine_rates().derive_cl(ctx, q, dt, lo, hi, order, frame, out))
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
        self._win = _Window()  # the rows held (the carry) and the chunk after them
        self._done = 0  # rows of the carry already returned
        self._first_row = 0  # row number (0-based) of the carry's first row
        self._scale = None

    def push(self, times, rotations) -> np.ndarray:
        return self._step(times, rotations, final=False)

    def push_unit(self, times, quats, valid, view: bool = False) -> np.ndarray:
        """As :meth:`push`, for (n, 4) unit quaternions (wxyz, the converter's dtype) already
        converted, with their ``valid`` mask (the file-level rate columns).  ``view``: the
        rates as a view of the stream's buffer, good until its next call, unscaled (the
        caller applies :attr:`factor`)."""
        return self._step(times, (quats, valid), final=False, view=view)

    def finish(self, view: bool = False) -> np.ndarray:
        return self._step(None, None, final=True, view=view)

    def _step(self, times, rotations, final: bool, view: bool = False) -> np.ndarray:
        win = self._win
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
            t, q, valid = win.append(t, q, valid)
        elif win.n == 0 and win.t is None:
            return np.empty((0, 3), dtype=self.conv.dtype)
        else:
            t, q, valid = win.rows()
        n = t.shape[0]
        end = n if final else max(self._done, n - ref.REACH)
        if end <= self._done and not final:
            return np.empty((0, 3), dtype=self.conv.dtype)
        dt = row_steps(t, self._scale, self._first_row, self.where, out=win.steps(n))
        gap = None if self.max_gap is None else self.max_gap * self._scale
        out = derive(q, valid, dt, self.order, self.frame, gap, self.conv, out=win.rates(n, q.dtype))[self._done:end]
        if not view:  # the buffer is reused by the next call
            out = out * self.factor if self.factor != 1.0 else out.copy()
        keep = max(0, end - ref.REACH)
        win.drop(keep)
        self._first_row += keep
        self._done = end - keep
        return out


class _Window:
    """A stream's rows: the carry (the last rows of the chunks so far that a stencil still
    needs) at the front of reused arrays, each chunk appended after it, so that a chunk is
    not concatenated into new arrays, nor its steps and rates written into new ones (each
    new array of a megabyte or more is mapped and its pages zeroed by the kernel again:
    rotcli.conversion.scratch).  A view of them is good until the next chunk."""

    def __init__(self):
        self.t = self.q = self.v = self.dt = self.out = None
        self.n = 0  # rows held

    def append(self, t, q, valid):
        """Views (times, quats, valid) of the carry followed by the chunk's rows."""
        c, k = self.n, t.shape[0]
        if self.t is not None and self.t.dtype != t.dtype:
            # a chunk of other times (int64 ns, then floats with a blank cell): both as float64
            self.t = self.t[:c].astype(np.float64)
            t = t.astype(np.float64)
        if self.t is None or self.t.shape[0] < c + k or self.q.dtype != q.dtype:
            cap = c + k + 2 * ref.REACH  # the next chunk of the same size fits beside the carry
            t2, q2, v2 = np.empty(cap, dtype=t.dtype), np.empty((cap, 4), dtype=q.dtype), np.empty(cap, dtype=bool)
            if c:
                t2[:c], q2[:c], v2[:c] = self.t[:c], self.q[:c], self.v[:c]
            self.t, self.q, self.v = t2, q2, v2
        self.t[c: c + k] = t
        self.q[c: c + k] = q
        self.v[c: c + k] = valid
        self.n = c + k
        return self.rows()

    def rows(self):
        return self.t[: self.n], self.q[: self.n], self.v[: self.n]

    def steps(self, n):
        if self.dt is None or self.dt.shape[0] < n:
            self.dt = np.empty(max(n, self.t.shape[0]), dtype=np.float64)
        return self.dt[:n]

    def rates(self, n, dtype):
        if self.out is None or self.out.shape[0] < n or self.out.dtype != dtype:
            self.out = np.empty((max(n, self.t.shape[0]), 3), dtype=dtype)
        return self.out[:n]

    def drop(self, keep: int) -> None:
        """Forget the first ``keep`` rows: the rest move to the front (a few rows)."""
        rest = self.n - keep
        if keep and rest:
            self.t[:rest] = self.t[keep: self.n].copy()
            self.q[:rest] = self.q[keep: self.n].copy()
            self.v[:rest] = self.v[keep: self.n].copy()
        self.n = rest


def engine_rates():
    """rotcli.engine.rates, imported on the device path only (kernels/rates.cl's calls)."""
    from ..engine import rates

    return rates
