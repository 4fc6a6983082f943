"""Figures of the path planner: wavefront uncertainty maps (paper Fig. 6-b, 6-c), the path
on the terrain with the visibility regions (Fig. 6-d) and the uncertainty along the path (Fig. 8).
"""

from __future__ import annotations

from collections.abc import Sequence
from os import PathLike
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import Colormap

from roughnav.planning.path import Path, Wavefront
from roughnav.plotting.terrain import draw_terrain, map_axes, saved_figure, terrain_extent
from roughnav.sensing.uncertainty import UncertaintyParams
from roughnav.terrain.grid import Terrain

__all__ = ["draw_path", "draw_wavefront", "plot_path", "plot_path_uncertainty", "plot_wavefronts"]

_REGION_COLOURS = ("tab:orange", "tab:purple", "tab:cyan", "tab:olive", "tab:pink", "tab:brown")


def _mark_ends(ax: Axes, terrain: Terrain, start: Sequence[float] | None, goal: Sequence[float] | None) -> None:
    for q, marker, label in ((start, "o", "start"), (goal, "*", "goal")):
        if q is not None:
            ax.plot(
                [q[0]], [q[1]], marker, color="white", mec="black", ms=11 if marker == "*" else 8, label=label, zorder=5
            )


def _draw_regions(ax: Axes, terrain: Terrain, regions: Sequence[Any]) -> None:
    x, y = terrain.x, terrain.y
    for i, reg in enumerate(regions):
        colour = _REGION_COLOURS[i % len(_REGION_COLOURS)]
        mask = np.asarray(reg.mask, dtype=float)
        if mask.any():
            ax.contourf(x, y, mask, levels=[0.5, 1.5], colors=[colour], alpha=0.25, zorder=2)
            ax.contour(x, y, mask, levels=[0.5], colors=[colour], linewidths=1.0, zorder=2)
        lm = getattr(reg, "landmark", None)
        if lm is not None:
            ax.plot([lm.x], [lm.y], "^", color=colour, mec="black", ms=9, zorder=5)
            ax.annotate(lm.name, (lm.x, lm.y), xytext=(5, 5), textcoords="offset points", fontsize=8, zorder=5)


def draw_wavefront(
    ax: Axes, wavefront: Wavefront, terrain: Terrain, *, vmax: float | None = None, cmap: str | Colormap = "Greys"
) -> Any:
    """Draw a wavefront's uncertainty map over the terrain (light: low I, dark: high I).

    Parameters
    ----------
    ax : matplotlib Axes
    wavefront : Wavefront
        Result of :func:`roughnav.pathplan.propagate`; its ``min_uncertainty``
        [m] is drawn where the wavefront reached.
    terrain : Terrain
        The grid (for the extent and the hillshaded background).
    vmax : float, optional
        Top of the colour scale [m] (default: the largest I drawn).
    cmap : str or Colormap
        Colour map of the uncertainty.

    Returns
    -------
    matplotlib image (for a colour bar)
    """
    draw_terrain(ax, terrain, shade=0.8, alpha=0.5)
    unc = np.where(wavefront.reached, wavefront.min_uncertainty, np.nan)
    im = ax.imshow(
        unc,
        origin="lower",
        extent=terrain_extent(terrain),
        cmap=cmap,
        vmin=0.0,
        vmax=vmax if vmax is not None else (np.nanmax(unc) if np.isfinite(unc).any() else 1.0),
        interpolation="nearest",
        zorder=1,
    )
    map_axes(ax, terrain)
    return im


def _names(path: Path, landmark_names: Sequence[str] | None) -> list[str]:
    """Landmark names in colour order: as given, else by first appearance along the path."""
    if landmark_names is not None:
        return list(landmark_names)
    seen: list[str] = []
    for cell in path.landmarks:
        seen.extend(n for n in cell if n not in seen)
    return seen


