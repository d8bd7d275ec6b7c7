"""Output files: a regular file is written to a temporary file beside it and renamed into
place on success; anything else (a device such as /dev/null, a FIFO, /dev/stdout) is
written into directly and never replaced.

A failed or interrupted run (any exception, KeyboardInterrupt included) removes the
temporary file and leaves an existing target as it was.  A symlink to a regular file
replaces the file it points to (the link stays); a dangling symlink is refused.
"""

from __future__ import annotations

import errno
import os
import stat
import tempfile
from dataclasses import dataclass

from ..errors import RotcliError, RotcliUsageError

_NAME_MAX = 255  # bytes in one file name on Linux, macOS and Windows file systems
_MAX_LINKS = 40


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@dataclass
class Target:
    """What an output path names: ``kind`` is 'new' (nothing there yet), 'regular' (a
    file: the rename route, at ``path`` with symlinks resolved), 'special' (a device,
    FIFO, socket or an open file's alias under /proc or /dev/fd: written into directly),
    'directory' or 'dangling' (a symlink to nothing)."""

    kind: str
    path: str
    fd: int | None = None  # /dev/stdout, /dev/fd/N, /proc/self/fd/N: that descriptor


def _fd_alias(path: str) -> int | None:
    for pre in ("/dev/fd/", "/proc/self/fd/", f"/proc/{os.getpid()}/fd/"):
        if path.startswith(pre) and path[len(pre):].isdigit():
            return int(path[len(pre):])
    return {"/dev/stdout": 1, "/dev/stderr": 2}.get(path)


def classify(path: str) -> Target:
    """Follow ``path``'s symlinks one by one (never creating anything) and say what it names."""
    p = os.path.abspath(path)
    followed = False
    for _ in range(_MAX_LINKS):
        fd = _fd_alias(p)
        if fd is not None or p.startswith("/proc/"):
            # an alias of an open file: whatever it is, write into it as the shell would
            try:
                st = os.stat(p)
            except OSError:
                return Target("dangling" if followed else "new", p)
            if stat.S_ISDIR(st.st_mode):
                return Target("directory", p)
            return Target("special", p, fd)
        try:
            st = os.lstat(p)
        except FileNotFoundError:
            return Target("dangling" if followed else "new", p)
        except NotADirectoryError:
            return Target("new", p)  # opening it gives the error
        except OSError:
            return Target("new", p)
        if stat.S_ISLNK(st.st_mode):
            link = os.readlink(p)
            if not os.path.isabs(link):  # '..' in a link counts from the real folder
                link = os.path.join(os.path.realpath(os.path.dirname(p)), link)
            p = os.path.normpath(link)
            followed = True
            continue
        if stat.S_ISREG(st.st_mode):
            return Target("regular", p)
        if stat.S_ISDIR(st.st_mode):
            return Target("directory", p)
        return Target("special", p)
    raise RotcliError(f"{path}: too many levels of symbolic links")


def _temp_prefix(target: str) -> str:
    """'.NAME.' for the temporary file, NAME shortened so that the whole name fits NAME_MAX."""
    name = os.path.basename(target)
    room = _NAME_MAX - len(".") - len(".") - 8 - len(".tmp")  # mkstemp adds 8 characters
    raw = os.fsencode(name)
    if len(raw) > room:
        name = raw[:room].decode("utf-8", "ignore")
    return f".{name}."


