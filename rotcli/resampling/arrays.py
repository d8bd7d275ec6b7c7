"""Resample at array level: rotation keys at times -> rotations at new times (SPEC section 2).

Arrays::

    q2 = rotcli.resample(times, quats, new_times, method="squad")
    e2 = rotcli.resample(t, euler_deg, t2, from_="euler:ZYX:deg", to="quat", extrapolate="clamp")

Tables (pandas DataFrame or pyarrow Table, returned as the same kind)::

    df2 = rotcli.resample_table(df, time="t", rate=100.0, groups=[(["qw", "qx", "qy", "qz"], "quat")])

The math (slerp, and a squad that is C1 on uneven steps and never wraps) is documented in
:mod:`rotcli.reference.resample`; the OpenCL dispatch is :mod:`rotcli.engine.resample`.

Times
    Any real or integer numbers in one unit (seconds, nanoseconds, ...), or numpy
    datetime64.  Integer times (int64 nanoseconds for example) are never rounded through
    float64 seconds: offsets from the first key are taken in exact integer arithmetic and
    only then turned into float64 (exact up to 2**53 units, 104 days of nanoseconds).
    Input times must increase strictly; unsorted or duplicate times are an error naming
    the first offending row (1-based), unless ``sort=True`` / ``dedupe="first"|"last"``.
    NaN times are an error.  Rows whose rotation is NaN (or not a rotation) are not keys.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..conversion.arrays import Converter
from ..engine.backend import Backend
from ..errors import RotcliError, RotcliUsageError
from ..reference import resample as ref
from ..specs import Spec, parse_spec
from ..timebase import TimeError, as_time_array, check_choice, first_nan, fmt_t, order_track, relative

METHODS = ref.METHODS
EXTRAPOLATE = ref.EXTRAPOLATE


_converters: dict = {}


def rotation_rows(rotations, spec: Spec, where: str = "") -> np.ndarray:
    """``rotations`` as an (n, spec.ncols) float64 array (one row may be given flat), or the
    usage error that states the shape expected and received."""
    vals = np.asarray(rotations, dtype=np.float64)
    if vals.ndim == 1 and vals.shape[0] == spec.ncols:
        vals = vals[None, :]
    if vals.ndim != 2 or vals.shape[1] != spec.ncols:
        raise RotcliUsageError(
            f"{where}{spec.text} has {spec.ncols} columns: expected rotations of shape (n, {spec.ncols}), "
            f"got {vals.shape}")
    return vals


def _converter(device, precision, converter=None):
    """``converter``, else one Converter per :class:`rotcli.Backend` (``device``: a Backend, or
    as ``--device`` with ``precision``) for the process."""
    if converter is not None:
        return converter

    backend = Backend.of(device, precision)
    conv = _converters.get(backend.key)
    if conv is None:
        conv = Converter(backend)
        _converters[backend.key] = conv
    return conv


_QUAT = parse_spec("quat")


def _to_quat(values: np.ndarray, src: Spec, conv) -> tuple[np.ndarray, np.ndarray]:
    """(valid mask, float64 unit quaternions of the valid rows)."""
    if src.kind == "quat":
        q = np.asarray(values, dtype=np.float64)
        if src.layout == "xyzw":
            q = q[:, [3, 0, 1, 2]]
        n2 = np.einsum("ij,ij->i", q, q)
        with np.errstate(invalid="ignore", over="ignore"):
            odd = ~((n2 > 1e-300) & (n2 < 1e300))
            nrm = np.sqrt(n2)
            if np.any(odd):
                # |q|^2 overflows above ~1e154 and underflows below ~1e-154 (such keys had
                # been dropped as invalid, where `convert` takes them): the norm of those
                # rows from q / max|q_i| (zero and non-finite rows stay invalid)
                qo = q[odd]
                big = np.max(np.abs(qo), axis=1)
                ok = np.isfinite(big) & (big > 0)
                qs = qo[ok] / big[ok, None]
                nrm_o = np.full(len(qo), np.nan)
                nrm_o[ok] = big[ok] * np.sqrt(np.einsum("ij,ij->i", qs, qs))
                nrm[odd] = nrm_o
            valid = np.isfinite(nrm) & (nrm > 0)
        return valid, (q / nrm[:, None] if valid.all() else q[valid] / nrm[valid, None])
    res = conv.convert_array(np.asarray(values, dtype=np.float64), src, _QUAT)
    valid = ~res.invalid
    q = np.asarray(res.values[valid], dtype=np.float64)
    q /= np.sqrt(np.einsum("ij,ij->i", q, q))[:, None]
    return valid, q


def _from_quat(q: np.ndarray, dst: Spec, conv, frame=None, ref_quats=None) -> np.ndarray:
    if frame is not None or ref_quats is not None:
        # the frame (rotcli/frames) and a --relative-to product in the output conversion's pass
        return conv.convert_array(q, _QUAT, dst, frame=frame, ref_quats=ref_quats).values
    if dst.kind == "quat" and dst.layout == "wxyz":
        return np.ascontiguousarray(q, dtype=conv.dtype)
    if dst.kind == "quat":
        return np.ascontiguousarray(q[:, [1, 2, 3, 0]], dtype=conv.dtype)
    return conv.convert_array(q, _QUAT, dst).values


def _evaluate(rel_keys, q_keys, rel_new, method, extrapolate, max_gap, conv, is_sorted):
    """Aligned keys -> (m, 4) quaternions, on the converter's device."""
    mode = "nan" if extrapolate == "nan" else "clamp"

    def on(ctx):
        from ..engine.resample import prepare_track, resample_cl

        return resample_cl(ctx, prepare_track(ctx, rel_keys, q_keys, method, max_gap), rel_new, mode,
                           is_sorted=is_sorted)

    got = conv.on_device(on)
    if got is not None:
        return got
    out = ref.resample_quat(rel_keys, q_keys, rel_new, method, mode, max_gap)
    return out.astype(conv.dtype, copy=False)


