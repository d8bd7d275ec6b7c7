"""Every candidate of a family against the gyro on all rows, in one kernel launch (up to
262,144 rows and 64 candidates; kernels/guess.cl through rotcli.engine.guess; docs/guess.md,
"Speed: the kernel").

The host prepares what is the same for every candidate: the family's columns, which rows
hold a rotation (the same for every candidate of a family), each row's rate window
(rotcli.reference.rates.windows, as rotcli.angular_velocity takes them) and each gyro
sample's track interval at the offset; the kernel converts, differentiates, interpolates
and sums per candidate; :func:`fits_from_sums` turns the sums into the
:class:`~rotcli.guessing.gyro.GyroFit` that :func:`rotcli.guessing.gyro.fit_candidate`
computes from the same samples in NumPy (its reference, kept for a machine without a device
through ``Converter.on_device``).  The 9-column family is converted once by the
conversion kernel (``matrix:row`` -> quaternion, with convert's polar factor); its two
candidates are that quaternion and its conjugate.
"""

from __future__ import annotations

import numpy as np

from ..engine.guess import fit_sums_cl
from ..frames import Frame
from ..reference import rates as ref_rates
from ..specs import parse_spec
from .gyro import FRAMES, UNITS, Gyro, GyroFit

_KIND = {"linear": 0, "euler": 1, "rotvec": 2}
_XYZW = np.array([[0, 0, 0, 1], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]], dtype=np.float64)  # (x,y,z,w) -> wxyz
_CONJ = np.diag([1.0, -1.0, -1.0, -1.0])


def _frame_matrix(cand) -> np.ndarray:
    f = Frame.build(axes=cand.axes, invert=cand.invert)
    return np.eye(4) if f is None else f.matrix


SCALES = (1.0, np.pi / 180.0)  # the kernel's two angle units (rad, deg)


def _descriptor(cand, columns) -> tuple[list, np.ndarray]:
    """(9 ints, the 4 x 4 map M) of kernels/guess.cl for one candidate of the family ``columns``."""
    spec = parse_spec(cand.spec)
    m = _frame_matrix(cand)
    idx = [columns.index(c) for c in cand.columns]
    if spec.kind == "quat":  # the candidate's columns in its order, then its layout
        return [_KIND["linear"], 0, 1, 2, 0, 0, 0, 0, 0], m @ (_XYZW if spec.layout == "xyzw" else np.eye(4)) @ \
            np.eye(4)[idx]
    if spec.kind == "matrix":  # the family's values: the quaternions of the row-major reading
        return [_KIND["linear"], 0, 1, 2, 0, 0, 0, 0, 0], m @ (_CONJ if spec.layout == "col" else np.eye(4))
    axes = spec.euler_axes if spec.kind == "euler" else (0, 1, 2)
    unit = SCALES.index(float(spec.angle_scale))
    return [_KIND[spec.kind], *idx, *axes, int(spec.extrinsic), unit], m


def family(values: dict, columns, cands, converter):
    """(values (n, k) float64, descriptors (C, 9) and maps (C, 16), valid rows) of the candidates
    ``cands`` of the family ``columns`` (9 columns: the quaternions of the row-major reading)."""
    vals = np.stack([np.asarray(values[c], dtype=np.float64) for c in columns], axis=1)
    if vals.shape[1] == 9:
        res = converter.convert_array(vals, "matrix:row", "quat")
        vals, valid = np.asarray(res.values, dtype=np.float64), ~np.asarray(res.invalid)
    elif vals.shape[1] == 4:  # rows as rotcli.comparison.sync.to_quat takes them, divided by their
        with np.errstate(all="ignore"):  # largest component (1e20 stays a rotation in single precision)
            nrm = np.sqrt(np.einsum("ij,ij->i", vals, vals))
            valid = np.isfinite(nrm) & (nrm > 0)
            vals = vals / np.where(valid, np.max(np.abs(vals), axis=1), 1.0)[:, None]
    else:
        valid = np.isfinite(vals).all(axis=1)
    vals = np.where(valid[:, None], vals, 0.0)
    desc = [_descriptor(c, tuple(columns)) for c in cands]
    return (vals, np.array([d[0] for d in desc], dtype=np.int32), np.array([d[1].reshape(16) for d in desc]),
            valid)


