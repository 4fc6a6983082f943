"""``plan.html``: an interactive 3-D viewer of a plan, one self-contained file (plotly, its JavaScript embedded).

What it shows: the terrain as a surface (decimated to at most
``max_mesh`` cells a side), the outlines of the landmarks' visibility
regions draped on it, the path coloured by its planned uncertainty I, the
trajectory coloured by the landmark it tracks with chassis footprints along
it, the landmarks, start and goal; a slider along the trajectory moves the
chassis outline (and its line of sight to the tracked landmark) and updates
a readout of roll, pitch, joint angles, the planned and the realized
uncertainty at that configuration.

The landmark colours are the figures' (:func:`roughnav.plotting.palette.landmark_colours`,
in the order of the regions). The file needs no network (plotly.js is
inlined: about 4.7 MB, the bulk of the file) and its bytes are the same for
the same plan (fixed div id, coordinates rounded to :data:`DIGITS` decimals).
"""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from os import PathLike
from typing import Any

import numpy as np
from numpy.typing import NDArray

from roughnav.plotting.palette import landmark_colours
from roughnav.terrain.grid import Terrain

__all__ = ["DIGITS", "DIV_ID", "MAX_MESH", "MAX_STEPS", "outputs_html", "plan_figure", "plan_html", "write_plan_html"]

#: Largest number of surface vertices along a side of the terrain mesh (the map is decimated to it).
MAX_MESH = 256
#: Largest number of slider positions (configurations sampled evenly along the trajectory).
MAX_STEPS = 200
#: Decimals [m] of every coordinate written (1 mm).
DIGITS = 3
#: The id of the plot's div (plotly draws a random one otherwise).
DIV_ID = "roughnav-plan"
#: Number of chassis footprints drawn along the trajectory (about).
_FOOTPRINTS = 40
# wheel order of the three-axle contacts: FL, FR, ML, MR, RL, RR -> outline FL, ML, RL, RR, MR, FR (closed)
_OUTLINE = [0, 2, 4, 5, 3, 1, 0]
_NONE_COLOUR = "#262626"
_POSE_COLOUR = "#e6194b"


def _r(a: Any) -> list[float | None]:
    """Rounded coordinates as a JSON list, None for NaN (a gap in a plotly line)."""
    v = np.round(np.asarray(a, dtype=np.float64), DIGITS)
    return [None if not math.isfinite(x) else float(x) + 0.0 for x in v.tolist()]


def _lines(pieces: Sequence[NDArray[np.float64]]) -> tuple[list[Any], list[Any], list[Any]]:
    """Polylines (each an (n, 3) array) as one plotly line trace's x, y, z, separated by gaps."""
    if not pieces:
        return [], [], []
    gap = np.full((1, 3), np.nan)
    xyz = np.concatenate([p for piece in pieces for p in (piece, gap)][:-1])
    return _r(xyz[:, 0]), _r(xyz[:, 1]), _r(xyz[:, 2])


def _line(xyz: tuple[list[Any], list[Any], list[Any]], name: str, line: dict[str, Any], **extra: Any) -> Any:
    """A plotly 3-D line trace through ``xyz`` (x, y, z lists as :func:`_lines` gives), without hover text."""
    import plotly.graph_objects as go

    x, y, z = xyz
    return go.Scatter3d(x=x, y=y, z=z, name=name, line=line, **{"mode": "lines", "hoverinfo": "skip", **extra})


def _ground(terrain: Terrain, x: Any, y: Any, lift: float) -> NDArray[np.float64]:
    """Terrain height [m] under (x, y) plus ``lift``, queried inside the grid of cell centres."""
    x0, x1 = float(terrain.x[0]), float(terrain.x[-1])
    y0, y1 = float(terrain.y[0]), float(terrain.y[-1])
    z = terrain.height(np.clip(np.asarray(x, float), x0, x1), np.clip(np.asarray(y, float), y0, y1))
    return np.asarray(z, dtype=np.float64) + lift


