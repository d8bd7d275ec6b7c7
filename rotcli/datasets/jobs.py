"""What a worker runs for one file: the file-level function of the verb, with the run's job.

:func:`run_file` calls ``rotcli.convert_file`` or ``rotcli.resample_file`` (the single-file
commands are one call of them too), so every output file is byte-identical to what the
single-file command writes.  It returns a small dict (picklable, for Dask and spawned
processes): ``ok``, ``error`` (one line naming the file), ``notes`` (what the command would
have said on stderr, as values) and ``seconds``.  Nothing raises out of it but a dying
process.

The OpenCL context lives as long as the worker process: rotcli.engine.context keeps one
per (device, precision), so the second file on a worker builds nothing.
"""

from __future__ import annotations

import dataclasses
import os
import time

from ..conversion.files import convert_file
from ..errors import RotcliError
from ..resampling.files import resample_file

FILE_FUNCTIONS = {"convert": convert_file, "resample": resample_file}


def describe_error(exc: BaseException) -> str:
    """One line for an exception, worded as rotcli.cli.main words it."""
    if isinstance(exc, RotcliError):
        return " ".join(str(exc).split())
    if isinstance(exc, MemoryError):
        return "out of memory; try a smaller --chunk-rows"
    if isinstance(exc, OSError) and exc.errno is not None:
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        return f"{where}{exc.strerror or exc}"
    return f"internal error ({type(exc).__name__}: {' '.join(str(exc).split())}); rerun with --debug and report it"


def file_job(job, *, times=None, times_input=None, **write_changes):
    """``job`` as each file's run gets it: the files every job reads by absolute path
    (``times``: --times, ``times_input``: --times-input) and ``write_changes`` to its write options."""
    changes = {"write": dataclasses.replace(job.write, **write_changes)}
    if times_input is not None:
        changes["read"] = dataclasses.replace(job.read, times_file=times_input)
    if times is not None:
        changes["times"] = times
    return dataclasses.replace(job, **changes)


def call_verb(verb: str, job, src: str, out: str, *, label: str | None = None) -> dict:
    """Run ``verb`` ('convert' or 'resample') with ``job`` on one input ``src`` into ``out``.

    ``label``: how messages name ``src`` (default: ``src`` itself).
    """
    t0 = time.monotonic()
    notes: list = []
    error = None
    try:
        folder = os.path.dirname(out)
        if folder:
            os.makedirs(folder, exist_ok=True)
        FILE_FUNCTIONS[verb](src, out, job, on_note=notes.append)
    except KeyboardInterrupt:
        raise
    except BaseException as exc:  # noqa: BLE001 - reported per file, the run goes on
        error = describe_error(exc)
    notes = [ln for ln in notes if ln.strip()]
    if label is not None:
        notes = [ln.replace(src, label) for ln in notes]
        if error:
            error = error.replace(src, label)
    name_shown = label or src
    if error is not None and name_shown not in error:
        error = f"{name_shown}: {error}"
    return {"ok": error is None, "error": error, "notes": notes, "seconds": time.monotonic() - t0}


def run_file(task: dict) -> dict:
    """One file of a run: ``task`` = {verb, job, input, output, label}."""
    return call_verb(task["verb"], task["job"], task["input"], task["output"], label=task.get("label"))
