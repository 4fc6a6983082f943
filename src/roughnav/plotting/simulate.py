"""Figures of the execution simulation: the fan of true trajectories over the plan, the
estimation error against distance with the planner's predicted uncertainty I(s), and the
calibration of the realized I(s) (true error quantiles per configuration against planned and
realized I).
"""

from __future__ import annotations

from collections.abc import Sequence
from os import PathLike
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle

from roughnav.plotting.palette import landmark_colours, landmark_names
from roughnav.plotting.terrain import (
    draw_terrain,
    end_marks,
    landmark_marks,
    map_axes,
    map_figsize,
    outside_legend,
    saved_figure,
    terrain_extent,
    unique_handles,
)

__all__ = [
    "draw_calibration",
    "draw_error_growth",
    "draw_execution_fan",
    "plot_calibration",
    "plot_error_growth",
    "plot_execution_fans",
]

_RUN_COLOURS = {True: "tab:blue", False: "tab:red"}


def draw_execution_fan(ax: Axes, mc: Any, *, max_runs: int = 200, title: str | None = None) -> list[Any]:
    """Draw the true trajectories of a Monte Carlo over its planned trajectory.

    Parameters
    ----------
    ax : matplotlib Axes
    mc : MonteCarlo
        From :func:`roughnav.simulate.monte_carlo`; successful runs are blue,
        failed ones red.
    max_runs : int
        Draw at most this many runs (the first ones).
    title : str, optional

    Returns
    -------
    list of Artist
        Legend handles: runs (reached the goal / failed), plan, start, goal,
        goal tolerance, landmarks.
    """
    sc = mc.scenario
    draw_terrain(ax, sc.terrain, shade=0.8, alpha=0.6)
    drawn = mc.runs[:max_runs]
    for r in drawn:
        ax.plot(r.true[:, 0], r.true[:, 1], "-", color=_RUN_COLOURS[bool(r.success)], lw=0.5, alpha=0.35, zorder=3)
    handles: list[Any] = [
        Line2D([], [], color=_RUN_COLOURS[ok], lw=1.2, label=label)
        for ok, label in ((True, "run that reached the goal"), (False, "run that failed"))
        if any(bool(r.success) == ok for r in drawn)
    ]
    handles += ax.plot(sc.dense[:, 0], sc.dense[:, 1], "-", color="black", lw=1.6, zorder=4, label="plan")
    gx, gy = sc.q_goal[0], sc.q_goal[1]
    tol = Circle(
        (gx, gy),
        sc.goal_tolerance,
        fill=False,
        ec="black",
        lw=1.3,
        ls="--",
        zorder=5,
        label=f"goal tolerance ({sc.goal_tolerance:g} m)",
    )
    ax.add_patch(tol)
    handles += end_marks(ax, sc.dense[0, :2], (gx, gy))
    handles.append(tol)
    handles += landmark_marks(ax, sc.landmarks, landmark_colours(landmark_names(sc.landmarks)))
    s = mc.summary
    lo, hi = s.success_interval
    ax.set_title(title if title is not None else "", fontsize=10)
    ax.text(
        0.02,
        0.98,
        f"success {100 * s.success_rate:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]\n{s.runs} runs",
        transform=ax.transAxes,
        va="top",
        ha="left",
        fontsize=9,
        bbox=dict(facecolor="white", alpha=0.8, lw=0),
    )
    x0, x1, y0, y1 = terrain_extent(sc.terrain)
    ax.set_xlim(x0, x1)  # the map, not the runs that left it
    ax.set_ylim(y0, y1)
    map_axes(ax, sc.terrain)
    return handles


def plot_execution_fans(
    results: Sequence[tuple[str, Any]],
    path_png: str | PathLike[str] | None = None,
    *,
    max_runs: int = 200,
    fig: Figure | None = None,
) -> Figure:
    """One execution fan per Monte Carlo, side by side, one legend below.

    Parameters
    ----------
    results : sequence of (title, MonteCarlo)
        E.g. ``[("landmark-aware", cmp.aware), ("landmark-blind", cmp.blind)]``.
    path_png : path-like, optional
        Write the figure there as a PNG.
    max_runs : int
        Runs drawn per panel.
    fig : matplotlib Figure, optional
        An empty figure to draw on (default: a new one).

    Returns
    -------
    matplotlib Figure
    """
    n = len(results)
    terrain = results[0][1].scenario.terrain
    size = map_figsize(terrain, map_width=5.4, ncols=n, extra_width=0.6, extra_height=2.2)
    with saved_figure(path_png, 130, 1, n, fig=fig, figsize=size, squeeze=False) as (fig, axes):
        groups = [
            draw_execution_fan(ax, mc, max_runs=max_runs, title=title) for ax, (title, mc) in zip(axes[0], results)
        ]
        handles = unique_handles(*groups)
        outside_legend(axes[0, 0], handles, figure=True, below=True)
    return fig


