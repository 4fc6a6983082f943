"""The uncertainty a trajectory realizes with its placed sensor poses, and its outputs."""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from pathlib import Path

import numpy as np
import pytest

from _outputs_fixture import small_plan
from roughnav import Robot
from roughnav.io import outputs as rio
from roughnav.io.builtin import two_landmarks
from roughnav.io.plans import read_plan
from roughnav.planning.pipeline import Plan, plan
from roughnav.planning.trajectory.realized import realized_uncertainty
from roughnav.sensing.sensor import SensorModel


@pytest.fixture(scope="module")
def example_plan() -> Plan:
    ex = two_landmarks()
    return plan(
        ex.terrain, Robot(), ex.landmarks, ex.start, ex.goal, cost=ex.cost, sensor=ex.sensor, uncertainty=ex.uncertainty
    )


def test_example_realizes_its_uncertainty_within_both_bounds(example_plan: Plan) -> None:
    p = example_plan
    real, tr, u = p.realized, p.trajectory, p.uncertainty
    assert real is not None and tr.uncertainty is not None
    assert tr.uncertainty.shape == (len(tr),)
    np.testing.assert_array_equal(tr.uncertainty, real.uncertainty)
    assert np.isfinite(real.uncertainty).all()
    assert real.uncertainty[0] == u.initial
    assert real.ok
    assert real.max_uncertainty == pytest.approx(float(real.uncertainty.max()))
    assert real.max_uncertainty <= u.max
    assert real.goal_uncertainty == real.uncertainty[-1] <= u.goal_max
    # both landmarks are really seen somewhere, and the fixes lower I there
    assert real.seen.any(axis=1).all()
    assert (np.diff(real.uncertainty) < 0).any()


def test_realized_equals_a_hand_recomputation(example_plan: Plan) -> None:
    p = example_plan
    real, tr, u, t = p.realized, p.trajectory, p.uncertainty, p.terrain
    assert real is not None
    model = SensorModel.of(p.sensor, p.robot)
    axes = np.asarray(tr.placement.sensor_axes)
    head = model.position(np.asarray(tr.placement.origin), axes)
    targets = [np.asarray(lm.position(t)) for lm in p.landmarks]
    seen_any = real.seen.any(axis=0)
    picks = [1, 2, int(np.flatnonzero(seen_any)[0]), int(np.flatnonzero(seen_any)[-1]), len(tr) - 1]
    for j in picks:
        r, c = t.nearest_cell(tr.x[j], tr.y[j])
        gamma = min(float(p.costmap.cost[int(r), int(c)]), p.lattice.forbidden_cost)
        d = abs(float(tr.length[j - 1]))
        ip = real.uncertainty[j - 1] + u.k * d * gamma
        f = 1.0
        for i, target in enumerate(targets):
            seen, _, dist, _, _ = model.sight(t, head[j : j + 1], axes[j : j + 1], np.ones(1, bool), [target])
            assert bool(seen[0]) == bool(real.seen[i, j])
            if seen[0]:
                f *= 1.0 - math.sqrt(1.0 - min(float(dist[0]) / model.d_max, 1.0))
        expect = min(ip, max(u.floor, f ** (d / u.fix_spacing) * ip)) if f < 1.0 else ip
        assert real.uncertainty[j] == pytest.approx(expect, rel=1e-12, abs=1e-15), j


def test_per_cell_rule_counts_one_fix_per_cell_crossed(example_plan: Plan) -> None:
    p = example_plan
    per_cell = dataclasses.replace(p.uncertainty, localization="per_cell")
    args = (p.terrain, p.costmap, p.robot, p.trajectory, p.landmarks)
    a = realized_uncertainty(*args, sensor=p.sensor, uncertainty=per_cell)
    b = realized_uncertainty(
        *args,
        sensor=p.sensor,
        uncertainty=dataclasses.replace(p.uncertainty, fix_spacing=p.terrain.resolution),
    )
    np.testing.assert_array_equal(a.uncertainty, b.uncertainty)
    assert a.goal_uncertainty < p.realized.goal_uncertainty  # type: ignore[union-attr]  # more fixes than per 0.25 m