def _portion_colour(names: list[str], landmarks: frozenset[str]) -> str:
    first = min((names.index(n) for n in landmarks if n in names), default=0)
    return _REGION_COLOURS[first % len(_REGION_COLOURS)]


def draw_path(
    ax: Axes, path: Path, *, colour_by_portion: bool = True, landmark_names: Sequence[str] | None = None
) -> None:
    """Draw a path: dead-reckoning portions in black, landmark portions in colour.

    Parameters
    ----------
    ax : matplotlib Axes
    path : Path
    colour_by_portion : bool
        False: one black line.
    landmark_names : sequence of str, optional
        Landmark order for the colours (as the regions are drawn).
    """
    if not colour_by_portion:
        ax.plot(path.x, path.y, "-", color="black", lw=2, zorder=4)
        return
    names = _names(path, landmark_names)
    for p in path.portions:
        # include the next cell so that consecutive portions join
        sl = slice(p.start, min(p.end + 1, len(path)))
        if p.dead_reckoning:
            ax.plot(path.x[sl], path.y[sl], "-", color="black", lw=2.2, zorder=4)
        else:
            colour = _portion_colour(names, p.landmarks)
            ax.plot(path.x[sl], path.y[sl], "-", color=colour, lw=3.2, zorder=4)
            ax.plot(path.x[sl], path.y[sl], "-", color="black", lw=0.8, zorder=4)


def plot_wavefronts(
    blind: Wavefront,
    aware: Wavefront,
    terrain: Terrain,
    path_png: str | PathLike[str],
    *,
    regions: Sequence[Any] = (),
    start: Sequence[float] | None = None,
    goal: Sequence[float] | None = None,
    uncertainty: UncertaintyParams | None = None,
) -> None:
    """Write the wavefront uncertainty maps without and with localization (paper Fig. 6-b, 6-c).

    Parameters
    ----------
    blind, aware : Wavefront
        Propagations ignoring the landmarks and using them (same grid).
    terrain : Terrain
    path_png : path-like
        Output PNG.
    regions : sequence of VisibilityRegion
        Drawn as outlines on the landmark-aware panel.
    start, goal : (x, y[, theta]), optional
        Marked on both panels [m].
    uncertainty : UncertaintyParams, optional
        Its ``max`` tops the shared colour scale.
    """
    vmax = uncertainty.max if uncertainty is not None and np.isfinite(uncertainty.max) else None
    if vmax is None:
        vals = [np.nanmax(w.min_uncertainty) for w in (blind, aware) if w.reached.any()]
        vmax = float(max(vals)) if vals else 1.0
    with saved_figure(path_png, 110, 1, 2, figsize=(12, 5.4)) as (fig, axes):
        for ax, wf, title in ((axes[0], blind, "without localization"), (axes[1], aware, "with localization")):
            im = draw_wavefront(ax, wf, terrain, vmax=vmax)
            if wf is aware:
                for i, reg in enumerate(regions):
                    ax.contour(
                        terrain.x,
                        terrain.y,
                        np.asarray(reg.mask, dtype=float),
                        levels=[0.5],
                        colors=[_REGION_COLOURS[i % len(_REGION_COLOURS)]],
                        linewidths=1.0,
                        zorder=2,
                    )
            if wf.path is not None:
                draw_path(ax, wf.path, colour_by_portion=False)
            _mark_ends(ax, terrain, start, goal)
            verdict = "goal reached" if wf.path is not None else f"no path ({wf.reason})"
            ax.set_title(f"Wavefront {title}: {verdict}")
        fig.colorbar(im, ax=axes, label="uncertainty I [m]", shrink=0.85)


