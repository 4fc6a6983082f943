"""Reading a small input file whole, safely: a regular file of bounded size, or a one-line refusal.

A FIFO would block a plain read forever, ``/dev/zero`` would never end it, and
a huge file would be read into memory before any check; :func:`read_regular`
opens without blocking, checks on the open descriptor that the file is a
regular file under a size limit, and only then reads it.
"""

from __future__ import annotations

import errno
import os
import stat
from os import PathLike

from roughnav.errors import InputError

__all__ = ["read_regular"]


def read_regular(path: str | PathLike[str], max_bytes: int, expected: str) -> bytes:
    """The bytes of a regular file of at most ``max_bytes``.

    Parameters
    ----------
    path : path-like
        The file.
    max_bytes : int
        Largest size accepted [bytes].
    expected : str
        What the file should be, for the messages (e.g. ``"a plan.json written by roughnav plan"``).

    Returns
    -------
    bytes
        The whole file.

    Raises
    ------
    InputError
        ``"<path>: <what is wrong> (expected <expected>)"``: missing, a folder,
        not a regular file (FIFO, device, socket), larger than ``max_bytes``,
        a symlink loop or any other error of the operating system.
    """
    shown = os.fspath(path)

    def refuse(why: str) -> InputError:
        return InputError(f"{shown}: {why} (expected {expected})")

    try:
        fd = os.open(shown, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise refuse("no such file") from None
    except IsADirectoryError:
        raise refuse("is a directory") from None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise refuse("a loop of symbolic links") from None
        raise refuse(f"cannot read: {exc.strerror or exc}") from None
    except ValueError:  # an embedded NUL byte
        raise refuse("a name with a NUL byte") from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise refuse("is a directory")
        if not stat.S_ISREG(st.st_mode):
            raise refuse("not a regular file")
        if st.st_size > max_bytes:
            raise refuse(f"{st.st_size} bytes, more than the {max_bytes} accepted")
        chunks: list[bytes] = []
        size = 0
        while True:
            try:
                b = os.read(fd, min(1 << 20, max_bytes + 1 - size))
            except OSError as exc:
                raise refuse(f"cannot read: {exc.strerror or exc}") from None
            if not b:
                break
            chunks.append(b)
            size += len(b)
            if size > max_bytes:  # grew while read
                raise refuse(f"more than the {max_bytes} bytes accepted")
        return b"".join(chunks)
    finally:
        os.close(fd)