def windows(seconds: np.ndarray, valid: np.ndarray):
    """(dt, lo, hi): the steps and each row's velocity window, as rotcli.angular_velocity."""
    n = seconds.shape[0]
    dt = np.zeros(n)
    dt[: n - 1] = np.diff(seconds)
    left, right = ref_rates.run_reach(ref_rates.connected_steps(dt[: n - 1], valid), n)
    lo, hi = ref_rates.windows(left, right, 1)
    return dt, lo, hi


def gyro_map(t: np.ndarray, tau: np.ndarray):
    """(interval k, fraction h) of each time ``tau`` on the track times ``t``, as np.interp
    takes them (h = 0 where tau is t_k exactly, or the last time); k = -1 outside."""
    n = t.shape[0]
    k = np.searchsorted(t, tau, side="right") - 1
    outside = ~((k >= 0) & (tau <= t[-1]))
    k = np.clip(k, 0, n - 1)
    span = t[np.minimum(k + 1, n - 1)] - t[k]
    with np.errstate(invalid="ignore", divide="ignore"):
        h = np.where(span > 0, (tau - t[k]) / np.where(span > 0, span, 1.0), 0.0)
    h[tau == t[k]] = 0.0
    k[outside] = -1
    return k.astype(np.int32), h


def fits_from_sums(group: int, s: np.ndarray, offset: float) -> list[GyroFit]:
    """The four fits (frames x units) of one candidate from its kernel sums ``s`` (NSUM,),
    with the arithmetic of rotcli.guessing.gyro._fit."""
    n = float(s[0])
    out = []
    for fi, frame in enumerate(FRAMES):
        b = 4 + 13 * fi
        sw, sww, sgw = s[b: b + 3], s[b + 3], s[b + 4]
        for ui, (unit, k) in enumerate(UNITS):
            sr, srr = s[b + 5 + 4 * ui: b + 8 + 4 * ui], s[b + 8 + 4 * ui]
            if n < 3:
                out.append(GyroFit(group, frame, unit, np.inf, (np.nan,) * 3, float(offset), np.nan, int(n)))
                continue
            bias = sr / n
            res = float(np.sqrt(max(srr / n - float(bias @ bias), 0.0)))
            den = k * k * (sww - float(sw @ sw) / n)
            num = k * (sgw - float(s[1:4] @ sw) / n)
            scale = float(num / den) if den > 0 else np.nan
            out.append(GyroFit(group, frame, unit, res, tuple(float(v) for v in bias), float(offset), scale, int(n)))
    return out


def device_fits(converter, seconds, values: dict, columns, convs, groups, gyro: Gyro, offsets: dict):
    """The fits of the conventions ``groups`` (indices into ``convs``) at their ``offsets``, on
    every row, on the converter's device: one launch per distinct offset.  None without a
    device (the caller keeps NumPy's)."""
    if converter is None or converter.choice.is_numpy or not groups:
        return None

    vals, ci, cm, valid = family(values, columns, [convs[k][0][0] for k in groups], converter)
    dt, lo, hi = windows(seconds, valid)
    by_offset: dict = {}
    for i, k in enumerate(groups):
        by_offset.setdefault(float(offsets[k]), []).append(i)
    found: dict = {}
    for d, sel in by_offset.items():
        gk, gh = gyro_map(seconds, gyro.seconds + d)
        inside = gk >= 0
        gk, gh, gv = gk[inside], gh[inside], gyro.values[inside]
        sums = converter.on_device(lambda ctx, sel=sel, gk=gk, gh=gh, gv=gv: fit_sums_cl(
            ctx, vals, dt, lo, hi, gk, gh, gv, ci[sel], cm[sel], SCALES))
        if sums is None:
            return None
        for i, row in zip(sel, sums):
            found[groups[i]] = fits_from_sums(groups[i], row, d)
    return [f for k in groups for f in found[k]]
