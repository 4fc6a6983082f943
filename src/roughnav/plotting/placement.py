"""The chassis placed on the terrain (paper Figs. 1 and 7): side and top views, a 3-D view, a panel of them."""

from __future__ import annotations

import math
from collections.abc import Sequence
from os import PathLike
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon

from roughnav.plotting.terrain import map_axes, new_figure, saved_figure
from roughnav.robot.three_axle.placement import Placement, Reason
from roughnav.robot.three_axle.robot import Robot
from roughnav.sensing.sensor import SensorModel
from roughnav.sensing.visibility import SensorParams
from roughnav.terrain.grid import Terrain

__all__ = ["draw_placement_3d", "plot_placement", "plot_placements"]

_WHEEL_NAMES = ("FL", "FR", "ML", "MR", "RL", "RR")


def _pick(p: Placement, index: tuple[int, ...] | int) -> dict[str, np.ndarray]:
    names = (
        "x",
        "y",
        "theta",
        "contacts",
        "wheel_centres",
        "axle_z",
        "link_pitch",
        "z",
        "roll",
        "pitch",
        "roll_joints",
        "pitch_joint",
        "tilt",
        "mass_centre",
        "origin",
        "sensor_axes",
        "tipover_margin",
        "clearance",
        "reason",
    )
    return {n: np.asarray(getattr(p, n))[index] for n in names}


def _hull(points: np.ndarray) -> np.ndarray:
    """Convex hull (counter-clockwise) of a few 2-D points, monotone chain."""
    pts = sorted(map(tuple, points))
    if len(pts) < 3:
        return np.asarray(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for q in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], q) <= 0:
            lower.pop()
        lower.append(q)
    upper: list = []
    for q in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], q) <= 0:
            upper.pop()
        upper.append(q)
    return np.asarray(lower[:-1] + upper[:-1])


def _title(q: dict[str, np.ndarray], robot: Robot) -> str:
    reason = Reason(int(q["reason"]))
    if reason == Reason.NONE:
        head = "valid"
    else:
        head = "invalid: " + ", ".join(str(f.name) for f in Reason if f and (f & reason) == f)
    details = (
        f"roll {math.degrees(q['roll']):.1f}°, pitch {math.degrees(q['pitch']):.1f}°, "
        f"tilt {math.degrees(q['tilt']):.1f}° (≤ {math.degrees(robot.tilt_limit):.0f}°); "
        f"roll joints {math.degrees(q['roll_joints'][0]):.1f}°/{math.degrees(q['roll_joints'][1]):.1f}° "
        f"(≤ {math.degrees(robot.roll_joint_limit):.0f}°), pitch joint {math.degrees(q['pitch_joint']):.1f}° "
        f"(≤ {math.degrees(robot.pitch_joint_limit):.0f}°)\n"
        f"tip-over margin {math.degrees(q['tipover_margin']):.1f}° (≥ {math.degrees(robot.min_tipover_margin):.0f}°), "
        f"body clearance {q['clearance']:.3f} m (≥ 0)"
    )
    return f"{head}\n{details}"


def plot_placement(
    robot: Robot,
    terrain: Terrain,
    placement: Placement,
    path: str | PathLike[str] | None = None,
    index: tuple[int, ...] | int = (),
    *,
    span: float | None = None,
    dpi: int = 120,
    sensor: SensorParams | None = None,
    fig: Figure | None = None,
) -> Figure:
    """The side and top views of one placement.

    Top view: the terrain around the robot (shaded heights), wheel footprints,
    both link bodies, the contacts, the support polygon (horizontal hull of the
    contacts) and the mass centre's projection. Side view, in the heading's
    vertical plane: the terrain profiles under the left and right wheel lines
    and the centre line, the wheel discs, links, body undersides, mass centre
    and sensor. The title names every failed constraint (or "valid") with the
    values checked.

    Parameters
    ----------
    robot : Robot
    terrain : Terrain
    placement : Placement
        From :func:`roughnav.place`; ``index`` selects one configuration of a batch.
    path : path-like, optional
        Write the figure there as a PNG.
    index : int or tuple of int
        Index of the configuration in ``placement`` (``()`` for a 0-d placement).
    span : float, optional
        Half-width of the views [m] (default: 1.5 x the robot's bounding radius).
    dpi : int
        Resolution of the PNG [dots per inch].
    sensor : SensorParams, optional
        The sensor whose head is drawn on its mount (default ``SensorParams()``).
    fig : matplotlib Figure, optional
        An empty figure to draw the two views on (default: a new one).

    Returns
    -------
    matplotlib Figure
    """
    q = _pick(placement, index)
    half = span if span is not None else 1.5 * robot.bounding_radius
    with saved_figure(path, dpi, 1, 2, fig=fig, figsize=(12, 5.8), width_ratios=[1, 1.3]) as (fig, (ax_top, ax_side)):
        _placement_views(fig, ax_top, ax_side, robot, terrain, q, half, sensor)
    return fig


