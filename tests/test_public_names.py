"""The lazily imported public names of ``roughnav`` (PEP 562) are those of the stages, and cost nothing to import."""

from __future__ import annotations

import importlib
import subprocess
import sys

import roughnav

#: One name of each stage: the stages the root exposes (a stage dropped from ``roughnav._STAGES`` fails here).
ONE_PER_STAGE = {
    "Terrain": "roughnav.terrain",
    "cost_map": "roughnav.cost",
    "visibility_regions": "roughnav.sensing",
    "Chassis": "roughnav.robot",
    "place": "roughnav.robot.three_axle",
    "plan_path": "roughnav.planning.path",
    "plan_trajectory": "roughnav.planning.trajectory",
    "monte_carlo": "roughnav.sim",
    "InputError": "roughnav.errors",
}


def test_every_stage_name_is_public_and_resolves_to_the_stage_object() -> None:
    for name, stage in ONE_PER_STAGE.items():
        assert roughnav._where(name) == stage, name
    for stage in roughnav._STAGES:
        mod = importlib.import_module(stage)
        assert set(mod.__all__) <= set(roughnav.__all__), stage
        for name in mod.__all__:
            assert getattr(roughnav, name) is getattr(mod, name), (stage, name)
    for name, module in roughnav._OWN.items():
        assert getattr(roughnav, name) is getattr(importlib.import_module(module), name), name
    assert roughnav.simulate is roughnav.sim.problem.simulate_problem


def test_star_import_and_submodules() -> None:
    ns: dict[str, object] = {}
    exec("from roughnav import *", ns)
    assert {"plan", "Terrain", "Problem", "InputError"} <= set(ns)
    assert roughnav.terrain.Terrain is roughnav.Terrain
    assert "plan" in dir(roughnav)


def test_import_roughnav_loads_no_stage() -> None:
    code = (
        "import sys, roughnav, roughnav.cli; "
        "print(sorted(m for m in sys.modules if m.startswith(('numba', 'numpy', 'roughnav.'))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "['roughnav._abort', 'roughnav.cli']", out


def test_a_problem_plans_and_simulates_itself() -> None:
    from roughnav.cli.demo import demo_problem

    _, problem = demo_problem()
    p = problem.plan()
    assert p.realized is not None and p.realized.ok
    cmp = roughnav.simulate(problem, runs=2, seed=0)
    assert cmp.aware.summary.runs == 2
