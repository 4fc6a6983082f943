"""What the command modules share: exit codes, progress on stderr, loading a problem, the budgets, one-line messages."""

from __future__ import annotations

import argparse
import math
import sys
import time
from typing import Any, NamedTuple

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_NO_PATH",
    "EXIT_OK",
    "Command",
    "Progress",
    "budget_arguments",
    "check_budgets",
    "load_problem",
    "no_path_text",
    "one_line",
]

#: Exit status: a plan was made (or the check passed, or the figures were drawn).
EXIT_OK = 0
#: Exit status: the problem is well formed but has no plan (the reason is printed).
EXIT_NO_PATH = 1
#: Exit status: bad input (problem file, terrain file, arguments).
EXIT_BAD_INPUT = 2
#: Exit status: an internal error (a bug: please report it with the ``--debug`` traceback).
EXIT_INTERNAL = 3
#: Exit status: interrupted (SIGINT), as the shell reports it.
EXIT_INTERRUPTED = 130
#: Exit status: terminated (SIGTERM), as the shell reports it.
EXIT_TERMINATED = 143


class Command(NamedTuple):
    """What the parser shows of a subcommand (each command module has one, ``COMMAND``)."""

    name: str
    help: str
    description: str
    epilog: str


class Progress:
    """Stage messages on stderr, only when stderr is a terminal and not ``--quiet``.

    Parameters
    ----------
    quiet : bool
        No messages at all.
    """

    def __init__(self, quiet: bool) -> None:
        self.enabled = (not quiet) and _isatty(sys.stderr)
        self._t0 = time.perf_counter()

    def stage(self, name: str) -> None:
        """Print ``name`` with the time [s] since the command started."""
        if self.enabled:
            print(f"roughnav: [{time.perf_counter() - self._t0:6.1f} s] {name}", file=sys.stderr, flush=True)


def _isatty(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def load_problem(path: str, mode: str | None = None) -> Any:
    """The :class:`~roughnav.io.problem.Problem` of a problem file, ``[planner] mode`` overridden by ``mode``."""
    import dataclasses

    from roughnav.io.problem import Problem

    problem = Problem.load(path)
    if mode is not None:
        problem = dataclasses.replace(problem, planner=dataclasses.replace(problem.planner, mode=mode))
    return problem


def budget_arguments(p: argparse.ArgumentParser) -> None:
    """The ``--memory-limit-mb`` and ``--time-limit-s`` arguments of the commands that refuse before planning."""
    p.add_argument(
        "--memory-limit-mb",
        type=float,
        default=None,
        metavar="MB",
        help="refuse (exit 2, before planning) a problem estimated to need more memory "
        "(default: $ROUGHNAV_MEMORY_LIMIT_MB or 8192)",
    )
    p.add_argument(
        "--time-limit-s",
        type=float,
        default=None,
        metavar="S",
        help="refuse (exit 2, before planning) a problem whose plane fit, dilation or visibility stage is "
        "estimated to take longer (default: $ROUGHNAV_TIME_LIMIT_S or 60)",
    )


def check_budgets(problem: Any, args: argparse.Namespace) -> Any:
    """Refuse a problem over the memory bound or the stage time limit; return its memory estimate.

    Raises
    ------
    MemoryBudgetError, WorkBudgetError
        (InputErrors: exit 2 with one line) With the numbers and what would fit.
    """
    from roughnav.planning.budget import check_memory, check_work, estimate_problem_memory, estimate_problem_work

    est = check_memory(estimate_problem_memory(problem), args.memory_limit_mb)
    check_work(estimate_problem_work(problem), args.time_limit_s)
    return est


def no_path_text(exc: Any) -> str:
    """The reason of a NoPathError, for the one line on stderr."""
    reason = exc.reason
    if reason == "uncertainty":
        best = exc.best_goal_uncertainty
        extra = (
            f"best reachable goal uncertainty {best:.3g} m"
            if math.isfinite(best)
            else "the wavefront never reached the goal within I_max"
        )
        return f"uncertainty ({extra})"
    if reason == "trajectory":
        return "trajectory" + (f" (portion {exc.portion})" if exc.portion is not None else " (start or goal placement)")
    if reason == "budget":
        return f"budget ({exc.expanded} expansions)"
    return str(reason)


def one_line(text: str) -> str:
    """``text`` with every run of whitespace (newlines included) made one space."""
    return " ".join(text.split())


def coord(value: float, resolution: float) -> str:
    """A map coordinate [m] printed with the precision the grid has: one decimal finer than the cell size.

    Parameters
    ----------
    value : float
        Coordinate [m] (UTM northings of millions of metres included: never in exponent notation).
    resolution : float
        Cell size [m].

    Returns
    -------
    str
        E.g. ``"4649012"`` for 74.6 m cells, ``"12.35"`` for 0.1 m cells.

    Examples
    --------
    >>> coord(4649012.3, 74.6), coord(12.3456, 0.1), coord(-3.0, 0.01)
    ('4649012', '12.35', '-3.000')
    """
    if not math.isfinite(value):
        return f"{value}"
    decimals = 0 if resolution >= 10 else min(6, max(0, 1 - math.floor(math.log10(resolution))))
    return f"{value:.{decimals}f}"
