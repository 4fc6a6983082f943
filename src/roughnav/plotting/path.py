"""Figures of the path planner: wavefront uncertainty maps (paper Fig. 6-b, 6-c), the path
on the terrain with the visibility regions (Fig. 6-d) and the uncertainty along the path (Fig. 8).

Landmark colours are those of :func:`roughnav.plotting.palette.landmark_colours`,
by the problem's landmark order.
"""

from __future__ import annotations

from collections.abc import Sequence
from os import PathLike
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import Colormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.text import Text

from roughnav.planning.path import Path, Wavefront
from roughnav.planning.path.approach import closest_approach
from roughnav.plotting.palette import (
    DEAD_RECKONING_COLOUR,
    landmark_colours,
    landmark_names,
    portion_landmark,
)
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
from roughnav.plotting.visibility import draw_visibility
from roughnav.sensing.uncertainty import UncertaintyParams
from roughnav.terrain.grid import Terrain

__all__ = [
    "draw_closest_approach",
    "draw_path",
    "draw_wavefront",
    "plot_path",
    "plot_path_uncertainty",
    "plot_wavefront",
    "plot_wavefronts",
]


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


def draw_closest_approach(ax: Axes, wavefront: Wavefront, terrain: Terrain, goal: Sequence[float]) -> list[Line2D]:
    """Mark where a wavefront without a path came closest to the goal, with its lowest I there.

    Parameters
    ----------
    ax : matplotlib Axes
    wavefront : Wavefront
        A propagation that found no path.
    terrain : Terrain
        Its grid.
    goal : (x, y[, theta])
        The goal [m].

    Returns
    -------
    list of Line2D
        The mark (``gid`` ``"closest-approach"``), labelled with the distance
        to the goal and I [m]; empty when the wavefront reached no cell.
    """
    near = closest_approach(wavefront, terrain, goal)
    if near is None:
        return []
    where = "at the goal" if near.distance == 0.0 else f"{near.distance:.1f} m from the goal"
    (mark,) = ax.plot(
        [near.x],
        [near.y],
        "X",
        ls="none",
        color="tab:red",
        mec="white",
        ms=11,
        zorder=9,
        label=f"closest approach: {where}, I = {near.uncertainty:.3g} m",
    )
    mark.set_gid("closest-approach")
    if near.distance > 0.0:
        ax.plot([near.x, goal[0]], [near.y, goal[1]], ":", color="tab:red", lw=1.2, zorder=8)
    return [mark]


def _portion_handles(path: Path, colours: dict[str, str]) -> list[Line2D]:
    """Legend lines of a path's portions: dead reckoning, then localized on each landmark the path uses."""
    used = {portion_landmark(colours, p.landmarks) for p in path.portions if not p.dead_reckoning}
    handles = [Line2D([], [], color=DEAD_RECKONING_COLOUR, lw=2.2, label="path, dead reckoning")]
    handles += [
        Line2D([], [], color=c, lw=3.2, label=f"path, localized on {n}") for n, c in colours.items() if n in used
    ]
    return handles


def draw_path(
    ax: Axes,
    path: Path,
    *,
    colour_by_portion: bool = True,
    landmark_names: Sequence[str] | None = None,
) -> list[Line2D]:
    """Draw a path: dead-reckoning portions in black, landmark portions in their landmark's colour.

    Parameters
    ----------
    ax : matplotlib Axes
    path : Path
    colour_by_portion : bool
        False: one black line.
    landmark_names : sequence of str, optional
        The problem's landmark names in order (they fix the colours); default:
        the names in order of appearance along the path.

    Returns
    -------
    list of Line2D
        Legend handles (one line per kind of portion drawn).
    """
    if not colour_by_portion:
        (line,) = ax.plot(path.x, path.y, "-", color=DEAD_RECKONING_COLOUR, lw=2, zorder=4, label="path")
        return [line]
    colours = landmark_colours(_names(path, landmark_names))
    for p in path.portions:
        # include the next cell so that consecutive portions join
        sl = slice(p.start, min(p.end + 1, len(path)))
        name = None if p.dead_reckoning else portion_landmark(colours, p.landmarks)
        if name is None:
            ax.plot(path.x[sl], path.y[sl], "-", color=DEAD_RECKONING_COLOUR, lw=2.2, zorder=4)
        else:
            (line,) = ax.plot(path.x[sl], path.y[sl], "-", color=colours[name], lw=3.2, zorder=4)
            line.set_gid(f"portion:{name}")
            ax.plot(path.x[sl], path.y[sl], "-", color="black", lw=0.8, zorder=4)
    return _portion_handles(path, colours)


