"""The one table from a job's field (rotcli.ConvertJob, rotcli.ResampleJob: the library's
words) to the command-line option that sets it.

A job's checks raise :class:`rotcli.errors.RotcliUsageError` with the ``field`` they are about
(rotcli.errors.about); at the CLI's boundary :func:`option_of` names its option.  The
messages people see are the library's, unchanged; tests/test_fields.py checks that each
field here is a field of the jobs and an option of the commands, and that the jobs' errors
name the option this table gives.
"""

from __future__ import annotations

OPTION = {
    # RotationOptions (both verbs)
    "from_spec": "--from",
    "to_spec": "--to",
    "columns": "--columns",
    "out_columns": "--out-columns",
    "device": "--device",
    "precision": "--precision",
    "axes": "--axes",
    "pre": "--pre",
    "post": "--post",
    "invert": "--invert",
    "relative_to": "--relative-to",
    "drop_reference": "--drop-reference",
    "unwrap": "--unwrap",
    "position": "--position",
    "times_output": "--times-output",
    "quiet": "--quiet",
    "angvel": "--angvel",
    "angacc": "--angacc",
    # ConvertJob
    "keep_input": "--keep-input",
    "sign": "--sign",
    "strict": "--strict",
    # both
    "time": "--time",
    "time_unit": "--time-unit",
    "by": "--by",
    "max_gap": "--max-gap",
    # ResampleJob
    "rate": "--rate",
    "step": "--step",
    "times": "--times",
    "method": "--method",
    "start": "--start",
    "end": "--end",
    "extrapolate": "--extrapolate",
    "max_samples": "--max-samples",
    "angle_units": "--angle-unit",
    "sort": "--sort",
    "dedupe": "--dedupe",
}


def option_of(exc) -> str | None:
    """The option a usage error is about: the one it names, else its job field's (OPTION)."""
    option = getattr(exc, "option", None)
    if option is None and getattr(exc, "field", None) is not None:
        option = OPTION.get(exc.field)
    return option
