"""``rotcli compare``: how far EST is from its reference REF (docs/compare.md)."""

from __future__ import annotations

import json

import click

from .io_options import input_options, read_options_from, write_options_from
from .options import CONTEXT_SETTINGS, SPEC, apply_options, debug_option, engine_options, note

_UNITS = click.Choice(["s", "ms", "us", "ns"])


def _side_options(f):
    """--ref-X / --est-X: per-side columns, spec, time, unit, positions and skipped lines."""
    for side in ("est", "ref"):
        up = side.upper()
        opts = [
            click.option(f"--{side}-columns", f"{side}_columns", multiple=True, metavar="A,B,C,...",
                         help=f"{up}'s columns of one rotation group, in --{side}-from order; repeat per group."),
            click.option(f"--{side}-from", f"{side}_from", type=SPEC, default=None,
                         help=f"{up}'s representation (default: --from, else found from the names)."),
            click.option(f"--{side}-time", f"{side}_time", default=None, metavar="COL",
                         help=f"{up}'s time column (default: --time, else found)."),
            click.option(f"--{side}-time-unit", f"{side}_time_unit", type=_UNITS, default=None,
                         help=f"Unit of {up}'s times (default: --time-unit, else its format's, name's or values')."),
            click.option(f"--{side}-position", f"{side}_position", default=None, metavar="X,Y,Z",
                         help=f"{up}'s position columns (TUM, KITTI and EuRoC have their own)."),
            click.option(f"--{side}-skip-rows", f"{side}_skip_rows", type=click.IntRange(min=0), default=None,
                         metavar="N", help=f"Lines skipped at the top of {up} (default: --skip-rows)."),
        ]
        f = apply_options(f, opts)
    return f


def _output_options(f):
    """-o (the per-row table), --output-format, --float-format, --overwrite."""
    opts = [
        click.option("-o", "--output", metavar="ERRORS", default=None,
                     help="Write the per-row table (REF's time, the error columns) to ERRORS ('-': stdout, "
                     "the statistics then go to stderr). Format from its extension."),
        click.option("--output-format", type=click.Choice(["csv", "tsv", "txt", "parquet"], case_sensitive=False),
                     default=None, help="Format of ERRORS (default: from its extension; stdout: csv)."),
        click.option("--float-format", metavar="FMT", default=None,
                     help="printf-style format for ERRORS' floats (default: the shortest exact text)."),
        click.option("--overwrite", is_flag=True, help="Replace ERRORS and the --plot FILE if they exist."),
    ]
    return apply_options(f, opts)


@click.command("compare", context_settings=CONTEXT_SETTINGS)
@click.argument("ref", metavar="REF")
@click.argument("est", metavar="EST")
@_output_options
@click.option("--json", "as_json", is_flag=True, help="The statistics as JSON instead of the table.")
@click.option("--plot", "plot", metavar="FILE", default=None,
              help="Draw the errors over time and their distribution to FILE (.png, .svg, .pdf).")
@click.option("--keep-est", is_flag=True, help="-o: add EST's interpolated (aligned) quaternion, est_qw..est_qz.")
@click.option("--from", "from_spec", type=SPEC, default=None, help="Both sides' representation (default: found).")
@click.option("-c", "--columns", "columns", multiple=True, metavar="A,B,C,...",
              help="Both sides' columns of one rotation group, in --from order; repeat per group.")
@click.option("--time", "time_col", default=None, metavar="COL", help="Both sides' time column (default: found).")
@click.option("--time-unit", type=_UNITS, default=None, help="Both sides' time unit (default: per file).")
@_side_options
@click.option("--max-dt", default=None, metavar="SEC",
              help="Use a REF time only between EST keys at most SEC apart (default: 1.5x EST's median step).")
@click.option("--time-offset", default="0", metavar="SEC", help="Seconds added to EST's times.")
@click.option("--estimate-offset", is_flag=True,
              help="Find the shift of EST's times that best aligns the angular speeds, report it and use it.")
@click.option("--offset-range", default="1", metavar="SEC", show_default=True,
              help="--estimate-offset searches --time-offset +- SEC.")
