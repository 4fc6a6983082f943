"""Analytic terrains with known answers, shared by the test modules.

Each builder returns a :class:`roughnav.Terrain`; the formulas are in the
docstrings so that a test can state the expected slope, normal or height.
"""

from __future__ import annotations

import os

import numpy as np
from hypothesis import settings

from roughnav import Terrain

settings.register_profile("default", deadline=None)
settings.register_profile("long", deadline=None, max_examples=2000)
settings.load_profile("long" if os.environ.get("ROUGHNAV_LONG") else "default")


def plane(shape=(64, 64), resolution=0.1, gx=0.0, gy=0.0, z0=0.0, origin=(0.0, 0.0)) -> Terrain:
    """z = z0 + gx*x + gy*y (gradients gx, gy dimensionless)."""
    h, w = shape
    x = origin[0] + resolution * np.arange(w)
    y = origin[1] + resolution * np.arange(h)
    return Terrain(z0 + gx * x[None, :] + gy * y[:, None], resolution, origin)


def sine(shape=(128, 128), resolution=0.1, amplitude=0.2, wavelength=6.0, direction=0.0) -> Terrain:
    """z = A sin(2π s / λ), s the coordinate along ``direction`` [rad from +x]."""
    h, w = shape
    x = resolution * np.arange(w)
    y = resolution * np.arange(h)
    s = np.cos(direction) * x[None, :] + np.sin(direction) * y[:, None]
    return Terrain(amplitude * np.sin(2 * np.pi * s / wavelength), resolution)


def gaussian_hill(shape=(128, 128), resolution=0.1, height=1.0, sigma=1.0, centre=None) -> Terrain:
    """z = H exp(-r²/(2σ²)) around ``centre`` (default: the map centre)."""
    h, w = shape
    x = resolution * np.arange(w)
    y = resolution * np.arange(h)
    cx, cy = centre if centre is not None else (x[-1] / 2, y[-1] / 2)
    r2 = (x[None, :] - cx) ** 2 + (y[:, None] - cy) ** 2
    return Terrain(height * np.exp(-r2 / (2 * sigma**2)), resolution)


def step(shape=(64, 64), resolution=0.1, height=0.2, x_step=3.0) -> Terrain:
    """z = 0 for x < x_step, ``height`` beyond."""
    h, w = shape
    x = resolution * np.arange(w)
    z = np.where(x[None, :] >= x_step, height, 0.0) * np.ones((h, 1))
    return Terrain(z, resolution)


def twisted(shape=(64, 64), resolution=0.1, a=0.05, centre=None) -> Terrain:
    """z = a (x - cx)(y - cy): a saddle whose twist is ``a`` [1/m]."""
    h, w = shape
    x = resolution * np.arange(w)
    y = resolution * np.arange(h)
    cx, cy = centre if centre is not None else (x[-1] / 2, y[-1] / 2)
    return Terrain(a * (x[None, :] - cx) * (y[:, None] - cy), resolution)