def resample(
    times,
    rotations,
    new_times,
    method: str = "squad",
    from_="quat",
    to=None,
    extrapolate: str = "error",
    max_gap=None,
    device=None,
    precision: str = "auto",
    *,
    sort: bool = False,
    dedupe: str | None = None,
    converter=None,
    where: str = "",
    frame=None,
):
    """Rotations at ``new_times`` interpolated from keys (``times``, ``rotations``).

    Parameters
    ----------
    times, new_times : array_like, shape (n,) and (m,)
        Key times, and output times in any order (sorted is fastest), in one unit.
    rotations : array_like (n, k) or scipy Rotation
        The keys in the spec ``from_`` (any SPEC-1 spec).
    method : {'squad', 'slerp'}
        squad is C1 (the default).
    from_, to : str or Spec
        The keys' spec and the output's (default ``from_``).
    extrapolate : {'error', 'clamp', 'nan'}
        What output times outside [first key, last key] get: raise, the end key, NaN.
    max_gap : float, optional
        Output times strictly inside a longer gap between keys (units of ``times``) are NaN.
    device, precision, converter
        As ``--device`` / ``--precision`` (or ``device`` a :class:`rotcli.Backend`: the device and
        precision in one), or a :class:`rotcli.Converter` to reuse (and its device).
    sort, dedupe
        Accept unsorted / repeated input times (:func:`rotcli.timebase.order_track`).
    where : str
        A prefix for error messages (a file or group name).
    frame : rotcli.Frame, optional
        Applied to the result (it commutes with slerp and squad; docs/frames.md).

    Returns
    -------
    ndarray (m, k')
        In the spec ``to``, the converter's precision, the order of ``new_times``.

    Examples
    --------
    >>> import numpy as np, rotcli
    >>> q = rotcli.convert([[0.0, 0, 0], [90.0, 0, 0]], "euler:ZYX:deg", "quat")
    >>> out = rotcli.resample([0.0, 1.0], q, [0.25, 0.5], method="slerp", to="euler:ZYX:deg")
    >>> np.round(out, 6)
    array([[22.5,  0. ,  0. ],
           [45. ,  0. ,  0. ]])
    """
    check_choice(method, METHODS, "--method")
    check_choice(extrapolate, EXTRAPOLATE, "--extrapolate")
    src = parse_spec(from_, "--from")
    dst = parse_spec(to, "--to") if to is not None else src
    if hasattr(rotations, "as_quat") and not isinstance(rotations, np.ndarray) and src.kind == "quat":
        rotations = rotations.as_quat(scalar_first=(src.layout == "wxyz"))
    vals = rotation_rows(rotations, src, where)
    t, _ = as_time_array(times, f"{where}times")
    if t.shape[0] != vals.shape[0]:
        raise RotcliUsageError(
            f"{where}times has {t.shape[0]} values but rotations has {vals.shape[0]} rows"
        )
    scalar_out = np.ndim(new_times) == 0
    nt, _ = as_time_array(new_times, f"{where}new_times")
    order = order_track(t, sort, dedupe, f"{where}times")
    if order is not None:
        t, vals = t[order], vals[order]
    conv = _converter(device, precision, converter)
    out = _resample_sorted_track(t, vals, nt, src, dst, method, extrapolate, max_gap, conv, where,
                                 frame=frame)
    return out[0] if scalar_out else out