def _names(path: Path, landmark_names: Sequence[str] | None) -> list[str]:
    """Landmark names in colour order: as given, else by first appearance along the path."""
    if landmark_names is not None:
        return list(landmark_names)
    seen: list[str] = []
    for cell in path.landmarks:
        seen.extend(n for n in cell if n not in seen)
    return seen


def _wavefront_panel(
    ax: Axes,
    wf: Wavefront,
    terrain: Terrain,
    vmax: float,
    regions: Sequence[Any],
    landmarks: Sequence[Any],
    start: Sequence[float] | None,
    goal: Sequence[float] | None,
) -> tuple[Any, list[Any]]:
    """One wavefront map with the regions' outlines, landmarks, path or closest approach; image and handles."""
    im = draw_wavefront(ax, wf, terrain, vmax=vmax)
    names = landmark_names(regions if regions else landmarks)
    colours = landmark_colours(names)
    handles: list[Any] = []
    for reg, name in zip(regions, names):
        if np.asarray(reg.mask).any():
            outline = ax.contour(
                terrain.x,
                terrain.y,
                np.asarray(reg.mask, dtype=float),
                levels=[0.5],
                colors=[colours[name]],
                linewidths=1.0,
                zorder=2,
            )
            outline.set_gid(f"region:{name}")
    if regions:
        handles.append(Line2D([], [], color="0.4", lw=1.0, label="visibility region outline"))
    if landmarks or regions:
        handles += landmark_marks(ax, landmarks if landmarks else regions, colours)
    if wf.path is not None:
        handles += draw_path(ax, wf.path, colour_by_portion=False)
    elif goal is not None:
        handles += draw_closest_approach(ax, wf, terrain, goal)
    handles += end_marks(ax, start, goal)
    return im, handles


def _vmax(wavefronts: Sequence[Wavefront], uncertainty: UncertaintyParams | None) -> float:
    """Top of a shared uncertainty colour scale [m]: I_max when finite, else the largest I reached."""
    if uncertainty is not None and np.isfinite(uncertainty.max):
        return float(uncertainty.max)
    vals = [np.nanmax(w.min_uncertainty) for w in wavefronts if w.reached.any()]
    return float(max(vals)) if vals else 1.0


def _verdict(wf: Wavefront) -> str:
    return "goal reached" if wf.path is not None else f"no path ({wf.reason})"


def plot_wavefront(
    wavefront: Wavefront,
    terrain: Terrain,
    path_png: str | PathLike[str] | None = None,
    *,
    regions: Sequence[Any] = (),
    landmarks: Sequence[Any] = (),
    start: Sequence[float] | None = None,
    goal: Sequence[float] | None = None,
    uncertainty: UncertaintyParams | None = None,
    title: str | None = None,
    ax: Axes | None = None,
) -> Figure:
    """One wavefront's uncertainty map; without a path, where it came closest to the goal and its I there.

    Parameters
    ----------
    wavefront : Wavefront
    terrain : Terrain
        Its grid.
    path_png : path-like, optional
        Write the figure there as a PNG.
    regions : sequence of VisibilityRegion
        Outlined in their landmark's colour.
    landmarks : sequence of Landmark
        Marked (default: the regions' landmarks).
    start, goal : (x, y[, theta]), optional
        Marked [m]; the closest approach is measured to ``goal``.
    uncertainty : UncertaintyParams, optional
        Its ``max`` [m] tops the colour scale.
    title : str, optional
    ax : matplotlib Axes, optional
        Draw on it (default: a new figure).

    Returns
    -------
    matplotlib Figure
    """
    size = map_figsize(terrain, extra_width=4.2)
    own = ax is None  # a figure drawn here: its legend goes in the layout's margin
    with saved_figure(path_png, 110, ax=ax, figsize=size) as (fig, ax):
        im, handles = _wavefront_panel(
            ax, wavefront, terrain, _vmax([wavefront], uncertainty), regions, landmarks, start, goal
        )
        fig.colorbar(im, ax=ax, label="lowest uncertainty I reached [m]", shrink=0.85)
        outside_legend(ax, handles, figure=own)
        ax.set_title(title or f"Wavefront: {_verdict(wavefront)}")
    return fig