def test_realized_uncertainty_round_trips_through_plan_json_and_csv(tmp_path: Path) -> None:
    problem, pl = small_plan(tmp_path)  # its realized uncertainty computed on its trajectory
    real = pl.realized
    assert real is not None
    out = tmp_path / "out"
    rio.write_outputs(out, problem, pl, timings=False)
    doc = rio.read_plan(out)
    td = doc["trajectory"]
    assert td["uncertainty_m"] == pytest.approx(real.uncertainty.tolist(), rel=1e-9)
    assert td["realized_ok"] is real.ok
    assert td["realized_max_uncertainty_m"] == pytest.approx(real.max_uncertainty, rel=1e-9)
    assert td["realized_goal_uncertainty_m"] == pytest.approx(real.goal_uncertainty, rel=1e-9)
    rows = list(csv.DictReader(io.StringIO((out / "trajectory.csv").read_text())))
    got = np.array([float(r["uncertainty_m"]) for r in rows])
    np.testing.assert_allclose(got, real.uncertainty, rtol=1e-9)
    back = read_plan(out)
    np.testing.assert_allclose(back.trajectory.uncertainty, real.uncertainty, rtol=1e-9)
    # a trajectory without a realized uncertainty writes empty cells and reads back None
    out2 = tmp_path / "out2"
    bare = dataclasses.replace(pl, trajectory=dataclasses.replace(pl.trajectory, uncertainty=None), realized=None)
    rio.write_outputs(out2, problem, bare, timings=False)
    assert read_plan(out2).trajectory.uncertainty is None
    assert rio.read_plan(out2)["trajectory"]["realized_ok"] is None
    rows2 = list(csv.DictReader(io.StringIO((out2 / "trajectory.csv").read_text())))
    assert all(r["uncertainty_m"] == "" for r in rows2)


class _BlindTo(SensorModel):
    """The real sensor, blind to the landmark at ``HIDDEN`` (e.g. a mast hidden by what the DEM does not hold)."""

    HIDDEN: np.ndarray = np.full(3, np.nan)

    def sight(self, terrain, sensor, axes, valid, targets):  # type: ignore[no-untyped-def]
        seen, idx, d, pan, tilt = super().sight(terrain, sensor, axes, valid, targets)
        if len(targets) == 1 and np.allclose(targets[0], self.HIDDEN):
            none = np.zeros_like(seen)
            nan = np.full(d.shape, np.nan)
            return none, np.full_like(idx, -1), nan, nan, nan
        return seen, idx, d, pan, tilt


def test_a_fix_the_trajectory_cannot_realize_is_replanned_or_fails_with_localization(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from roughnav.errors import NoPathError
    from roughnav.planning.trajectory import realized as realized_mod

    ex = two_landmarks()
    east = next(lm for lm in ex.landmarks if lm.name == "east peak")
    monkeypatch.setattr(_BlindTo, "HIDDEN", np.asarray(east.position(ex.terrain), dtype=np.float64))
    monkeypatch.setattr(realized_mod, "SensorModel", _BlindTo)
    kw = {"cost": ex.cost, "sensor": ex.sensor, "uncertainty": ex.uncertainty}
    # without replanning: the plan that counts on the east peak's fixes is refused
    with pytest.raises(NoPathError) as err:
        plan(ex.terrain, Robot(), ex.landmarks, ex.start, ex.goal, replan_rounds=0, **kw)
    assert err.value.reason == "localization"
    assert err.value.best_goal_uncertainty > ex.uncertainty.goal_max
    # with replanning: another route whose realized uncertainty holds, or a clear "localization" failure
    try:
        p = plan(ex.terrain, Robot(), ex.landmarks, ex.start, ex.goal, replan_rounds=3, **kw)
    except NoPathError as exc:
        assert exc.reason == "localization"
    else:
        assert p.realized is not None and p.realized.ok
        assert p.replanning and "east peak" in p.replanning[0]["failed_fixes"]
        assert p.realized.goal_uncertainty <= ex.uncertainty.goal_max
