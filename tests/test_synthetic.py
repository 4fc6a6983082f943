"""The synthetic generator: hills and rocks added in their windows give the whole-grid surface, bit for bit."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from roughnav import Hill, synthetic_terrain
from roughnav.terrain.synthetic import Rock, Step, fractal_surface


def _whole_grid(shape, resolution, seed, roughness, hills, rocks, steps, origin=(0.0, 0.0)):
    """The surface with every hill, rock and step evaluated over the whole grid (the definition)."""
    h, w = shape
    xx, yy = np.meshgrid(origin[0] + resolution * np.arange(w), origin[1] + resolution * np.arange(h))
    z = (
        fractal_surface(shape, resolution, amplitude=roughness, seed=seed, beta=2.4)
        if roughness > 0
        else np.zeros(shape)
    )
    for hl in hills:
        z += hl.height * np.exp(-((xx - hl.x) ** 2 + (yy - hl.y) ** 2) / (2.0 * hl.sigma**2))
    for rk in rocks:
        z += rk.height * np.sqrt(np.clip(1.0 - ((xx - rk.x) ** 2 + (yy - rk.y) ** 2) / rk.radius**2, 0.0, None)) ** 0.5
    for st in steps:
        side = (xx - st.x) * -np.sin(st.angle) + (yy - st.y) * np.cos(st.angle)
        along = np.abs((xx - st.x) * np.cos(st.angle) + (yy - st.y) * np.sin(st.angle))
        z += np.where((side > 0) & (along <= st.length / 2.0), st.height, 0.0)
    return z


CASES = [
    # hills of small and large sigma (a window wider than the map), a hollow, rocks on and off the border
    (
        (90, 120),
        0.1,
        3,
        0.05,
        (Hill(3.0, 4.0, 2.5, 0.2, "a"), Hill(6.0, 2.0, -1.0, 9.0), Hill(11.5, 0.5, 1.0, 1.5, "b")),
    ),
    ((150, 70), 0.05, 11, 0.0, (Hill(-2.0, 3.0, 1.5, 0.8),)),
    ((64, 64), 0.25, 0, 0.1, ()),
]
ROCKS = (Rock(0.0, 0.0, 0.4, 0.3), Rock(2.05, 3.3, 0.35, 0.2), Rock(-0.5, 1.0, 1.2, 0.3), Rock(5.0, 5.0, 0.01, 0.5))
STEPS = (Step(2.0, 2.0, 0.7, 0.3, 3.0), Step(1.0, 1.0, -0.2, -0.1))


@pytest.mark.parametrize("shape, res, seed, rough, hills", CASES)
@pytest.mark.parametrize("origin", [(0.0, 0.0), (-0.35, 0.15)])
def test_windows_equal_the_whole_grid(shape, res, seed, rough, hills, origin):
    kw = {"hills": hills, "rocks": ROCKS, "steps": STEPS, "origin": origin}
    syn = synthetic_terrain(shape, res, seed=seed, roughness=rough, **kw)
    ref = _whole_grid(shape, res, seed, rough, hills, ROCKS, STEPS, origin)
    assert np.array_equal(syn.terrain.elevation, ref)
    assert sorted(syn.peaks) == sorted(h.name for h in hills if h.name)


def test_random_rocks_unchanged():
    """Random rocks: the surface of the generator before windows (its bytes' digest, recorded from it)."""
    z = synthetic_terrain((200, 160), 0.1, seed=5, roughness=0.05, hills=(Hill(8.0, 9.0, 2.5, 1.5, "h"),), rocks=40)
    digest = hashlib.sha256(np.ascontiguousarray(z.terrain.elevation).tobytes()).hexdigest()
    assert digest == DIGEST_RANDOM_ROCKS
    assert np.count_nonzero(z.terrain.elevation > 0.15) > 100  # the rocks are there


DIGEST_RANDOM_ROCKS = "01ec2ed8457fc71a9ef4cdd5652bdd70d7e2d0b0b346dd68b69524a0ba7470b5"  # main at 5b16c5f
