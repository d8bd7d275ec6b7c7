"""The ``rotcli`` command group and the one place where errors become exit codes.

Every failure ends as one ``Error: ...`` line on stderr: exit 1 for data and runtime
errors, 2 for usage errors, 130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP (each leaves no
temporary file); a closed stdout ends quietly; a traceback is shown only with ``--debug``
(or ``ROTCLI_DEBUG=1``).
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from importlib import import_module

import click

from .. import __version__
from ..errors import RotcliError, RotcliUsageError
from .options import CONTEXT_SETTINGS


# The commands, imported only when used: a run of one command does not pay for the
# imports of the others (about 40 ms of a small file's run).
COMMANDS = {
    "convert": "convert",
    "resample": "resample",
    "info": "info",
    "devices": "devices",
    "plot": "plot",
    "compare": "compare",
    "guess": "guess",
    "mean": "mean",
    "integrate": "integrate",
}


class _LazyGroup(click.Group):
    def list_commands(self, ctx):
        return sorted(COMMANDS)

    def get_command(self, ctx, name):
        if name not in COMMANDS:
            return None

        return getattr(import_module(f"{__package__}.{COMMANDS[name]}"), name)


@click.group(cls=_LazyGroup, context_settings=CONTEXT_SETTINGS)
@click.version_option(__version__, "--version", prog_name="rotcli", message="%(prog)s %(version)s")
@click.option("--debug", is_flag=True, help="Show tracebacks for errors (or set ROTCLI_DEBUG=1).")
def cli(debug):
    """Convert and resample rotation data files on OpenCL devices.

    \b
    Examples:
      rotcli convert poses.csv -o euler.csv --from quat:xyzw --to euler:ZYX:deg
      rotcli resample track.csv -o track_100hz.csv --time t --rate 100
      rotcli info track.csv
      rotcli integrate imu.csv -c gx,gy,gz --unit deg --to quat -o orientation.csv
      rotcli plot track.csv --as euler:ZYX:deg -o track.png
      rotcli compare gt.txt:tum est.txt:tum --align-positions se3 --delta 1s
      rotcli guess imu.csv --gyro gx,gy,gz
      rotcli devices
    """


def _one_line(text: str, width: int = 600) -> str:
    """One line of at most ``width`` characters: a longer one keeps its start and its advice."""
    line = " ".join(str(text).split())
    if len(line) > width:
        line = line[: width - 205] + " ... " + line[-200:]
    return line


def _quiet_stdout():
    """After EPIPE: point stdout at /dev/null so interpreter shutdown does not complain."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where the program is: every cleanup path that handles
    Ctrl-C (the temporary output file) handles it too."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


_SIGNALS = ("SIGTERM", "SIGHUP")


def _on_signal(signum, frame):
    for name in _SIGNALS:  # one is enough: a second one must not interrupt the cleanup
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_IGN)
    raise Terminated(signum)


def _install_signal_handlers() -> dict:
    """SIGTERM/SIGHUP -> :class:`Terminated`; returns the handlers to put back."""
    saved = {}
    if threading.current_thread() is not threading.main_thread():
        return saved
    for name in _SIGNALS:
        num = getattr(signal, name, None)
        if num is None:
            continue
        try:
            old = signal.getsignal(num)
            if old == signal.SIG_IGN:  # nohup: stay ignored
                continue
            signal.signal(num, _on_signal)
            saved[num] = old
        except (OSError, ValueError):
            pass
    return saved


def _restore_signal_handlers(saved: dict) -> None:
    for num, old in saved.items():
        try:
            signal.signal(num, old if old is not None else signal.SIG_DFL)
        except (OSError, ValueError, TypeError):
            pass


def _guard_std_streams() -> None:
    """Started with stdin, stdout or stderr closed (``<&-``, ``>&-``, ``2>&-``): put
    /dev/null on the descriptor, so that no file opened later lands on 0, 1 or 2 (and
    receives what is meant for the terminal), and leave ``sys.stdin``/``sys.stdout``/
    ``sys.stderr`` None, as Python set them: reading '-' or writing the table to stdout
    then is an error, notes and errors are dropped."""
    for fd, flags in ((0, os.O_RDONLY), (1, os.O_WRONLY), (2, os.O_WRONLY)):
        try:
            os.fstat(fd)
        except OSError:
            try:
                new = os.open(os.devnull, flags)
                if new != fd:
                    os.dup2(new, fd)
                    os.close(new)
            except OSError:
                pass


GC_THRESHOLD = 100_000  # young objects between collections of a command-line run (Python: 700)


