"""``rotcli info``: what a file holds -- columns, rotation groups, time base, data quality."""

from __future__ import annotations

import json
import math

import click

from .io_options import input_options, read_options_from

try:
    from .options import CONTEXT_SETTINGS
except ImportError:  # pragma: no cover
    CONTEXT_SETTINGS = {"help_option_names": ["-h", "--help"]}


@click.command("info", context_settings=CONTEXT_SETTINGS)
@click.argument("input", metavar="INPUT")
@click.option("--json", "as_json", is_flag=True, help="Print the report as JSON.")
@input_options
@click.option("--debug", is_flag=True, hidden=True, expose_value=False)
def info(input, as_json, **io_kwargs):
    """Describe INPUT: rows, columns and types, rotation groups, time base, data quality.

    Reports the rotation groups rotcli finds and their likely representation; for a time
    column the duration, median rate, jitter, gaps and non-increasing steps; per group the
    quaternion norm range or matrix orthogonality error, NaN and all-zero (invalid) rows and
    sign flips.

    \b
    Time columns: names with time/timestamp/stamp (%time, #timestamp, Time (Seconds),
    time_boot_ms, field.header.stamp), secs+nsecs and sec+nanosec pairs (exact int64 ns) and
    ISO-8601 text.  The unit comes from the name ([ns], _us, _ms, (Seconds)), else from the
    values (epoch magnitude, else the integer step); resample uses the same choice.
    Rotation names: see the README ("Files and pipelines").

    \b
    Examples:
      rotcli info track.csv
      rotcli info groundtruth.txt --json | jq .time
      rotcli info export.tsv --skip-rows 10 --delimiter tab
    """
    from ..io import open_table
    from ..io.inspect import inspect_table

    with open_table(input, read_options_from(io_kwargs)) as src:
        report = inspect_table(src)
        from ..skeleton.options import skeleton_report  # a BVH's joints (issue 28)

        skeleton = skeleton_report(src)
        if skeleton is not None:
            report["skeleton"] = skeleton
        report["warnings"] = list(getattr(src, "warnings", []))
    for w in report["warnings"]:
        click.echo(w, err=True)
    if as_json:
        click.echo(json.dumps(_jsonable(report), indent=2, allow_nan=False))
    else:
        click.echo(format_report(report))


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if hasattr(x, "item"):
        return _jsonable(x.item())
    return x


def _g(x, digits=6):
    return "-" if x is None else f"{x:.{digits}g}"


def format_report(r: dict) -> str:
    from ..io.inspect import GAP_STEPS, LONG_GAP_STEPS

    lines = []
    how = r["format"].upper()
    if r.get("delimiter"):
        how += f", {r['delimiter']}-separated"
    if r.get("exporter"):
        how += f", {r['exporter']} export"
    if r.get("data_line", 1) > 1:
        how += f", data from line {r['data_line']}"
    lines.append(f"{r['file']}: {how}")
    for n in r.get("notes", []):
        lines.append(f"  note: {n}")
    lines.append(f"rows: {r['rows']}")
    lines.append(f"columns ({len(r['columns'])}):")
    width = max((len(c["name"]) for c in r["columns"]), default=0)
    tw = max((len(c["type"]) for c in r["columns"]), default=0)
    for c in r["columns"]:
        also = f"  (header {c['header']!r}; --time takes either)" if c.get("header") else ""
        lines.append(f"  {c['name']:<{width}}  {c['type']:<{tw}}{also}".rstrip())
    t = r.get("time")
    if t:
        how = {"split": "seconds + nanoseconds, as exact int64 ns", "text": "ISO-8601 text, as int64 ns"}
        lines.append(f"time: column {t['column']!r} ({t['unit']}; "
                     f"{how.get(t.get('kind')) or t.get('unit_from', 'unit from the name')})")
        if t.get("other_time_columns"):
            lines.append(f"  other time-like columns: {', '.join(t['other_time_columns'])} (--time picks one)")
        if "duration_s" in t:
            lines.append(f"  duration {_g(t['duration_s'])} s, median rate {_g(t.get('median_rate_hz'))} Hz "
                         f"(step {_g(t.get('median_step_s'))} s)")
            lines.append(f"  jitter: std {_g(t.get('jitter_std_s'), 3)} s, max {_g(t.get('jitter_max_s'), 3)} s")
            gaps = t.get("gaps", 0)
            gap = f"; largest {_g(t['largest_gap_s'], 4)} s before row {t['largest_gap_row']}" if gaps else ""
            lines.append(f"  gaps (> {_g(GAP_STEPS)} steps): {gaps}{gap}; over {_g(LONG_GAP_STEPS)} steps "
                         f"(plot's bands, resample's warning): {t.get('long_gaps', 0)}")
            ni = t.get("non_increasing_steps", 0)
            first = f" (first at row {t['first_non_increasing_row']})" if ni else ""
            lines.append(f"  non-increasing steps: {ni}{first}")
    else:
        lines.append("time: no time column recognised")
    if r["groups"]:
        lines.append(f"rotation groups ({len(r['groups'])}):")
        for g in r["groups"]:
            lines.append(f"  {g['spec']}: {', '.join(g['columns'])}")
            lines.append("    " + _group_line(g))
    else:
        lines.append(f"rotation groups: none ({r.get('groups_error')})")
    for g in r.get("euler_candidates", []):
        lines.append(f"  Euler angles (sequence unknown): {', '.join(g['columns'])}")
        lines.append("    " + _group_line(g))
    others = [o for o in r.get("other_candidates", []) if not o.startswith("euler:?")]
    if others:
        lines.append("  also found: " + "; ".join(others))
    if r.get("skeleton"):
        from ..skeleton.options import format_skeleton

        lines += format_skeleton(r["skeleton"])
    for h in r.get("hints", []):
        lines.append(f"hint: {h}")
    return "\n".join(lines)


def _group_line(g: dict) -> str:
    bits = [f"NaN rows {g['nan_rows']}"]
    if "invalid_rows" in g:
        bits.append(f"invalid (all-zero) rows {g['invalid_rows']}")
    if g.get("non_numeric_cells"):
        bits.append(f"non-numeric cells {g['non_numeric_cells']}")
    if "norm_min" in g:
        bits.insert(0, f"norm {_g(g['norm_min'], 8)}..{_g(g['norm_max'], 8)}")
        bits.append(f"sign flips {g['sign_flips']}")
    if "orthogonality_error_max" in g:
        bits.insert(0, f"orthogonality error max {_g(g['orthogonality_error_max'], 3)}, det "
                       f"{_g(g['det_min'], 6)}..{_g(g['det_max'], 6)}")
    if "abs_max" in g:
        bits.insert(0, f"|angle| max {_g(g['abs_max'], 5)}")
        bits.append(f"wraps {g['wraps']}")
    return ", ".join(bits)
