"""Tests of the built-in examples, and the paper's Fig. 6 situation on ``two_landmarks``."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from roughnav.cost.costmap import cost_map
from roughnav.errors import NoPathError
from roughnav.io.builtin import BUILTIN_NAMES, BuiltinExample, builtin, two_landmarks
from roughnav.planning.path import evaluate_path, plan_path
from roughnav.sensing.visibility import distance_stack, visibility_regions


@pytest.fixture(scope="module")
def example():
    ex = two_landmarks()
    cm = cost_map(ex.terrain, ex.cost)
    regions = visibility_regions(ex.terrain, cm, ex.landmarks, ex.sensor)
    return ex, cm, regions


def test_dispatch_and_determinism():
    assert "two_landmarks" in BUILTIN_NAMES
    a, b = builtin("two_landmarks"), two_landmarks()
    assert isinstance(a, BuiltinExample)
    assert np.array_equal(a.terrain.elevation, b.terrain.elevation) and a.landmarks == b.landmarks
    with pytest.raises(ValueError, match="two_landmarks"):
        builtin("nope")


def test_example_geometry(example):
    ex, cm, regions = example
    assert ex.terrain.shape == (300, 300) and ex.terrain.resolution == pytest.approx(0.1)
    assert len(ex.landmarks) == 2 and all(lm.name for lm in ex.landmarks)
    # traversable in wide areas (the trajectory planner must be able to follow)
    assert np.isfinite(cm.cost).mean() > 0.7
    for q in (ex.start, ex.goal):
        r, c = ex.terrain.nearest_cell(q[0], q[1])
        assert np.isfinite(cm.cost[r, c])
    assert all(reg.mask.sum() > 1000 for reg in regions)


def test_fig6_landmarks_make_the_goal_reachable(example):
    ex, cm, regions = example
    kw = dict(cost=ex.cost, sensor=ex.sensor, uncertainty=ex.uncertainty, costmap=cm)
    # landmark-blind: the uncertainty bound stops the wavefront before the goal (paper Fig. 6-b)
    for mode in ("exact", "paper"):
        with pytest.raises(NoPathError) as err:
            plan_path(ex.terrain, ex.start, ex.goal, (), mode=mode, **kw)
        assert err.value.reason == "uncertainty"
        assert not err.value.wavefront.reached[ex.terrain.nearest_cell(*ex.goal[:2])]
    # landmark-aware: success (Fig. 6-c, 6-d)
    p = plan_path(ex.terrain, ex.start, ex.goal, ex.landmarks, regions=regions, **kw)
    try:
        pp = plan_path(ex.terrain, ex.start, ex.goal, ex.landmarks, mode="paper", regions=regions, **kw)
    except NoPathError as err:
        # one node per cell: the weak fixes at the edge of a region hold the cells beyond it
        assert err.reason == "uncertainty"
        paths = [p]
    else:
        assert pp.total_potential >= p.total_potential * (1 - 1e-12)
        paths = [p, pp]
    for p in paths:
        assert p.goal_uncertainty <= ex.uncertainty.goal_max
        assert np.all(p.uncertainty <= ex.uncertainty.max)
        names = [sorted(q.landmarks) for q in p.portions]
        # dead reckoning / landmark alternate, starting and ending in dead reckoning, both landmarks used
        assert names[0] == [] and names[-1] == []
        assert all(bool(a) != bool(b) for a, b in itertools.pairwise(names))
        assert {n for s in names for n in s} == {lm.name for lm in ex.landmarks}
        # the path enters each visibility region
        for reg in regions:
            assert reg.mask[p.cells[:, 0], p.cells[:, 1]].any()
        ev = evaluate_path(
            p.cells, cm.cost, ex.terrain.resolution, distance_stack(regions), ex.sensor.d_max, ex.uncertainty
        )
        assert ev.valid
        np.testing.assert_allclose(ev.potential, p.potential, rtol=1e-9)
        np.testing.assert_allclose(ev.uncertainty, p.uncertainty, rtol=1e-9)


def test_path_figures_are_written(example, tmp_path):
    from roughnav.planning.path import plan_wavefront
    from roughnav.plotting import plot_path, plot_path_uncertainty, plot_wavefronts

    ex, cm, regions = example
    kw = dict(sensor=ex.sensor, uncertainty=ex.uncertainty, costmap=cm)
    blind = plan_wavefront(ex.terrain, ex.start, ex.goal, (), **kw)
    aware = plan_wavefront(ex.terrain, ex.start, ex.goal, ex.landmarks, regions=regions, **kw)
    assert blind.path is None and aware.path is not None
    plot_wavefronts(
        blind,
        aware,
        ex.terrain,
        tmp_path / "wf.png",
        regions=regions,
        start=ex.start,
        goal=ex.goal,
        uncertainty=ex.uncertainty,
    )
    plot_path(aware.path, ex.terrain, regions, tmp_path / "path.png")
    plot_path_uncertainty(aware.path, ex.uncertainty, tmp_path / "unc.png")
    for name in ("wf.png", "path.png", "unc.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
