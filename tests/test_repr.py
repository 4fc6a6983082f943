"""Compact reprs of the results: one line with the shapes and key numbers, never the arrays."""

from __future__ import annotations

import numpy as np
import pytest

from roughnav import Robot
from roughnav.io.builtin import two_landmarks
from roughnav.planning.pipeline import plan, plan_path_stages
from roughnav.robot.three_axle.placement import Reason, place, placement_bounds


@pytest.fixture(scope="module")
def example_plan():
    ex = two_landmarks()
    return plan(
        ex.terrain, Robot(), ex.landmarks, ex.start, ex.goal, cost=ex.cost, sensor=ex.sensor, uncertainty=ex.uncertainty
    )


def _one_line(obj: object, limit: int = 300) -> str:
    text = repr(obj)
    assert "\n" not in text and len(text) < limit, text
    assert "array(" not in text and "[[" not in text, text
    return text


def test_plan_repr_is_a_short_summary(example_plan) -> None:
    p = example_plan
    text = _one_line(p)
    assert text.startswith("Plan(exact, 300x300 cells, 2 landmarks")
    assert f"path {len(p.path)} cells" in text and f"I_goal={p.path.goal_uncertainty:.3f} m" in text
    assert f"trajectory {len(p.trajectory)} configurations" in text


def test_result_reprs_name_their_sizes_and_numbers(example_plan) -> None:
    p = example_plan
    assert _one_line(p.path) == (
        f"Path({len(p.path)} cells, {p.path.length:.2f} m, Π={p.path.total_potential:.2f} m, "
        f"I_goal={p.path.goal_uncertainty:.3f} m, {len(p.path.portions)} portions)"
    )
    assert f"{p.wavefront.expanded} expanded" in _one_line(p.wavefront)
    assert f"{len(p.trajectory)} configurations" in _one_line(p.trajectory)
    assert "realized I_goal=" in repr(p.trajectory)
    assert (
        _one_line(p.trajectory.placement)
        == f"Placement(shape ({len(p.trajectory)},), {len(p.trajectory)} valid, 0 invalid)"
    )
    assert "ok" in _one_line(p.realized)
    assert _one_line(p.trajectory.areas[0]).startswith("PlanningArea(")
    assert _one_line(plan_path_stages_of(p)).startswith("PathStages(2 visibility regions, Wavefront(")


def plan_path_stages_of(p):
    from roughnav.planning.pipeline import PathStages

    return PathStages(p.costmap, p.regions, p.wavefront)


def test_a_failed_wavefront_says_why() -> None:
    ex = two_landmarks()
    from roughnav.io.problem import Problem

    blind = Problem(
        ex.terrain, Robot(), (), ex.start, ex.goal, cost=ex.cost, sensor=ex.sensor, uncertainty=ex.uncertainty
    )
    wf = plan_path_stages(blind).wavefront
    assert wf.path is None
    assert f"no path ({wf.reason})" in _one_line(wf)


def test_placement_reprs_print_reason_names() -> None:
    ex = two_landmarks()
    one = place(Robot(), ex.terrain, 10.0, 10.0, 0.3)
    assert _one_line(one).startswith("Placement(x=10.00 m, y=10.00 m, θ=0.300 rad, tilt ")
    off = place(Robot(), ex.terrain, np.array([10.0, -5.0]), 10.0, 0.3)
    assert _one_line(off) == "Placement(shape (2,), 1 valid, 1 invalid: OUT_OF_MAP)"
    assert "undecided" in _one_line(placement_bounds(Robot(), ex.terrain, np.array([10.0, -5.0]), 10.0, 0.3))
    assert f"{Reason.TILT | Reason.STABILITY}" == "TILT|STABILITY" == str(Reason(48))