def plot_wavefronts(
    blind: Wavefront,
    aware: Wavefront,
    terrain: Terrain,
    path_png: str | PathLike[str] | None = None,
    *,
    regions: Sequence[Any] = (),
    start: Sequence[float] | None = None,
    goal: Sequence[float] | None = None,
    uncertainty: UncertaintyParams | None = None,
    fig: Figure | None = None,
) -> Figure:
    """The wavefront uncertainty maps without and with localization side by side (paper Fig. 6-b, 6-c).

    Parameters
    ----------
    blind, aware : Wavefront
        Propagations ignoring the landmarks and using them (same grid).
    terrain : Terrain
    path_png : path-like, optional
        Write the figure there as a PNG.
    regions : sequence of VisibilityRegion
        Drawn as outlines on the landmark-aware panel.
    start, goal : (x, y[, theta]), optional
        Marked on both panels [m].
    uncertainty : UncertaintyParams, optional
        Its ``max`` tops the shared colour scale.
    fig : matplotlib Figure, optional
        An empty figure to draw the two panels on (default: a new one).

    Returns
    -------
    matplotlib Figure
    """
    vmax = _vmax([blind, aware], uncertainty)
    size = map_figsize(terrain, map_width=5.0, ncols=2, extra_width=1.2, extra_height=2.2)
    with saved_figure(path_png, 110, 1, 2, fig=fig, figsize=size) as (fig, axes):
        groups = []
        for ax, wf, what, regs in ((axes[0], blind, "without", ()), (axes[1], aware, "with", regions)):
            im, handles = _wavefront_panel(ax, wf, terrain, vmax, regs, regions, start, goal)
            groups.append(handles)
            ax.set_title(f"{what} localization: {_verdict(wf)}", fontsize=10)
        fig.colorbar(im, ax=axes, label="lowest uncertainty I reached [m]", shrink=0.85)
        handles = unique_handles(*groups)
        outside_legend(axes[0], handles, figure=True, below=True)
        fig.suptitle("Wavefront of the path search")
    return fig


def plot_path(
    path: Path,
    terrain: Terrain,
    regions: Sequence[Any],
    path_png: str | PathLike[str] | None = None,
    *,
    start: Sequence[float] | None = None,
    goal: Sequence[float] | None = None,
    title: str | None = None,
    ax: Axes | None = None,
) -> Figure:
    """The path on the terrain with the landmarks' visibility regions (paper Fig. 6-d), a legend beside.

    Parameters
    ----------
    path : Path
    terrain : Terrain
    regions : sequence of VisibilityRegion
        In the problem's landmark order; shaded, with their landmark marked and named.
    path_png : path-like, optional
        Write the figure there as a PNG.
    start, goal : (x, y[, theta]), optional
        Marked [m] (default: the path's ends).
    title : str, optional
    ax : matplotlib Axes, optional
        Draw on it (default: a new figure).

    Returns
    -------
    matplotlib Figure
    """
    own = ax is None  # a figure drawn here: its legend goes in the layout's margin
    with saved_figure(path_png, 110, ax=ax, figsize=map_figsize(terrain, extra_width=3.2)) as (fig, ax):
        draw_terrain(ax, terrain)
        handles: list[Any] = end_marks(
            ax,
            start if start is not None else (path.x[0], path.y[0]),
            goal if goal is not None else (path.x[-1], path.y[-1]),
        )
        handles += draw_visibility(ax, terrain, regions, alpha=0.25)
        handles += draw_path(ax, path, landmark_names=landmark_names(regions))
        map_axes(ax, terrain)
        outside_legend(ax, handles, figure=own)
        ax.set_title(
            title
            or f"Path: {path.length:.1f} m, Π = {path.total_potential:.1f} m, "
            f"I at the goal {path.goal_uncertainty:.2f} m"
        )
    return fig


def _place_labels(ax: Axes, labels: Sequence[Text], pad_px: float = 4.0) -> int:
    """Move portion labels down, row by row, until no two boxes intersect; the number of rows used.

    Labels are placed left to right; each goes into the highest row whose
    labels it does not overlap (horizontally, with ``pad_px`` [pixels]).
    """
    fig = ax.get_figure(root=True)
    assert fig is not None
    fig.draw_without_rendering()
    rows: list[list[tuple[float, float]]] = []
    left, right = ax.bbox.x0 + pad_px, ax.bbox.x1 - pad_px
    for text in sorted(labels, key=lambda t: float(t.get_position()[0])):
        box = text.get_window_extent()
        shift = max(left - box.x0, 0.0) + min(right - box.x1, 0.0)  # keep it over the axes
        if shift:
            centre = ax.transData.inverted().transform(((box.x0 + box.x1) / 2 + shift, 0.0))[0]
            text.set_x(centre)
            box = text.get_window_extent()
        span = (box.x0 - pad_px, box.x1 + pad_px)
        k = next((k for k, row in enumerate(rows) if all(span[1] <= a or span[0] >= b for a, b in row)), len(rows))
        if k == len(rows):
            rows.append([])
        rows[k].append(span)
        text.set_y(0.97 - 0.075 * k)
    return len(rows)


