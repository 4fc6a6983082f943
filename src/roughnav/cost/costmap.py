"""Cost map of the terrain for the rover (paper §3.1.1): the public API.

For every cell P, a least-squares plane is fitted over the disc CD of
radius ``r_cd`` (:mod:`roughnav.cost.plane`); the cost is composed from the
plane's layers by the cost terms (:mod:`roughnav.cost.terms`):

    Γ = 1 + w_s·σ/σ_max + w_r·ρ/ρ_max,

and Γ = inf (forbidden) where σ > σ_max, ρ > ρ_max, any cell of the disc is
unknown, or the disc leaves the map.

The dilated cost Γ(P, I) — the largest Γ over the cells within distance I of
P (paper §3.1.3) — is precomputed for a ladder of radii by
:func:`~roughnav.cost.dilation.dilate_cost` (re-exported here) so that the
path planner reads it in O(1).

Speed: ``benchmarks/bench_costmap.py`` compares the cost map with skimage's
``MCP_Geometric.find_costs`` on the same grid (results in
``benchmarks/results-*.md``).

References
----------
Paper §3.1.1 (cost bitmap: slope and roughness over the circular domain CD),
§3.1.3 (cost under position uncertainty: the maximum over a disc of radius I).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from roughnav.cost.dilation import DEFAULT_MAX_LEVELS, DilatedCost, dilate_cost
from roughnav.cost.plane import disc_offsets, fit_planes_and_cost
from roughnav.cost.terms import DEFAULT_TERMS, CostTerm, compose_cost
from roughnav.params import param
from roughnav.terrain.grid import Terrain

__all__ = [
    "DEFAULT_MAX_LEVELS",
    "CostMap",
    "CostParams",
    "DilatedCost",
    "cost_map",
    "dilate_cost",
    "disc_offsets",
]


@dataclass(frozen=True)
class CostParams:
    """Parameters of the cost map.

    Parameters
    ----------
    r_cd : float
        Radius of the disc CD over which the plane is fitted [m]. The default
        0.8 m is about the bounding radius of the LAMA rover (three axles,
        about 1.5 m long and 1 m wide), so the disc is the ground the
        chassis covers.
    slope_max : float
        Largest admissible slope σ_max [rad] (default 20°).
    roughness_max : float
        Largest admissible roughness ρ_max [m] (largest absolute residual to
        the fitted plane; default 0.25 m, about the LAMA wheel radius).
    w_slope, w_roughness : float
        Weights w_s, w_r of the slope and roughness terms of the cost.

    Raises
    ------
    ValueError
        If a field is not a positive finite number.

    Examples
    --------
    >>> p = CostParams(r_cd=0.5)
    >>> round(math.degrees(p.slope_max))
    20
    """

    r_cd: float = param(0.8, unit="m", doc="radius of the disc CD of the plane fit", gt=0, le=1000)
    slope_max: float = param(math.radians(20.0), unit="rad", doc="largest admissible slope σ_max", gt=0, lt=90)
    roughness_max: float = param(0.25, unit="m", doc="largest admissible roughness ρ_max", gt=0, le=100)
    w_slope: float = param(1.0, unit="", doc="weight of the slope term of Γ", gt=0, le=1e6)
    w_roughness: float = param(1.0, unit="", doc="weight of the roughness term of Γ", gt=0, le=1e6)

    def __post_init__(self) -> None:
        for name in ("r_cd", "slope_max", "roughness_max", "w_slope", "w_roughness"):
            value = getattr(self, name)
            try:
                v = float(value)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"CostParams.{name} must be a positive finite number, got {value!r}") from exc
            if not math.isfinite(v) or v <= 0.0:
                raise ValueError(f"CostParams.{name} must be a positive finite number, got {value!r}")
            object.__setattr__(self, name, v)
        if self.slope_max >= math.pi / 2:
            raise ValueError(f"CostParams.slope_max must be below pi/2 rad, got {self.slope_max!r}")


@dataclass(frozen=True, eq=False)
class CostMap:
    """The cost map of a terrain and the layers it is made of.

    All layers have the grid's shape (H, W) and are read-only. Where the
    plane cannot be fitted (fewer than three known cells in the disc, or all
    of them on one line) the layers are NaN and the cost is inf.

    Attributes
    ----------
    slope : ndarray of shape (H, W)
        Tilt σ of the fitted plane [rad].
    roughness : ndarray of shape (H, W)
        Largest absolute residual of the disc's known cells to the fitted
        plane [m].
    roughness_rms : ndarray of shape (H, W)
        Root mean square of those residuals [m].
    cost : ndarray of shape (H, W)
        Γ = 1 + w_s·σ/σ_max + w_r·ρ/ρ_max (>= 1); inf where σ > σ_max,
        ρ > ρ_max, any cell of the disc is unknown, or the disc leaves the
        map (a disc that leaves the map is treated as touching unknown
        terrain: the rover would stand partly on ground the map says
        nothing about).
    normal : ndarray of shape (H, W, 3)
        Unit normal (n_x, n_y, n_z) of the fitted plane, n_z > 0.
    plane_height : ndarray of shape (H, W)
        Height of the fitted plane at the cell centre [m].
    params : CostParams
        The parameters used.
    resolution : float
        Cell size [m].
    origin : tuple of float
        World position (x, y) [m] of the centre of cell (0, 0).
    """

    slope: NDArray[np.float64]
    roughness: NDArray[np.float64]
    roughness_rms: NDArray[np.float64]
    cost: NDArray[np.float64]
    normal: NDArray[np.float64]
    plane_height: NDArray[np.float64]
    params: CostParams
    resolution: float
    origin: tuple[float, float]

    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape (H, W)."""
        return self.cost.shape

    @property
    def traversable(self) -> NDArray[np.bool_]:
        """Boolean mask (H, W) of the cells whose cost is finite."""
        return np.isfinite(self.cost)


