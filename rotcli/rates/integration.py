"""Orientation from angular velocity samples (a gyro): ``rotcli.integrate`` (issue 24).

Each step's rotation vector (zoh, midpoint or magnus4: :mod:`rotcli.reference.rates`)
becomes the exact exponential of it, and the running product of those quaternions is a
prefix scan: in blocks with NumPy, or the work-efficient block scan of
``kernels/rates.cl`` on an OpenCL device.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ..errors import RotcliUsageError
from ..reference import rates as ref
from ..specs import parse_spec
from ..timebase import check_choice
from .samples import engine_rates, get_converter, row_steps, time_scale, unit_factor

METHODS = ref.METHODS
_QUAT = parse_spec("quat")


@dataclass(frozen=True)
class IntegrateInfo:
    """What :func:`integrate` could not integrate: ``held_steps`` (steps across a NaN
    sample, a non-finite time or a gap longer than ``max_gap``: the rotation was held)
    and ``nan_rows`` (rows whose own sample is NaN: NaN in the output)."""

    held_steps: int
    nan_rows: int


def _initial_quat(initial, initial_spec, conv):
    if initial is None:
        return np.array([1.0, 0.0, 0.0, 0.0])
    if hasattr(initial, "as_quat") and not isinstance(initial, np.ndarray):
        return np.asarray(initial.as_quat(scalar_first=True), dtype=np.float64).reshape(4)
    spec = parse_spec(initial_spec, "initial_spec")
    a = np.asarray(initial, dtype=np.float64).reshape(1, -1)
    if a.shape[1] != spec.ncols:
        raise RotcliUsageError(f"initial: {spec.text} has {spec.ncols} values, got {a.shape[1]}")
    res = conv.convert_array(a, spec, _QUAT)
    if res.n_invalid:
        raise RotcliUsageError(f"initial {a[0].tolist()}: not a rotation in {spec.text}")
    q = np.asarray(res.values[0], dtype=np.float64)
    return q / np.sqrt(q @ q)


def _samples(times, omega, bias, unit, time_unit):
    """(rad/s samples less the bias, valid rows, steps in seconds, seconds per time unit)."""
    t, scale = time_scale(times, time_unit)
    w = np.array(omega, dtype=np.float64)
    if w.ndim != 2 or w.shape[1] != 3 or w.shape[0] != t.shape[0]:
        raise RotcliUsageError(f"omega must have shape ({t.shape[0]}, 3) (one row per time), got {w.shape}")
    if bias is not None:
        b = np.asarray(bias, dtype=np.float64).reshape(-1)
        if b.shape != (3,):
            raise RotcliUsageError(f"bias must have 3 values (bx, by, bz), got {b.shape[0]}")
        w -= b
    w /= unit_factor(unit)
    valid = np.all(np.isfinite(w), axis=1)
    if t.dtype.kind == "f":
        valid &= np.isfinite(t)
    return w, valid, row_steps(t, scale), scale


def _scan(theta, q0, frame, conv):
    got = conv.on_device(lambda ctx: engine_rates().integrate_cl(ctx, theta, q0, frame))
    if got is not None:
        return got
    th = theta.astype(conv.dtype, copy=False)
    return ref.apply_initial(q0.astype(conv.dtype), ref.prefix_products(ref.increments(th), frame), frame)


def integrate(times, omega, *, frame: str = "body", unit: str = "rad", method: str = "midpoint",
              initial=None, initial_spec: str = "quat", bias=None, max_gap=None, to="quat",
              time_unit: str = "s", device=None, precision: str = "auto", converter=None,
              return_info: bool = False):
    """Orientation from angular velocity samples.

    Parameters
    ----------
    times : (n,) array_like
        Sample times in ``time_unit`` (strictly increasing; int64 nanoseconds stay exact).
    omega : (n, 3) array_like
        Angular velocity samples.
    frame : {'body', 'world'}
        'body': a gyro on the body, q' = 1/2 q (x) (0, w); 'world': w in the fixed frame,
        q' = 1/2 (0, w) (x) q.
    unit : {'rad', 'deg'}
        rad/s or deg/s.
    method : {'midpoint', 'zoh', 'magnus4'}
        'zoh': each sample held over the next step (first order); 'midpoint': the mean
        of a step's two samples (second order, the default); 'magnus4': fourth-order
        Magnus expansion on the cubic through the neighbouring samples.  Each step's
        increment is the exact exponential of its rotation vector.
    initial : array_like or scipy Rotation, optional
        The rotation at ``times[0]`` in ``initial_spec`` (default: identity).
    bias : (3,) array_like, optional
        A constant gyro bias, subtracted from every sample (in ``unit``).
    max_gap : float, optional
        Steps longer than this (units of ``times``) are held, like NaN samples.
    to : str
        Output spec (default 'quat', scalar first).
    device, precision, converter
        As in :func:`rotcli.convert`.
    return_info : bool
        Also return an :class:`IntegrateInfo` with the counts.

    Returns
    -------
    ndarray, shape (n, k)
        The orientation at every sample time, renormalised.  Steps across NaN samples or
        gaps hold the rotation (a warning gives the count) and rows whose sample is NaN
        are NaN, so nothing is invented silently.

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> t = np.array([0.0, 0.5, 0.7, 1.0])
    >>> w = np.tile([0.0, 0.0, np.pi], (4, 1))                  # half a turn a second about z
    >>> rotcli.integrate(t, w, device="numpy")[-1].round(12)      # cos(pi/2), sin(pi/2) z
    array([0., 0., 0., 1.])
    """
    check_choice(frame, ref.FRAMES, "frame")
    check_choice(method, METHODS, "method")
    conv = get_converter(device, precision, converter)
    w, valid, dt, scale = _samples(times, omega, bias, unit, time_unit)
    n = w.shape[0]
    gap = None if max_gap is None else float(max_gap) * scale
    if gap is not None and not gap > 0:
        raise RotcliUsageError(f"--max-gap {max_gap!r}: must be a positive time", option="--max-gap")
    q0 = _initial_quat(initial, initial_spec, conv)
    if n == 0:
        out = np.empty((0, 4), dtype=conv.dtype)
        info = IntegrateInfo(0, 0)
    else:
        conn = ref.connected_steps(dt[: n - 1], valid, gap)
        left, right = ref.run_reach(conn, n)
        theta = ref.step_vectors(w, dt, conn, method, frame, left, right)
        out = np.asarray(_scan(theta, q0, frame, conv))
        out[~valid] = np.nan
        info = IntegrateInfo(int(np.count_nonzero(~conn)), int(np.count_nonzero(~valid)))
        if info.held_steps:
            warnings.warn(f"integrate: {info.held_steps} step(s) held (NaN samples or gaps) and "
                          f"{info.nan_rows} row(s) without a sample set to NaN", RuntimeWarning, stacklevel=2)
    dst = parse_spec(to, "to")
    if not (dst.kind == "quat" and dst.layout == "wxyz"):
        out = conv.convert_array(out, _QUAT, dst).values
    return (out, info) if return_info else out