def _placement_views(
    fig: Figure,
    ax_top: Any,
    ax_side: Any,
    robot: Robot,
    terrain: Terrain,
    q: dict[str, np.ndarray],
    half: float,
    sensor: SensorParams | None,
) -> None:
    """The top and the side view of one placement ``q`` [m, rad], and the figure's title."""
    x, y, th = float(q["x"]), float(q["y"]), float(q["theta"])
    f = np.array([math.cos(th), math.sin(th)])
    left = np.array([-math.sin(th), math.cos(th)])

    # ---- top view
    xs = terrain.x
    ys = terrain.y
    cols = (xs >= x - half) & (xs <= x + half)
    rows = (ys >= y - half) & (ys <= y + half)
    if cols.sum() >= 2 and rows.sum() >= 2:
        sub = terrain.elevation[np.ix_(rows, cols)]
        res = terrain.resolution
        ext = (xs[cols][0] - res / 2, xs[cols][-1] + res / 2, ys[rows][0] - res / 2, ys[rows][-1] + res / 2)
        im = ax_top.imshow(sub, origin="lower", extent=ext, cmap="terrain", interpolation="nearest")
        fig.colorbar(im, ax=ax_top, fraction=0.046, pad=0.04, label="height [m]")
    wc = q["wheel_centres"]
    ct = q["contacts"]
    if np.all(np.isfinite(wc)):
        for k in range(6):
            c = wc[k, :2]
            r = robot.wheel_radius
            hwid = robot.wheel_width / 2
            corners = [c + a * r * f + b * hwid * left for a, b in ((1, 1), (1, -1), (-1, -1), (-1, 1))]
            ax_top.add_patch(Polygon(corners, closed=True, fc="0.2", ec="k", alpha=0.8))
            ax_top.annotate(_WHEEL_NAMES[k], c, color="w", fontsize=7, ha="center", va="center")
        for a_idx, b_idx in ((0, 1), (1, 2)):
            ca = np.mean(wc[2 * a_idx : 2 * a_idx + 2, :2], axis=0)
            cb = np.mean(wc[2 * b_idx : 2 * b_idx + 2, :2], axis=0)
            mid = (ca + cb) / 2
            d = (ca - cb) / max(np.linalg.norm(ca - cb), 1e-9)
            lft = np.array([-d[1], d[0]])
            hl = robot.body_length / 2
            hb = robot.body_width / 2
            corners = [mid + a * hl * d + b * hb * lft for a, b in ((1, 1), (1, -1), (-1, -1), (-1, 1))]
            ax_top.add_patch(Polygon(corners, closed=True, fc="tab:blue", ec="navy", alpha=0.35))
        hull = _hull(ct[:, :2])
        ax_top.add_patch(Polygon(hull, closed=True, fill=False, ec="tab:red", lw=2, label="support polygon"))
        ax_top.plot(ct[:, 0], ct[:, 1], "o", color="tab:red", ms=5, label="contacts")
        g = q["mass_centre"]
        ax_top.plot(g[0], g[1], "*", color="gold", mec="k", ms=14, label="mass centre")
        ax_top.arrow(x, y, 0.4 * f[0], 0.4 * f[1], width=0.02, color="k")
    else:
        ax_top.plot(x, y, "x", color="tab:red", ms=12)
    ax_top.set_xlim(x - half, x + half)
    ax_top.set_ylim(y - half, y + half)
    map_axes(ax_top, terrain)
    ax_top.legend(loc="lower left", fontsize=8)
    ax_top.set_title("top view")

    # ---- side view, in the heading's vertical plane through the middle axle
    s = np.linspace(-half, half, 400)
    hw = robot.track / 2
    for off, style, lab in ((hw, "-", "left wheel line"), (0.0, ":", "centre line"), (-hw, "--", "right wheel line")):
        px = x + s * f[0] + off * left[0]
        py = y + s * f[1] + off * left[1]
        ax_side.plot(s, terrain.height(px, py), style, color="saddlebrown", lw=1.2, label=lab)
    if np.all(np.isfinite(wc)):

        def long(p3: np.ndarray) -> np.ndarray:
            return (p3[..., 0] - x) * f[0] + (p3[..., 1] - y) * f[1]

        for k in range(6):
            ls = "-" if k % 2 == 0 else "--"
            ax_side.add_patch(
                Circle((float(long(wc[k])), float(wc[k, 2])), robot.wheel_radius, fill=False, ls=ls, ec="0.2")
            )
        ax_side.plot(long(ct), ct[:, 2], "o", color="tab:red", ms=5, label="contacts")
        axle = np.array([np.mean(wc[2 * a : 2 * a + 2], axis=0) for a in range(3)])
        ax_side.plot(long(axle), axle[:, 2], "-o", color="navy", lw=2.5, label="links")
        for a_idx, b_idx in ((0, 1), (1, 2)):
            pa, pb = axle[a_idx], axle[b_idx]
            d = pa - pb
            d = d / np.linalg.norm(d)
            up = np.array([-d[0] * d[2], -d[1] * d[2], 1 - d[2] ** 2])
            up = up / max(np.linalg.norm(up), 1e-9)
            mid = (pa + pb) / 2 + robot.body_clearance * up
            ends = np.array([mid - robot.body_length / 2 * d, mid + robot.body_length / 2 * d])
            ax_side.plot(long(ends), ends[:, 2], color="tab:blue", lw=4, alpha=0.6)
        g = q["mass_centre"]
        ax_side.plot(long(g), g[2], "*", color="gold", mec="k", ms=14, label="mass centre")
        sen = SensorModel.of(SensorParams() if sensor is None else sensor, robot).position(
            q["origin"], q["sensor_axes"]
        )
        ax_side.plot([long(axle[1]), long(sen)], [axle[1, 2], sen[2]], color="0.4", lw=1.5)
        ax_side.plot(long(sen), sen[2], "s", color="tab:green", ms=7, label="sensor")
    ax_side.set_xlim(-half, half)
    ax_side.set_aspect("equal")
    ax_side.set_xlabel("along the heading [m]")
    ax_side.set_ylabel("z [m]")
    ax_side.legend(loc="upper left", fontsize=8)
    ax_side.set_title("side view")

    fig.suptitle(_title(q, robot), fontsize=9)


