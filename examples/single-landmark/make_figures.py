"""Draw figures/ of the single-landmark example (paper Figs. 6 and 7; run from anywhere; deterministic).

* ``wavefronts.png``: the wavefront's uncertainty without the landmark (it
  stops at I_max before the goal, Fig. 6-b) and with it (it bends through the
  visibility region and reaches the goal, Fig. 6-c);
* ``path_uncertainty.png``: I along the path, planned and realized by the
  trajectory's placed sensor;
* ``placement.png``: the chassis placed on this terrain (Fig. 7): a valid
  configuration of the trajectory and the three kinds of constraint the
  placement checks: a mechanical limit (a roll joint, one side on a rock),
  a collision (a rock under the body) and stability (tilt, across the hill).

    python examples/single-landmark/make_figures.py [OUT_DIR]   # default: figures/ beside this file
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from roughnav import place
from roughnav.errors import NoPathError
from roughnav.io.problem import Problem
from roughnav.planning.path import plan_path
from roughnav.planning.pipeline import plan_problem
from roughnav.robot.three_axle.placement import Reason

HERE = Path(__file__).resolve().parent

#: Configurations (x, y, theta) [m, m, rad] of the placement figure, with what each shows.
PLACEMENTS = (
    ((12.2, 13.1, math.radians(90.0)), "mechanical limit: wheels on a rock"),
    ((6.0, 9.5, math.radians(0.0)), "collision: a rock under the body"),
    ((4.0, 13.9, math.radians(0.0)), "stability: across the hill's flank"),
)


def main(out: Path) -> list[Path]:
    """Plan the example and write its three figures into ``out``; return their paths."""
    from roughnav import plotting as pl  # late: it loads matplotlib

    problem = Problem.load(HERE / "problem.toml")
    result = plan_problem(problem)
    try:
        ends = (problem.q_start, problem.q_goal)
        plan_path(
            problem.terrain, *ends, (), costmap=result.costmap, sensor=problem.sensor, uncertainty=problem.uncertainty
        )
        raise SystemExit("the landmark-blind path reached the goal: the example no longer shows Fig. 6")
    except NoPathError as exc:
        blind = exc.wavefront
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "wavefronts.png", out / "path_uncertainty.png", out / "placement.png"]
    pl.plot_wavefronts(
        blind,
        result.wavefront,
        problem.terrain,
        files[0],
        regions=result.regions,
        start=problem.q_start,
        goal=problem.q_goal,
        uncertainty=problem.uncertainty,
    )
    names = [lm.name for lm in problem.landmarks]
    pl.plot_path_uncertainty(
        result.path, problem.uncertainty, files[1], landmark_names=names, trajectory=result.trajectory
    )
    tr = result.trajectory
    j = len(tr) // 3
    xs = np.array([tr.x[j]] + [q[0] for q, _ in PLACEMENTS])
    ys = np.array([tr.y[j]] + [q[1] for q, _ in PLACEMENTS])
    ths = np.array([tr.theta[j]] + [q[2] for q, _ in PLACEMENTS])
    placed = place(problem.robot, problem.terrain, xs, ys, ths)
    assert bool(placed.valid[0]) and not placed.valid[1:].any(), [Reason(int(r)) for r in placed.reason]
    titles = ["on the trajectory"] + [t for _, t in PLACEMENTS]
    fig = pl.plot_placements(
        problem.robot, problem.terrain, placed, range(len(titles)), files[2], titles=titles, sensor=problem.sensor
    )
    fig.clf()
    return files


if __name__ == "__main__":
    for f in main(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / "figures"):
        print(f"wrote {f}")
