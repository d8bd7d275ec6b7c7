"""guess's answer: the JSON-ready report (:func:`build_report`) and its short table
(:func:`format_text`), which ends with the exact options to use, or says that there are none."""

from __future__ import annotations

import shlex

import numpy as np

from ..comparison.sync import to_quat
from ..conversion.arrays import open_converter
from ..errors import RotcliError
from ..frames import AXES_PRESETS
from .against_ref import rank_ref
from .evidence import evidence
from .gyro import make_gyro
from .ranking import MAX_SHARE, MIN_MARGIN, rank_gyro

SHOWN = 8  # rows of the text table


def _track(main):
    """(seconds from the first rotation row, values at those rows) of the rows with a time and
    numbers in every rotation column; times must increase."""
    ok = np.isfinite(main.seconds)
    for c in main.columns:
        ok &= np.isfinite(main.values[c])
    idx = np.flatnonzero(ok)
    if idx.shape[0] < 3:
        raise RotcliError(f"{main.name}: {idx.shape[0]} rows with a time and every rotation column; guess needs 3")
    t = main.seconds[idx]
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.shape[0]:
        raise RotcliError(f"{main.name}: the times do not increase at data row {int(idx[bad[0] + 1]) + 1} "
                          "(of the rows with a rotation); sort the file first (rotcli resample --sort)")
    return t[0], t - t[0], {c: main.values[c][idx] for c in main.columns}


def build_report(main, ref, job, given, on_note=None) -> dict:
    origin, t, values = _track(main)
    presets = tuple(AXES_PRESETS) if job.axes_candidates else ()
    common = dict(given=given, axes_presets=presets, estimate_offset=job.estimate_offset,
                  offset_range=job.offset_range, max_rows=int(job.max_rows))
    if ref is not None:
        rvals = np.stack([ref.values[c] for c in ref.columns], axis=1)
        ok = np.isfinite(ref.seconds) & np.isfinite(rvals).all(axis=1)
        rq, _ = to_quat(rvals[ok], ref.spec, "--ref")
        ranking = rank_ref(t, values, main.columns, ref.seconds[ok] - origin, rq, **common)
        return _ranked(ranking, given, unit="rad", what=f"reference {ref.name} ({ref.spec} "
                       f"[{', '.join(ref.columns)}]), after world alignment")
    if job.gyro:
        gv = np.stack([main.values[c] for c in job.gyro], axis=1)
        gyro = make_gyro(main.seconds - origin, gv, main.name)

        conv = open_converter(job.device, job.precision, on_note, rows=t.shape[0])
        ranking = rank_gyro(t, values, main.columns, gyro, converter=conv, **common)
        return _ranked(ranking, given, unit=None, what=f"gyro {','.join(job.gyro)}")
    ev = evidence(values, main.columns)
    return {"decided": False, "mode": "data", "options": [], "frame": None, "gyro_unit": None, "bias": None,
            "offset_s": None, "residual": None, "margin": None, "candidates": [], "columns": list(main.columns),
            "findings": ev.findings, "cannot_decide": ev.cannot, "angle_unit": ev.angle_unit}


def _ranked(ranking, given, unit, what) -> dict:
    best = ranking.winner
    out = {
        "decided": bool(ranking.decided),
        "mode": ranking.mode,
        "options": list(best.options) if ranking.decided else [],
        "frame": best.frame if ranking.decided else None,
        "gyro_unit": best.unit if ranking.decided else None,
        "bias": [float(b) for b in best.bias] if ranking.decided and best.bias is not None else None,
        "offset_s": float(best.offset) if ranking.decided else None,
        "residual": _num(best.residual),
        "residual_unit": unit or best.unit,
        "margin": _num(ranking.margin),
        "scale": _num(best.scale) if best.scale is not None else None,
        "baseline": _num(ranking.baseline),
        "reason": ranking.reason,
        "rows": int(ranking.rows),
        "against": what,
        "tied": [e.as_dict() for e in ranking.tied] if not ranking.decided else [],
        "candidates": [e.as_dict() for e in ranking.entries],
    }
    if given is not None:  # the consistency check of one convention
        out["consistent"] = bool(ranking.baseline > 0 and best.residual <= MAX_SHARE * ranking.baseline)
    return out


def _num(x):
    return None if x is None or not np.isfinite(x) else float(x)


def _fmt(x, digits=4) -> str:
    return "-" if x is None else f"{x:.{digits}g}"


def format_text(report: dict, source: str = "") -> str:
    """The short table: the leading candidates, the decision, and last the options to use."""
    if report["mode"] == "data":
        lines = [f"guess: {source}: rotation columns {','.join(report['columns'])}, no --gyro or --ref: only what "
                 "the values decide"]
        lines += [f"  decided: {f}" for f in report["findings"]]
        lines += [f"  cannot decide: {c}" for c in report["cannot_decide"]]
        lines.append("options: undecided (give --gyro GX,GY,GZ or --ref FILE)")
        return "\n".join(lines)
    gyro = report["mode"] == "gyro"
    lines = [f"guess: {source}: against the {report['against']}, {report['rows']:,} rows; residuals in "
             + ("the gyro's units" if gyro else "rad")]
    head = f"  {'rank':>4}  " + (f"{'frame':<6}{'gyro':<7}" if gyro else "") + f"{'residual':>10}  {'x best':>7}  options"
    lines.append(head)
    best = report["candidates"][0]["residual"] or 0.0
    for i, c in enumerate(report["candidates"][:SHOWN], 1):
        unit = c.get("gyro_unit") if gyro else "rad"
        ratio = (c["residual"] / best) if best and c["residual"] is not None else float("inf")
        row = f"  {i:>4}  " + (f"{c['frame']:<6}{c['gyro_unit']:<7}" if gyro else "") + \
            f"{_fmt(c['residual']):>10}  {ratio:>7.3g}  {shlex.join(c['options'])}"
        if c["same_as"]:
            row += "  (same as " + "; ".join(shlex.join(s) for s in c["same_as"][:2]) + \
                (" ..." if len(c["same_as"]) > 2 else "") + ")"
        lines.append(row)
    if len(report["candidates"]) > SHOWN:
        lines.append(f"  ... {len(report['candidates']) - SHOWN} more (--json lists all)")
    if "consistent" in report:
        lines.append("consistency: " + ("the rotation and the " + ("gyro" if gyro else "reference")
                                        + (" belong together" if report["consistent"] else " do not belong together")
                                        + f" (residual {_fmt(report['residual'])} of {_fmt(report['baseline'])} "
                                        "explaining nothing)"))
    if report["decided"]:
        extra = ""
        if gyro:
            extra = (f"; gyro in the {report['frame']} frame, {report['gyro_unit']}, bias "
                     + ", ".join(_fmt(b, 3) for b in report["bias"]) + f" {report['gyro_unit']}, offset "
                     f"{report['offset_s']:.4g} s, scale {_fmt(report['scale'])}")
        lines.append(f"decided: {report['reason']} (at least {MIN_MARGIN} needed){extra}")
        lines.append("options: " + shlex.join(report["options"]))
    else:
        lines.append(f"undecided: {report['reason']}")
        tied = ["`" + shlex.join(e["options"]) + (f" ({e['frame']}, {e['gyro_unit']})" if gyro else "") + "`"
                for e in report["tied"][:6]]
        lines.append("options: undecided" + (("; tied: " + "; ".join(tied)) if tied else ""))
    return "\n".join(lines)
