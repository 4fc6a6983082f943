"""The ``roughnav`` command line: one module per command, each thin over the library.

:mod:`~roughnav.cli.app` holds the parser, the mapping of errors to exit codes
and the command runner; :mod:`~roughnav.cli.plan`, :mod:`~roughnav.cli.check`,
:mod:`~roughnav.cli.figures`, :mod:`~roughnav.cli.demo` and
:mod:`~roughnav.cli.simulate` one command each. :func:`main`, the console
script, handles SIGINT and SIGTERM from its first instruction: a signal while
the libraries load still ends with one line and exit 130 or 143.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Callable, Sequence

from roughnav._abort import Terminated, kill_descendants, run_abort_actions

__all__ = ["console", "in_worker", "main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``roughnav`` command line (:func:`roughnav.cli.app.main`), signals handled from the start.

    The libraries are imported, and the command run, in a worker thread
    (:func:`in_worker`): a signal while numpy or numba load cannot break
    their import, and one while a kernel runs cannot tear it.

    Parameters
    ----------
    argv : sequence of str, optional
        As for :func:`roughnav.cli.app.main`.

    Returns
    -------
    int
        The exit status of :func:`roughnav.cli.app.main`; 130 or 143 when a signal stops it.
    """

    def run() -> int:
        from roughnav.cli.app import main as app_main  # loads numpy, numba and the stages

        return app_main(argv)

    return in_worker(run)


def in_worker(run: Callable[[], int]) -> int:
    """Call ``run`` in a worker thread while the main thread waits for it and for SIGINT / SIGTERM.

    Python runs signal handlers in the main thread only. While ``run`` runs,
    the main thread sits in ``join`` with a short timeout, so a SIGINT or
    SIGTERM raises there within a fraction of a second — never inside an
    import or a compiled kernel of the worker. The main thread then runs the
    registered clean-up actions (:mod:`roughnav._abort`: staging folders,
    locks), kills the processes it started, prints one line and ends the process (130 or
    143) without waiting for the worker. An exception of ``run`` itself (a
    ``KeyboardInterrupt`` raised in it included) is re-raised here as if it
    had run in this thread. Off the main thread, ``run`` is simply called.

    Parameters
    ----------
    run : callable
        The command; returns the exit status.

    Returns
    -------
    int
        What ``run`` returned.
    """
    if threading.current_thread() is not threading.main_thread():
        return run()
    result: list[int] = []
    failure: list[BaseException] = []

    def work() -> None:
        try:
            result.append(int(run()))
        except BaseException as exc:  # handed to the main thread
            failure.append(exc)

    def terminate(signum: int, frame: object) -> None:
        raise Terminated

    previous = signal.signal(signal.SIGTERM, terminate)
    try:
        worker = threading.Thread(target=work, name="roughnav-command", daemon=True)
        worker.start()
        while worker.is_alive():
            worker.join(0.05)
    except (KeyboardInterrupt, Terminated) as exc:
        run_abort_actions()
        interrupted = isinstance(exc, KeyboardInterrupt)
        # fd 2 to /dev/null before the processes are killed: a process started meanwhile by a thread of this one
        # (multiprocessing's resource tracker, started again by a Dask nanny seeing its worker die) inherits it
        # and cannot print after the last line
        last = _quiet_stderr()
        kill_descendants()  # worker processes (Dask, pools) do not outlive the command
        text = "roughnav: interrupted" if interrupted else "roughnav: terminated"
        if last is None:
            print(text, file=sys.stderr, flush=True)
        else:
            with contextlib.suppress(OSError):
                os.write(last, (text + "\n").encode())
        with contextlib.suppress(Exception):
            sys.stdout.flush()
        os._exit(130 if interrupted else 143)  # the worker is not waited for
    finally:
        signal.signal(signal.SIGTERM, previous)
    if failure:
        raise failure[0]
    return result[0]


def _quiet_stderr() -> int | None:
    """Point file descriptor 2 at /dev/null; a duplicate of the previous one (None when ``sys.stderr`` is not fd 2)."""
    try:
        if sys.stderr is None or sys.stderr.fileno() != 2:
            return None
        sys.stderr.flush()
        saved = os.dup(2)
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 2)
        os.close(null)
    except (OSError, ValueError, AttributeError):  # no real stderr (captured, closed)
        return None
    return saved


def console() -> int:
    """The ``roughnav`` console script: :func:`main`, then the exit status, which a late signal cannot change.

    Once the command has finished (its outputs complete), SIGINT and SIGTERM
    are ignored for the few milliseconds the interpreter takes to exit, so
    the status is the command's, not a death by the signal.

    Returns
    -------
    int
        The exit status of :func:`main`.
    """
    code = main()
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
    return code
