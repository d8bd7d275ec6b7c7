"""The field -> option table (issue 23): a job's checks raise usage errors carrying the job's
field; rotcli/cli/fields.py is the one table that names its option, and the messages people
see stay the library's."""

from __future__ import annotations

import dataclasses

import pytest

import rotcli
from rotcli.cli.fields import OPTION, option_of
from rotcli.cli.main import cli
from rotcli.errors import RotcliUsageError, about

from clirun import SAMPLE_CSV, run

JOB_FIELDS = {f.name for job in (rotcli.ConvertJob, rotcli.ResampleJob) for f in dataclasses.fields(job) if f.init}


def _options(name):
    return {o for p in cli.get_command(None, name).params for o in p.opts}


def test_every_field_is_a_job_field_and_a_command_option():
    assert set(OPTION) <= JOB_FIELDS, set(OPTION) - JOB_FIELDS
    options = _options("convert") | _options("resample")
    assert set(OPTION.values()) <= options, set(OPTION.values()) - options


@pytest.mark.parametrize("make, field", [
    (lambda: rotcli.ConvertJob(columns=["a,b,c,d"]), "from_spec"),
    (lambda: rotcli.ConvertJob(to_spec="quat:abcd"), "to_spec"),
    (lambda: rotcli.ConvertJob(columns=["a,,c,d"], from_spec="quat"), "columns"),
    (lambda: rotcli.ConvertJob(drop_reference=True), "drop_reference"),
    (lambda: rotcli.ConvertJob(by="k"), "by"),
    (lambda: rotcli.ConvertJob(max_gap=1.0), "max_gap"),
    (lambda: rotcli.ResampleJob(rate=10, step=0.1), "rate"),
    (lambda: rotcli.ResampleJob(step=-1), "step"),
    (lambda: rotcli.ResampleJob(rate=10, max_gap="x"), "max_gap"),
    (lambda: rotcli.ResampleJob(rate=10, angle_units=["x=deg2"]), "angle_units"),
])
def test_job_errors_carry_their_field(make, field):
    """Planted bug: the -c/--columns-needs---from error raised without its field fails the
    first case (option_of then has nothing to go on where the option is not named)."""
    with pytest.raises(RotcliUsageError) as err:
        make()
    assert err.value.field == field
    assert err.value.option in (None, OPTION[field])  # where the library names it, the same option
    assert option_of(err.value) == OPTION[field]


def test_about_keeps_a_field_already_named():
    with pytest.raises(RotcliUsageError) as err:
        with about("outer"):
            with about("inner"):
                raise RotcliUsageError("x")
    assert err.value.field == "inner"


def test_messages_people_see_are_unchanged():
    res = run(["resample", SAMPLE_CSV, "--rate", "10", "--step", "0.1"])
    assert res.code == 2
    assert res.error_lines == ["Error: give the output times with exactly one of --rate HZ, --step DT or "
                               "--times FILE[:COL] (got --rate and --step)"]
    res = run(["convert", SAMPLE_CSV, "--to", "quat", "--drop-reference"])
    assert res.code == 2 and res.error_lines == ["Error: --drop-reference needs --relative-to"]


def test_each_rule_is_written_once():
    """The option rules of issue 23 live in one function each (io/columns.py check_out_columns
    and check_out_names, conversion/relative.py check_relative, timebase.check_time_base).
    Planted bug: resample_table raising its own '--drop-reference needs --relative-to' again
    fails this."""
    import os
    import re

    root = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "rotcli")
    rules = {r"out-columns was given": "io/columns.py", r"needs --relative-to": "conversion/relative.py",
             r"columns\{shown\}": "io/columns.py", r"give (the output times with )?exactly one of": "timebase.py"}
    where: dict = {}
    for dirpath, _, files in os.walk(root):
        for f in files:
            if f.endswith(".py"):
                rel = os.path.relpath(os.path.join(dirpath, f), root).replace(os.sep, "/")
                code = "\n".join(ln for ln in open(os.path.join(dirpath, f), encoding="utf-8").read().splitlines()
                                 if re.search(r"RotcliUsageError\(|^\s*f?\"", ln))
                for rule in rules:
                    if re.search(rule, code):
                        where.setdefault(rule, set()).add(rel)
    assert where == {rule: {home} for rule, home in rules.items()}