def plot_path(
    path: Path,
    terrain: Terrain,
    regions: Sequence[Any],
    path_png: str | PathLike[str],
    *,
    start: Sequence[float] | None = None,
    goal: Sequence[float] | None = None,
    title: str | None = None,
) -> None:
    """Write the path on the terrain with the landmarks' visibility regions (paper Fig. 6-d).

    Parameters
    ----------
    path : Path
    terrain : Terrain
    regions : sequence of VisibilityRegion
        Shaded, with their landmark marked and named.
    path_png : path-like
        Output PNG.
    start, goal : (x, y[, theta]), optional
        Marked [m] (default: the path's ends).
    title : str, optional
    """
    with saved_figure(path_png, 110, figsize=(6.8, 6.0)) as (_fig, ax):
        draw_terrain(ax, terrain)
        _draw_regions(ax, terrain, regions)
        draw_path(ax, path, landmark_names=[getattr(getattr(r, "landmark", None), "name", "") for r in regions])
        _mark_ends(
            ax,
            terrain,
            start if start is not None else (path.x[0], path.y[0]),
            goal if goal is not None else (path.x[-1], path.y[-1]),
        )
        map_axes(ax, terrain)
        ax.set_title(
            title
            or f"Path: {path.length:.1f} m, Π = {path.total_potential:.1f} m, I_goal = {path.goal_uncertainty:.2f} m"
        )


def plot_path_uncertainty(
    path: Path,
    uncertainty: UncertaintyParams,
    path_png: str | PathLike[str],
    *,
    title: str | None = None,
    landmark_names: Sequence[str] | None = None,
    trajectory: Any = None,
) -> None:
    """Write the uncertainty along the path with the bounds drawn (paper Fig. 8).

    Parameters
    ----------
    path : Path
    uncertainty : UncertaintyParams
        ``max`` (I_max) and ``goal_max`` (I_goal_max) are drawn as lines.
    path_png : path-like
        Output PNG.
    title : str, optional
    landmark_names : sequence of str, optional
        Landmark order for the colours (as in :func:`plot_path`).
    trajectory : Trajectory, optional
        With its realized uncertainty (``trajectory.uncertainty``), drawn
        over the distance travelled along its arcs beside the planned one.
    """
    s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(path.x), np.diff(path.y)))))
    with saved_figure(path_png, 110, figsize=(8.0, 3.6)) as (_fig, ax):
        names = _names(path, landmark_names)
        for p in path.portions:
            if not p.dead_reckoning:
                colour = _portion_colour(names, p.landmarks)
                ax.axvspan(s[p.start], s[min(p.end, len(path) - 1)], color=colour, alpha=0.25, lw=0)
                ax.text(
                    (s[p.start] + s[min(p.end, len(path) - 1)]) / 2,
                    0.02,
                    "+".join(sorted(p.landmarks)),
                    transform=ax.get_xaxis_transform(),
                    ha="center",
                    fontsize=8,
                )
        ax.plot(s, path.uncertainty, "-", color="black", lw=1.8, label="I along the path (planned)")
        xmax = float(s[-1])
        realized = getattr(trajectory, "uncertainty", None)
        if realized is not None:
            st = np.concatenate(([0.0], np.cumsum(np.abs(np.asarray(trajectory.length, dtype=np.float64)))))
            ax.plot(st, realized, "-", color="tab:orange", lw=1.4, label="I along the trajectory (realized)")
            xmax = max(xmax, float(st[-1]))
        if np.isfinite(uncertainty.max):
            ax.axhline(uncertainty.max, color="tab:red", ls="--", lw=1.2, label="I_max")
        if np.isfinite(uncertainty.goal_max):
            ax.axhline(uncertainty.goal_max, color="tab:blue", ls=":", lw=1.5, label="I_goal_max")
        ax.set_xlabel("distance along the path / travelled along the trajectory [m]")
        ax.set_ylabel("uncertainty I [m]")
        ax.set_xlim(0.0, max(xmax, 1e-9))
        ax.set_ylim(0.0, None)
        ax.legend(loc="upper right", fontsize=8)
        ax.set_title(title or "Uncertainty along the path (shaded: localization on landmarks)")
