"""The two rounds of ``resample DATASET --by KEYS -o OUTDIR`` (see :mod:`.shuffle`)."""

from __future__ import annotations

import dataclasses
import os
import shutil
import tempfile
import time

from ..errors import RotcliError, RotcliUsageError
from ..io.options import normalise_format
from .common import Notes, check_existing, clean_temporaries, echo, execute, job_files, summary
from .jobs import file_job
from .progress import FilesProgress
from .runner import make_runner
from .shuffle import gather, key_label, key_path, resample_track, split_file

_EXT = {"csv": ".csv", "tsv": ".tsv", "txt": ".txt", "parquet": ".parquet"}


class _Keys:
    """What FilesProgress needs of a list of tracks (they have no file to count)."""

    def __init__(self, label):
        self.path = label


def run_by(params, job, items, outdir, *, jobs: int, scheduler, fail_fast: bool) -> None:
    """``params``: the resample command's parsed parameters; ``job``: its ResampleJob."""
    by_cols = [c.strip() for c in params["by"].split(",")]
    if any(not c for c in by_cols):
        raise RotcliUsageError(f"--by {params['by']!r}: empty column name in the list", option="--by")
    fmt = normalise_format(params.get("output_format"), "--output-format") or "parquet"
    if fmt not in _EXT:
        raise RotcliUsageError(f"--output-format {fmt}: resample --by over several files writes a folder of "
                               "parquet, csv, tsv or txt partitions", option="--output-format")
    quiet = bool(params.get("quiet"))
    if os.path.exists(outdir) and not os.path.isdir(outdir):
        raise RotcliUsageError(f"output {outdir} is a file; resample --by over several files writes a "
                               "folder of key=value partitions", option="--output")
    os.makedirs(outdir, exist_ok=True)
    scratch = tempfile.mkdtemp(prefix=".rotcli-shuffle-", dir=outdir)
    files = job_files(params)
    ropts = job.read
    names = [it.path for it in items]
    t0 = time.monotonic()
    runner = make_runner(jobs, scheduler)
    notes = Notes(quiet)
    outs: list = []
    try:
        split_tasks = [
            {"ropts": ropts, "input": os.path.abspath(it.path), "partitions": it.partitions,
             "by": by_cols,
             "scratch": scratch, "index": i}
            for i, it in enumerate(items)
        ]
        bar = FilesProgress(params.get("progress"), "resample (reading by key)", items)
        try:
            good, failed = execute(runner, split_file, split_tasks, names, fail_fast=fail_fast, notes=notes, bar=bar)
        finally:
            bar.close()
        if failed:
            more = "" if len(failed) == 1 else f" (and {len(failed) - 1} more)"
            raise RotcliError(
                f"{failed[0][0]}{more} could not be read, so no track was written: any track "
                "could have rows in it (fix or leave out the file)"
            )
        tracks = gather([good[i] for i in sorted(good)], by_cols)
        outs = [os.path.join(outdir, key_path(by_cols, k), "part-0" + _EXT[fmt]) for k, _, _ in tracks]
        check_existing(outs, bool(params.get("overwrite")))
        labels = [f"{outdir}: track {key_label(by_cols, k)}" for k, _, _ in tracks]
        # checked just above; a rerun replaces its own output.  Each track is resampled into a
        # Parquet file and written from there, without its --by columns, in the run's format
        track_job = file_job(job, **files, format="parquet", float_format=None, overwrite=True)
        write = dataclasses.replace(job.write, format=params.get("output_format"), overwrite=True, infer_text=False)
        track_tasks = [
            {"job": track_job, "write": write, "by": by_cols, "pieces": pieces, "label": lab,
             "output": os.path.abspath(o)}
            for (k, pieces, _), lab, o in zip(tracks, labels, outs)
        ]
        bar = FilesProgress(params.get("progress"), "resample", [_Keys(lab) for lab in labels],
                            rows=[rows for _, _, rows in tracks])
        try:
            done, failed = execute(runner, resample_track, track_tasks, labels, fail_fast=fail_fast,
                                   notes=notes, bar=bar)
        finally:
            bar.close()
    finally:
        runner.close()
        shutil.rmtree(scratch, ignore_errors=True)
        clean_temporaries(outs)
    if not quiet:
        echo(f"rotcli: resampled {len(done)} of {len(tracks)} tracks (--by {','.join(by_cols)}) from "
              f"{len(items)} files into {outdir} in {time.monotonic() - t0:.1f} s ({runner.kind})")
    summary("resample", failed, len(tracks), fail_fast and bool(failed), what="tracks")