class AtomicFile:
    """``with AtomicFile(path) as f: f.write(...)`` -- a regular file ``path`` appears (or is
    replaced) only if the block succeeds; a device, FIFO or /dev/stdout is written into."""

    def __init__(self, path: str):
        self.path = path
        self.tmp_path: str | None = None
        self.file = None
        self.direct = False  # written into the target itself (not a regular file)
        self.target: Target | None = None

    def open(self):
        t = classify(self.path)
        self.target = t
        if t.kind == "directory":
            raise RotcliUsageError(f"output {self.path} is a directory; give a file name", option="--output")
        if t.kind == "dangling":
            raise RotcliUsageError(
                f"output {self.path} is a symbolic link to {t.path}, which does not exist; "
                "remove the link or give another name", option="--output")
        if t.kind == "special":
            return self._open_direct(t)
        target = t.path
        folder = os.path.dirname(target)
        if not os.path.isdir(folder):
            raise RotcliError(f"{self.path}: the folder {folder} does not exist")
        if len(os.fsencode(os.path.basename(target))) > _NAME_MAX:
            raise RotcliError(f"{self.path}: the file name is too long (over {_NAME_MAX} bytes)")
        try:
            fd, tmp = tempfile.mkstemp(prefix=_temp_prefix(target), suffix=".tmp", dir=folder)
        except PermissionError:
            raise RotcliError(f"{self.path}: permission denied (cannot create a file in {folder})") from None
        except OSError as exc:
            raise error_for(self.path, exc) from None
        self.tmp_path = tmp
        try:
            mode = os.stat(target).st_mode & 0o7777 if t.kind == "regular" else 0o666 & ~_umask()
            os.chmod(tmp, mode)
        except OSError:
            pass
        self.file = os.fdopen(fd, "wb", buffering=1 << 20)
        return self.file

    def _open_direct(self, t: Target):
        """A device, FIFO or an open file's alias: write into it, never replace it."""
        self.direct = True
        try:
            if t.fd is not None:
                fd = os.dup(t.fd)  # /dev/stdout: the same open file (offset, append mode)
            else:
                fd = os.open(t.path, os.O_WRONLY | getattr(os, "O_CLOEXEC", 0))
        except OSError as exc:
            raise error_for(self.path, exc) from None
        self.file = os.fdopen(fd, "wb", buffering=1 << 20)
        return self.file

    def commit(self):
        f, self.file = self.file, None
        if self.direct:
            try:
                f.close()
            except BrokenPipeError:
                raise
            except OSError as exc:
                raise error_for(self.path, exc) from None
            return
        try:
            f.flush()
            os.fsync(f.fileno())
            f.close()
            now = classify(self.path)
            if now.kind not in ("new", "regular") or now.path != self.target.path:
                raise RotcliError(f"{self.path}: changed while rotcli was writing it (now not a regular "
                                  "file); nothing was written")
            os.replace(self.tmp_path, self.target.path)
        except (OSError, RotcliError) as exc:
            try:
                f.close()
            except OSError:
                pass
            self._remove()
            if isinstance(exc, RotcliError):
                raise
            raise error_for(self.path, exc) from None
        self.tmp_path = None

    def abort(self):
        f, self.file = self.file, None
        if f is not None and self.direct:
            try:  # drop what is still buffered rather than send a partial table on
                os.close(f.fileno())
            except (OSError, ValueError):
                pass
        if f is not None:
            try:
                f.close()
            except (OSError, ValueError):
                pass
        self._remove()

    def _remove(self):
        if self.tmp_path is not None:
            try:
                os.unlink(self.tmp_path)
            except FileNotFoundError:
                pass
            self.tmp_path = None

    def __enter__(self):
        return self.open()

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.commit()
        else:
            self.abort()
        return False


def error_for(path: str, exc: OSError) -> RotcliError:
    """An OSError while writing ``path`` -> one line for people."""
    if exc.errno in (errno.ENOSPC, errno.EDQUOT):
        return RotcliError(f"{path}: no space left on the device; nothing was written")
    if exc.errno in (errno.EACCES, errno.EPERM):
        return RotcliError(f"{path}: permission denied")
    if exc.errno == errno.ENAMETOOLONG:
        return RotcliError(f"{path}: the file name is too long; nothing was written")
    if exc.errno == errno.EROFS:
        return RotcliError(f"{path}: the file system is read-only")
    return RotcliError(f"{path}: cannot write ({exc.strerror or exc}); nothing was written")
