"""Execution simulation: drive a plan with odometry drift and landmark fixes, many times.

The model and its parameters are in :mod:`roughnav.sim.simulate`; see there
for the modules of this package.
"""

from roughnav.sim.comparison import Comparison, blind_uncertainty, compare
from roughnav.sim.results import (
    Calibration,
    MonteCarlo,
    Outcome,
    RunResult,
    Summary,
    calibration,
    summarize,
    wilson_interval,
)
from roughnav.sim.runs import monte_carlo, simulate_run
from roughnav.sim.scenario import Scenario, scenario
from roughnav.sim.simulate import SimParams, rayleigh_factor

__all__ = [
    "Calibration",
    "Comparison",
    "MonteCarlo",
    "Outcome",
    "RunResult",
    "Scenario",
    "SimParams",
    "Summary",
    "blind_uncertainty",
    "calibration",
    "compare",
    "monte_carlo",
    "rayleigh_factor",
    "scenario",
    "simulate_run",
    "summarize",
    "wilson_interval",
]
