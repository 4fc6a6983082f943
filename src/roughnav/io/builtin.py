"""Built-in example problems.

``two_landmarks`` is the situation of paper §3.3 and §5 (Figs. 6 and 8): a
30 m x 30 m rough terrain at 0.1 m with two hills whose tops serve as
landmarks. The goal lies too far from the start for dead reckoning: without
the landmarks the wavefront's uncertainty exceeds ``I_max`` before it gets
there; with them the path passes through both visibility regions, and its
portions alternate dead reckoning and localization.

Every example is a pure function of nothing: the same bytes on every call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from roughnav.cost.costmap import CostParams
from roughnav.sensing.uncertainty import UncertaintyParams
from roughnav.sensing.visibility import Landmark, SensorParams
from roughnav.terrain.grid import Terrain
from roughnav.terrain.synthetic import Hill, Rock, Step, synthetic_terrain

__all__ = ["BUILTIN_NAMES", "BuiltinExample", "builtin", "two_landmarks"]


@dataclass(frozen=True, eq=False)
class BuiltinExample:
    """A ready-made planning problem with its recommended parameters.

    Attributes
    ----------
    name : str
        Its name in ``builtin(name)`` and ``source = "builtin:<name>"``.
    terrain : Terrain
        The elevation grid [m].
    landmarks : tuple of Landmark
        The landmarks of the example.
    start, goal : (x, y, theta)
        Start and goal configurations [m, m, rad].
    cost, sensor, uncertainty : CostParams, SensorParams, UncertaintyParams
        The parameters the example is meant to be planned with.
    description : str
        What the example shows.
    """

    name: str
    terrain: Terrain
    landmarks: tuple[Landmark, ...]
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    cost: CostParams
    sensor: SensorParams
    uncertainty: UncertaintyParams
    description: str


def two_landmarks() -> BuiltinExample:
    """The two-landmark example of paper §5 (30 m x 30 m at 0.1 m).

    Fractal relief (σ = 4 cm), two smooth hills (2.5 m high; their flanks are
    too steep for the rover, their tops are the landmarks ``"west peak"`` and
    ``"east peak"``), a low shallow mound, 30 rocks and two 0.3 m high ledges
    (raised bars bounded by steps) the rover must go around. The start (2, 2) and the goal (28, 28) are 37 m
    apart: dead reckoning (drift 4 % per metre on easy ground) would exceed
    ``I_max`` = 1 m well before the goal, while localizing near the first
    hill and then near the second brings the goal within ``I_goal_max``.

    Returns
    -------
    BuiltinExample

    Examples
    --------
    >>> ex = two_landmarks()
    >>> ex.terrain.shape, [lm.name for lm in ex.landmarks]
    ((300, 300), ['west peak', 'east peak'])
    """
    hills = (
        Hill(8.0, 17.0, 2.5, 1.5, "west peak"),
        Hill(21.0, 12.0, 2.5, 1.5, "east peak"),
        Hill(15.0, 25.0, 0.6, 3.0),
    )
    rocks = (
        Rock(5.0, 8.0, 0.4, 0.35),
        Rock(13.0, 6.0, 0.35, 0.3),
        Rock(17.0, 19.0, 0.4, 0.35),
        Rock(25.0, 22.0, 0.35, 0.3),
    )
    syn = synthetic_terrain(
        (300, 300),
        0.1,
        seed=2026,
        roughness=0.04,
        beta=2.4,
        hills=hills,
        rocks=rocks + _random_rocks(),
        steps=_ledge(13.0, 8.0, math.radians(45.0), 0.3, length=6.0, width=1.2)
        + _ledge(20.0, 22.0, math.radians(-30.0), 0.3, length=5.0, width=1.0),
    )
    landmarks = tuple(
        Landmark(px, py, z=pz + 0.3, name=name)
        for name, (px, py, pz) in sorted(syn.peaks.items(), key=lambda kv: kv[1][0])
    )
    return BuiltinExample(
        name="two_landmarks",
        terrain=syn.terrain,
        landmarks=landmarks,
        start=(2.0, 2.0, math.radians(45.0)),
        goal=(28.0, 28.0, math.radians(45.0)),
        cost=CostParams(),
        sensor=SensorParams(mount_height=1.0, d_min=1.0, d_max=6.0, margin=0.3),
        uncertainty=UncertaintyParams(k=0.04, initial=0.1, max=1.0, goal_max=0.8, floor=0.1),
        description=(
            "Paper §5: two landmarks on hill tops; the goal is out of reach by dead reckoning "
            "and reachable when localizing on both landmarks."
        ),
    )


def _ledge(x: float, y: float, angle: float, height: float, length: float, width: float) -> tuple[Step, Step]:
    """A raised bar: two opposite steps ``width`` apart [m], centred on (x, y), along ``angle`` [rad]."""
    nx, ny = -math.sin(angle), math.cos(angle)
    half = width / 2.0
    return (
        Step(x - half * nx, y - half * ny, angle, height, length),
        Step(x + half * nx, y + half * ny, angle, -height, length),
    )


def _random_rocks() -> tuple[Rock, ...]:
    """A fixed scatter of small rocks (seeded, away from start and goal)."""
    import numpy as np

    rng = np.random.default_rng(7)
    out: list[Rock] = []
    while len(out) < 26:
        x, y = rng.uniform(1.0, 29.0, 2)
        if math.hypot(x - 2.0, y - 2.0) < 2.0 or math.hypot(x - 28.0, y - 28.0) < 2.0:
            continue
        out.append(Rock(float(x), float(y), float(rng.uniform(0.15, 0.35)), float(rng.uniform(0.08, 0.3))))
    return tuple(out)


_BUILDERS = {"two_landmarks": two_landmarks}

BUILTIN_NAMES: tuple[str, ...] = tuple(sorted(_BUILDERS))


def builtin(name: str) -> BuiltinExample:
    """A built-in example by name.

    Parameters
    ----------
    name : str
        One of :data:`BUILTIN_NAMES`.

    Returns
    -------
    BuiltinExample

    Raises
    ------
    ValueError
        For an unknown name (the message lists the known ones).
    """
    try:
        return _BUILDERS[name]()
    except KeyError:
        raise ValueError(f"unknown built-in example {name!r}; known: {', '.join(BUILTIN_NAMES)}") from None