def cost_map(
    terrain: Terrain, params: CostParams = CostParams(), *, terms: Sequence[CostTerm] = DEFAULT_TERMS
) -> CostMap:
    """Compute the cost map of a terrain.

    Parameters
    ----------
    terrain : Terrain
        Elevation grid; NaN cells are unknown.
    params : CostParams
        Disc radius [m], limits [rad, m] and weights (dimensionless).
    terms : sequence of CostTerm
        The cost terms, added in this order (default
        :data:`~roughnav.cost.terms.DEFAULT_TERMS`: slope and roughness).

    Returns
    -------
    CostMap
        Slope [rad], roughness [m], roughness RMS [m], cost Γ, plane normal
        and plane height [m] per cell.

    Raises
    ------
    ValueError
        If the disc CD holds fewer than the 5 cells of a radius of one cell
        (``r_cd`` below the resolution), so that no plane can be fitted.

    References
    ----------
    Paper §3.1.1.

    Examples
    --------
    >>> import numpy as np
    >>> x = 0.1 * np.arange(40)
    >>> t = Terrain(0.1 * x[None, :] * np.ones((40, 1)), 0.1)
    >>> cm = cost_map(t, CostParams(r_cd=0.5))
    >>> round(float(np.degrees(cm.slope[20, 20])), 6)
    5.710593
    >>> bool(np.isinf(cm.cost[0, 0])), bool(np.isfinite(cm.cost[20, 20]))
    (True, True)
    """
    if not isinstance(terrain, Terrain):
        raise TypeError(f"cost_map expects a Terrain, got {type(terrain).__name__}")
    if not isinstance(params, CostParams):
        raise TypeError(f"cost_map expects CostParams, got {type(params).__name__}")
    # the paper's two terms are formed inside the compiled plane fit (the same bits as compose_cost,
    # without its passes over the layers); any other list of terms composes in numpy
    limits = (params.w_slope, params.slope_max, params.w_roughness, params.roughness_max)
    plane, cost = fit_planes_and_cost(terrain, params.r_cd, limits if tuple(terms) == DEFAULT_TERMS else None)
    if cost is None:
        cost = compose_cost(plane, params, terms)
    layers = (plane.slope, plane.roughness, plane.roughness_rms, cost, plane.normal, plane.plane_height)
    for a in layers:
        a.setflags(write=False)
    return CostMap(
        slope=plane.slope,
        roughness=plane.roughness,
        roughness_rms=plane.roughness_rms,
        cost=cost,
        normal=plane.normal,
        plane_height=plane.plane_height,
        params=params,
        resolution=terrain.resolution,
        origin=terrain.origin,
    )
