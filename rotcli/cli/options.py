"""Click options shared by several commands (engine options and spec strings)."""

from __future__ import annotations

import click

CONTEXT_SETTINGS = {"help_option_names": ["-h", "--help"], "max_content_width": 100}


class SpecParam(click.ParamType):
    """A rotation spec string, checked when the command line is parsed."""

    name = "SPEC"

    def convert(self, value, param, ctx):
        from ..errors import RotcliUsageError
        from ..specs import Spec, parse_spec

        if isinstance(value, Spec):
            return value
        try:
            return parse_spec(value)
        except RotcliUsageError as exc:
            self.fail(str(exc), param, ctx)


SPEC = SpecParam()


def split_columns(values, option):
    """('a,b,c', 'd,e,f') -> [['a','b','c'], ['d','e','f']] for repeated -c options."""
    from ..errors import RotcliUsageError

    groups = []
    for v in values or ():
        cols = [c.strip() for c in v.split(",")]
        if any(c == "" for c in cols):
            raise RotcliUsageError(f"{option} {v!r}: empty column name in the list", option=option)
        groups.append(cols)
    return groups


def column_groups(columns, out_columns, from_spec):
    """(groups of -c, groups of --out-columns), checking that -c comes with --from."""
    from ..errors import RotcliUsageError

    col_groups = split_columns(columns, "--columns")
    out_groups = split_columns(out_columns, "--out-columns")
    if col_groups and from_spec is None:
        raise RotcliUsageError("-c/--columns needs --from to say what the columns hold", option="--from")
    return col_groups, out_groups


def device_named(device) -> bool:
    """Whether the user chose a device (--device or ROTCLI_DEVICE)."""
    import os

    return bool(str(device or "").strip() or os.environ.get("ROTCLI_DEVICE", "").strip())


def make_converter(device, precision, quiet: bool, rows: int | None = None):
    """A Converter whose notes (NumPy fallback, no fp64, kernel builds) go to stderr.

    ``rows``: the whole input's row count when it is known to be small; below
    small_job_rows(), with no device named, the NumPy reference does the work (OpenCL's
    import, context and program load cost more than the math: docs/benchmarks.md)."""
    from ..conversion.arrays import Converter, small_job_rows

    if rows is not None and rows < small_job_rows() and not device_named(device):
        device = "numpy"
    conv = Converter(device, precision)
    if not quiet:
        for line in conv.notes:
            note(line)
        conv.on_note = note  # a later fallback to NumPy (kernel build failure) says so
    return conv


def job_rows(src, batches):
    """(rows, batches): the whole input's row count where it is below small_job_rows()
    (else None), decided from the input alone, never from how it is chunked (issue 30:
    the first chunk of ``--chunk-rows 7`` looked like a big job, so the output's last
    digits depended on the chunk size).  Parquet: the row count in its metadata; text:
    chunks are read ahead until the threshold is reached or the input ends (at most
    small_job_rows() rows wait).  ``batches``: what to iterate instead of the ones given."""
    import itertools

    from ..conversion.arrays import small_job_rows

    limit = small_job_rows()
    known = getattr(src, "num_rows", None)
    if known is not None:
        return (known if known < limit else None), batches
    head, rows = [], 0
    for batch in batches:
        head.append(batch)
        rows += batch.num_rows
        if rows >= limit:
            return None, itertools.chain(head, batches)
    return rows, iter(head)


def engine_options(f):
    """--device, --precision."""
    f = click.option(
        "--precision",
        type=click.Choice(["auto", "double", "single"], case_sensitive=False),
        default="auto",
        show_default=True,
        help="Floating-point precision; auto = double where the device has fp64.",
    )(f)
    f = click.option(
        "--device",
        metavar="DEV",
        default=None,
        help="OpenCL device: P:D, cpu, gpu, part of its name, or numpy "
        "(default: $ROTCLI_DEVICE, else a GPU, else the CPU; see 'rotcli devices').",
    )(f)
    return f


def debug_option(f):
    return click.option("--debug", is_flag=True, hidden=True, expose_value=False)(f)


def note(msg: str) -> None:
    click.echo(msg, err=True)


def group_finder(src, col_groups, from_spec, candidates, tell: bool):
    """What finds the rotation groups of an open input: the groups of -c (with a warning
    where their names contradict --from), or discovery among ``candidates`` (said on
    stderr when ``tell``)."""
    from ..io import describe_groups, discover_groups, group_from_columns, name_conflict, resolve_names

    def find():
        if col_groups:
            given = [group_from_columns(resolve_names(src, g, "-c/--columns"), from_spec, src.columns, src.name)
                     for g in col_groups]
            for g in given:
                warn = name_conflict(g.columns, g.spec)
                if warn:
                    note(warn)
            return given
        found = discover_groups(candidates, from_spec, source_name=src.name)
        src.check_unique([c for g in found if not g.by_position for c in g.columns])
        if tell:
            note(describe_groups(found, src.name))
        return found

    return find


def note_renamed(src) -> None:
    """One note for each repeated column name the reader made unique."""
    for new_name, old_name in src.renamed.items():
        note(f"note: {src.name}: column name {old_name!r} appears more than once; "
             f"a later one is written as {new_name!r}")
