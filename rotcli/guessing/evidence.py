"""What the rotation columns alone decide, without a gyro or a reference (docs/guess.md).

- 4 columns: whether the rows are unit quaternions; which column holds the largest mean
  square and which never changes sign (exporters that force w >= 0), both hints at the
  scalar; never the conjugate.
- 9 columns: whether the matrices are orthonormal with det +1; never row against column
  major (a transpose is a rotation too).
- 3 columns: degrees against radians from the ranges and the wrap steps (a jump of a turn);
  which column is the middle angle of an Euler sequence (it never wraps and stays within a
  quarter turn, Tait-Bryan, or within [0, pi], proper Euler); never the axes or the order.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

TURN = 2 * np.pi


@dataclass
class Evidence:
    findings: list = field(default_factory=list)
    cannot: list = field(default_factory=list)
    angle_unit: str | None = None  # 'deg' or 'rad' when the data decide it


def evidence(values: dict, columns) -> Evidence:
    cols = list(columns)
    a = np.stack([np.asarray(values[c], dtype=np.float64) for c in cols], axis=1)
    a = a[np.isfinite(a).all(axis=1)]
    ev = Evidence()
    if a.shape[0] == 0:
        ev.cannot.append("no row holds numbers in every rotation column")
        return ev
    {4: _quaternions, 9: _matrices, 3: _angles}.get(len(cols), lambda *_: None)(a, cols, ev)
    ev.cannot.append("with --gyro GX,GY,GZ (a gyro recorded beside it) or --ref FILE (the same motion in a known "
                     "convention) guess ranks every convention instead")
    return ev


def _quaternions(a, cols, ev: Evidence) -> None:
    with np.errstate(all="ignore"):  # scaled by each row's largest entry: 1e300 does not overflow
        big = np.abs(a).max(axis=1)
        scaled = np.linalg.norm(a / big[:, None], axis=1)
        norm = np.where(big > 0, big * scaled, 0.0)
        unit = a / (big * scaled)[:, None]  # as rotcli normalises them; rows of zeros drop out
    off = np.abs(norm - 1.0)
    fine = off < 1e-3
    if np.quantile(off, 0.99) < 1e-3:
        unit = unit[fine]  # the few rows that are not unit are not quaternions: they decide nothing
        rest = "" if fine.all() else (f"; {np.count_nonzero(~fine)} of {len(off)} rows are not (norms "
                                      f"{norm[~fine].min():.4g} to {norm[~fine].max():.4g})")
        ev.findings.append(f"unit quaternions: norms {norm[fine].min():.6g} to {norm[fine].max():.6g}{rest}")
    else:
        ev.findings.append(f"not unit quaternions: norms {norm.min():.4g} to {norm.max():.4g} "
                           "(rotcli normalises them; check that these columns are a quaternion)")
    unit = unit[np.isfinite(unit).all(axis=1)]
    if unit.shape[0] == 0:
        ev.cannot.append("scalar first or last: no row is a quaternion (every row is zero)")
        return
    ms = np.mean(unit * unit, axis=0)  # of the normalised rows: one wild row cannot decide it
    k = int(np.argmax(ms))
    ev.findings.append(f"largest mean square: {cols[k]!r} ({ms[k]:.3g}; "
                       + ", ".join(f"{c} {m:.3g}" for c, m in zip(cols, ms)) + ")")
    one_sign = [c for c, col in zip(cols, unit.T) if (col >= 0).all() or (col <= 0).all()]
    if len(one_sign) == 1:
        ev.findings.append(f"{one_sign[0]!r} never changes sign while the others do: the scalar of an exporter "
                           "that forces w >= 0, most likely")
    hint = {0: "quat:wxyz", 3: "quat:xyzw"}.get(k)
    ev.cannot.append("scalar first or last: the largest mean square is the scalar only while the rotations stay "
                     "within 90 degrees of the identity" + (f" (by that rule alone: --from {hint})" if hint else ""))
    ev.cannot.append("world-to-body against body-to-world (--invert): q and its conjugate are both unit "
                     "quaternions")


def _matrices(a, cols, ev: Evidence) -> None:
    m = a.reshape(-1, 3, 3)
    with np.errstate(all="ignore"):  # huge entries overflow: those rows are simply not rotations
        err = np.abs(m @ np.swapaxes(m, 1, 2) - np.eye(3)).max(axis=(1, 2))
        det = np.linalg.det(m)
    err = np.where(np.isfinite(err) & np.isfinite(det), err, np.inf)
    if np.quantile(err, 0.99) < 1e-3 and (det > 0).all():
        ev.findings.append(f"orthonormal matrices, det +1 (largest error of R R^T - I: {err.max():.3g})")
    else:
        bad = int(np.count_nonzero(~(err < 1e-3) | ~(det > 0)))
        ev.findings.append(f"{bad} of {m.shape[0]} rows are not rotation matrices (R R^T - I up to "
                           f"{err.max():.3g}, det {det.min():.3g} to {det.max():.3g})")
    ev.cannot.append("row- against column-major (matrix:row or matrix:col): the transpose of a rotation "
                     "matrix is a rotation too")


def _angles(a, cols, ev: Evidence) -> None:
    big = float(np.abs(a).max())
    with np.errstate(all="ignore"):  # -1e308 to 1e308 overflows: no step of a turn there
        steps = np.abs(np.diff(a, axis=0))
    wraps_deg = [(c, int(np.count_nonzero(np.abs(s - 360.0) < 36.0))) for c, s in zip(cols, steps.T)]
    wraps_rad = [(c, int(np.count_nonzero(np.abs(s - TURN) < 0.2 * np.pi))) for c, s in zip(cols, steps.T)]
    if any(n for _, n in wraps_deg) and big <= 360.5:
        ev.angle_unit = "deg"
        ev.findings.append("degrees: jumps of a turn (360) in " + _counted(wraps_deg))
    elif big > TURN * 1.01:
        ev.angle_unit = "deg"
        ev.findings.append(f"degrees: values up to {big:.4g} (radians of Euler angles or a rotation vector stay "
                           "within a turn unless unwrapped over more than one)")
    elif any(n for _, n in wraps_rad) and big <= np.pi * 1.01:
        ev.angle_unit = "rad"
        ev.findings.append("radians: jumps of a turn (2 pi) in " + _counted(wraps_rad))
    else:
        ev.cannot.append(f"degrees or radians: every value is within {big:.4g} (radians, or degrees of a motion "
                         "this small) and no column wraps")
    full = 360.0 if ev.angle_unit == "deg" else TURN
    wrapping = [c for c, n in (wraps_deg if ev.angle_unit == "deg" else wraps_rad) if n]
    if ev.angle_unit is not None and wrapping:
        still = [(i, c) for i, c in enumerate(cols) if c not in wrapping]
        quarter = [(i, c) for i, c in still if np.abs(a[:, i]).max() <= full / 4 * 1.001]
        half = [(i, c) for i, c in still if a[:, i].min() >= -1e-9 and a[:, i].max() <= full / 2 * 1.001]
        wraps = ", ".join(repr(c) for c in wrapping)
        if len(still) == 1 and quarter:
            i, c = quarter[0]
            ev.findings.append(f"{c!r} never wraps and stays within a quarter turn while {wraps} wrap: the middle "
                               f"angle of a Tait-Bryan sequence (xyz, ZYX, ...), column {i + 1} of {len(cols)}")
        elif len(still) == 1 and half:
            i, c = half[0]
            ev.findings.append(f"{c!r} never wraps and stays within [0, half a turn] while {wraps} wrap: the "
                               f"middle angle of a proper Euler sequence (zxz, YXY, ...), column {i + 1} of {len(cols)}")
        elif len(still) > 1:
            ev.cannot.append("which column is the middle angle: " + ", ".join(repr(c) for _, c in still)
                             + " never wrap")
    ev.cannot.append("which Euler sequence, intrinsic or extrinsic, or a rotation vector: every sequence "
                     "describes every rotation")


def _counted(pairs) -> str:
    return ", ".join(f"{c!r} ({n}x)" for c, n in pairs if n)
