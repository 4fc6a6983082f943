"""The landmark sensor, as every stage sees it.

One :class:`SensorModel` carries what the stages need to know of the sensor:
its mount on the chassis (the mast foot ``mount_x``, ``mount_y`` in the body
frame and the head ``mount_height`` above the chassis' reference point), its
range and occlusion margin, and the pan/tilt limits of the head relative to
the body. The chassis gives only the body frame (its reference point and
axes, :class:`~roughnav.robot.chassis.ChassisPlacement`) and the height of
that reference point over the ground (``reference_height``);
:meth:`SensorModel.position` puts the head on a placed chassis and
:meth:`SensorModel.sight` is the one sight test of an exactly placed sensor:
in range, within the pan/tilt limits, in line of sight.

One height for the path and the trajectory steps. The path step (paper
§3.1.2) knows only the plane fitted under a cell, not the chassis pose; it
stands the sensor ``h_s`` along the plane's unit normal above the fitted
ground point, with

    h_s = reference_height + mount_height,

the chassis' reference point over the ground on a plane (the three-axle
rover's middle axle centre: ``wheel_radius``; the disc's centre: 0) plus the
head above that point along the body's up axis -- which is where the
placement puts the head on a plane, so the two steps use one sensor height.
The mast foot offsets ``mount_x``, ``mount_y`` are not in the simplified
model (the heading is unknown there); at the trajectory step they are.

What the model does not hold, and why: the accuracy floor of a fix
(``UncertaintyParams.floor``) and the fix spacing
(``UncertaintyParams.fix_spacing``) stay with the localization model in
:mod:`roughnav.sensing.uncertainty`, whose factor F they enter and which the
path kernels read as one settings vector; the sensor model can read them
there when a stage needs them with the sensor.

Who takes the model: the visibility regions
(:func:`~roughnav.sensing.visibility.visibility_region`: ``h_s``, range,
margin and the tilt limits relative to the fitted plane), the trajectory
search (:meth:`SensorModel.position`, :meth:`SensorModel.sight`) and the
execution simulator (:func:`~roughnav.sim.scenario.scenario`). The simulator
applies the same test as :meth:`SensorModel.sight` twice: inside its
compiled step loop on the true pose's chassis standing on the cell's fitted
plane (no placement per step), and after the run on the exact placement of
every pose where it fused a fix (see :mod:`roughnav.sim.simulate`).
:meth:`SensorModel.confirms` is the same check without the head limits.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from roughnav.sensing.los import line_of_sight
from roughnav.sensing.visibility import SensorParams
from roughnav.terrain.grid import Terrain

if TYPE_CHECKING:
    from roughnav.robot.chassis import Chassis

__all__ = ["SensorModel", "Sight"]

Sight = tuple[NDArray[np.bool_], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


@dataclass(frozen=True)
class SensorModel:
    """The landmark sensor on a chassis: mount, range, margin and head limits.

    Parameters
    ----------
    params : SensorParams
        The ``[sensor]`` table: mount ``mount_x``, ``mount_y``,
        ``mount_height`` [m] on the chassis, range ``d_min``/``d_max`` [m],
        occlusion ``margin`` [m], head limits ``pan_limit``, ``tilt_min``,
        ``tilt_max`` [rad].
    reference_height : float
        Height [m] of the chassis' reference point (the origin of its body
        frame) above the ground plane it stands on; 0 when no chassis is
        known. See the module notes: ``h_s = reference_height + mount_height``.
    """

    params: SensorParams = SensorParams()
    reference_height: float = 0.0

    @classmethod
    def of(cls, params: SensorParams, chassis: Chassis) -> SensorModel:
        """The sensor of ``params`` mounted on ``chassis``.

        Parameters
        ----------
        params : SensorParams
            Mount [m], range [m], margin [m] and head limits [rad].
        chassis : Chassis
            Any :class:`~roughnav.robot.chassis.Chassis` (its
            ``reference_height`` [m] is read), e.g.
            :class:`~roughnav.robot.three_axle.robot.Robot`.

        Returns
        -------
        SensorModel
        """
        return cls(params, float(chassis.reference_height))

    @property
    def h_s(self) -> float:
        """Height [m] of the sensor over the fitted ground plane, along its normal (the path step's sensor)."""
        return float(self.reference_height) + float(self.params.mount_height)

    @property
    def mount(self) -> NDArray[np.float64]:
        """The head in the body frame: (forward, left, up) of the chassis' reference point [m]."""
        p = self.params
        return np.array([p.mount_x, p.mount_y, p.mount_height], dtype=np.float64)

    @property
    def d_min(self) -> float:
        """Shortest detection range [m]."""
        return float(self.params.d_min)

    @property
    def d_max(self) -> float:
        """Longest detection range [m] (D_max of the localization model)."""
        return float(self.params.d_max)

    @property
    def margin(self) -> float:
        """Occlusion margin [m] next to the landmark."""
        return float(self.params.margin)

    @property
    def limits(self) -> tuple[float, float, float, float]:
        """(pan_min, pan_max, tilt_min, tilt_max) [rad] of the head relative to the body (pan from forward)."""
        p = self.params
        return -float(p.pan_limit), float(p.pan_limit), float(p.tilt_min), float(p.tilt_max)

    def position(self, origin: NDArray[np.float64], axes: NDArray[np.float64]) -> NDArray[np.float64]:
        """The head's world position on placed chassis: ``origin + mount @ axes``.

        Parameters
        ----------
        origin : ndarray of shape (..., 3)
            The chassis' reference point in the world [m]
            (:attr:`~roughnav.robot.chassis.ChassisPlacement.origin`; NaN
            where not placed).
        axes : ndarray of shape (..., 3, 3)
            Body axes (forward, left, up), unit vectors.

        Returns
        -------
        ndarray of shape (..., 3)
            Sensor positions [m].
        """
        origin = np.asarray(origin, dtype=np.float64)
        axes = np.asarray(axes, dtype=np.float64)
        mx, my, mh = (float(v) for v in self.mount)
        return origin + mx * axes[..., 0, :] + my * axes[..., 1, :] + mh * axes[..., 2, :]

    def sight(
        self,
        terrain: Terrain,
        sensor: NDArray[np.float64],
        axes: NDArray[np.float64],
        valid: NDArray[np.bool_],
        targets: Sequence[NDArray[np.float64]],
    ) -> Sight:
        """Which of ``targets`` each placed sensor sees, and the nearest one seen.

        A landmark is seen when it lies within ``[d_min, d_max]`` of the
        sensor, within the pan/tilt limits of the head relative to the body
        axes, and in line of sight (terrain not within ``margin`` of the
        landmark).

        Parameters
        ----------
        terrain : Terrain
            The elevation map [m].
        sensor : ndarray of shape (..., 3)
            Sensor positions [m] (NaN where not placed).
        axes : ndarray of shape (..., 3, 3)
            Body axes (forward, left, up) of each placement, unit vectors.
        valid : ndarray of bool
            Placements to consider.
        targets : sequence of ndarray of shape (3,)
            Landmark positions [m], in order of preference on ties.

        Returns
        -------
        seen : ndarray of bool, shape (m,)
        index : ndarray of int64, shape (m,)
            Index into ``targets`` of the nearest landmark seen, or -1.
        distance, pan, tilt : ndarray of float, shape (m,)
            Distance [m], pan and tilt [rad] to it (NaN where none is seen).
        """
        s = sensor.reshape(-1, 3)
        ax = axes.reshape(-1, 3, 3)
        ok = valid.reshape(-1) & np.isfinite(s).all(axis=1)
        m = s.shape[0]
        best_i = np.full(m, -1, dtype=np.int64)
        best_d = np.full(m, np.inf)
        best_pan = np.full(m, np.nan)
        best_tilt = np.full(m, np.nan)
        pmin, pmax, tmin, tmax = self.limits
        d_min, d_max = self.d_min, self.d_max
        for li, target in enumerate(targets):  # a portion tracks one or two landmarks
            v = target[None, :] - s
            f = np.einsum("mk,mk->m", v, ax[:, 0, :])
            lft = np.einsum("mk,mk->m", v, ax[:, 1, :])
            up = np.einsum("mk,mk->m", v, ax[:, 2, :])
            with np.errstate(invalid="ignore"):
                d = np.sqrt(f * f + lft * lft + up * up)
                pan = np.arctan2(lft, f)
                tilt = np.arctan2(up, np.hypot(f, lft))
                cand = (
                    ok
                    & (d >= d_min)
                    & (d <= d_max)
                    & (pan >= pmin)
                    & (pan <= pmax)
                    & (tilt >= tmin)
                    & (tilt <= tmax)
                    & (d < best_d)
                )
            if cand.any():
                idx = np.flatnonzero(cand)
                clear = line_of_sight(terrain, s[idx], target, margin=self.params.margin)
                idx = idx[clear]
                best_i[idx] = li
                best_d[idx] = d[idx]
                best_pan[idx] = pan[idx]
                best_tilt[idx] = tilt[idx]
        best_d[best_i < 0] = np.nan
        return best_i >= 0, best_i, best_d, best_pan, best_tilt

    def confirms(
        self, terrain: Terrain, sensor: NDArray[np.float64], valid: NDArray[np.bool_], target: NDArray[np.float64]
    ) -> NDArray[np.bool_]:
        """Which exactly placed sensors have ``target`` in range and in line of sight (no head limits).

        The execution simulator's check of a fix it has already fused. It
        differs from :meth:`sight` on purpose, and the simulator's outcomes
        depend on the difference:

        * the pan/tilt limits are not tested: the simulator took the fix after
          testing them on its own pose estimate (the true pose on the cell's
          fitted plane), and this check asks only whether the exact sensor
          pose of the placement could make the same measurement;
        * each target is checked on its own, where :meth:`sight` keeps the
          nearest of several;
        * the range is the world-frame norm ``|target - sensor|``, where
          :meth:`sight` takes it from the body-frame components (the two
          differ in the last bits, which matters at ``d_min``/``d_max``).

        Parameters
        ----------
        terrain : Terrain
            The elevation map [m].
        sensor : ndarray of shape (m, 3)
            Sensor positions [m] (NaN where not placed).
        valid : ndarray of bool, shape (m,)
            Placements to consider.
        target : ndarray of shape (3,)
            Landmark position [m].

        Returns
        -------
        ndarray of bool, shape (m,)
            True where ``valid``, ``d_min <= |target - sensor| <= d_max`` and
            the line of sight is clear (terrain not within ``margin`` of the
            target).
        """
        d = np.linalg.norm(sensor - target, axis=1)
        ok = valid & (d >= self.params.d_min) & (d <= self.params.d_max)
        ok &= line_of_sight(terrain, sensor, target, margin=self.params.margin)
        return ok