def _wheel_rim(centre: np.ndarray, axle: np.ndarray, forward: np.ndarray, radius: float) -> np.ndarray:
    """(33, 3) points of a wheel's rim: the circle of ``radius`` [m] about ``centre``, normal to ``axle``."""
    a = axle / max(float(np.linalg.norm(axle)), 1e-12)
    u = forward - float(forward @ a) * a
    u = u / max(float(np.linalg.norm(u)), 1e-12)
    v = np.cross(a, u)
    t = np.linspace(0.0, 2.0 * math.pi, 33)[:, None]
    return centre + radius * (np.cos(t) * u + np.sin(t) * v)


def _values(q: dict[str, np.ndarray]) -> str:
    """Roll, pitch and the joint angles of a placement [deg], and its verdict, on two lines."""
    reason = Reason(int(q["reason"]))
    head = "valid" if reason == Reason.NONE else ", ".join(str(f.name) for f in Reason if f and (f & reason) == f)
    deg = math.degrees
    return (
        f"{head}: roll {deg(q['roll']):.1f}°, pitch {deg(q['pitch']):.1f}°\n"
        f"roll joints {deg(q['roll_joints'][0]):.1f}°/{deg(q['roll_joints'][1]):.1f}°, "
        f"pitch joint {deg(q['pitch_joint']):.1f}°"
    )


