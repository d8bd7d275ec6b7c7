"""What the two drivers share (rotcli.datasets.driver, and .shuffle_run for ``resample --by``):
running a list of jobs with per-file reporting, the up-front checks and the clean-up."""

from __future__ import annotations

import os
import sys

from ..errors import RotcliError, RotcliUsageError


def echo(line: str) -> None:
    sys.stderr.write(line + "\n")
    sys.stderr.flush()


def _abs_times(spec):
    if not spec:
        return spec
    if os.path.exists(spec):
        return os.path.abspath(spec)
    path, sep, col = spec.rpartition(":")
    if sep and os.path.exists(path):
        return os.path.abspath(path) + ":" + col
    return spec


def job_files(params: dict) -> dict:
    """The files every job of a run reads, by absolute path ({times, times_input}: as
    :func:`rotcli.datasets.jobs.file_job` takes them); --times-output, which names one file
    that every job would write, is refused."""
    if params.get("times_output"):
        raise RotcliUsageError(
            "--times-output names one file, and every input would write it; convert the files one "
            "at a time for KITTI times files", option="--times-output")
    out = {}
    for key, name in (("times_file", "times"), ("times_input", "times_input")):
        if params.get(key):
            out[name] = _abs_times(params[key])
    return out


class Notes:
    """Prints each note once: notes that differ only by the file they name are the same note.

    A line that starts with the file's name is that file's own report (``NAME: found 1
    rotation group: ...``, ``NAME: time column ...``): every file gets its own, also where
    it reads like another file's (issue 33: the second of two Xsens DOT files got none)."""

    def __init__(self, quiet: bool):
        self.quiet = quiet
        self.seen: set = set()

    def show(self, lines, name: str, bar) -> None:
        if self.quiet:
            return
        for ln in lines:
            if not ln.startswith(name + ": "):
                key = ln.replace(name, "{}")
                if key in self.seen:
                    continue
                self.seen.add(key)
            bar.clear()
            echo(ln)


def execute(runner, fn, tasks, names, *, fail_fast: bool, notes: Notes, bar) -> tuple[dict, list]:
    """Run ``tasks``; returns ({index: result of the good ones}, [(name, error)]) in input order."""
    good: dict = {}
    failed: dict = {}
    for i, res in runner.run(fn, tasks):
        notes.show(res.get("notes") or (), names[i], bar)
        if res["ok"]:
            good[i] = res
        else:
            err = res["error"] or "failed"
            if names[i] not in err:
                err = f"{names[i]}: {err}"
            failed[i] = err
            bar.clear()
            echo(f"Error: {err}")
            if fail_fast:
                runner.stop()
        bar.done(i, ok=res["ok"])
    return good, [(names[i], failed[i]) for i in sorted(failed)]


def clean_temporaries(outputs) -> None:
    """Remove the temporary files (``.NAME.*.tmp``) that a killed worker left beside ``outputs``."""
    by_folder: dict = {}
    for out in outputs:
        by_folder.setdefault(os.path.dirname(os.path.abspath(out)), set()).add(os.path.basename(out))
    for folder, names in by_folder.items():
        try:
            entries = os.listdir(folder)
        except OSError:
            continue
        for e in entries:
            if e.startswith(".") and e.endswith(".tmp"):
                base = e[1:-4].rsplit(".", 1)[0]
                if base in names:
                    try:
                        os.unlink(os.path.join(folder, e))
                    except OSError:
                        pass


def check_existing(outputs, overwrite: bool, inputs=()) -> None:
    for src, out in zip(inputs, outputs):
        if os.path.exists(out) and os.path.samefile(src, out):
            raise RotcliUsageError(f"output {out} is the input file {src}; give another output folder "
                                   "(rotcli never replaces its input)", option="--output")
    if overwrite:
        return
    existing = [o for o in outputs if os.path.exists(o)]
    if existing:
        more = f" (and {len(existing) - 1} more)" if len(existing) > 1 else ""
        raise RotcliUsageError(f"output {existing[0]} exists{more}; pass --overwrite to replace them",
                               option="--overwrite")


def summary(command, failed, total, stopped, what="files"):
    if not failed:
        return
    names = ", ".join(n for n, _ in failed)
    if stopped:
        raise RotcliError(f"stopped at the first failure (--fail-fast): {names}; "
                          f"the {what} not yet written were left out")
    raise RotcliError(f"{len(failed)} of {total} {what} failed: {names}")
