"""Landmark-aware against landmark-blind execution of one problem, and its JSON record.

:func:`compare` plans the landmark-aware and the landmark-blind path of one
problem (the blind one with the uncertainty bounds lifted,
:func:`blind_uncertainty`) and runs both Monte Carlos on the same seeds;
:meth:`Comparison.to_dict` is the ``roughnav.simulate/1`` record the CLI
writes.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from roughnav.sensing.sensor import SensorModel
from roughnav.sensing.uncertainty import UncertaintyParams
from roughnav.sensing.visibility import Landmark
from roughnav.sim import kernel as K
from roughnav.sim.results import MonteCarlo, calibration
from roughnav.sim.runs import monte_carlo
from roughnav.sim.simulate import SimParams
from roughnav.terrain.grid import Terrain

__all__ = ["Comparison", "blind_uncertainty", "compare"]


@dataclass(frozen=True, eq=False)
class Comparison:
    """Landmark-aware against landmark-blind execution on the same seeds.

    Attributes
    ----------
    aware, blind : MonteCarlo
    aware_plan, blind_plan : Plan
    """

    aware: MonteCarlo
    blind: MonteCarlo
    aware_plan: Any
    blind_plan: Any

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summaries and per-run scalars (``roughnav.simulate/1``)."""
        out: dict[str, Any] = {"schema": "roughnav.simulate/1"}
        for name, mc in (("aware", self.aware), ("blind", self.blind)):
            sc = mc.scenario
            out[name] = {
                "summary": mc.summary.to_dict(),
                "calibration": calibration(mc).to_dict(),
                "seed": mc.seed,
                "trajectory_length_m": float(sc.trajectory.distance_travelled),
                "predicted_goal_uncertainty_m": float(sc.predicted[-1]),
                "fix_spacing_m": sc.fix_spacing,
                "k_m_per_m": sc.k,
                "initial_m": sc.initial,
                "bias_sigma": float(sc.prm[K.P_SIG_BIAS]),
                "landmarks_tracked": sorted({n for n in np.asarray(sc.trajectory.landmark).tolist() if n}),
                "runs": [r.to_dict() for r in mc.runs],
            }
        out["params"] = {k: v for k, v in dataclasses.asdict(self.aware.scenario.params).items()}
        return out


def blind_uncertainty(uncertainty: UncertaintyParams) -> UncertaintyParams:
    """The uncertainty bounds lifted: the planner then returns the cheapest safe path.

    ``max`` and ``goal_max`` become inf and the cost is not dilated (a disc
    of unbounded radius means nothing); k and I_0 are kept, so the path still
    carries the planner's dead-reckoning I(s).

    Parameters
    ----------
    uncertainty : UncertaintyParams

    Returns
    -------
    UncertaintyParams
    """
    return dataclasses.replace(uncertainty, max=math.inf, goal_max=math.inf, dilate_cost=False)


def compare(
    terrain: Terrain,
    robot: Any,
    landmarks: Sequence[Landmark],
    q_start: Sequence[float],
    q_goal: Sequence[float],
    *,
    runs: int = 200,
    seed: int = 0,
    params: SimParams = SimParams(),
    workers: int = 1,
    progress: bool | Callable[[int, int, str], None] = False,
    plan_kwargs: dict[str, Any] | None = None,
    aware_plan: Any = None,
    blind_plan: Any = None,
    sensor: SensorModel | None = None,
) -> Comparison:
    """Execute the landmark-aware and the landmark-blind plan of one problem on the same seeds.

    The landmark-blind plan is the same planner with no landmarks and the
    uncertainty bounds lifted (:func:`blind_uncertainty`): the cheapest safe
    path. Both are judged against the same goal tolerance (``params``'s, or
    the problem's ``I_goal_max``) and run in a world with the same landmarks.

    Parameters
    ----------
    terrain, robot, landmarks, q_start, q_goal
        The problem (see :func:`roughnav.planning.pipeline.plan`).
    runs, seed, params, workers, progress
        See :func:`monte_carlo`.
    plan_kwargs : dict, optional
        Keyword arguments of :func:`~roughnav.planning.pipeline.plan` (cost, sensor,
        uncertainty, lattice, mode, ...), shared by both plans.
    aware_plan, blind_plan : Plan, optional
        Plans already made (skips planning).
    sensor : SensorModel, optional
        The sensor of both executions (range [m], margin [m], mast height
        [m], head limits [rad]); default: each plan's sensor on ``robot``.

    Returns
    -------
    Comparison
        Both Monte Carlos and both plans.

    Raises
    ------
    NoPathError
        When either plan fails.
    """
    from roughnav.planning.pipeline import plan

    kw = dict(plan_kwargs or {})
    unc = kw.get("uncertainty", UncertaintyParams())
    if aware_plan is None:
        aware_plan = plan(terrain, robot, landmarks, q_start, q_goal, **kw)
    if blind_plan is None:
        kb = dict(kw, uncertainty=blind_uncertainty(unc))
        blind_plan = plan(terrain, robot, (), q_start, q_goal, **kb)
    tol = params.goal_tolerance if params.goal_tolerance is not None else unc.goal_max
    run = partial(
        monte_carlo, runs=runs, seed=seed, params=params, workers=workers, progress=progress, goal_tolerance=tol
    )
    a = run(aware_plan, label="landmark-aware", sensor=sensor)
    b = run(blind_plan, label="landmark-blind", landmarks=tuple(landmarks), sensor=sensor)
    return Comparison(a, b, aware_plan, blind_plan)
