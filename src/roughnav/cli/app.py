"""The ``roughnav`` command line: the parser, the entry point and the mapping of errors to exit codes.

Commands (one module each in :mod:`roughnav.cli`, each thin over the library)
-----------------------------------------------------------------------------
``roughnav demo [--out DIR]`` (:mod:`roughnav.cli.demo`)
    The built-in two-landmark example (paper §5) end to end, with figures and
    a one-screen summary.
``roughnav plan PROBLEM.toml [--out DIR] [--mode exact|paper] [--no-figures] [--json] [--no-timings]``
    (:mod:`roughnav.cli.plan`) Plan a problem file; writes ``plan.json``,
    ``path.csv``, ``trajectory.csv``, ``plan.geojson`` and the figures into DIR.
``roughnav check PROBLEM.toml`` (:mod:`roughnav.cli.check`)
    Validate and summarise a problem without planning.
``roughnav figures DIR`` (:mod:`roughnav.cli.figures`)
    Redraw the figures of a finished plan from its ``plan.json``.
``roughnav simulate PROBLEM.toml [--runs N]`` (:mod:`roughnav.cli.simulate`)
    Landmark-aware against landmark-blind execution.
``roughnav view DIR`` (:mod:`roughnav.cli.view`)
    Open ``DIR/plan.html``, the interactive viewer, in the browser.

Exit codes: 0 success; 1 no path (:class:`~roughnav.errors.NoPathError`, the
reason is printed); 2 bad input (:class:`~roughnav.errors.InputError`, or an
:class:`OSError` reading or writing a file); 3 internal error (anything else:
a bug); 130 interrupted (SIGINT), 143 terminated (SIGTERM). Errors are one line on stderr
(``roughnav: error: ...``); ``--debug`` shows the traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import traceback
import warnings
from collections.abc import Iterator, Sequence
from typing import NoReturn

from roughnav._abort import Terminated
from roughnav.cli import batch, check, demo, figures, plan, simulate, view
from roughnav.cli._shared import (
    EXIT_BAD_INPUT,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_NO_PATH,
    EXIT_OK,
    EXIT_TERMINATED,
    Progress,
    one_line,
)
from roughnav.errors import InputError, NoPathError

__all__ = ["EXIT_BAD_INPUT", "EXIT_INTERNAL", "EXIT_INTERRUPTED", "EXIT_NO_PATH", "EXIT_OK", "EXIT_TERMINATED", "main"]

_DESCRIPTION = "Uncertainty-aware motion planning for an articulated rover on rough terrain."

_EPILOG = (
    "examples:\n  roughnav demo --out results\n"
    "  roughnav check examples/two-landmarks/problem.toml\n"
    "  roughnav plan examples/two-landmarks/problem.toml --out results/two-landmarks\n"
    "  roughnav figures results/two-landmarks\n"
    "  roughnav view results/two-landmarks\n"
    "  roughnav simulate examples/two-landmarks/problem.toml --runs 200\n\n"
    "exit codes: 0 planned, 1 no path, 2 bad input, 3 internal error, 130 interrupted"
)


class _Formatter(argparse.HelpFormatter):
    r"""argparse's formatter, with descriptions and epilogs wrapped to the terminal by paragraph.

    A description or epilog is read as blocks: a run of lines with the same
    indentation is one paragraph, wrapped to the width at that indentation
    (blank lines and indentation kept); a command line (``roughnav ...``)
    is its own block and, when too long, continues on the next lines after a
    ``\`` (as a shell reads it), indented 8 more (below the 4 of an explanation).

    Examples
    --------
    >>> f = _Formatter("roughnav", width=40)
    >>> print(f._fill_text("example:\n  roughnav plan PROBLEM.toml --out results/a --layers --nav2\n"
    ...                    "      plans it and writes every output, the GeoTIFF layers too", 40, ""))
    example:
      roughnav plan PROBLEM.toml --out \
              results/a --layers --nav2
          plans it and writes every output,
          the GeoTIFF layers too
    """

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        out: list[str] = []
        block: list[str] = []
        margin = ""

        def flush() -> None:
            if block:
                out.extend(_wrap(" ".join(block), width, indent + margin))
                block.clear()

        for line in text.splitlines():
            body = line.lstrip(" ")
            pad = line[: len(line) - len(body)]
            if not body or pad != margin or body.startswith("roughnav "):
                flush()
            margin = pad
            if not body:
                out.append("")
            elif body.startswith("roughnav "):
                out.extend(_wrap(body, width, indent + pad, command=True))
            else:
                block.append(body)
        flush()
        return "\n".join(out)


def _wrap(text: str, width: int, indent: str, command: bool = False) -> list[str]:
    """``text`` in lines of at most ``width`` columns at ``indent`` (a command: continued with ``\\``)."""
    import textwrap

    if not command:
        return textwrap.wrap(text, width, initial_indent=indent, subsequent_indent=indent, break_on_hyphens=False)
    more = indent + " " * 8
    lines = textwrap.wrap(
        text, width - 2, initial_indent=indent, subsequent_indent=more, break_long_words=False, break_on_hyphens=False
    )
    return [line + " \\" for line in lines[:-1]] + lines[-1:]


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error: ``roughnav plan: error: ... (roughnav plan --help)``, exit 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {one_line(message)} (see {self.prog} --help)\n")


@contextlib.contextmanager
def _warnings(debug: bool) -> Iterator[None]:
    """Warnings silenced unless ``--debug`` or ``python -W`` asks for them (signals: :func:`roughnav.cli.in_worker`)."""
    with warnings.catch_warnings():
        if not debug and not sys.warnoptions:
            warnings.simplefilter("ignore")
        yield


def _parser() -> argparse.ArgumentParser:
    from roughnav import __version__

    # the options are accepted before and after the command; SUPPRESS keeps a subcommand from resetting them
    common = _Parser(add_help=False)
    common.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help="show the traceback of an error"
    )
    common.add_argument(
        "--quiet", "-q", action="store_true", default=argparse.SUPPRESS, help="no progress messages on stderr"
    )
    parser = _Parser(prog="roughnav", description=_DESCRIPTION, formatter_class=_Formatter, epilog=_EPILOG)
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress messages on stderr")
    parser.add_argument("--version", action="version", version=f"roughnav {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in (demo, plan, check, figures, simulate, batch, view):
        name, summary, description, epilog = module.COMMAND
        p = sub.add_parser(
            name,
            parents=[common],
            help=summary,
            description=description,
            epilog=epilog,
            formatter_class=_Formatter,
        )
        module.arguments(p)
        p.set_defaults(run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``roughnav`` command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 done, 1 no path, 2 bad input, 3 internal error, 130 interrupted.
    """
    parser = _parser()
    try:
        args = parser.parse_args(None if argv is None else list(argv))
    except SystemExit as exc:  # argparse: --help / --version (0) or bad arguments (2)
        return int(exc.code) if isinstance(exc.code, int) else EXIT_BAD_INPUT
    if getattr(args, "run", None) is None:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    progress = Progress(args.quiet)
    try:
        with _warnings(args.debug):
            try:
                return _run_in_worker(args, progress)
            finally:
                progress.close()  # before any message: whole lines on stderr
    except KeyboardInterrupt:
        print("roughnav: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Terminated:
        print("roughnav: terminated", file=sys.stderr)
        return EXIT_TERMINATED
    except Exception as exc:
        return _report(exc, args.debug)


def _run_in_worker(args: argparse.Namespace, progress: Progress) -> int:
    """The command, run by :func:`roughnav.cli.in_worker` (signals handled by the main thread)."""
    from roughnav.cli import in_worker

    return in_worker(lambda: int(args.run(args, progress)))


def _report(exc: BaseException, debug: bool) -> int:
    """Print one line for ``exc`` on stderr (and the traceback with ``debug``); return the exit code.

    :class:`NoPathError` is 1 (an :class:`~roughnav.errors.EndpointError` is
    both, and counts as no path); :class:`InputError` and :class:`OSError`
    are 2; anything else, a plain :class:`ValueError` included, is a bug: 3.
    """
    if debug:
        traceback.print_exception(exc, file=sys.stderr)
    if isinstance(exc, NoPathError):
        print(f"roughnav: no path ({exc.reason}): {one_line(str(exc))}", file=sys.stderr)
        return EXIT_NO_PATH
    if isinstance(exc, (InputError, OSError)):
        print(f"roughnav: error: {one_line(str(exc) or type(exc).__name__)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(
        f"roughnav: internal error ({type(exc).__name__}): {one_line(str(exc))} (run with --debug for the traceback)",
        file=sys.stderr,
    )
    return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
