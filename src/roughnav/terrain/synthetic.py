"""Seeded synthetic terrains: fractal relief, smooth hills, rocks and steps.

The generator is the source of the built-in examples and of the random
terrains used by tests and benchmarks. Every call is a pure function of its
arguments and its seed (a local :class:`numpy.random.Generator`).

The relief is spectral synthesis (one inverse real FFT, O(N log N) in the
cells N); each hill and rock changes only the window of cells it reaches (a
rock its radius, a hill the distance beyond which its Gaussian underflows to
exactly 0), so they cost their windows, not the map, and the surface is the
same, bit for bit, as adding each of them over the whole grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from roughnav.terrain.grid import Terrain

__all__ = ["Hill", "Rock", "Step", "SyntheticTerrain", "fractal_surface", "synthetic_terrain"]


@dataclass(frozen=True)
class Hill:
    """A smooth Gaussian hill.

    Parameters
    ----------
    x, y : float
        Centre [m].
    height : float
        Peak height above the surrounding relief [m] (negative: a hollow).
    sigma : float
        Standard deviation of the Gaussian [m].
    name : str or None
        When given, the hill top is reported as a named peak that can serve
        as a landmark.
    """

    x: float
    y: float
    height: float
    sigma: float
    name: str | None = None


@dataclass(frozen=True)
class Rock:
    """A rock: a flattened dome of given radius and height [m] at (x, y) [m]."""

    x: float
    y: float
    radius: float
    height: float


@dataclass(frozen=True)
class Step:
    """A straight step: terrain beyond the line is raised by ``height`` [m].

    The line passes through ``(x, y)`` [m] with direction ``angle`` [rad]
    (from +x); the raised side is on the left of that direction. The step
    spans ``length`` [m] centred on (x, y) (``inf``: the whole map).
    """

    x: float
    y: float
    angle: float
    height: float
    length: float = float("inf")


@dataclass(frozen=True)
class SyntheticTerrain:
    """A generated terrain and the named peaks on it.

    Attributes
    ----------
    terrain : Terrain
    peaks : dict of str to (x, y, z)
        World position [m] of each named hill top, on the generated surface.
    """

    terrain: Terrain
    peaks: dict[str, tuple[float, float, float]] = field(default_factory=dict)


def fractal_surface(
    shape: tuple[int, int],
    resolution: float,
    *,
    amplitude: float,
    beta: float = 2.2,
    cutoff: float | None = None,
    seed: int = 0,
) -> NDArray[np.float64]:
    """Fractal (power-law spectrum) relief.

    Parameters
    ----------
    shape : (H, W)
        Rows and columns of the grid [cells].
    resolution : float
        Cell size [m] (sets the scale of ``cutoff``).
    amplitude : float
        Standard deviation of the returned relief [m].
    beta : float
        Spectral exponent: power ∝ f**(-beta) (2 to 3 for natural terrain).
    cutoff : float, optional
        Longest wavelength kept at full power [m]; longer ones are flattened
        (default: the map size).
    seed : int
        Seed of the local random generator.

    Returns
    -------
    ndarray of shape (H, W)
        Zero-mean relief [m].
    """
    rng = np.random.default_rng(seed)
    h, w = shape
    fy = np.fft.fftfreq(h, d=resolution)
    fx = np.fft.rfftfreq(w, d=resolution)
    f = np.hypot(fy[:, None], fx[None, :])
    fmin = 1.0 / (cutoff if cutoff is not None else max(h, w) * resolution)
    f = np.maximum(f, fmin)
    amp = f ** (-beta / 2.0)
    amp[0, 0] = 0.0
    spec = amp * (rng.standard_normal(amp.shape) + 1j * rng.standard_normal(amp.shape))
    z = np.fft.irfft2(spec, s=(h, w))
    z -= z.mean()
    sd = z.std()
    if sd > 0:
        z *= amplitude / sd
    return z


def synthetic_terrain(
    shape: tuple[int, int] = (300, 300),
    resolution: float = 0.1,
    *,
    seed: int = 0,
    roughness: float = 0.05,
    beta: float = 2.4,
    hills: tuple[Hill, ...] = (),
    rocks: tuple[Rock, ...] | int = 0,
    rock_radius: tuple[float, float] = (0.15, 0.4),
    rock_height: tuple[float, float] = (0.1, 0.35),
    steps: tuple[Step, ...] = (),
    origin: tuple[float, float] = (0.0, 0.0),
) -> SyntheticTerrain:
    """Generate a seeded rough terrain.

    Parameters
    ----------
    shape : (H, W)
        Grid shape.
    resolution : float
        Cell size [m].
    seed : int
        Seed of the local random generator (relief and random rocks).
    roughness : float
        Standard deviation of the fractal relief [m].
    beta : float
        Spectral exponent of the relief.
    hills : tuple of Hill
        Smooth hills; named ones are reported as peaks.
    rocks : tuple of Rock or int
        Rocks to place, or a number of rocks placed at random.
    rock_radius, rock_height : (min, max)
        Ranges [m] for random rocks.
    steps : tuple of Step
        Straight steps.
    origin : (x, y)
        World position of cell (0, 0) [m].

    Returns
    -------
    SyntheticTerrain

    Examples
    --------
    >>> s = synthetic_terrain((64, 64), 0.1, seed=3, hills=(Hill(3.0, 3.0, 1.0, 0.8, "top"),))
    >>> s.terrain.shape, sorted(s.peaks)
    ((64, 64), ['top'])
    """
    h, w = shape
    x = origin[0] + resolution * np.arange(w)
    y = origin[1] + resolution * np.arange(h)
    z = (
        fractal_surface(shape, resolution, amplitude=roughness, beta=beta, seed=seed)
        if roughness > 0
        else np.zeros(shape)
    )
    for hill in hills:
        # exp underflows to exactly 0 beyond _EXP_ZERO: the window holds every cell the hill changes
        ra, rb, ca, cb = _window(x, y, hill.x, hill.y, abs(hill.sigma) * math.sqrt(2.0 * _EXP_ZERO), resolution)
        xw, yw = x[None, ca:cb], y[ra:rb, None]
        z[ra:rb, ca:cb] += hill.height * np.exp(-((xw - hill.x) ** 2 + (yw - hill.y) ** 2) / (2.0 * hill.sigma**2))
    if isinstance(rocks, (int, np.integer)):
        rng = np.random.default_rng([seed, 1])
        n = int(rocks)
        rock_list = tuple(
            Rock(
                float(rng.uniform(x[0], x[-1])),
                float(rng.uniform(y[0], y[-1])),
                float(rng.uniform(*rock_radius)),
                float(rng.uniform(*rock_height)),
            )
            for _ in range(n)
        )
    else:
        rock_list = tuple(rocks)
    for rock in rock_list:
        # the dome is 0 outside its radius: only the cells of its window change
        ra, rb, ca, cb = _window(x, y, rock.x, rock.y, abs(rock.radius), resolution)
        d2 = ((x[None, ca:cb] - rock.x) ** 2 + (y[ra:rb, None] - rock.y) ** 2) / rock.radius**2
        # a flattened dome: steep flanks, rounded top
        z[ra:rb, ca:cb] += rock.height * np.sqrt(np.clip(1.0 - d2, 0.0, None)) ** 0.5
    xx, yy = x[None, :], y[:, None]
    for step in steps:
        nx, ny = -np.sin(step.angle), np.cos(step.angle)
        tx, ty = np.cos(step.angle), np.sin(step.angle)
        side = (xx - step.x) * nx + (yy - step.y) * ny
        along = np.abs((xx - step.x) * tx + (yy - step.y) * ty)
        z += np.where((side > 0) & (along <= step.length / 2.0), step.height, 0.0)
    terrain = Terrain(z, resolution, origin)
    peaks: dict[str, tuple[float, float, float]] = {}
    for hill in hills:
        if hill.name is None:
            continue
        # the top of the generated surface near the hill centre
        r0, c0 = terrain.nearest_cell(hill.x, hill.y)
        rad = max(1, int(round(hill.sigma / resolution)))
        ra, rb = max(r0 - rad, 0), min(r0 + rad + 1, h)
        ca, cb = max(c0 - rad, 0), min(c0 + rad + 1, w)
        win = z[ra:rb, ca:cb]
        k = int(np.nanargmax(win))
        ri, ci = divmod(k, win.shape[1])
        px, py = terrain.index_to_world(ra + ri, ca + ci)
        peaks[hill.name] = (px, py, float(z[ra + ri, ca + ci]))
    return SyntheticTerrain(terrain, peaks)


#: -ln of the smallest positive double, rounded up: ``exp(-a)`` is exactly 0 for every ``a`` above it.
_EXP_ZERO = 746.0


def _window(
    x: NDArray[np.floating[Any]], y: NDArray[np.floating[Any]], cx: float, cy: float, reach: float, resolution: float
) -> tuple[int, int, int, int]:
    """Rows ``ra:rb`` and columns ``ca:cb`` of the cells within ``reach`` [m] of (cx, cy) [m], one cell to spare.

    ``x`` and ``y`` are the ascending cell-centre coordinates [m] of the columns and rows.
    """
    pad = reach + resolution
    ca, cb = np.searchsorted(x, [cx - pad, cx + pad], side="left")
    ra, rb = np.searchsorted(y, [cy - pad, cy + pad], side="left")
    return int(ra), int(rb), int(ca), int(cb)
