"""Angular velocity and acceleration at array level (issue 24; docs/rates.md).

Two kinds of rates:

- of the samples themselves (``new_times=None``): central differences on the rotation
  group with weights for uneven steps (:mod:`rotcli.reference.rates`), on the
  converter's device;
- of rotcli's own slerp or squad curve at ``new_times``: the analytic derivative of the
  curve ``rotcli.resample`` draws (:mod:`rotcli.reference.interp_rates`; the ``curve``
  kernel of ``kernels/rates.cl`` on a device).
"""

from __future__ import annotations

import numpy as np

from ..errors import RotcliUsageError
from ..reference import interp_rates
from ..resampling.arrays import EXTRAPOLATE, METHODS, prepare_keys
from ..specs import Spec, parse_spec
from ..timebase import as_time_array, check_choice, order_track
from .samples import check_options, derive, engine_rates, get_converter, row_steps, time_scale, to_quats, unit_factor


def _rates(order, times, rotations, spec, frame, unit, max_gap, time_unit, new_times, method,
           extrapolate, sort, dedupe, track, device, precision, converter, where):
    check_options(order, frame, max_gap)
    factor = unit_factor(unit)
    src = spec if isinstance(spec, Spec) else parse_spec(spec, "spec")
    conv = get_converter(device, precision, converter)
    t, scale = time_scale(times, time_unit, where)
    if new_times is not None and track is not None:
        raise RotcliUsageError(f"{where}track and new_times together: give the rows of one track at a time")
    if new_times is not None:
        out = _curve_rates(order, t, scale, rotations, src, frame, max_gap, new_times, method,
                           extrapolate, sort, dedupe, conv, where)
    elif track is not None:
        labels = np.asarray(track)
        if labels.shape[0] != t.shape[0]:
            raise RotcliUsageError(f"{where}track has {labels.shape[0]} labels but times has {t.shape[0]}")
        valid, q = to_quats(rotations, src, conv, where)
        out = np.full((t.shape[0], 3), np.nan, dtype=conv.dtype)
        _, inverse = np.unique(labels, return_inverse=True)
        for k in range(int(inverse.max()) + 1 if inverse.size else 0):
            rows = np.flatnonzero(inverse == k)
            out[rows] = _sample_rates(order, t[rows], scale, q[rows], valid[rows], frame, max_gap, conv,
                                      f"{where}track {labels[rows[0]]!r}: ", rows)
    else:
        valid, q = to_quats(rotations, src, conv, where)
        out = _sample_rates(order, t, scale, q, valid, frame, max_gap, conv, where)
    return out * factor if factor != 1.0 else out


def _sample_rates(order, t, scale, q, valid, frame, max_gap, conv, where, rows=None):
    if t.shape[0] != q.shape[0]:
        raise RotcliUsageError(f"{where}times has {t.shape[0]} values but rotations has {q.shape[0]} rows")
    if t.dtype.kind == "f":
        valid = valid & np.isfinite(t)
    dt = row_steps(t, scale, 0, where)
    gap = None if max_gap is None else float(max_gap) * scale
    return derive(q, valid, dt, order, frame, gap, conv)


def _curve_rates(order, t, scale, rotations, src, frame, max_gap, new_times, method, extrapolate,
                 sort, dedupe, conv, where):
    check_choice(method, METHODS, "--method")
    check_choice(extrapolate, EXTRAPOLATE, "--extrapolate")
    if hasattr(rotations, "as_quat") and not isinstance(rotations, np.ndarray):
        rotations = rotations.as_quat(scalar_first=(src.layout == "wxyz"))
    vals = np.asarray(rotations, dtype=np.float64)
    if vals.ndim != 2 or vals.shape[1] != src.ncols:
        raise RotcliUsageError(
            f"{where}{src.text} has {src.ncols} columns: expected rotations of shape (n, {src.ncols}), got {vals.shape}")
    if t.shape[0] != vals.shape[0]:
        raise RotcliUsageError(f"{where}times has {t.shape[0]} values but rotations has {vals.shape[0]} rows")
    nt, _ = as_time_array(new_times, f"{where}new_times")
    order_rows = order_track(t, sort, dedupe, f"{where}times")
    if order_rows is not None:
        t, vals = t[order_rows], vals[order_rows]
    keys = prepare_keys(t, vals, nt, src, extrapolate, max_gap, conv, where)
    mode = "nan" if extrapolate == "nan" else "clamp"
    idx, tc, span, zero, bad = interp_rates.locate(keys.rel_keys, keys.rel_new, mode, keys.max_gap)
    seg = interp_rates.segment_rows(keys.rel_keys, keys.q, method)
    vel, acc = _curve_eval(seg, idx, tc, span, method, frame, conv)
    vel, acc = interp_rates.mask(vel, acc, zero, bad)
    return vel / scale if order == 1 else acc / (scale * scale)


def _curve_eval(seg, idx, tc, span, method, frame, conv):
    got = conv.on_device(lambda ctx: engine_rates().curve_cl(ctx, seg, idx, tc, span, method, frame))
    if got is not None:
        return got
    vel, acc = interp_rates.evaluate(seg[idx], tc, span, method, frame)
    return vel.astype(conv.dtype, copy=False), acc.astype(conv.dtype, copy=False)


