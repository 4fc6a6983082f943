"""Output folders as a transaction: every file of a run appears at once, or none does.

A command that writes a set of outputs (``roughnav plan``, ``demo``,
``simulate``) writes them into a fresh staging folder beside ``--out`` and,
when every file is on disk, swaps the staging folder in for ``--out`` in one
step (``renameat2(RENAME_EXCHANGE)`` on Linux; elsewhere two renames, with the
previous folder kept under a temporary name until the new one is in place).
So:

* a run that fails or is interrupted leaves ``--out`` as it was;
* a run leaves exactly its own files: no stale ``path.csv`` of an earlier run
  beside a new ``plan.json`` saying "no path";
* two runs into one folder cannot mix their files: a lock beside the folder
  makes the second refuse while the first writes, and the swap of whole
  folders means that even without it the folder holds one run's set.

Before any work, :func:`check_output_folder` refuses an ``--out`` that could
lose a user's file: one that holds the problem file or the terrain (or lies
above them), one that holds anything but a previous roughnav output (its
``plan.json`` or ``simulate.json`` names a ``roughnav.`` schema, and every
other entry is a file name roughnav writes), the current folder or one of its
parents (the swap would move the shell's working folder), and anything that
is not a folder.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import fnmatch
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from os import PathLike
from pathlib import Path as FsPath

from roughnav._abort import critical, on_abort
from roughnav.errors import InputError
from roughnav.io.atomic import umask

__all__ = ["MARKERS", "check_output_folder", "output_folder", "problem_reads"]

#: Files whose ``schema`` member (``roughnav.…``) marks a folder as roughnav's own output.
MARKERS = ("plan.json", "simulate.json")

#: Largest marker file read to recognise an output folder [bytes].
_MARKER_MAX_BYTES = 256 << 20

_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _refuse(out: FsPath, why: str, expected: str) -> InputError:
    return InputError(f"--out {out}: {why}; expected {expected}")


def _inside(path: FsPath, folder: FsPath) -> bool:
    return path == folder or folder in path.parents


def _is_roughnav_marker(path: FsPath) -> bool:
    try:
        if not path.is_file() or path.stat().st_size > _MARKER_MAX_BYTES:
            return False
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return False
    return isinstance(doc, dict) and str(doc.get("schema", "")).startswith("roughnav.")


def check_output_folder(
    out: str | PathLike[str],
    *,
    reads: Iterable[str | PathLike[str] | None],
    known: Iterable[str],
    folders: Iterable[str] | None = None,
    markers: Mapping[str, Callable[[FsPath], bool]] | None = None,
) -> None:
    """Refuse an output folder whose replacement could lose a file the user still needs.

    Parameters
    ----------
    out : path-like
        The output folder (``--out``); it need not exist.
    reads : iterable of path-like or None
        Files the run reads (the problem file, the terrain); None entries are skipped.
        ``out`` must neither hold them nor lie above them.
    known : iterable of str
        File names (or ``fnmatch`` patterns, e.g. ``simulate_*.png``)
        roughnav writes into such a folder: a folder that exists must be
        empty or hold one of the markers and nothing but such files.
    folders : iterable of str, optional
        When given, ``out`` may also hold folders (``roughnav batch``'s one
        per query), each a roughnav output of these file names (a
        :data:`MARKERS` file with a roughnav schema and nothing else).
    markers : mapping of str to callable, optional
        The files that mark ``out`` as roughnav's, each with the test of its
        content; default: :data:`MARKERS` naming a ``roughnav.`` schema.

    Raises
    ------
    InputError
        Naming ``--out``, what it holds and what is expected.
    """
    shown = FsPath(os.fspath(out))
    target = FsPath(os.path.abspath(shown))
    real = FsPath(os.path.realpath(shown))
    cwd = FsPath(os.path.realpath(os.getcwd()))
    if _inside(cwd, real):
        raise _refuse(shown, "is the current folder or one above it", "a folder below it, e.g. --out results")
    for f in reads:
        if f is None:
            continue
        rf = FsPath(os.path.realpath(os.fspath(f)))
        if _inside(rf, real) or _inside(rf, target):
            raise _refuse(shown, f"holds {rf.name}, which this run reads", "a folder apart from the inputs")
    if not os.path.lexists(shown):
        return
    if shown.is_symlink() or not shown.is_dir():
        raise _refuse(shown, "is not a folder", "a new folder or one roughnav wrote")
    own = dict.fromkeys(MARKERS, _is_roughnav_marker) if markers is None else dict(markers)
    inner = None if folders is None else tuple(folders)
    try:
        names = sorted(os.listdir(shown))
    except OSError as exc:
        raise _refuse(shown, f"cannot be read ({exc.strerror})", "a readable folder") from None
    if not names:
        return
    foreign = [n for n in names if not _ours(shown / n, (*known, *own), inner)]
    if foreign:
        listed = ", ".join(foreign[:3]) + (f" and {len(foreign) - 3} more" if len(foreign) > 3 else "")
        raise _refuse(shown, f"holds {listed}, which roughnav did not write", "a new or empty folder")
    if not any(test(shown / m) for m, test in own.items() if m in names):
        expected = "a new, empty or roughnav output folder"
        raise _refuse(shown, f"holds files but no roughnav {' or '.join(own)}", expected)


def _ours(p: FsPath, allowed: Sequence[str], inner: Sequence[str] | None) -> bool:
    """Whether ``p`` is a file roughnav writes (a name of ``allowed``) or, with ``inner``, a folder of its output."""
    if p.is_symlink():
        return False
    if p.is_dir():
        return inner is not None and _is_output(p, inner)
    return any(fnmatch.fnmatchcase(p.name, pat) for pat in allowed) and p.is_file()


def _is_output(folder: FsPath, known: Sequence[str]) -> bool:
    """A folder of roughnav's output: a :data:`MARKERS` file with a roughnav schema, otherwise files of ``known``."""
    try:
        names = os.listdir(folder)
    except OSError:
        return False
    mine = all(_ours(folder / n, (*known, *MARKERS), None) for n in names)
    return mine and any(_is_roughnav_marker(folder / m) for m in MARKERS if m in names)


