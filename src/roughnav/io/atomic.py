"""Atomic file writes: a temporary file in the destination's folder, fsync, then rename.

A failure or an interruption (SIGINT) never leaves a partial file: the bytes
go to a temporary file next to the destination, which is flushed to disk
and renamed over the destination (``os.replace``, atomic on one file
system); on any error the temporary file is removed and the destination is
left as it was.

One routine serves every writer of the package:

* :func:`write_files` writes several files as a group: all are written to
  temporary files first, then renamed in order, so an error before the
  renames leaves every destination as it was;
* :func:`atomic_write` is the one-file case;
* :func:`atomic_path` is for writers that need a file *name* (e.g.
  matplotlib's ``savefig``, which picks the format from the suffix); in a
  group, the same is a :class:`ByName` content of :func:`write_files`
  (GDAL's GeoTIFF and GeoPackage writers).

Every file ends with the permissions of a new file under the umask
(``0o666 & ~umask``: 0644 under the usual 022), whichever way it was made.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, suppress
from dataclasses import dataclass
from os import PathLike
from pathlib import Path as FsPath
from typing import IO

from roughnav._abort import critical, on_abort

__all__ = ["UMASK", "ByName", "Content", "atomic_path", "atomic_write", "file_mode", "umask", "write_files"]


@dataclass(frozen=True)
class ByName:
    """Content made by a library that writes to a file *name* (GDAL, SQLite, matplotlib).

    Attributes
    ----------
    write : callable
        ``write(path)`` creates the file ``path`` (a temporary name in the
        destination's folder ending with the destination's suffix; it does
        not exist yet) and closes it.
    """

    write: Callable[[FsPath], object]


#: Content of a file: text (written as UTF-8), bytes, a function writing into a binary file object,
#: or a :class:`ByName` writer.
Content = str | bytes | Callable[[IO[bytes]], object] | ByName

#: ``mode`` value of :func:`write_files`: the permissions of a new file under the current umask.
UMASK = -1


def umask() -> int:
    """The process's umask (read by setting it and putting it back: Python has no pure read).

    Returns
    -------
    int
        The umask bits, e.g. ``0o022``.
    """
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def file_mode() -> int:
    """Permissions of a new file under the current umask (``mkstemp`` alone would leave 0600).

    Returns
    -------
    int
        ``0o666 & ~umask``.
    """
    return 0o666 & ~umask()


def _temporary(dest: FsPath, suffix: str = ".tmp") -> tuple[int, FsPath]:
    folder = dest.parent if str(dest.parent) else FsPath(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=suffix, dir=folder)
    return fd, FsPath(tmp)


def _named_temporary(dest: FsPath) -> FsPath:
    """A fresh temporary name next to ``dest``, ending with its suffix; the file does not exist."""
    fd, tmp = _temporary(dest, suffix=".tmp" + dest.suffix)
    os.close(fd)
    os.unlink(tmp)  # the writer creates the file
    return tmp


def _sync(path: FsPath) -> None:
    with open(path, "rb+") as f:
        os.fsync(f.fileno())


def _fill(fd: int, content: str | bytes | Callable[[IO[bytes]], object]) -> None:
    with os.fdopen(fd, "wb") as f:
        if callable(content):
            content(f)
        else:
            f.write(content.encode("utf-8") if isinstance(content, str) else bytes(content))
        f.flush()
        os.fsync(f.fileno())


def _discard(temps: Sequence[FsPath]) -> None:
    for tmp in temps:
        with suppress(OSError):
            os.unlink(tmp)


def write_files(files: Sequence[tuple[str | PathLike[str], Content]], *, mode: int | None = UMASK) -> None:
    """Write several files atomically as a group: every temporary file first, then the renames in order.

    Parameters
    ----------
    files : sequence of (path-like, content)
        Destinations (their folders must exist) and contents: str (written
        as UTF-8), bytes, a function ``write(fileobj)`` writing into a
        binary file object, or a :class:`ByName` writer that creates the
        file from its name.
    mode : int or None
        Permissions given to the files: :data:`UMASK` (default) for those of
        a new file under the current umask, an explicit mode, or None to
        keep the owner-only 0600 of a temporary file.

    Raises
    ------
    OSError
        When a folder is not writable or the disk is full; no temporary file
        is left behind and no destination has been touched.
    """
    temps: list[tuple[FsPath, FsPath]] = []
    perm = file_mode() if mode == UMASK else mode
    # a signal ends the process from the main thread, past this thread's except clause: the abort's
    # clean-up removes the temporary files (each made and registered in one critical step)
    with on_abort(lambda: _discard([tmp for _, tmp in temps])):
        try:
            for path, content in files:
                dest = FsPath(os.fspath(path))
                if isinstance(content, ByName):
                    with critical():
                        tmp = _named_temporary(dest)
                        temps.append((dest, tmp))
                    content.write(tmp)
                    _sync(tmp)
                else:
                    with critical():
                        fd, tmp = _temporary(dest)
                        temps.append((dest, tmp))
                    _fill(fd, content)
                if perm is not None:
                    os.chmod(tmp, perm)
            for dest, tmp in temps:
                os.replace(tmp, dest)
        except BaseException:
            _discard([tmp for _, tmp in temps])
            raise


def atomic_write(path: str | PathLike[str], data: Content, *, mode: int | None = UMASK) -> None:
    """Write one file atomically (temporary file in the same folder, fsync, rename).

    Parameters
    ----------
    path : path-like
        Destination; its folder must exist.
    data : str, bytes or callable
        Content (str is encoded as UTF-8; a callable writes into a binary
        file object).
    mode : int or None
        Permissions, as for :func:`write_files` (default: under the umask).

    Raises
    ------
    OSError
        When the folder is not writable; no file is left behind.
    """
    write_files([(path, data)], mode=mode)


@contextmanager
def atomic_path(path: str | PathLike[str]) -> Iterator[FsPath]:
    """A temporary file name next to ``path``, renamed over ``path`` when the block succeeds.

    The temporary name ends with the destination's suffix, so that writers
    that choose a format from it (matplotlib) write the same format. The
    writer creates the file itself; it is flushed to disk and given the
    permissions of a new file under the umask before the rename. On an error the temporary file is
    removed and ``path`` is left as it was.

    Parameters
    ----------
    path : path-like
        Destination; its folder must exist.

    Yields
    ------
    pathlib.Path
        The temporary file to write.
    """
    dest = FsPath(os.fspath(path))
    with critical():
        tmp = _named_temporary(dest)
    with on_abort(lambda: _discard([tmp])):  # a signal: removed by the abort's clean-up (see write_files)
        try:
            yield tmp
            _sync(tmp)
            os.chmod(tmp, file_mode())
            os.replace(tmp, dest)
        except BaseException:
            _discard([tmp])
            raise
