"""What to undo when the command line is stopped by a signal: a registry of clean-up actions.

``roughnav`` runs each command in a worker thread while the main thread waits
for it (:func:`roughnav.cli.app.main`). Python runs signal handlers in the
main thread only, so a SIGINT or SIGTERM never lands inside a compiled
kernel (where it used to surface as a ``SystemError`` or a segmentation
fault once the kernel returned) and is acted on at once, however long the
kernel runs. The main thread then calls the actions registered here, newest
first — remove a staging folder and its lock (:mod:`roughnav.io.transaction`),
stop worker processes — and ends the process with 130 or 143 without waiting
for the kernel.

Library code registers an action for the time it holds a resource::

    with on_abort(lambda: shutil.rmtree(stage, ignore_errors=True)):
        ...  # write into stage

Outside the command line nothing calls the actions: an interrupted library
call unwinds normally (``finally`` blocks and context managers clean up).
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
import time
from collections.abc import Callable, Iterator

__all__ = ["Terminated", "critical", "kill_descendants", "make_folder", "on_abort", "run_abort_actions"]


class Terminated(BaseException):
    """SIGTERM arrived: unwinds like Ctrl-C (outputs rolled back, workers stopped); the command line exits 143."""


_LOCK = threading.RLock()
_ACTIONS: dict[int, Callable[[], object]] = {}
_NEXT = [0]
_ABORTING = [False]


@contextlib.contextmanager
def critical() -> Iterator[None]:
    """A short step done whole with respect to an abort: creating a resource and registering its clean-up.

    The main thread's :func:`run_abort_actions` waits for a step in progress
    to end, so it sees the resource and its action together or neither; a
    step begun after the abort never runs (the thread waits for the process
    to end). Keep the step short: a ``mkdir``, an ``open``, a rename.

    Yields
    ------
    None
    """
    _LOCK.acquire()
    if _ABORTING[0]:
        _LOCK.release()
        threading.Event().wait()  # the process is ending: start nothing new
    try:
        yield
    finally:
        _LOCK.release()


def make_folder(path: str | os.PathLike[str]) -> None:
    """Create a folder and its parents (none if it exists) in a :func:`critical` step.

    A writer that makes sure of its folder (``mkdir(exist_ok=True)``) would
    otherwise bring back a staging folder that an abort's clean-up has just
    removed, if it ran late enough (a kernel of the command's thread returning
    after the clean-up, before the process ends): after an abort this call
    never returns, so nothing is written into a folder nobody will remove.

    Parameters
    ----------
    path : path-like
        The folder.
    """
    with critical():
        os.makedirs(path, exist_ok=True)


@contextlib.contextmanager
def on_abort(action: Callable[[], object]) -> Iterator[None]:
    """Register ``action`` to run if the process is stopped by a signal while the block runs.

    Parameters
    ----------
    action : callable
        Called with no argument, from the main thread; must be quick and must
        not raise (an exception is ignored).

    Yields
    ------
    None
    """
    with _LOCK:
        key = _NEXT[0]
        _NEXT[0] += 1
        _ACTIONS[key] = action
    try:
        yield
    finally:
        with _LOCK:
            _ACTIONS.pop(key, None)


def run_abort_actions() -> None:
    """Run every registered action, newest first (each at most once; errors ignored); no new step starts after."""
    with _LOCK:  # waits for a critical step of another thread to end
        _ABORTING[0] = True
        actions = [_ACTIONS.pop(k) for k in sorted(_ACTIONS, reverse=True)]
    # the actions are idempotent (remove a folder, a file): a second pass, a moment later, also removes
    # what a step still running in another thread made meanwhile
    for attempt in range(2):
        if attempt:
            time.sleep(0.05)
        for action in actions:
            with contextlib.suppress(Exception):
                action()


def kill_descendants(rounds: int = 3) -> int:
    """SIGKILL every process this one started, and theirs (Dask nannies and workers, process pools).

    The command line calls it last when a signal stops it, so that no worker
    outlives the command. No thread of this process starts a process through
    :mod:`multiprocessing` any more (a Dask nanny restarting the worker it
    saw die, a resource tracker started again: the thread waits for the
    process to end); every process is stopped (SIGSTOP) before any is
    killed, so that a helper still running cannot react to the death of
    another; and what was started meanwhile is killed in a next round.

    Parameters
    ----------
    rounds : int
        Rounds of stopping and killing, while new processes appear [rounds].

    Returns
    -------
    int
        How many processes were sent SIGKILL.
    """
    import psutil

    _no_new_processes()
    killed = 0
    for _ in range(rounds):
        children = psutil.Process().children(recursive=True)
        if not children:
            break
        for step in (psutil.Process.suspend, psutil.Process.kill):
            for child in children:
                with contextlib.suppress(psutil.Error):
                    step(child)
        killed += len(children)
        psutil.wait_procs(children, timeout=0.2)
    return killed


def _no_new_processes() -> None:
    """From now on a thread of this process that starts a process with :mod:`multiprocessing` waits for the end."""
    util = sys.modules.get("multiprocessing.util")
    if util is not None:  # popen_spawn_posix, forkserver and resource_tracker call util.spawnv_passfds
        setattr(util, "spawnv_passfds", _wait_for_the_end)  # noqa: B010 - the stub is not typed


def _wait_for_the_end(*args: object, **kwargs: object) -> int:
    threading.Event().wait()  # the process is ending (os._exit): start nothing new
    return -1  # pragma: no cover - never reached