def _footprints(trajectory: Any, robot: Any, idx: NDArray[np.int64]) -> NDArray[np.float64]:
    """Chassis outlines of configurations ``idx``: shape (len(idx), n, 3) [m]."""
    pl = trajectory.placement
    contacts = getattr(pl, "contacts", None)  # wheel contacts of the three-axle chassis
    if contacts is not None:
        return np.asarray(contacts, dtype=np.float64)[idx][:, _OUTLINE, :]
    # any other chassis: a circle of its bounding radius in its body plane
    radius = float(getattr(robot, "bounding_radius", 0.3))
    a = np.linspace(0.0, 2.0 * np.pi, 17)
    axes = np.asarray(pl.sensor_axes, dtype=np.float64)[idx]
    origin = np.asarray(pl.origin, dtype=np.float64)[idx]
    ring = np.cos(a)[None, :, None] * axes[:, None, 0, :] + np.sin(a)[None, :, None] * axes[:, None, 1, :]
    return origin[:, None, :] + radius * ring


def _deg(a: Any, i: int) -> str:
    if a is None:
        return "n/a"
    v = float(np.asarray(a)[i])
    return "n/a" if not math.isfinite(v) else f"{math.degrees(v):+.1f}°"


def _metres(v: float) -> str:
    return "n/a" if not math.isfinite(v) else f"{v:.3f} m"


def _planned_at(path: Any, trajectory: Any) -> NDArray[np.float64]:
    """The path's planned I [m] at the nearest path cell of each configuration's own portion (NaN without a path)."""
    m = len(trajectory.x)
    out = np.full(m, np.nan)
    if path is None or len(path) == 0:
        return out
    from scipy.spatial import cKDTree

    portion = np.asarray(trajectory.portion)
    pts = np.column_stack([trajectory.x, trajectory.y])
    spans = [(p.start, p.end) for p in path.portions] or [(0, len(path))]
    for k in np.unique(portion):
        a, b = spans[int(k)] if 0 <= k < len(spans) else (0, len(path))
        tree = cKDTree(np.column_stack([path.x[a:b], path.y[a:b]]))
        sel = portion == k
        _, j = tree.query(pts[sel])
        out[sel] = np.asarray(path.uncertainty)[a:b][j]
    return out


def _readout(trajectory: Any, i: int, driven: float, planned: float, realized: float) -> str:
    """The slider's text for configuration ``i`` (plotly annotation HTML)."""
    pl = trajectory.placement
    name = str(trajectory.landmark[i]) or "none (dead reckoning)"
    joints = getattr(pl, "roll_joints", None)
    rj = None if joints is None else np.asarray(joints)
    front = None if rj is None else rj[:, 0]
    rear = None if rj is None else rj[:, 1]
    return (
        f"<b>configuration {i}</b> of {len(trajectory.x) - 1} · {driven:.2f} m driven · "
        f"portion {int(trajectory.portion[i])} · tracking {html.escape(name)}<br>"
        f"roll {_deg(getattr(pl, 'roll', None), i)} · pitch {_deg(getattr(pl, 'pitch', None), i)} · "
        f"joints: front roll {_deg(front, i)}, rear roll {_deg(rear, i)}, "
        f"pitch {_deg(getattr(pl, 'pitch_joint', None), i)}<br>"
        f"uncertainty I: planned {_metres(planned)} (path) · realized {_metres(realized)} (trajectory)"
    )