_COMMON = """
    Parameters
    ----------
    times : (n,) array_like
        Sample times: numbers in ``time_unit`` (int64 nanoseconds stay exact) or datetime64.
        They must increase strictly (within each track).
    rotations : (n, k) array_like or scipy Rotation
        Rotations in ``spec`` (any rotcli spec string: 'quat', 'quat:xyzw', 'matrix',
        'euler:ZYX:deg', ...).  Rows that are not rotations (NaN, zero) give NaN rates and
        break the stencil like a gap.
    spec : str
        The representation of ``rotations`` (default 'quat', scalar first).
    frame : {'body', 'world'}
        'body': what a gyro strapped to the body measures (q' = 1/2 q (x) (0, w_b));
        'world': the same vector in the fixed frame, w_w = R w_b.
    unit : {'rad', 'deg'}
        rad/s (rad/s^2) or deg/s (deg/s^2).
    max_gap : float, optional
        Steps longer than this (in the units of ``times``) break the track: one-sided
        differences beside them, NaN inside them (``new_times``).
    time_unit : {'s', 'ms', 'us', 'ns'}
        Unit of ``times`` (rates are per second).
    new_times : array_like, optional
        If given, the analytic rate of rotcli's own ``method`` curve (what
        :func:`rotcli.resample` draws through the samples) at these times.
    method : {'squad', 'slerp'}
        The curve for ``new_times``.  slerp's rate is constant on each segment and jumps
        at keys (the value at a key is the next segment's); squad's is continuous.
    extrapolate : {'error', 'clamp', 'nan'}
        ``new_times`` outside the samples: an error, 0 (the end rotation is held), or NaN.
    sort, dedupe
        As in :func:`rotcli.resample`, for ``new_times``.
    track : (n,) array_like, optional
        Labels: each track (rows with one label, in their order) is differentiated alone.
    device, precision, converter
        As in :func:`rotcli.convert` (``device='numpy'`` for the NumPy reference).

    Returns
    -------
    ndarray, shape (n, 3) (or (m, 3) with ``new_times``)
"""


def angular_velocity(times, rotations, spec="quat", *, frame: str = "body", unit: str = "rad",
                     max_gap=None, time_unit: str = "s", new_times=None, method: str = "squad",
                     extrapolate: str = "error", sort: bool = False, dedupe=None, track=None,
                     device=None, precision: str = "auto", converter=None, where: str = ""):
    """Angular velocity of a rotation track.

    Without ``new_times``: central differences on the rotation group (the log map of
    the relative rotation to each neighbour) with second-order weights for uneven
    steps, one-sided at the ends, beside invalid rows and gaps; exact to rounding for a
    constant angular velocity, whatever the steps.
    {common}
    Examples
    --------
    >>> import numpy as np, rotcli
    >>> t = np.array([0.0, 0.1, 0.25, 0.3, 0.5])            # uneven steps
    >>> q = np.stack([np.cos(t), 0 * t, 0 * t, np.sin(t)], axis=1)   # 2 rad/s about z
    >>> w = rotcli.angular_velocity(t, q, device="numpy")
    >>> bool(np.allclose(w, [0.0, 0.0, 2.0], rtol=0, atol=1e-12))
    True
    >>> rotcli.angular_velocity(t, q, new_times=[0.2], method="slerp", device="numpy").round(12)
    array([[0., 0., 2.]])
    """
    return _rates(1, times, rotations, spec, frame, unit, max_gap, time_unit, new_times, method,
                  extrapolate, sort, dedupe, track, device, precision, converter, where)


def angular_acceleration(times, rotations, spec="quat", *, frame: str = "body", unit: str = "rad",
                         max_gap=None, time_unit: str = "s", new_times=None, method: str = "squad",
                         extrapolate: str = "error", sort: bool = False, dedupe=None, track=None,
                         device=None, precision: str = "auto", converter=None, where: str = ""):
    """Angular acceleration of a rotation track (rad/s^2; the same vector's derivative in
    either frame, since d/dt (R w_b) = R dw_b/dt).

    Without ``new_times``: the second derivative on the group, with 5-row windows (4 near
    run ends: second order on uneven steps) and 3-row runs at first order; shorter runs
    give NaN.  With ``new_times``: squad's analytic second derivative (slerp's is 0).
    {common}
    Examples
    --------
    >>> import numpy as np, rotcli
    >>> t = np.linspace(0.0, 1.0, 11)
    >>> q = np.stack([np.cos(t * t / 2), np.sin(t * t / 2), 0 * t, 0 * t], axis=1)  # angle t^2
    >>> a = rotcli.angular_acceleration(t, q, device="numpy")
    >>> bool(np.allclose(a[:, 0], 2.0, rtol=0, atol=1e-9))
    True
    """
    return _rates(2, times, rotations, spec, frame, unit, max_gap, time_unit, new_times, method,
                  extrapolate, sort, dedupe, track, device, precision, converter, where)


angular_velocity.__doc__ = angular_velocity.__doc__.replace("{common}", _COMMON)
angular_acceleration.__doc__ = angular_acceleration.__doc__.replace("{common}", _COMMON)
