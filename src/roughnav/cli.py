"""The ``roughnav`` command line: thin over the planner, the outputs and the figures.

Commands
--------
``roughnav demo [--out DIR]``
    The built-in two-landmark example (paper §5) end to end, with figures and
    a one-screen summary.

Exit codes: 0 success; 1 no path (the reason is printed); 2 bad input.
Errors are one line on stderr (``roughnav: error: ...``); ``--debug`` shows
the traceback.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import traceback
from pathlib import Path as FsPath
from typing import Any, Callable, Sequence

__all__ = ["main", "EXIT_OK", "EXIT_NO_PATH", "EXIT_BAD_INPUT", "EXIT_INTERNAL", "EXIT_INTERRUPTED"]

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


# ---------------------------------------------------------------------- progress


class _Progress:
    """Stage messages on stderr, only when stderr is a terminal and not ``--quiet``."""

    def __init__(self, quiet: bool) -> None:
        self.enabled = (not quiet) and _isatty(sys.stderr)
        self._t0 = time.perf_counter()

    def stage(self, name: str) -> None:
        if self.enabled:
            print(f"roughnav: [{time.perf_counter() - self._t0:6.1f} s] {name}", file=sys.stderr, flush=True)


def _isatty(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


# ---------------------------------------------------------------------- figures


def _figure(out: FsPath, name: str, written: list[str], draw: Callable[[FsPath], None]) -> None:
    """Draw one figure into ``out / name``, recording it in ``written``."""
    target = out / name
    draw(target)
    written.append(name)


def _plotting() -> Any:
    """The plotting package (imported late: it loads matplotlib)."""
    from . import plotting

    return plotting


# ---------------------------------------------------------------------- demo


def _cmd_demo(args: argparse.Namespace, progress: _Progress) -> int:
    from .builtin import two_landmarks
    from .costmap import cost_map
    from .errors import NoPathError
    from .pathplan import plan_path
    from .visibility import visibility_regions

    out = FsPath(args.out)
    out.mkdir(parents=True, exist_ok=True)
    plotting = _plotting()
    written: list[str] = []

    progress.stage("building the built-in example two_landmarks")
    ex = two_landmarks()
    terrain = ex.terrain
    t0 = time.perf_counter()
    progress.stage("cost map")
    cmap = cost_map(terrain, ex.cost)
    t_cost = time.perf_counter() - t0
    progress.stage("visibility regions")
    t0 = time.perf_counter()
    regions = visibility_regions(terrain, cmap, ex.landmarks, ex.sensor)
    t_vis = time.perf_counter() - t0

    progress.stage("path planning without landmarks (dead reckoning only)")
    t0 = time.perf_counter()
    blind_error: NoPathError | None = None
    blind_path = None
    try:
        blind_path = plan_path(terrain, ex.start, ex.goal, (), costmap=cmap, sensor=ex.sensor,
                               uncertainty=ex.uncertainty)
    except NoPathError as exc:
        blind_error = exc
    t_blind = time.perf_counter() - t0

    progress.stage("path planning with the landmarks")
    t0 = time.perf_counter()
    aware_error: NoPathError | None = None
    path = None
    aware = None
    try:
        path = plan_path(terrain, ex.start, ex.goal, ex.landmarks, costmap=cmap, regions=regions,
                         sensor=ex.sensor, uncertainty=ex.uncertainty)
    except NoPathError as exc:
        aware_error = exc
    t_aware = time.perf_counter() - t0
    aware = _aware_wavefront(terrain, cmap, regions, ex)

    progress.stage("figures")
    _figure(out, "terrain.png", written, lambda p: plotting.plot_terrain(terrain, p, title="Built-in example: terrain"))
    _figure(out, "costmap.png", written, lambda p: plotting.plot_cost_map(cmap, terrain, p))
    for name, draw in _optional_path_figures(plotting, terrain, cmap, regions, ex, blind_error, path, aware):
        _figure(out, name, written, draw)

    lines = [
        f"roughnav demo: {ex.description}",
        f"  terrain      {terrain.shape[1]} x {terrain.shape[0]} cells at {terrain.resolution:g} m "
        f"({terrain.size[0]:g} m x {terrain.size[1]:g} m)",
        f"  start/goal   ({ex.start[0]:g}, {ex.start[1]:g}) -> ({ex.goal[0]:g}, {ex.goal[1]:g}) m, "
        f"{math.dist(ex.start[:2], ex.goal[:2]):.1f} m apart",
        f"  uncertainty  k = {ex.uncertainty.k:g} m/m, I_max = {ex.uncertainty.max:g} m, "
        f"I_goal_max = {ex.uncertainty.goal_max:g} m",
        f"  cost map     {100.0 * float(cmap.traversable.mean()):.0f} % of the cells traversable ({t_cost:.2f} s)",
    ]
    for lm, reg in zip(ex.landmarks, regions):
        lines.append(f"  landmark     {lm.name!r} at ({lm.x:.1f}, {lm.y:.1f}) m: visible from "
                     f"{int(reg.mask.sum())} cells ({t_vis:.2f} s for all)")
    if blind_error is not None:
        lines.append(f"  no landmarks FAILS ({blind_error.reason}): best goal uncertainty "
                     f"{blind_error.best_goal_uncertainty:g} m, {blind_error.expanded} labels expanded ({t_blind:.2f} s)")
    elif blind_path is not None:
        lines.append(f"  no landmarks path found, goal uncertainty {blind_path.goal_uncertainty:.3f} m")
    if path is not None:
        kinds = " | ".join(", ".join(sorted(p.landmarks)) or "dead reckoning" for p in path.portions)
        lines.append(f"  landmarks    path of {len(path)} cells, {path.length:.1f} m, Π = {path.total_potential:.1f} m, "
                     f"goal uncertainty {path.goal_uncertainty:.3f} m ({t_aware:.2f} s)")
        lines.append(f"  portions     {kinds}")
    elif aware_error is not None:
        lines.append(f"  landmarks    FAILS ({aware_error.reason}): {aware_error}")
    lines.append(f"  figures      {out}/: {', '.join(written)}")
    print("\n".join(lines))
    return EXIT_OK if path is not None else EXIT_NO_PATH


def _aware_wavefront(terrain: Any, cmap: Any, regions: Any, ex: Any) -> Any:
    """The landmark-aware wavefront of the built-in example (for paper Fig. 6-c)."""
    from .pathplan import propagate
    from .visibility import distance_stack

    cells = [terrain.nearest_cell(q[0], q[1]) for q in (ex.start, ex.goal)]
    return propagate(cmap.cost, terrain.resolution, cells[0], cells[1], distances=distance_stack(regions),
                     d_max=ex.sensor.d_max, uncertainty=ex.uncertainty, mode="exact", heuristic=True,
                     origin=terrain.origin, landmark_names=[lm.name for lm in ex.landmarks])


def _optional_path_figures(plotting: Any, terrain: Any, cmap: Any, regions: Any, ex: Any, blind_error: Any,
                           path: Any, aware: Any) -> list[tuple[str, Callable[[FsPath], None]]]:
    """The visibility, wavefront and path figures (paper Figs. 4, 6 and 8), as far as the plotting package has them."""
    figs: list[tuple[str, Callable[[FsPath], None]]] = []
    if hasattr(plotting, "plot_visibility_regions"):
        figs.append(("visibility.png", lambda p: plotting.plot_visibility_regions(terrain, regions, p)))
    blind_wf = getattr(blind_error, "wavefront", None)
    if blind_wf is not None and aware is not None and hasattr(plotting, "plot_wavefronts"):
        figs.append(("wavefronts.png", lambda p: plotting.plot_wavefronts(
            blind_wf, aware, terrain, p, regions=regions, start=ex.start, goal=ex.goal, uncertainty=ex.uncertainty)))
    if path is not None and hasattr(plotting, "plot_path"):
        figs.append(("path.png", lambda p: plotting.plot_path(path, terrain, regions, p, start=ex.start, goal=ex.goal)))
    if path is not None and hasattr(plotting, "plot_path_uncertainty"):
        names = [r.landmark.name for r in regions]
        figs.append(("path_uncertainty.png", lambda p: plotting.plot_path_uncertainty(
            path, ex.uncertainty, p, landmark_names=names)))
    return figs


# ---------------------------------------------------------------------- parser


_DESCRIPTION = "Uncertainty-aware motion planning for an articulated rover on rough terrain."

_DEMO_EPILOG = """example:
  roughnav demo --out results
      plans the built-in two-landmark example and writes its figures into results/
