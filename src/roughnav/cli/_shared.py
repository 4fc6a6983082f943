"""What the command modules share: exit codes, progress on stderr, loading a problem, the budgets, one-line messages."""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
import threading
import time
from collections.abc import Iterator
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
    """Live progress on stderr (rich): one row per stage, only when stderr is a terminal and not ``--quiet``.

    Each stage gets a row with a spinner and its elapsed time, replaced by a
    tick and what it did when it ends; the trajectory's portions are a bar
    ("portion 7/39"); a row "compiling kernels (first run only)" shows while
    numba compiles (a cold cache). :meth:`stage` starts a row of the command
    itself (reading, writing, figures); :meth:`event` is the library's
    callback (``plan_problem(..., progress=progress.event)``, events of
    :mod:`roughnav.progress`). Rows go to stderr only: stdout is untouched.
    :meth:`close` ends the display (the command calls it before printing its
    summary; the command runner calls it again when the command ends); a
    signal ends it too (an abort action of :mod:`roughnav._abort`), so the
    terminal is left with whole lines and a visible cursor.

    Parameters
    ----------
    quiet : bool
        No progress at all.
    """

    #: Redraws a second [1/s] (rich's thread): the spinner and the elapsed time move between events.
    refresh_per_second = 2.0

    def __init__(self, quiet: bool) -> None:
        self.enabled = (not quiet) and _isatty(sys.stderr)
        self._lock = threading.RLock()
        self._bars: Any = None  # rich.progress.Progress while shown
        self._row: Any = None  # the row of the running stage
        self._label = ""
        self._compile_row: Any = None
        self._compile_t0 = 0.0
        self._compiled = 0.0  # [s] compiling kernels in the running stage
        self._closed = False
        self._abort = contextlib.ExitStack()

    def stage(self, name: str) -> None:
        """End the running stage's row and start one for ``name`` (a step of the command)."""
        with self._lock:
            bars = self._open()
            if bars is not None:
                self._start(bars, name, None)

    def event(self, ev: Any) -> None:
        """Show one :class:`~roughnav.progress.ProgressEvent` of the library (its ``progress`` callback)."""
        from roughnav.progress import STAGE_LABELS

        with self._lock:
            bars = self._open()
            if bars is None:
                return
            if ev.kind == "start":
                self._start(bars, STAGE_LABELS.get(ev.stage, ev.stage), ev.total)
            elif ev.kind == "advance" and self._row is not None:
                what = f"{self._label}: portion {ev.done}/{ev.total}" if ev.stage == "trajectory" else self._label
                bars.update(self._row, completed=ev.done, description=what, refresh=True)  # each portion shown
            elif ev.kind == "compiling":
                self._compile_t0 = time.perf_counter()
                bars.reset(self._compile_row, visible=True)
            elif ev.kind == "compiled":
                self._compiled += time.perf_counter() - self._compile_t0
                bars.update(self._compile_row, visible=False)
            elif ev.kind == "end":
                self._finish(bars, ev.note)

    def __call__(self, done: int, total: int, label: str) -> None:
        """The simulator's runs callback (:func:`roughnav.sim.runs.monte_carlo`): a bar of ``done``/``total`` runs."""
        self.count(f"runs {label}".strip(), done, total, "runs")

    def count(self, name: str, done: int, total: int, unit: str) -> None:
        """A row ``name`` with a bar: ``done`` of ``total`` ``unit`` finished (ends at ``total``)."""
        with self._lock:
            bars = self._open()
            if bars is None:
                return
            if self._label != name or self._row is None:
                self._start(bars, name, total)
            bars.update(self._row, completed=done, description=f"{name}: {done}/{total}")
            if done >= total:
                self._finish(bars, f"{total} {unit}")

    def close(self) -> None:
        """End the display (every row whole, the cursor shown); nothing more is shown after. Idempotent."""
        with self._lock:
            self._closed = True
            bars, self._bars = self._bars, None
            if bars is not None:
                self._finish(bars, "")
                bars.stop()
            self._abort.close()

    # -- the rows
    def _open(self) -> Any:
        """The live display, started on first use (None: disabled or closed)."""
        if not self.enabled or self._closed:
            return None
        if self._bars is None:
            from rich.console import Console
            from rich.progress import Progress as Bars
            from rich.progress import SpinnerColumn, TextColumn
            from rich.table import Column

            from roughnav._abort import on_abort

            bar, seconds = _rich_columns()
            self._bars = Bars(
                SpinnerColumn(finished_text="[green]✓"),
                TextColumn("{task.description}", table_column=Column(ratio=1, no_wrap=True, overflow="ellipsis")),
                bar(bar_width=24),
                seconds(),
                console=Console(stderr=True),
                redirect_stdout=False,
                redirect_stderr=False,
                expand=True,  # the description takes what the other columns leave, cut with an ellipsis
                refresh_per_second=self.refresh_per_second,
            )
            self._compile_row = self._bars.add_task("  compiling kernels (first run only)", visible=False, total=None)
            self._abort.enter_context(on_abort(self.close))  # a signal: the terminal left clean
            self._abort.enter_context(_closed_by_stdout(self))
            self._bars.start()
        return self._bars

    def _start(self, bars: Any, label: str, total: int | None) -> None:
        self._finish(bars, "")
        self._label, self._compiled = label, 0.0
        self._row = bars.add_task(label, total=total, bar=total is not None)

    def _finish(self, bars: Any, note: str) -> None:
        if self._row is None:
            return
        bars.update(self._compile_row, visible=False)
        text = self._label + (f": {note}" if note else "")
        if self._compiled >= 0.05:
            text += f" ({self._compiled:.1f} s compiling kernels)"
        task = bars.tasks[[t.id for t in bars.tasks].index(self._row)]
        done = task.total if task.total is not None else 1
        bars.update(self._row, total=done, completed=done, description=text)
        # a finished row is printed once above the live rows and leaves them: each redraw draws the running
        # stage only (a redraw of every row costs the planning thread time on a loaded machine)
        bars.console.print(bars.make_tasks_table([task]))
        bars.remove_task(self._row)
        bars.refresh()  # the live rows without it at once
        self._row = None