def _fewer_collections() -> None:
    """A command-line run's garbage collector runs every 100,000 new objects, not 700 (#29).

    The imports of numpy, pyarrow and pyopencl make ~70,000 objects that live for the whole
    run; at Python's threshold the collector ran ~100 times during them, scanning them again
    as they aged: 30-40 ms of a 0.7 s squad resample, for ~300 objects freed.  Cycles are still
    collected, later; an in-process call (tests, notebooks) keeps its own settings."""
    import gc

    if gc.get_threshold()[0] < GC_THRESHOLD:
        gc.set_threshold(GC_THRESHOLD, *gc.get_threshold()[1:])


def _echo_err(line: str) -> None:
    try:
        click.echo(line, err=True)
    except (OSError, ValueError):  # stderr gone (a hung-up terminal)
        pass


def main(argv=None):
    from_command_line = argv is None
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv or os.environ.get("ROTCLI_DEBUG", "") not in ("", "0")
    if from_command_line:
        _guard_std_streams()
        _fewer_collections()
    saved_handlers = _install_signal_handlers()
    try:
        code = _run(argv, debug)
    except Terminated as exc:  # a signal while an error was being reported
        code = 128 + exc.signum
    except KeyboardInterrupt:
        code = 130
    finally:
        _restore_signal_handlers(saved_handlers)
    try:
        if sys.stdout is not None:
            sys.stdout.flush()
    except BrokenPipeError:
        _quiet_stdout()
    except (OSError, ValueError):
        pass
    if from_command_line:
        # Everything is written, flushed and (output files) renamed into place: skip the
        # interpreter's teardown, which with OpenCL loaded takes ~50 ms of every run.
        try:
            if sys.stderr is not None:
                sys.stderr.flush()
        except (OSError, ValueError):
            pass
        _cleanup_at_exit()
        os._exit(code)
    sys.exit(code)


def _cleanup_at_exit() -> None:
    """What atexit would do for rotcli (os._exit skips it): record PoCL's cache for the next
    run's check, remove this run's temporary cache folders."""
    eng = sys.modules.get("rotcli.engine.cachedir")
    if eng is not None:
        try:
            eng.remove_private_caches()
        except Exception:  # noqa: BLE001 - leaving a temporary folder is not worth an error
            pass


def _run(argv, debug) -> int:
    try:
        # make_context/invoke rather than cli.main: click's main turns EPIPE into exit 1
        with cli.make_context("rotcli", argv) as ctx:
            rv = cli.invoke(ctx)
        code = rv if isinstance(rv, int) else 0
    except click.exceptions.Exit as exc:
        code = exc.exit_code
    except click.exceptions.Abort:
        _echo_err("Error: interrupted")
        code = 130
    except click.UsageError as exc:
        if debug:
            raise
        hint = ""
        if exc.ctx is not None:
            hint = f" (see '{exc.ctx.command_path} --help')"
        click.echo(f"Error: {_one_line(exc.format_message())}{hint}", err=True)
        code = 2
    except click.ClickException as exc:
        if debug:
            raise
        click.echo(f"Error: {_one_line(exc.format_message())}", err=True)
        code = exc.exit_code
    except BrokenPipeError:
        _quiet_stdout()
        code = 0
    except Terminated as exc:
        what = {getattr(signal, "SIGHUP", None): "hung up (SIGHUP)"}.get(exc.signum, "terminated (SIGTERM)")
        _echo_err(f"Error: {what}")
        code = 128 + exc.signum
    except KeyboardInterrupt:
        _echo_err("Error: interrupted")
        code = 130
    except Exception as exc:  # noqa: BLE001 - the one boundary where every error is reported

        if debug:
            raise
        if isinstance(exc, RotcliError):
            if isinstance(exc, RotcliUsageError):
                from .fields import option_of

                exc.option = option_of(exc)  # a job's field -> its option (the one table)
            click.echo(f"Error: {_one_line(exc)}", err=True)
            code = exc.exit_code
        elif isinstance(exc, MemoryError):
            click.echo("Error: out of memory; try a smaller --chunk-rows", err=True)
            code = 1
        elif isinstance(exc, OSError) and exc.errno is not None:
            where = f" {exc.filename}" if getattr(exc, "filename", None) else ""
            click.echo(f"Error:{where} {exc.strerror or exc}", err=True)
            code = 1
        else:
            click.echo(
                f"Error: internal error ({type(exc).__name__}: {_one_line(exc)}); "
                "rerun with --debug and report it",
                err=True,
            )
            code = 1
    return code
