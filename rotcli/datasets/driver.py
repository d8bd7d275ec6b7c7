"""Runs ``convert`` or ``resample`` over many files: plan, execute, report per file.

Called by the CLI when INPUT... is more than one file, a folder, a glob, or ``-o`` is a
folder.  Every failure is one ``Error: FILE: ...`` line as it happens; the other files are
still written; at the end a RotcliError lists the failed files (exit 1).  ``--fail-fast``
stops at the first failure.  A failed file leaves nothing behind: the single-file command
writes through a temporary file and a rename, and the temporary files a dying worker leaves
are removed here at the end.
"""

from __future__ import annotations

import os
import time

from ..errors import RotcliUsageError
from .common import Notes, check_existing, clean_temporaries, echo, execute, job_files, summary
from .inputs import expand_inputs, plan_outputs
from .jobs import file_job, run_file
from .progress import FilesProgress
from .runner import make_runner
from .shuffle_run import run_by

_VERB = {"convert": "converted", "resample": "resampled"}


def run_dataset(verb: str, params: dict, job, *, jobs: int, scheduler: str | None, fail_fast: bool) -> None:
    """``rotcli VERB INPUT... -o OUTDIR`` (see the module's docstring).

    ``verb``: 'convert' or 'resample'; ``params``: the command's parsed parameters (where the
    files go); ``job``: its ConvertJob or ResampleJob, which every file runs with.
    """
    output = params.get("output")
    if output in (None, "-"):
        raise RotcliUsageError(
            "several inputs (or a folder, or a glob) need -o OUTDIR, a folder for the output files",
            option="--output",
        )
    quiet = bool(params.get("quiet"))
    items = expand_inputs(params["inputs"], output)
    by = params.get("by") if verb == "resample" else None
    if by:
        return run_by(params, job, items, output, jobs=jobs, scheduler=scheduler, fail_fast=fail_fast)
    outs = plan_outputs(items, output, params.get("output_format"))
    check_existing(outs, bool(params.get("overwrite")), [it.path for it in items])
    # Checked once, here, before any job ran.  A job may run twice (Dask reruns the tasks of a
    # worker that died before its results arrived): a second run replaces its own first output.
    each = file_job(job, **job_files(params), overwrite=True)
    tasks = [
        {"verb": verb, "job": each, "input": os.path.abspath(it.path), "output": os.path.abspath(o),
         "label": it.path}
        for it, o in zip(items, outs)
    ]
    names = [it.path for it in items]
    t0 = time.monotonic()
    bar = FilesProgress(params.get("progress"), verb, items)
    runner = make_runner(min(jobs, len(tasks)), scheduler)
    try:
        good, failed = execute(runner, run_file, tasks, names, fail_fast=fail_fast, notes=Notes(quiet), bar=bar)
    finally:
        bar.close()
        runner.close()
        clean_temporaries(outs)
    if not quiet:
        echo(f"rotcli: {_VERB[verb]} {len(good)} of {len(items)} files into {output} "
              f"in {time.monotonic() - t0:.1f} s ({runner.kind})")
    summary(verb, failed, len(items), fail_fast and bool(failed))
