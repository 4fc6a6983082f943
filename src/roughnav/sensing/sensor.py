"""The landmark sensor, as every stage sees it.

One :class:`SensorModel` carries what the stages need to know of the sensor:
its range and occlusion margin, its mast height over the fitted ground plane
(the simplified model of path planning, paper §3.1.2), and the pan/tilt
limits of the head relative to the body (trajectory planning, §4.2, and the
execution simulator). :meth:`SensorModel.sight` is the one sight test of an
exactly placed sensor: in range, within the pan/tilt limits, in line of sight.

The path step places the sensor ``h_s`` above the fitted plane of the cell
(:class:`~roughnav.sensing.visibility.SensorParams`); the trajectory step
takes the sensor pose from the chassis placement. Both heights are kept as
they are given today; the model is the place where they are to be unified.

Who takes the model: the visibility regions
(:func:`~roughnav.sensing.visibility.visibility_region`: range, margin and
mast height), the trajectory search (:meth:`SensorModel.sight`) and the
execution simulator (:func:`~roughnav.sim.scenario.scenario`). The simulator
tests a fix twice, in two forms that differ from :meth:`SensorModel.sight`
on purpose (the simulated outcomes are defined by them):

* inside the compiled step loop (:mod:`roughnav.sim.kernel`), from the true
  pose standing on the cell's fitted plane with the sensor ``h_s`` along its
  normal (the path step's model, so no placement per step): the cell is in
  the landmark's ``"exact"`` visibility region, the range is within
  ``[d_min, d_max]`` and the pan/tilt within :attr:`SensorModel.limits` of
  body axes built from the plane normal and the heading; every allowed
  landmark in view is fused, not only the nearest;
* after the run, from the exact sensor pose of each true pose's placement
  (:meth:`SensorModel.confirms`): range and line of sight, no head limits.
"""

from __future__ import annotations

import math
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
    """The landmark sensor: range, margin, mast height and head limits.

    Parameters
    ----------
    params : SensorParams
        Range ``d_min``/``d_max`` [m], occlusion ``margin`` [m] and mast
        height ``h_s`` [m] over the fitted plane (path planning).
    pan_limit : float
        The head pans within ``[-pan_limit, +pan_limit]`` [rad] of the body's
        forward axis.
    tilt_min, tilt_max : float
        Tilt range [rad] above the body's horizontal plane.
    """

    params: SensorParams = SensorParams()
    pan_limit: float = math.pi
    tilt_min: float = -math.pi / 2
    tilt_max: float = math.pi / 2

    @classmethod
    def of(cls, params: SensorParams, chassis: Chassis) -> SensorModel:
        """The sensor of ``params`` on the head of ``chassis``.

        Parameters
        ----------
        params : SensorParams
            Range [m], margin [m] and mast height [m].
        chassis : Chassis
            Any :class:`~roughnav.robot.chassis.Chassis` (its
            ``sensor_pan_limit`` [rad], ``sensor_tilt_min`` [rad] and
            ``sensor_tilt_max`` [rad] are read), e.g.
            :class:`~roughnav.robot.three_axle.robot.Robot`.

        Returns
        -------
        SensorModel
        """
        return cls(
            params,
            float(chassis.sensor_pan_limit),
            float(chassis.sensor_tilt_min),
            float(chassis.sensor_tilt_max),
        )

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
        """(pan_min, pan_max, tilt_min, tilt_max) [rad] of the head relative to the body."""
        pan = float(self.pan_limit)
        return -pan, pan, float(self.tilt_min), float(self.tilt_max)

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
        d_min, d_max = self.params.d_min, self.params.d_max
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