@click.option("--error-frame", type=click.Choice(["body", "world"]), default="body", show_default=True,
              help="The error rotation: REF^-1 . EST (body) or EST . REF^-1 (world).")
@click.option("--axes-error", default=None, metavar="SEQ",
              help="Also the error rotation's Euler angles in SEQ (ZYX: yaw, pitch, roll errors).")
@click.option("--unit", type=click.Choice(["deg", "rad"]), default="deg", show_default=True,
              help="Unit of every angle reported.")
@click.option("--delta", default=None, metavar="1s|10f",
              help="Relative errors over a delta in seconds (1s, matched by time) or samples (10f).")
@click.option("--all-pairs/--consecutive-pairs", "all_pairs", default=True, show_default=True,
              help="--delta: a pair from every row (default), or evo's consecutive, non-overlapping pairs.")
@click.option("--align", type=click.Choice(["none", "world", "body", "both", "yaw"]), default="none",
              show_default=True, help="Constant rotations solved first: REF ~ A.EST (world), EST.B (body), "
              "A.EST.B (both), A about --up (yaw); printed as --pre/--post options.")
@click.option("--up", type=click.Choice(["x", "y", "z"]), default="z", show_default=True,
              help="--align yaw: the up axis.")
@click.option("--align-window", default=None, metavar="START:END",
              help="Solve the alignments on REF times in START:END only (REF's unit; either may be empty).")
@click.option("--align-positions", type=click.Choice(["none", "se3", "sim3"]), default="none", show_default=True,
              help="Umeyama alignment of EST's positions before the translation errors (sim3: with scale).")
@engine_options
@input_options
@click.option("-q", "--quiet", is_flag=True, help="No notes on stderr (warnings and errors still show).")
@debug_option
def compare(ref, est, as_json, plot, keep_est, quiet, **kw):
    """How far the rotation track EST is from its reference REF.

    EST is slerped at REF's times (each file in its own time unit), optionally aligned, and
    the per-row and relative errors are summarised (rmse, mean, median, std, min, max, p95,
    count) on stdout (stderr when -o - takes stdout).  REF/EST may be FILE:FORMAT
    (gt.txt:tum).  Read options (--input-format, --skip-rows, ...) apply to both sides;
    --ref-X/--est-X set one side.

    \b
    Examples:
      rotcli compare gt.txt:tum est.txt:tum --align-positions se3 --delta 1s
      rotcli compare mocap.csv imu.csv --estimate-offset --align both --axes-error ZYX
      rotcli compare ref.csv est.csv --align world -o errors.csv --keep-est --plot errors.png
      rotcli compare gt.csv est.csv --delta 10f --consecutive-pairs --json
    """
    import dataclasses

    from ..comparison.files import CompareJob, compare_files
    from ..comparison.reading import SideOptions
    from ..comparison.report import json_dict, table_text

    read = read_options_from(kw)

    def side(name):
        skip = kw[f"{name}_skip_rows"]
        return SideOptions(read=read if skip is None else dataclasses.replace(read, skip_rows=skip),
                           columns=kw[f"{name}_columns"] or kw["columns"],
                           from_spec=kw[f"{name}_from"] or kw["from_spec"],
                           time=kw[f"{name}_time"] or kw["time_col"],
                           time_unit=kw[f"{name}_time_unit"] or kw["time_unit"], position=kw[f"{name}_position"])

    job = CompareJob(
        ref=side("ref"), est=side("est"), max_dt=kw["max_dt"], time_offset=kw["time_offset"],
        estimate_offset=kw["estimate_offset"], offset_range=kw["offset_range"], error_frame=kw["error_frame"],
        axes_error=kw["axes_error"], unit=kw["unit"], delta=kw["delta"],
        pairs="all" if kw["all_pairs"] else "consecutive", align=kw["align"], up=kw["up"],
        align_window=kw["align_window"], align_positions=kw["align_positions"], keep_est=keep_est,
        device=kw["device"], precision=kw["precision"], write=write_options_from(kw), quiet=quiet)
    output = kw.get("output")
    res = compare_files(ref, est, job, output=output, plot=plot, on_note=None if quiet else note)
    text = json.dumps(json_dict(res), indent=2) + "\n" if as_json else table_text(res)
    click.echo(text, nl=False, err=output == "-")