def draw_placement_3d(
    robot: Robot,
    terrain: Terrain,
    placement: Placement,
    index: tuple[int, ...] | int = (),
    *,
    ax: Any = None,
    span: float | None = None,
    sensor: SensorParams | None = None,
    title: str | None = None,
) -> Figure:
    """Draw one placement in 3-D: the terrain patch, wheels, axles, links, support polygon, sensor mast.

    The wheels are their rims (discs normal to their axle), the axles join
    each pair of wheel centres, the two links join the axle centres, the
    support polygon is the hull of the six contacts (drawn on them), the
    mast rises from the middle axle to the sensor head. The title gives the
    body roll and pitch, the two roll joints and the pitch joint [deg] and
    the verdict (the failed constraints, or "valid").

    Parameters
    ----------
    robot : Robot
        The chassis (wheel radius [m], limits).
    terrain : Terrain
        The elevation grid under it [m].
    placement : Placement
        Placements from :func:`roughnav.place`, one or a batch.
    index : int or tuple of int
        Which configuration of ``placement`` to draw (``()``: a 0-d placement).
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D, optional
        A 3-D axes to draw on (``projection="3d"``); a new figure when omitted.
    span : float, optional
        Half-width of the terrain patch [m] (default: 1.3 x the robot's bounding radius).
    sensor : SensorParams, optional
        The sensor whose head is drawn on its mount (default ``SensorParams()``).
    title : str, optional
        A first title line (e.g. what the panel shows).

    Returns
    -------
    matplotlib.figure.Figure
        The figure of ``ax``.

    Raises
    ------
    ValueError
        If ``ax`` is not a 3-D axes.
    """
    if ax is None:
        ax = new_figure(None, (6.5, 5.5)).add_subplot(projection="3d")
    if getattr(ax, "name", "") != "3d":
        raise ValueError(f"draw_placement_3d needs a 3-D axes (projection='3d'), got a {getattr(ax, 'name', ax)!r} one")
    q = _pick(placement, index)
    x, y, th = float(q["x"]), float(q["y"]), float(q["theta"])
    half = span if span is not None else 1.3 * robot.bounding_radius
    cols = np.flatnonzero((terrain.x >= x - half) & (terrain.x <= x + half))
    rows = np.flatnonzero((terrain.y >= y - half) & (terrain.y <= y + half))
    step = max(1, int(round(0.1 / terrain.resolution)))
    cols, rows = cols[::step], rows[::step]
    gx, gy = np.meshgrid(terrain.x[cols], terrain.y[rows])
    gz = terrain.elevation[np.ix_(rows, cols)]
    ax.plot_surface(gx, gy, gz, cmap="terrain", alpha=0.55, linewidth=0, antialiased=False, shade=True)
    wc, ct = q["wheel_centres"], q["contacts"]
    forward = np.array([math.cos(th), math.sin(th), 0.0])
    if np.all(np.isfinite(wc)):
        for a_idx in range(3):
            lw_, rw_ = wc[2 * a_idx], wc[2 * a_idx + 1]
            for c in (lw_, rw_):
                rim = _wheel_rim(c, lw_ - rw_, forward, robot.wheel_radius)
                ax.plot(rim[:, 0], rim[:, 1], rim[:, 2], color="0.15", lw=1.6)
            ax.plot(*np.stack([lw_, rw_]).T, color="tab:orange", lw=2.0, label="axles" if a_idx == 0 else None)
        axle = np.array([np.mean(wc[2 * a : 2 * a + 2], axis=0) for a in range(3)])
        ax.plot(*axle.T, "-o", color="navy", lw=3.0, ms=4, label="links")
        hull = _hull(ct[:, :2])
        idx = [int(np.argmin(np.hypot(*(ct[:, :2] - h).T))) for h in hull]
        ring = ct[idx + idx[:1]]
        ax.plot(*ring.T, color="tab:red", lw=2.0, label="support polygon")
        ax.scatter(*ct.T, color="tab:red", s=12)
        g = q["mass_centre"]
        ax.scatter(*g, marker="*", color="gold", edgecolor="k", s=120, label="mass centre", depthshade=False)
        head = SensorModel.of(SensorParams() if sensor is None else sensor, robot).position(
            q["origin"], q["sensor_axes"]
        )
        ax.plot(*np.stack([axle[1], head]).T, color="0.4", lw=1.5)
        ax.scatter(*head, marker="s", color="tab:green", s=30, label="sensor", depthshade=False)
    ax.set_xlim(x - half, x + half)
    ax.set_ylim(y - half, y + half)
    zc = float(np.nanmean(gz))
    ax.set_zlim(zc - half, zc + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(elev=28.0, azim=math.degrees(th) - 120.0)
    ax.set_title((f"{title}\n" if title else "") + _values(q), fontsize=8)
    return ax.figure


def plot_placements(
    robot: Robot,
    terrain: Terrain,
    placement: Placement,
    indices: Sequence[int],
    path: str | PathLike[str] | None = None,
    *,
    titles: Sequence[str] | None = None,
    sensor: SensorParams | None = None,
    span: float | None = None,
    dpi: int = 120,
    fig: Figure | None = None,
) -> Figure:
    """A row of 3-D placements (paper Fig. 7: examples of the placement's constraints).

    Parameters
    ----------
    robot : Robot
        The chassis.
    terrain : Terrain
        The elevation grid [m].
    placement : Placement
        A batch from :func:`roughnav.place` (1-D).
    indices : sequence of int
        The configurations to draw, one panel each.
    path : path-like, optional
        Output PNG (none: the figure is only returned).
    titles : sequence of str, optional
        A first title line per panel.
    sensor : SensorParams, optional
        The sensor drawn on its mount.
    span : float, optional
        Half-width of each terrain patch [m].
    dpi : int
        Resolution of the PNG [dots per inch].
    fig : matplotlib Figure, optional
        An empty figure to draw the panels on (default: a new one).

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = len(indices)
    if fig is None:
        fig = new_figure(path, (5.2 * n, 5.4), layout=None)  # 3-D panels: the margins below are set by hand
    for k, i in enumerate(indices):
        ax = fig.add_subplot(1, n, k + 1, projection="3d")
        draw_placement_3d(
            robot, terrain, placement, int(i), ax=ax, span=span, sensor=sensor, title=titles[k] if titles else None
        )
    handles, labels = fig.axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.08, top=0.88, wspace=0.02)
    if path is not None:
        fig.savefig(path, dpi=dpi)
    return fig