def draw_error_growth(
    ax: Axes, mc: Any, *, colour: str = "tab:blue", label: str = "", max_runs: int = 40, bins: int = 40
) -> None:
    """Draw the estimation error of the runs against distance, with the planner's I(s).

    Thin lines: ``|true - estimate|`` of the first ``max_runs`` runs; thick
    line: its q-quantile over all runs per distance bin (q the simulation's
    ``quantile``); dashed: the planner's predicted I (median per bin).

    Parameters
    ----------
    ax : matplotlib Axes
    mc : MonteCarlo
    colour : str
    label : str
    max_runs : int
    bins : int
        Distance bins of the quantile curve.
    """
    q = mc.scenario.params.quantile
    for r in mc.runs[:max_runs]:
        ax.plot(r.travelled, r.error, "-", color=colour, lw=0.4, alpha=0.25)
    d = np.concatenate([r.travelled for r in mc.runs])
    e = np.concatenate([r.error for r in mc.runs])
    p = np.concatenate([r.predicted for r in mc.runs])
    edges = np.linspace(0.0, float(d.max()) if d.size else 1.0, bins + 1)
    which = np.clip(np.searchsorted(edges, d, side="right") - 1, 0, bins - 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    qe = np.full(bins, np.nan)
    pm = np.full(bins, np.nan)
    for b in np.unique(which):  # a few dozen bins
        sel = which == b
        qe[b] = np.quantile(e[sel], q)
        pm[b] = np.median(p[sel])
    ax.plot(centres, qe, "-", color=colour, lw=2.2, label=f"{label} observed {100 * q:.0f} % quantile")
    ax.plot(centres, pm, "--", color=colour, lw=1.8, label=f"{label} planner's I(s)")
    ax.set_xlabel("distance driven [m]")
    ax.set_ylabel("position error |true - estimate| [m]")


def plot_error_growth(
    results: Sequence[tuple[str, Any]],
    path_png: str | PathLike[str] | None = None,
    *,
    max_runs: int = 40,
    ax: Axes | None = None,
) -> Figure:
    """The estimation error against distance for each Monte Carlo, with the planner's I(s).

    Parameters
    ----------
    results : sequence of (label, MonteCarlo)
    path_png : path-like, optional
        Write the figure there as a PNG.
    max_runs : int
        Individual runs drawn per Monte Carlo.
    ax : matplotlib Axes, optional
        Draw on it (default: a new figure).

    Returns
    -------
    matplotlib Figure
    """
    with saved_figure(path_png, 130, ax=ax, figsize=(7.5, 4.6)) as (fig, ax):
        colours = ("tab:blue", "tab:red", "tab:green", "tab:purple")
        for i, (label, mc) in enumerate(results):
            draw_error_growth(ax, mc, colour=colours[i % len(colours)], label=label, max_runs=max_runs)
        ax.set_ylim(bottom=0.0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
        ax.set_title("Position error against distance driven", fontsize=10)
    return fig


def draw_calibration(ax: Axes, cal: Any, *, title: str = "") -> None:
    """Draw the true error quantiles along the trajectory against the planned and the realized I(s).

    Parameters
    ----------
    ax : matplotlib Axes
    cal : Calibration
        From :func:`roughnav.sim.results.calibration` (distances and radii in m).
    title : str
    """
    q = 100 * cal.quantile
    p = cal.profile
    d = p["distance"]
    ax.fill_between(d, 0.0, p["error_quantile"], color="tab:blue", alpha=0.18, lw=0)
    ax.plot(d, p["error_median"], "-", color="tab:blue", lw=1.0, label="true error, median of runs")
    ax.plot(d, p["error_quantile"], "-", color="tab:blue", lw=2.0, label=f"true error, {q:.0f} % of runs")
    ax.plot(d, p["planned"], "--", color="black", lw=1.4, label="planned I (path)")
    ax.plot(d, p["realized"], "-", color="tab:orange", lw=1.8, label="realized I (trajectory)")
    head = f"{title}: " if title else ""
    ax.set_title(
        f"{head}error > realized I in {100 * cal.exceed_pairs:.1f} % of (run, configuration) pairs,\n"
        f"in {100 * cal.exceed_any:.1f} % of {cal.runs} runs at some configuration",
        fontsize=9,
    )
    ax.set_xlabel("distance along the trajectory [m]")
    ax.set_ylabel("position error / uncertainty radius [m]")
    ax.set_ylim(bottom=0.0)
    ax.grid(alpha=0.3)


def plot_calibration(
    results: Sequence[tuple[str, Any]], path_png: str | PathLike[str] | None = None, *, fig: Figure | None = None
) -> Figure:
    """One calibration panel per plan (:func:`draw_calibration`), side by side, one legend below.

    Parameters
    ----------
    results : sequence of (title, Calibration)
    path_png : path-like, optional
        Write the figure there as a PNG.
    fig : matplotlib Figure, optional
        An empty figure to draw on (default: a new one).

    Returns
    -------
    matplotlib Figure
    """
    n = len(results)
    with saved_figure(path_png, 130, 1, n, fig=fig, figsize=(6.2 * n, 5.0), squeeze=False) as (fig, axes):
        for ax, (title, cal) in zip(axes[0], results):
            draw_calibration(ax, cal, title=title)
        handles, _ = axes[0, 0].get_legend_handles_labels()
        outside_legend(axes[0, 0], handles, figure=True, below=True)
    return fig
