"""The ``roughnav`` command line: one module per command, each thin over the library.

:mod:`~roughnav.cli.app` holds the parser, the mapping of errors to exit codes
and the command runner; :mod:`~roughnav.cli.plan`, :mod:`~roughnav.cli.check`,
:mod:`~roughnav.cli.figures`, :mod:`~roughnav.cli.demo` and
:mod:`~roughnav.cli.simulate` one command each. :func:`main`, the console
script, handles SIGINT and SIGTERM from its first instruction: a signal while
the libraries load still ends with one line and exit 130 or 143.
"""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Sequence

from roughnav._abort import Terminated

__all__ = ["console", "main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``roughnav`` command line (:func:`roughnav.cli.app.main`), signals handled from the start.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 done, 1 no path, 2 bad input, 3 internal error, 130 interrupted, 143 terminated.
    """

    def terminate(signum: int, frame: object) -> None:
        raise Terminated

    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, terminate)
    try:
        from roughnav.cli.app import main as run  # loads numpy, numba and the stages

        return run(argv)
    except KeyboardInterrupt:
        print("roughnav: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("roughnav: terminated", file=sys.stderr)
        return 143
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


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