"""


def _parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", help="show the traceback of an error")
    common.add_argument("--quiet", "-q", action="store_true", help="no progress messages on stderr")

    parser = argparse.ArgumentParser(
        prog="roughnav", description=_DESCRIPTION, parents=[common],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  roughnav demo --out results\n\nexit codes: 0 planned, 1 no path, 2 bad input",
    )
    from . import __version__

    parser.add_argument("--version", action="version", version=f"roughnav {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("demo", parents=[common], help="plan the built-in example and draw its figures",
                       description="Plan the built-in two-landmark example (paper §5) and draw its figures.",
                       epilog=_DEMO_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="results", metavar="DIR", help="output directory (default: results)")
    p.set_defaults(run=_cmd_demo)
    return parser


# ---------------------------------------------------------------------- entry point


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``roughnav`` command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 planned, 1 no path, 2 bad input, 130 interrupted.
    """
    parser = _parser()
    try:
        args = parser.parse_args(None if argv is None else list(argv))
    except SystemExit as exc:  # argparse: --help / --version (0) or bad arguments (2)
        return int(exc.code) if isinstance(exc.code, int) else EXIT_BAD_INPUT
    if getattr(args, "run", None) is None:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    progress = _Progress(args.quiet)
    try:
        return int(args.run(args, progress))
    except KeyboardInterrupt:
        print("roughnav: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # noqa: BLE001 - every failure becomes one line and an exit code
        return _report(exc, args.debug)


def _report(exc: BaseException, debug: bool) -> int:
    """Print one line for ``exc`` on stderr (and the traceback with ``debug``); return the exit code."""
    from .errors import NoPathError

    if debug:
        traceback.print_exception(exc, file=sys.stderr)
    if isinstance(exc, NoPathError):
        print(f"roughnav: no path ({exc.reason}): {_one_line(str(exc))}", file=sys.stderr)
        return EXIT_NO_PATH
    if isinstance(exc, (ValueError, OSError, TypeError)):
        print(f"roughnav: error: {_one_line(str(exc) or type(exc).__name__)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"roughnav: internal error ({type(exc).__name__}): {_one_line(str(exc))} (run with --debug for the "
          "traceback)", file=sys.stderr)
    return EXIT_INTERNAL


def _one_line(text: str) -> str:
    return " ".join(text.split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
