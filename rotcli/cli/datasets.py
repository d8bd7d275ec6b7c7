"""Options for many inputs (--jobs, --scheduler, --fail-fast) and the switch to rotcli.datasets."""

from __future__ import annotations

import click

from .options import apply_options


def dataset_options(f):
    """--jobs, --scheduler, --fail-fast (used when INPUT... is several files, a folder or a glob)."""
    opts = [
        click.option("-j", "--jobs", type=click.IntRange(min=1), default=1, show_default=True, metavar="N",
                     help="Many inputs: convert N files at a time on N local worker processes "
                     "(spawned processes; ROTCLI_LOCAL_WORKERS=dask: a Dask LocalCluster)."),
        click.option("--scheduler", metavar="ADDRESS", default=None, envvar="ROTCLI_SCHEDULER",
                     help="Many inputs: run on an existing Dask cluster, e.g. tcp://10.0.0.5:8786 "
                     "(or $ROTCLI_SCHEDULER); the workers must see the same paths."),
        click.option("--fail-fast", is_flag=True,
                     help="Many inputs: stop at the first file that fails (default: write the others)."),
    ]
    return apply_options(f, opts)


def run_if_dataset(verb: str, inputs, kwargs: dict, job) -> bool:
    """Run the many-file form of ``verb`` with ``job`` and return True, unless this is one file
    into a file -o.

    Pops --jobs/--scheduler/--fail-fast from ``kwargs`` either way.
    """
    jobs = kwargs.pop("jobs", 1) or 1
    scheduler = kwargs.pop("scheduler", None)
    fail_fast = kwargs.pop("fail_fast", False)
    from ..datasets.inputs import is_dataset_call

    if not is_dataset_call(inputs, kwargs.get("output")):
        return False
    from ..datasets.driver import run_dataset

    params = dict(click.get_current_context().params)
    run_dataset(verb, params, job, jobs=jobs, scheduler=scheduler, fail_fast=fail_fast)
    return True