class _StdoutGuard:
    """``sys.stdout`` while the display is shown: the first write ends the display, then passes through.

    The command's own output (a summary, ``--json``) goes to the real stdout
    unchanged, never into the live rows of a terminal showing both.
    """

    def __init__(self, stream: Any, progress: Progress) -> None:
        self._stream = stream
        self._progress = progress

    def write(self, text: str) -> int:
        self._progress.close()
        return int(self._stream.write(text))

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


@contextlib.contextmanager
def _closed_by_stdout(progress: Progress) -> Iterator[None]:
    """Guard ``sys.stdout`` (:class:`_StdoutGuard`) while the block runs; restore it after."""
    real = sys.stdout
    guard = _StdoutGuard(real, progress)
    sys.stdout = guard
    try:
        yield
    finally:
        if sys.stdout is guard:
            sys.stdout = real


def _rich_columns() -> tuple[type, type]:
    """The two columns of :class:`Progress` (rich imported on first use)."""
    from rich.progress import BarColumn, ProgressColumn
    from rich.text import Text

    class PortionBar(BarColumn):
        """A bar only on the rows that count units (the trajectory's portions)."""

        def render(self, task: Any) -> Any:
            return super().render(task) if task.fields.get("bar") and not task.finished else Text("")

    class Seconds(ProgressColumn):
        """The row's elapsed time [s], e.g. ``"12.3 s"``."""

        def render(self, task: Any) -> Any:
            elapsed = task.finished_time if task.finished else task.elapsed
            return Text("" if elapsed is None else f"{elapsed:7.1f} s", style="progress.elapsed")

    return PortionBar, Seconds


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
