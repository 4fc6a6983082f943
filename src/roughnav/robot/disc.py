"""A disc robot: a second, simple :class:`~roughnav.robot.chassis.Chassis`.

The robot is a rigid disc of radius ``r`` (a round body on a skid-steered
base); its body frame's origin is the footprint's centre. At a configuration ``(x, y, θ)`` it
rests on the least-squares plane fitted to the terrain's grid nodes under its
footprint (the nodes within ``r`` of ``(x, y)``): its centre sits on the plane
at ``(x, y)``, its up axis is the plane's normal and its forward axis the
heading ``θ`` projected onto the plane. It is valid when

* every node under the footprint is on the map (``OUT_OF_MAP``) and known
  (``UNKNOWN_TERRAIN``),
* the plane's tilt from the horizontal stays within ``tilt_limit``
  (``TILT``),
* the terrain under the footprint stays within ``clearance`` of the plane,
  above or below (``CLEARANCE``: a rock would hit the body, a hole would
  leave the base hanging).

The sensor is mounted relative to the centre (``reference_height`` 0: the
centre lies on the plane), see :class:`~roughnav.sensing.sensor.SensorModel`.
Everything is whole-array numpy over the configurations (in chunks, to keep
the node stencil's memory bounded); there is no bounds pre-check, so
:meth:`DiscRobot.is_valid` is :meth:`DiscRobot.place` without the geometry.

It exists to show what a robot needs to offer the trajectory planner; the
three-axle rover (:mod:`roughnav.robot.three_axle`) is the model of the paper.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from roughnav.terrain.grid import Terrain

__all__ = ["DiscPlacement", "DiscReason", "DiscRobot"]

# Configurations placed per chunk (times the stencil size: the memory of one chunk).
_CHUNK = 4096


class DiscReason(enum.IntFlag):
    """Why a placement of the disc robot is invalid (flags combine; ``NONE``: valid)."""

    NONE = 0
    UNKNOWN_TERRAIN = 1
    OUT_OF_MAP = 2
    TILT = 4
    CLEARANCE = 8


@dataclass(frozen=True, eq=False)
class DiscPlacement:
    """Placements of the disc robot for a broadcast array of configurations (shape ``...``).

    Attributes
    ----------
    x, y, theta : ndarray of shape (...)
        The configurations [m, m, rad].
    z : ndarray of shape (...)
        Height of the fitted plane at ``(x, y)`` [m] (NaN where not placed).
    tilt : ndarray of shape (...)
        Angle of the plane's normal from the vertical [rad].
    deviation : ndarray of shape (...)
        Largest distance, measured vertically, between the terrain under the
        footprint and the plane [m].
    origin : ndarray of shape (..., 3)
        The body frame's origin in the world: the centre on the plane [m].
    sensor_axes : ndarray of shape (..., 3, 3)
        Body axes in the world: forward, left, up (unit vectors).
    valid : ndarray of bool, shape (...)
        Whether the disc rests there within its limits.
    reason : ndarray of int, shape (...)
        The :class:`DiscReason` flags that fail (0 where valid).
    """

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    theta: NDArray[np.float64]
    z: NDArray[np.float64]
    tilt: NDArray[np.float64]
    deviation: NDArray[np.float64]
    origin: NDArray[np.float64]
    sensor_axes: NDArray[np.float64]
    valid: NDArray[np.bool_]
    reason: NDArray[np.int64]


@dataclass(frozen=True)
class DiscRobot:
    """A disc robot (implements :class:`~roughnav.robot.chassis.Chassis`).

    Parameters
    ----------
    radius : float
        Radius of the footprint [m].
    clearance : float
        Largest admissible vertical distance between the terrain under the
        footprint and the fitted plane [m].
    tilt_limit : float
        Largest tilt of the plane from the horizontal [rad], in (0, pi/2].

    Raises
    ------
    ValueError
        If a length is not positive or an angle is out of its range.

    Examples
    --------
    >>> import numpy as np
    >>> from roughnav import Terrain
    >>> t = Terrain(np.zeros((40, 40)), 0.1)
    >>> p = DiscRobot().place(t, 2.0, 2.0, 0.0)
    >>> bool(p.valid), float(p.z), float(p.origin[2])
    (True, 0.0, 0.0)
    """

    radius: float = 0.5
    clearance: float = 0.15
    tilt_limit: float = 0.4

    def __post_init__(self) -> None:
        half_pi = math.pi / 2
        # name -> (lowest, highest, whether the lowest is admitted)
        ranges = {
            "radius": (0.0, math.inf, False),
            "clearance": (0.0, math.inf, False),
            "tilt_limit": (0.0, half_pi, False),
        }
        for name, (lo, hi, closed) in ranges.items():
            v = float(getattr(self, name))
            if not (math.isfinite(v) and (lo <= v if closed else lo < v) and v <= hi):
                interval = f"{'[' if closed else '('}{lo:g}, {hi:g}{']' if hi < math.inf else ')'}"
                raise ValueError(f"{name} must lie in {interval}, got {v!r}")

    @property
    def bounding_radius(self) -> float:
        """Radius of the vertical cylinder about the centre that holds the robot [m]: the disc's."""
        return float(self.radius)

    @property
    def reference_height(self) -> float:
        """Height of the body frame's origin over the plane it rests on [m]: 0 (the centre is on it)."""
        return 0.0

    def place(self, terrain: Terrain, x: ArrayLike, y: ArrayLike, theta: ArrayLike) -> DiscPlacement:
        """Rest the disc on the plane fitted under it at configurations ``(x, y, theta)``.

        Parameters
        ----------
        terrain, x, y, theta
            The elevation grid, the centre of the footprint [m] and the
            heading [rad], broadcast together, as for
            :meth:`roughnav.robot.chassis.Chassis.place`.

        Returns
        -------
        DiscPlacement
            Arrays of the broadcast shape.

        Raises
        ------
        ValueError
            If the disc is narrower than 1.5 grid cells (too few nodes under
            it to fit a plane).
        """
        if self.radius < 1.5 * terrain.resolution:
            raise ValueError(
                f"radius {self.radius:g} m is below 1.5 cells of the terrain ({terrain.resolution:g} m): "
                "too few grid nodes under the disc to fit a plane"
            )
        xa, ya, ta = np.broadcast_arrays(
            np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64), np.asarray(theta, dtype=np.float64)
        )
        shape = xa.shape
        xs, ys, ts = xa.ravel(), ya.ravel(), ta.ravel()
        n = xs.shape[0]
        z = np.full(n, np.nan)
        grad = np.full((n, 2), np.nan)
        dev = np.full(n, np.nan)
        reason = np.zeros(n, dtype=np.int64)
        for a in range(0, n, _CHUNK):
            b = min(n, a + _CHUNK)
            z[a:b], grad[a:b], dev[a:b], reason[a:b] = self._fit(terrain, xs[a:b], ys[a:b])
        with np.errstate(invalid="ignore"):
            # the plane z = z0 + gx dx + gy dy: normal (-gx, -gy, 1), forward the heading lifted onto it
            up = np.stack([-grad[:, 0], -grad[:, 1], np.ones(n)], axis=1)
            up /= np.linalg.norm(up, axis=1)[:, None]
            c, s = np.cos(ts), np.sin(ts)
            fwd = np.stack([c, s, grad[:, 0] * c + grad[:, 1] * s], axis=1)
            fwd /= np.linalg.norm(fwd, axis=1)[:, None]
            left = np.cross(up, fwd)
            tilt = np.arccos(np.clip(up[:, 2], -1.0, 1.0))
            reason |= np.where(tilt > self.tilt_limit, int(DiscReason.TILT), 0)
            reason |= np.where(dev > self.clearance, int(DiscReason.CLEARANCE), 0)
        centre = np.stack([xs, ys, z], axis=1)
        axes = np.stack([fwd, left, up], axis=1)
        return DiscPlacement(
            x=xa.copy(),
            y=ya.copy(),
            theta=ta.copy(),
            z=z.reshape(shape),
            tilt=tilt.reshape(shape),
            deviation=dev.reshape(shape),
            origin=centre.reshape(shape + (3,)),
            sensor_axes=axes.reshape(shape + (3, 3)),
            valid=(reason == 0).reshape(shape),
            reason=reason.reshape(shape),
        )

    def _fit(
        self, terrain: Terrain, xs: NDArray[np.float64], ys: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
        """Plane height at the centre [m], gradient (dz/dx, dz/dy), deviation [m] and reason flags."""
        res = terrain.resolution
        h, w = terrain.shape
        k = int(math.ceil(self.radius / res)) + 1
        gi, gj = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1), indexing="ij")
        di, dj = gi.ravel(), gj.ravel()
        r0, c0 = terrain.nearest_cell(xs, ys)
        rows = np.asarray(r0)[:, None] + di[None, :]
        cols = np.asarray(c0)[:, None] + dj[None, :]
        nx, ny = terrain.index_to_world(rows, cols)
        dx = np.asarray(nx) - xs[:, None]
        dy = np.asarray(ny) - ys[:, None]
        under = dx * dx + dy * dy <= self.radius * self.radius
        inside = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
        zz = terrain.elevation[np.clip(rows, 0, h - 1), np.clip(cols, 0, w - 1)]
        reason = np.where((under & ~inside).any(axis=1), int(DiscReason.OUT_OF_MAP), 0)
        reason |= np.where((under & inside & np.isnan(zz)).any(axis=1), int(DiscReason.UNKNOWN_TERRAIN), 0)
        use = under & inside & ~np.isnan(zz)
        wgt = use.astype(np.float64)
        zz = np.where(use, zz, 0.0)
        # weighted normal equations of z = a + b dx + c dy over the nodes in use
        basis = np.stack([np.ones_like(dx), dx, dy], axis=2)  # (m, k, 3)
        ata = np.einsum("mk,mki,mkj->mij", wgt, basis, basis)
        atz = np.einsum("mk,mki,mk->mi", wgt, basis, zz)
        ok = reason == 0
        coef = np.full((xs.shape[0], 3), np.nan)
        if ok.any():
            coef[ok] = np.linalg.solve(ata[ok], atz[ok][:, :, None])[:, :, 0]
        plane = coef[:, 0:1] + coef[:, 1:2] * dx + coef[:, 2:3] * dy
        dev = np.where(use, np.abs(zz - plane), 0.0).max(axis=1)
        dev[~ok] = np.nan
        return coef[:, 0], coef[:, 1:3], dev, reason.astype(np.int64)

    def is_valid(
        self, terrain: Terrain, x: ArrayLike, y: ArrayLike, theta: ArrayLike, *, use_bounds: bool = True
    ) -> NDArray[np.bool_]:
        """Whether the disc rests validly at each configuration: the verdict of :meth:`place` alone.

        ``terrain``, ``x`` [m], ``y`` [m] and ``theta`` [rad] as for :meth:`place`;
        ``use_bounds`` is accepted for the :class:`~roughnav.robot.chassis.Chassis`
        protocol and changes nothing (the disc has no pre-check).
        """
        return self.place(terrain, x, y, theta).valid

    def describe_reason(self, reason: int) -> str:
        """The :class:`DiscReason` flag names set in the int ``reason``, e.g. ``"TILT|CLEARANCE"``."""
        flag = DiscReason(int(reason) & 15)
        return flag.name or str(int(reason))
