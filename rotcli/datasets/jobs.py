"""What a worker runs for one file: the single-file command itself.

:func:`run_file` calls the click command's own function (``rotcli convert FILE -o OUT``
with the run's options), so every output file is byte-identical to what the single-file
command writes.  It returns a small dict (picklable, for Dask and spawned processes):
``ok``, ``error`` (one line naming the file), ``notes`` (what the command would have said on
stderr) and ``seconds``.  Nothing raises out of it but a dying process.

The OpenCL context lives as long as the worker process: rotcli.engine.context keeps one
per (device, precision), so the second file on a worker builds nothing.
"""

from __future__ import annotations

import io
import os
import sys
import time

# Test hook, read by workers only (never the driver): ROTCLI_TEST_CRASH=TEXT makes a worker
# process exit abruptly after writing the first batch of any input whose path contains
# TEXT; TEXT@FOLDER does so once per input (a marker file in FOLDER remembers it); several
# such specs may be given, separated by commas.  Used by
# tests/test_datasets_*.py to check that a dying worker leaves no half-written file.
CRASH_ENV = "ROTCLI_TEST_CRASH"
_in_worker = False


def mark_worker() -> None:
    """Called once in each worker process (spawned or Dask)."""
    global _in_worker
    _in_worker = True


def _in_a_worker() -> bool:
    if _in_worker:
        return True
    try:
        from distributed import get_worker

        get_worker()
        return True
    except (ImportError, ValueError):
        return False


def _arm_crash(path: str) -> None:
    for spec in os.environ.get(CRASH_ENV, "").split(","):
        text, _, marker_dir = spec.partition("@")
        if not text or text not in path or not _in_a_worker():
            continue
        if marker_dir:
            marker = os.path.join(marker_dir, os.path.basename(path) + ".crashed")
            if os.path.exists(marker):
                continue
            open(marker, "w").close()
        _crash_after_first_write()
        return


def _crash_after_first_write() -> None:
    from ..io import writer

    original = writer.TableSink.write

    def write_then_die(self, table):
        original(self, table)
        if self._out is not None:
            self._out.flush()
        os._exit(70)

    writer.TableSink.write = write_then_die


def describe_error(exc: BaseException) -> str:
    """One line for an exception, worded as rotcli.cli.main words it."""
    import click

    from ..errors import RotcliError

    if isinstance(exc, click.ClickException):
        return " ".join(exc.format_message().split())
    if isinstance(exc, RotcliError):
        return " ".join(str(exc).split())
    if isinstance(exc, MemoryError):
        return "out of memory; try a smaller --chunk-rows"
    if isinstance(exc, OSError) and exc.errno is not None:
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        return f"{where}{exc.strerror or exc}"
    return f"internal error ({type(exc).__name__}: {' '.join(str(exc).split())}); rerun with --debug and report it"


def _command(ref: str):
    """'package.module:name' -> the click command's function (imported here, in the worker).

    The CLI hands rotcli.datasets its commands by reference, so that this package does not
    import rotcli.cli (which imports it) and a Dask worker imports the command by name.
    """
    import importlib

    module, _, name = ref.partition(":")
    return getattr(importlib.import_module(module), name).callback


def call_command(ref: str, params: dict, src: str, out: str, *, label: str | None = None) -> dict:
    """Run the command ``ref`` ('module:name') on one input ``src`` into ``out`` with the run's
    other ``params``.

    ``label``: how messages name ``src`` (default: ``src`` itself).
    """
    t0 = time.monotonic()
    kw = dict(params)
    kw.update(inputs=(src,), output=out, jobs=1, scheduler=None, fail_fast=False)
    if "progress" in kw:
        kw["progress"] = False
    cmd = _command(ref)
    saved = sys.stderr
    buf = io.StringIO()
    sys.stderr = buf
    error = None
    try:
        folder = os.path.dirname(out)
        if folder:
            os.makedirs(folder, exist_ok=True)
        _arm_crash(src)
        cmd(**kw)
    except KeyboardInterrupt:
        raise
    except BaseException as exc:  # noqa: BLE001 - reported per file, the run goes on
        if isinstance(exc, SystemExit) and not exc.code:
            error = None
        else:
            error = describe_error(exc)
    finally:
        sys.stderr = saved
    notes = [ln for ln in buf.getvalue().splitlines() if ln.strip()]
    if label is not None:
        notes = [ln.replace(src, label) for ln in notes]
        if error:
            error = error.replace(src, label)
    name_shown = label or src
    if error is not None and name_shown not in error:
        error = f"{name_shown}: {error}"
    return {"ok": error is None, "error": error, "notes": notes, "seconds": time.monotonic() - t0}


def run_file(task: dict) -> dict:
    """One file of a run: ``task`` = {command ('module:name'), params, input, output, label}."""
    return call_command(task["command"], task["params"], task["input"], task["output"], label=task.get("label"))