def problem_reads(problem: object) -> tuple[str | None, ...]:
    """The files a problem reads: its problem file and its terrain (None for a built-in or in-memory one).

    Parameters
    ----------
    problem : Problem
        A loaded problem (:class:`roughnav.io.problem.Problem`).

    Returns
    -------
    tuple of str or None
        The problem file and the terrain file.
    """
    source = str(getattr(problem, "source", "") or "")
    spec = getattr(problem, "terrain_spec", None)
    terrain = getattr(spec, "path", None)
    own = source and not source.startswith("<") and not source.startswith("builtin:")
    return (source if own else None, terrain)


def _exchange(a: FsPath, b: FsPath) -> bool:
    """Swap two folders atomically (Linux ``renameat2(RENAME_EXCHANGE)``); False where unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), os.fspath(a))


@contextlib.contextmanager
def _lock(parent: FsPath, name: str) -> Iterator[FsPath]:
    """An exclusive lock on ``parent/.name.roughnav-lock``, refused at once when another run holds it.

    The file is created, locked and its clean-up registered for an abort in
    one critical step (:func:`roughnav._abort.critical`); it is removed at
    the end while still locked (a run that opened it meanwhile finds it
    locked and refuses). The clean-up after an abort also removes every
    staging folder of this output: the lock keeps every other run out, so
    they are this run's (or stale).
    """
    path = parent / f".{name}.roughnav-lock"

    def remove() -> None:
        with contextlib.suppress(OSError):
            os.unlink(path)

    def abandon() -> None:  # a signal stopped the command line: no staging folder of this output, no lock
        with contextlib.suppress(OSError):
            _clean_stale(parent, name)  # ours: the lock keeps every other run out
        remove()

    with contextlib.ExitStack() as stack:
        with critical():
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o600)
            stack.callback(os.close, fd)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise InputError(
                    f"--out {parent / name}: another roughnav run is writing it (lock {path}); "
                    "expected one run per output folder at a time"
                ) from None
            stack.enter_context(on_abort(abandon))
        try:
            yield path
        finally:
            remove()


def _commit(stage: FsPath, out: FsPath) -> FsPath | None:
    """Put ``stage`` in the place of ``out`` (which may not exist); the folder left to remove (the previous set)."""
    os.chmod(stage, 0o777 & ~umask())
    with critical():  # an abort waits for the renames: the folder is the previous set or the new one
        if not os.path.lexists(out):
            os.rename(stage, out)
            return None
        if _exchange(stage, out):  # out is now the new set, stage the previous one
            return stage
        old = FsPath(tempfile.mkdtemp(prefix=f".{out.name}.roughnav-old-", dir=out.parent))
        os.rmdir(old)
        os.rename(out, old)
        try:
            os.rename(stage, out)
        except BaseException:
            os.rename(old, out)
            raise
        return old


def _clean_stale(parent: FsPath, name: str) -> None:
    """Clear what a killed run of this output folder left (called with its lock held).

    Staging folders of new sets are removed; a previous set moved aside is
    put back when the folder is missing (the run died between its two
    renames), removed otherwise. The same clean-up runs on an abort, for the
    run's own folders.
    """
    for p in sorted(parent.glob(f".{name}.roughnav-new-*")):
        _remove_tree(p)
    for p in sorted(parent.glob(f".{name}.roughnav-old-*")):
        whole = not p.name.endswith("-abandoned")  # not one half removed
        if whole and not os.path.lexists(parent / name):  # stopped between the two renames: the previous set back
            os.rename(p, parent / name)
        else:
            _remove_tree(p)


def _remove_tree(p: FsPath) -> None:
    """Remove a staging folder a writer may still be writing into (the command's thread, after an abort).

    The folder is moved away first, so that the writer's next file fails
    (the name is gone) instead of landing in a folder being removed; a
    writer never makes the folder again (:func:`roughnav._abort.make_folder`).
    """
    gone = p if p.name.endswith("-abandoned") else p.with_name(p.name + "-abandoned")
    with contextlib.suppress(OSError):
        os.rename(p, gone)
    shutil.rmtree(gone, ignore_errors=True)


@contextlib.contextmanager
def output_folder(
    out: str | PathLike[str],
    *,
    reads: Iterable[str | PathLike[str] | None] = (),
    known: Iterable[str] = (),
    folders: Iterable[str] | None = None,
    markers: Mapping[str, Callable[[FsPath], bool]] | None = None,
) -> Iterator[FsPath]:
    """A staging folder for a run's outputs, swapped in for ``out`` when the block succeeds.

    Parameters
    ----------
    out : path-like
        The output folder; created (with its parents) when missing.
    reads : iterable of path-like or None
        Files the run reads (see :func:`check_output_folder`).
    known : iterable of str
        File names roughnav writes (see :func:`check_output_folder`).
    folders, markers : optional
        The folders ``out`` may hold and the files that mark it as
        roughnav's (see :func:`check_output_folder`).

    Yields
    ------
    pathlib.Path
        The empty staging folder to write every output into.

    Raises
    ------
    InputError
        When ``out`` is refused (:func:`check_output_folder`) or another run
        is writing it.
    OSError
        When the parent folder cannot be written; ``out`` is left as it was.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> root = pathlib.Path(tempfile.mkdtemp())
    >>> with output_folder(root / "results", known=["a.txt"]) as stage:
    ...     _ = (stage / "plan.json").write_text('{"schema": "roughnav.plan/1"}')
    ...     _ = (stage / "a.txt").write_text("first")
    >>> with output_folder(root / "results", known=["a.txt"]) as stage:
    ...     _ = (stage / "plan.json").write_text('{"schema": "roughnav.plan/1"}')
    >>> sorted(p.name for p in (root / "results").iterdir())  # the second run's set alone
    ['plan.json']
    """
    known = tuple(known)
    reads = tuple(reads)
    folders = None if folders is None else tuple(folders)

    def check() -> None:
        check_output_folder(out, reads=reads, known=known, folders=folders, markers=markers)

    check()
    target = FsPath(os.path.abspath(os.fspath(out)))
    target.parent.mkdir(parents=True, exist_ok=True)
    with _lock(target.parent, target.name):
        _clean_stale(target.parent, target.name)
        check()  # again, now that no other run can change it
        with critical():  # after an abort no staging folder is made (the lock's clean-up removes any made before)
            stage = FsPath(tempfile.mkdtemp(prefix=f".{target.name}.roughnav-new-", dir=target.parent))
        try:
            yield stage
            previous = _commit(stage, target)
        except BaseException:
            shutil.rmtree(stage, ignore_errors=True)
            raise
        if previous is not None:
            shutil.rmtree(previous, ignore_errors=True)