def plot_path_uncertainty(
    path: Path,
    uncertainty: UncertaintyParams,
    path_png: str | PathLike[str] | None = None,
    *,
    title: str | None = None,
    landmark_names: Sequence[str] | None = None,
    trajectory: Any = None,
    ax: Axes | None = None,
) -> Figure:
    """The uncertainty along the path with the bounds drawn (paper Fig. 8).

    Portions localized on landmarks are shaded in their landmark's colour and
    named at the top (labels stacked so that none overlaps another); the legend
    is beside the axes.

    Parameters
    ----------
    path : Path
    uncertainty : UncertaintyParams
        ``max`` (I_max) and ``goal_max`` (I_goal_max) [m] are drawn as lines.
    path_png : path-like, optional
        Write the figure there as a PNG.
    title : str, optional
    landmark_names : sequence of str, optional
        The problem's landmark names in order (they fix the colours, as in :func:`plot_path`).
    trajectory : Trajectory, optional
        With its realized uncertainty (``trajectory.uncertainty``), drawn
        over the distance travelled along its arcs beside the planned one.
    ax : matplotlib Axes, optional
        Draw on it (default: a new figure).

    Returns
    -------
    matplotlib Figure
    """
    s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(path.x), np.diff(path.y)))))
    own = ax is None  # a figure drawn here: its legend goes in the layout's margin
    with saved_figure(path_png, 110, ax=ax, figsize=(10.0, 4.2)) as (fig, ax):
        colours = landmark_colours(_names(path, landmark_names))
        labels = []
        for p in path.portions:
            name = None if p.dead_reckoning else portion_landmark(colours, p.landmarks)
            if name is None:
                continue
            a, b = s[p.start], s[min(p.end, len(path) - 1)]
            span = ax.axvspan(a, b, color=colours[name], alpha=0.25, lw=0)
            span.set_gid(f"portion:{name}")
            text = ax.text(
                (a + b) / 2, 0.97, "+".join(sorted(p.landmarks)), transform=ax.get_xaxis_transform(), ha="center"
            )
            text.set(va="top", fontsize=8, gid="portion-label")
            labels.append(text)
        ax.plot(s, path.uncertainty, "-", color="black", lw=1.8, label="I along the path (planned)")
        xmax = float(s[-1])
        top = float(np.nanmax(path.uncertainty)) if len(path) else 1.0
        realized = getattr(trajectory, "uncertainty", None)
        if realized is not None:
            st = np.concatenate(([0.0], np.cumsum(np.abs(np.asarray(trajectory.length, dtype=np.float64)))))
            ax.plot(st, realized, "-", color="tab:green", lw=1.4, label="I along the trajectory (realized)")
            xmax = max(xmax, float(st[-1]))
            top = max(top, float(np.nanmax(realized)))
        if np.isfinite(uncertainty.max):
            ax.axhline(uncertainty.max, color="tab:red", ls="--", lw=1.2, label="I_max")
            top = max(top, uncertainty.max)
        if np.isfinite(uncertainty.goal_max):
            ax.axhline(uncertainty.goal_max, color="tab:blue", ls=":", lw=1.5, label="I_goal_max")
            top = max(top, uncertainty.goal_max)
        ax.set_xlabel("distance along the path / travelled along the trajectory [m]")
        ax.set_ylabel("uncertainty I [m]")
        ax.set_xlim(0.0, max(xmax, 1e-9))
        handles, _ = ax.get_legend_handles_labels()
        used = {portion_landmark(colours, p.landmarks) for p in path.portions if not p.dead_reckoning}
        handles += [Patch(color=c, alpha=0.25, label=f"localized on {n}") for n, c in colours.items() if n in used]
        outside_legend(ax, handles, figure=own)
        ax.set_title(title or "Uncertainty along the path")
        ax.set_ylim(0.0, 1.08 * top if top > 0 else 1.0)
        if labels:
            rows = _place_labels(ax, labels)
            ax.set_ylim(0.0, 1.08 * top / max(1.0 - 0.075 * rows - 0.03, 0.3))
    return fig