def plan_figure(
    terrain: Terrain,
    trajectory: Any,
    *,
    path: Any = None,
    regions: Sequence[Any] | None = None,
    landmarks: Sequence[Any] = (),
    robot: Any = None,
    uncertainty: Any = None,
    title: str = "plan",
    max_mesh: int = MAX_MESH,
    max_steps: int = MAX_STEPS,
) -> Any:
    """The viewer's plotly figure: the 3-D plan and its slider (what :func:`plan_html` writes).

    Parameters
    ----------
    terrain : Terrain
        The elevation map [m]; drawn decimated to at most ``max_mesh``
        vertices a side.
    trajectory : Trajectory
        Drawn with its placement's body origins [m], footprints (the wheel
        contacts of the three-axle chassis, else a circle of the robot's
        ``bounding_radius`` [m]), tracked landmarks and realized
        ``uncertainty`` [m].
    path : Path, optional
        Drawn coloured by its planned uncertainty [m].
    regions : sequence of VisibilityRegion, optional
        Their outlines are draped on the terrain; their order gives the
        landmark colours.
    landmarks : sequence of Landmark
        Drawn as markers, and the targets of the line of sight.
    robot : Chassis, optional
        Only for the footprint of a chassis without wheel contacts.
    uncertainty : UncertaintyParams, optional
        ``max`` and ``goal_max`` [m], against which the realized
        uncertainty is reported.
    title : str
        The page's title.
    max_mesh : int
        Largest number of terrain vertices along a side [-].
    max_steps : int
        Largest number of slider positions [-].

    Returns
    -------
    plotly.graph_objects.Figure
    """
    import plotly.graph_objects as go

    if max_mesh < 2 or max_steps < 1:
        raise ValueError(f"max_mesh must be >= 2 and max_steps >= 1, got {max_mesh} and {max_steps}")
    h, w = terrain.shape
    s = max(1, math.ceil(max(h, w) / max_mesh))
    zs = np.asarray(terrain.elevation, dtype=np.float64)[::s, ::s]
    finite = zs[np.isfinite(zs)]
    zmin, zmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    zrange = max(zmax - zmin, 1e-3)
    lift = 0.02 * zrange
    wx, wy = float(terrain.x[-1] - terrain.x[0]) or 1.0, float(terrain.y[-1] - terrain.y[0]) or 1.0
    side = max(wx, wy)
    # vertical exaggeration: the relief drawn a quarter of the map's side, at most 10x, never flattened
    exaggeration = float(min(10.0, max(1.0, round(0.25 * side / zrange, 1))))

    names = [r.landmark.name for r in regions] if regions else [lm.name for lm in landmarks]
    colours = landmark_colours(names)
    traces: list[Any] = [
        go.Surface(
            x=np.round(terrain.x[::s], DIGITS),
            y=np.round(terrain.y[::s], DIGITS),
            z=np.round(zs, DIGITS).astype(np.float32),
            colorscale="Earth",
            showscale=False,
            name="terrain",
            hovertemplate="x %{x:.2f} m<br>y %{y:.2f} m<br>z %{z:.2f} m<extra>terrain</extra>",
            lighting={"ambient": 0.6, "diffuse": 0.7, "roughness": 0.9, "specular": 0.05},
        )
    ]
    if regions:
        from roughnav.io.outputs import region_outlines

        origin = (float(terrain.x[0]), float(terrain.y[0]))
        for reg in regions:
            rings = [
                r
                for poly in region_outlines(np.asarray(reg.mask)[::s, ::s], origin, terrain.resolution * s)
                for r in poly
            ]
            pieces = [np.column_stack([r, _ground(terrain, r[:, 0], r[:, 1], lift)]) for r in rings]
            colour = colours.get(reg.landmark.name, _NONE_COLOUR)
            line = {"color": colour, "width": 3}
            traces.append(
                _line(_lines(pieces), f"visible from {reg.landmark.name}", line, legendgroup=f"lm-{reg.landmark.name}")
            )
    if path is not None and len(path) > 0:
        xyz = (_r(path.x), _r(path.y), _r(_ground(terrain, path.x, path.y, 2 * lift)))
        colour_bar = {"title": {"text": "planned I [m]"}, "x": 1.0, "len": 0.6}
        line = {"color": _r(path.uncertainty), "colorscale": "Viridis", "width": 6, "colorbar": colour_bar}
        hover = {
            "customdata": _r(path.uncertainty),
            "hovertemplate": "planned I %{customdata:.3f} m<extra>path</extra>",
        }
        # plotly's legend cannot draw a line of many colours: the legend entry is a second, empty trace
        traces.append(_line(xyz, "path", line, legendgroup="path", showlegend=False, hoverinfo=None, **hover))
        empty: tuple[list[Any], list[Any], list[Any]] = ([None], [None], [None])
        traces.append(_line(empty, "path (colour: planned I)", {"color": "#21918c", "width": 6}, legendgroup="path"))
    m = len(trajectory.x)
    origin_xyz = np.asarray(trajectory.placement.origin, dtype=np.float64).reshape(m, 3)
    tracked = np.asarray([str(n) for n in trajectory.landmark])
    # the trajectory, one trace per tracked landmark (runs joined to the next configuration: no gaps)
    starts = np.flatnonzero(np.r_[True, tracked[1:] != tracked[:-1]])
    ends = np.r_[starts[1:], m - 1] + 1
    lm_change = starts[1:]
    every = max(1, m // _FOOTPRINTS)
    fidx = np.unique(np.r_[np.arange(0, m, every), lm_change, m - 1]).astype(np.int64)
    outlines = _footprints(trajectory, robot, fidx)
    for n in dict.fromkeys(tracked[starts].tolist()):
        colour = colours.get(n, _NONE_COLOUR) if n else _NONE_COLOUR
        label = f"trajectory tracking {n}" if n else "trajectory, no landmark"
        runs = [origin_xyz[a : min(b, m)] for a, b in zip(starts, ends) if tracked[a] == n]
        traces.append(_line(_lines(runs), label, {"color": colour, "width": 5}, legendgroup=f"tr-{n}"))
        feet = _lines([o for o, k in zip(outlines, fidx) if tracked[k] == n])
        line = {"color": colour, "width": 2}
        traces.append(_line(feet, "chassis footprints", line, legendgroup=f"tr-{n}", showlegend=False))
    lm_xyz = {lm.name: lm.position(terrain) for lm in landmarks}
    if lm_xyz:
        traces.append(
            go.Scatter3d(
                x=_r([p[0] for p in lm_xyz.values()]),
                y=_r([p[1] for p in lm_xyz.values()]),
                z=_r([p[2] for p in lm_xyz.values()]),
                mode="markers+text",
                name="landmarks",
                text=list(lm_xyz),
                textposition="top center",
                marker={
                    "symbol": "diamond",
                    "size": 7,
                    "color": [colours.get(n, _NONE_COLOUR) for n in lm_xyz],
                    "line": {"color": "black", "width": 1},
                },
                hovertemplate="%{text}<br>x %{x:.2f} m, y %{y:.2f} m, z %{z:.2f} m<extra>landmark</extra>",
            )
        )
    ends_xyz = origin_xyz[[0, -1]]
    traces.append(
        go.Scatter3d(
            x=_r(ends_xyz[:, 0]),
            y=_r(ends_xyz[:, 1]),
            z=_r(ends_xyz[:, 2]),
            mode="markers+text",
            name="start, goal",
            text=["start", "goal"],
            textposition="top center",
            marker={
                "symbol": ["circle", "square"],
                "size": 6,
                "color": ["white", "gold"],
                "line": {"color": "black", "width": 1},
            },
            hoverinfo="text",
        )
    )

    # the slider: the pose (chassis outline, heading) and the sight line, updated with the readout
    steps_idx = np.unique(np.round(np.linspace(0, m - 1, min(m, max_steps))).astype(np.int64))
    driven = np.r_[0.0, np.cumsum(np.abs(np.asarray(trajectory.length, dtype=np.float64)))]
    planned = _planned_at(path, trajectory)
    realized = (
        np.full(m, np.nan)
        if getattr(trajectory, "uncertainty", None) is None
        else np.asarray(trajectory.uncertainty, dtype=np.float64)
    )
    pose_outline = _footprints(trajectory, robot, steps_idx)
    axes = np.asarray(trajectory.placement.sensor_axes, dtype=np.float64).reshape(m, 3, 3)
    heading_len = 0.5 * float(np.nanmax(np.ptp(pose_outline[..., :2], axis=1))) if pose_outline.size else 0.3
    pose_data, sight_data, texts = [], [], []
    for k, i in enumerate(steps_idx.tolist()):
        tip = origin_xyz[i] + heading_len * axes[i, 0]
        pose_data.append(_lines([pose_outline[k], np.stack([origin_xyz[i], tip])]))
        n = tracked[i]
        sight_data.append(_lines([np.stack([origin_xyz[i], lm_xyz[n]])]) if n in lm_xyz else ([], [], []))
        texts.append(_readout(trajectory, i, float(driven[i]), float(planned[i]), float(realized[i])))
    i_pose = len(traces)
    dots = {"mode": "lines+markers", "marker": {"size": 4, "color": _POSE_COLOUR}}  # visible on a large map too
    traces.append(_line(pose_data[0], "pose (slider)", {"color": _POSE_COLOUR, "width": 8}, **dots))
    traces.append(_line(sight_data[0], "line of sight", {"color": _POSE_COLOUR, "width": 2, "dash": "dash"}))
    steps = [
        {
            "label": str(i),
            "method": "update",
            "args": [
                {"x": [p[0], q[0]], "y": [p[1], q[1]], "z": [p[2], q[2]]},
                {"annotations[0].text": t},
                [i_pose, i_pose + 1],
            ],
        }
        for i, p, q, t in zip(steps_idx.tolist(), pose_data, sight_data, texts)
    ]
    summary = _summary(trajectory, realized, uncertainty)
    fig = go.Figure(data=traces)
    fig.update_layout(
        title={"text": f"{html.escape(title)}<br><sup>{summary}</sup>", "x": 0.01},
        scene={
            "xaxis": {"title": {"text": "x [m]"}},
            "yaxis": {"title": {"text": "y [m]"}},
            "zaxis": {"title": {"text": f"z [m] (vertical ×{exaggeration:g})"}},
            "camera": {"eye": {"x": 0.35, "y": -1.35, "z": 0.95}},  # from the south-south-east, above
            "aspectmode": "manual",
            "aspectratio": {"x": wx / side, "y": wy / side, "z": zrange * exaggeration / side},
        },
        legend={"x": 0.0, "y": 0.85, "bgcolor": "rgba(255,255,255,0.7)"},
        margin={"l": 0, "r": 0, "t": 70, "b": 0},
        annotations=[
            {
                "text": texts[0],
                "showarrow": False,
                "xref": "paper",
                "yref": "paper",
                "x": 0.01,
                "y": 0.13,
                "xanchor": "left",
                "yanchor": "bottom",
                "align": "left",
                "bgcolor": "rgba(255,255,255,0.85)",
                "font": {"size": 12},
            }
        ],
        sliders=[
            {
                "active": 0,
                "steps": steps,
                "currentvalue": {"prefix": "configuration "},
                "x": 0.02,
                "len": 0.96,
                "y": 0.02,
                "pad": {"t": 0, "b": 0},
            }
        ],
        template="plotly_white",
    )
    return fig


def _summary(trajectory: Any, realized: NDArray[np.float64], uncertainty: Any) -> str:
    """One line: the trajectory's size and its realized uncertainty against I_max and I_goal_max."""
    text = f"{len(trajectory.x)} configurations, cost {float(trajectory.cost):.1f} m"
    if np.isfinite(realized).any():
        imax, igoal = float(np.nanmax(realized)), float(realized[-1])
        text += f" · realized I: max {imax:.3f} m, at the goal {igoal:.3f} m"
        if uncertainty is not None:
            ok = imax <= uncertainty.max and igoal <= uncertainty.goal_max
            verdict = "holds" if ok else "exceeded"
            text += f" (I_max {uncertainty.max:g} m, I_goal_max {uncertainty.goal_max:g} m: {verdict})"
    return text


def plan_html(terrain: Terrain, trajectory: Any, **kwargs: Any) -> str:
    """The text of ``plan.html``: a self-contained interactive 3-D view of a plan.

    Parameters
    ----------
    terrain : Terrain
        The elevation map [m].
    trajectory : Trajectory
        The trajectory [m, rad].
    **kwargs
        The keyword arguments of :func:`plan_figure` (path, regions,
        landmarks, robot, uncertainty, title, max_mesh, max_steps).

    Returns
    -------
    str
        A complete HTML document (plotly.js inlined, no network needed), the
        same bytes for the same arguments.
    """
    fig = plan_figure(terrain, trajectory, **kwargs)
    title = str(kwargs.get("title", "plan"))
    text = fig.to_html(
        include_plotlyjs=True,
        full_html=True,
        div_id=DIV_ID,
        default_width="100%",
        default_height="100vh",
        config={"displaylogo": False, "responsive": True},
    )
    meta = '<meta charset="utf-8" />'
    return str(text).replace(meta, f"{meta}\n    <title>{html.escape(title)} - roughnav</title>", 1)


def outputs_html(outputs: Any, *, title: str = "plan") -> str:
    """:func:`plan_html` of what an output writer has (:class:`roughnav.io.outputs.PlanOutputs`).

    Parameters
    ----------
    outputs : PlanOutputs
        Its problem (terrain, landmarks, robot, uncertainty bounds), regions,
        path and trajectory (not None).
    title : str
        The page's title.

    Returns
    -------
    str
    """
    pr = outputs.problem
    return plan_html(
        pr.terrain,
        outputs.trajectory,
        path=outputs.path,
        regions=outputs.regions,
        landmarks=pr.landmarks,
        robot=pr.robot,
        uncertainty=pr.uncertainty,
        title=title,
    )


def write_plan_html(path_html: str | PathLike[str], outputs: Any, *, title: str = "plan") -> None:
    """Write :func:`outputs_html` into ``path_html`` (UTF-8).

    Parameters
    ----------
    path_html : path-like
        The file to write.
    outputs : PlanOutputs
        What to draw (its trajectory not None).
    title : str
        The page's title.
    """
    with open(path_html, "w", encoding="utf-8", newline="\n") as f:
        f.write(outputs_html(outputs, title=title))