def _resample_sorted_track(t, vals, nt, src, dst, method, extrapolate, max_gap, conv, where,
                           what="new_times", frame=None, raw=False):
    """The work of :func:`resample` once input times increase strictly (``raw``: return
    the (m, 4) quaternions, before ``frame`` and the conversion to ``dst``)."""
    keys = prepare_keys(t, vals, nt, src, extrapolate, max_gap, conv, where, what)
    quats = _evaluate(keys.rel_keys, keys.q, keys.rel_new, method, extrapolate, keys.max_gap, conv,
                      keys.is_sorted)
    if raw:
        return quats
    return _from_quat(quats, dst, conv, frame)


@dataclass(frozen=True)
class Keys:
    """A track's keys as the interpolants see them (shared by resample and rotcli.rates)."""

    rel_keys: np.ndarray  # float64 key times, relative to the first key
    q: np.ndarray  # (n, 4) float64 unit quaternions, hemisphere-aligned
    rel_new: np.ndarray  # float64 output times, same origin
    max_gap: float | None
    is_sorted: bool


def prepare_keys(t, vals, nt, src, extrapolate, max_gap, conv, where="", what="new_times") -> Keys:
    """Keys (rows with a time and a valid rotation, at least 2), output times checked
    against ``extrapolate`` and ``max_gap``; ``t`` must increase strictly."""
    valid, q = _to_quat(vals, src, conv)
    n_keys = q.shape[0]
    if n_keys < 2:
        nan_note = f" ({vals.shape[0] - n_keys} row(s) have no valid rotation and are not keys)" if n_keys < vals.shape[0] else ""
        raise RotcliError(
            f"{where}resampling needs at least 2 keys (rows with a time and a valid rotation), "
            f"got {n_keys}{nan_note}"
        )
    tk = t[valid]
    kind = "i" if (tk.dtype.kind == "i" and nt.dtype.kind == "i") else "f"
    i = first_nan(nt)
    if i is not None:
        raise TimeError(f"{where}{what}: sample {i + 1} has time {nt[i]}; output times must be finite", i)
    rel_keys = relative(tk, tk[0], kind)
    rel_new = relative(nt, tk[0], kind)
    m = rel_new.shape[0]
    is_sorted = bool(m < 2 or np.all(rel_new[1:] >= rel_new[:-1]))
    if extrapolate == "error" and m:
        lo, hi = (rel_new[0], rel_new[-1]) if is_sorted else (rel_new.min(), rel_new.max())
        if lo < 0 or hi > rel_keys[-1]:
            bad = rel_new < 0 if lo < 0 else rel_new > rel_keys[-1]
            j = int(np.flatnonzero(bad)[0])
            raise TimeError(
                f"{where}{what}: sample {j + 1} at {fmt_t(nt[j])} is outside the input time range "
                f"[{fmt_t(tk[0])}, {fmt_t(tk[-1])}]; use --extrapolate clamp|nan "
                "or an output range inside the input",
                j,
            )
    gap = None
    if max_gap is not None:
        gap = float(max_gap)
        if not gap > 0:
            raise RotcliUsageError(f"--max-gap {max_gap!r}: must be a positive time", option="--max-gap")
    return Keys(rel_keys, ref.align_keys(q), rel_new, gap, is_sorted)
