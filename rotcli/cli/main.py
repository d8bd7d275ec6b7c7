"""The ``rotcli`` command group and the one place where errors become exit codes.

Every failure ends as one ``Error: ...`` line on stderr: exit 1 for data and runtime
errors, 2 for usage errors, 130 for Ctrl-C; a closed stdout ends quietly; a traceback is
shown only with ``--debug`` (or ``ROTCLI_DEBUG=1``).
"""

from __future__ import annotations

import os
import sys

import click

from .. import __version__
from .options import CONTEXT_SETTINGS


# The commands, imported only when used: a run of one command does not pay for the
# imports of the others (about 40 ms of a small file's run).
COMMANDS = {
    "convert": "convert",
    "resample": "resample",
    "info": "info",
    "devices": "devices",
    "plot": "plot",
}


class _LazyGroup(click.Group):
    def list_commands(self, ctx):
        return sorted(COMMANDS)

    def get_command(self, ctx, name):
        if name not in COMMANDS:
            return None
        from importlib import import_module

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
      rotcli plot track.csv --as euler:ZYX:deg -o track.png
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


def main(argv=None):
    from_command_line = argv is None
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv or os.environ.get("ROTCLI_DEBUG", "") not in ("", "0")
    try:
        # make_context/invoke rather than cli.main: click's main turns EPIPE into exit 1
        with cli.make_context("rotcli", argv) as ctx:
            rv = cli.invoke(ctx)
        code = rv if isinstance(rv, int) else 0
    except click.exceptions.Exit as exc:
        code = exc.exit_code
    except click.exceptions.Abort:
        click.echo("Error: interrupted", err=True)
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
    except KeyboardInterrupt:
        click.echo("Error: interrupted", err=True)
        code = 130
    except Exception as exc:  # noqa: BLE001 - the one boundary where every error is reported
        from ..errors import RotcliError

        if debug:
            raise
        if isinstance(exc, RotcliError):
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
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        _quiet_stdout()
    except (OSError, ValueError):
        pass
    if from_command_line:
        # Everything is written, flushed and (output files) renamed into place: skip the
        # interpreter's teardown, which with OpenCL loaded takes ~50 ms of every run.
        try:
            sys.stderr.flush()
        except (OSError, ValueError):
            pass
        os._exit(code)
    sys.exit(code)
