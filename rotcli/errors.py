"""Exceptions that carry a message meant for people.

The CLI turns :class:`RotcliError` into one ``Error: ...`` line on stderr and exit
status 1; :class:`RotcliUsageError` (a bad option or spec string) exits with 2.

A job's checks (``ConvertJob``, ``ResampleJob``) raise usage errors that carry the job's
``field`` (``time_unit``); ``rotcli/cli/fields.py`` is the one table that turns a field into
its option name (``--time-unit``).
"""

from contextlib import contextmanager


class RotcliError(Exception):
    """A data or runtime error (exit status 1): the message is one line for people.

    Its subclass ``rotcli.errors.RotcliUsageError`` (also a ``ValueError``) is a bad option,
    spec string or argument (exit status 2), with the option it names in ``.option``.

    Attributes
    ----------
    exit_code : int
        The CLI's exit status: 1 (2 for a usage error).

    Examples
    --------
    >>> import rotcli
    >>> try:
    ...     rotcli.parse_spec("euler:ZZZ")
    ... except rotcli.RotcliError as exc:
    ...     print(type(exc).__name__, exc.exit_code, str(exc)[:44])
    RotcliUsageError 2 invalid rotation spec 'euler:ZZZ' (...
    """

    exit_code = 1


class RotcliUsageError(RotcliError, ValueError):
    """A bad option, spec string or argument (exit status 2)."""

    exit_code = 2

    def __init__(self, message, option=None, field=None):
        super().__init__(message)
        self.option = option
        self.field = field  # the job field it is about, in the library's words (cli/fields.py)


@contextmanager
def about(field: str):
    """Usage errors raised inside name the job field ``field`` (unless they name one)."""
    try:
        yield
    except RotcliUsageError as exc:
        if exc.field is None:
            exc.field = field
        raise


class InvalidRowsError(RotcliError):
    """``strict`` was asked for and a row could not be a rotation."""

    def __init__(self, message, rows):
        super().__init__(message)
        self.rows = rows
