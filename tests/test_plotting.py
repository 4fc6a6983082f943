"""The figures explain themselves: one colour per landmark everywhere, no clipped text, labels that do not
overlap, a failed plan's closest approach, Figures returned and no backend chosen by an import."""

from __future__ import annotations

import os
import subprocess
import sys
from collections import defaultdict
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.text import Text

from roughnav.errors import NoPathError
from roughnav.io.problem import Problem
from roughnav.planning.path import plan_path
from roughnav.planning.pipeline import plan_problem

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def _close_figures() -> Iterator[None]:
    """Figures returned without a file are pyplot's: closed after each test."""
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.fixture(scope="module")
def planned() -> tuple[Problem, object, object]:
    """The two-landmarks example planned, and its landmark-blind wavefront (no path)."""
    problem = Problem.load(ROOT / "examples" / "two-landmarks" / "problem.toml")
    result = plan_problem(problem)
    with pytest.raises(NoPathError) as err:
        _plan_blind(problem, result.costmap)
    return problem, result, err.value.wavefront


def _plan_blind(problem: Problem, costmap: object) -> object:
    """The path of ``problem`` without its landmarks (raises NoPathError on the examples)."""
    return plan_path(
        problem.terrain,
        problem.q_start,
        problem.q_goal,
        (),
        costmap=costmap,
        sensor=problem.sensor,
        uncertainty=problem.uncertainty,
    )


def _figures(planned: tuple[Problem, object, object]) -> Iterator[tuple[str, Figure]]:
    """Every map and path figure of the plan, returned (not written)."""
    from roughnav import plotting as pl

    problem, r, blind = planned
    names = [lm.name for lm in problem.landmarks]
    start, goal = problem.q_start, problem.q_goal
    yield "terrain", pl.plot_terrain(problem.terrain)
    yield "costmap", pl.plot_cost_map(r.costmap, problem.terrain)
    yield "visibility", pl.plot_visibility(problem.terrain, r.regions)
    yield "path", pl.plot_path(r.path, problem.terrain, r.regions, start=start, goal=goal)
    yield (
        "path_uncertainty",
        pl.plot_path_uncertainty(r.path, problem.uncertainty, landmark_names=names, trajectory=r.trajectory),
    )
    yield "trajectory", pl.plot_trajectory(r.trajectory, problem.terrain, path=r.path, regions=r.regions)
    yield "planning_areas", pl.plot_planning_areas(r.trajectory, problem.terrain, path=r.path, regions=r.regions)
    yield (
        "wavefronts",
        pl.plot_wavefronts(
            blind,
            r.wavefront,
            problem.terrain,
            regions=r.regions,
            start=start,
            goal=goal,
            uncertainty=problem.uncertainty,
        ),
    )
    yield (
        "wavefront",
        pl.plot_wavefront(
            blind, problem.terrain, landmarks=problem.landmarks, start=start, goal=goal, uncertainty=problem.uncertainty
        ),
    )


def _colour(artist: object) -> tuple[float, ...]:
    """The RGBA an artist is drawn in: a marker's face, a line's colour, a patch's face, a collection's edge."""
    if hasattr(artist, "get_marker") and artist.get_marker() not in (None, "None", ""):
        return tuple(to_rgba(artist.get_markerfacecolor()))
    if hasattr(artist, "get_linestyle") and hasattr(artist, "get_xdata"):
        return tuple(to_rgba(artist.get_color()))
    if hasattr(artist, "get_edgecolor") and not hasattr(artist, "get_facecolor"):
        return tuple(to_rgba(np.asarray(artist.get_edgecolor()).reshape(-1, 4)[0]))
    if type(artist).__name__ in ("PolyCollection", "QuadContourSet", "ContourSet"):
        return tuple(np.asarray(artist.get_edgecolor()).reshape(-1, 4)[0])
    return tuple(to_rgba(artist.get_facecolor()))


#: The gids ``kind:name`` of what a figure draws in a landmark's colour: its triangle, the path portions
#: localized on it, its visibility region's outline, the footprints tracking it.
_KINDS = ("landmark", "portion", "region", "track")


def _landmark_artists(fig: Figure) -> dict[str, list[tuple[str, tuple[float, ...]]]]:
    """Landmark name -> (kind, RGBA) of every artist drawn for it (by its gid ``kind:name``)."""
    found: dict[str, list[tuple[str, tuple[float, ...]]]] = defaultdict(list)
    for artist in fig.findobj(lambda a: (a.get_gid() or "").split(":")[0] in _KINDS):
        kind, name = artist.get_gid().split(":", 1)
        if name:
            found[name].append((kind, _colour(artist)))
    return found


def test_a_landmark_has_one_colour_in_every_figure(planned: tuple[Problem, object, object]) -> None:
    from roughnav import plotting as pl
    from roughnav.sim.problem import simulate_problem

    problem = planned[0]
    names = [lm.name for lm in problem.landmarks]
    expected = {n: to_rgba(c) for n, c in pl.landmark_colours(names).items()}
    assert len(set(expected.values())) == len(names) == 2
    figures = dict(_figures(planned))
    cmp = simulate_problem(problem, runs=3, seed=1)
    figures["simulate_fans"] = pl.plot_execution_fans([("landmark-aware", cmp.aware), ("landmark-blind", cmp.blind)])
    marked = {"visibility", "path", "trajectory", "planning_areas", "wavefronts", "wavefront", "simulate_fans"}
    for key, fig in figures.items():
        drawn = _landmark_artists(fig)
        if key in marked:  # every landmark is marked (a triangle in its colour)
            assert {n for n, arts in drawn.items() if any(k == "landmark" for k, _ in arts)} == set(names), key
        for name, arts in drawn.items():
            for kind, rgba in arts:
                # fills are translucent: the same colour, their own alpha
                assert rgba[:3] == pytest.approx(expected[name][:3]), (key, name, kind)
                if kind == "landmark":
                    assert rgba == pytest.approx(expected[name]), (key, name)
    # the path figures colour the portions localized on each landmark, the trajectory the footprints tracking it
    assert {"portion"} <= {k for arts in _landmark_artists(figures["path"]).values() for k, _ in arts}
    assert {"portion"} <= {k for arts in _landmark_artists(figures["path_uncertainty"]).values() for k, _ in arts}
    assert {"track"} <= {k for arts in _landmark_artists(figures["trajectory"]).values() for k, _ in arts}


def test_the_colours_follow_the_problem_order_not_the_order_of_appearance() -> None:
    from roughnav.plotting import landmark_colour, landmark_colours

    a = landmark_colours(["a", "b", "c"])
    b = landmark_colours(["c", "b", "a"])
    assert a["b"] == b["b"] and a["a"] == b["c"] and a["a"] != a["c"]
    assert landmark_colour(a, {"c", "b"}) == a["b"]


def _outside(fig: Figure) -> list[str]:
    """The visible texts whose box leaves the figure (more than a pixel)."""
    fig.draw_without_rendering()
    box = fig.bbox
    undrawn = set()  # labels of ticks outside an axis' view: matplotlib keeps them, never draws them
    for ax in fig.axes:
        for axis in [getattr(ax, n) for n in ("xaxis", "yaxis", "zaxis") if hasattr(ax, n)]:
            lo, hi = sorted(axis.get_view_interval())
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                if not lo - 1e-9 * abs(hi - lo) <= tick.get_loc() <= hi + 1e-9 * abs(hi - lo):
                    undrawn |= {id(tick.label1), id(tick.label2)}
    bad = []
    for t in fig.findobj(Text):
        if id(t) in undrawn or not t.get_visible() or not t.get_text().strip():
            continue
        e = t.get_window_extent()
        if e.x0 < box.x0 - 1 or e.y0 < box.y0 - 1 or e.x1 > box.x1 + 1 or e.y1 > box.y1 + 1:
            bad.append(t.get_text())
    return bad


def test_no_text_is_clipped_and_titles_are_plain(planned: tuple[Problem, object, object]) -> None:
    for key, fig in _figures(planned):
        assert _outside(fig) == [], key
        for t in fig.findobj(Text):
            assert "sweep" not in t.get_text() and "Fig." not in t.get_text(), (key, t.get_text())


def test_a_map_figure_hugs_a_non_square_map() -> None:
    from roughnav import Terrain
    from roughnav.plotting import plot_terrain

    wide = Terrain(np.add.outer(np.arange(50.0), np.arange(200.0)) * 0.01, 1.0)
    fig = plot_terrain(wide)
    fig.draw_without_rendering()
    (ax, _bar) = fig.axes
    used = ax.get_position().height * ax.get_position().width
    assert used > 0.3  # the map fills the figure; a square figure would leave it about a fifth
    assert fig.get_figwidth() > 2 * fig.get_figheight()


def test_portion_labels_do_not_overlap_on_the_real_terrain() -> None:
    from roughnav.plotting import plot_path_uncertainty

    problem = Problem.load(ROOT / "examples" / "real-terrain" / "problem.toml")
    r = plan_problem(problem)
    names = [lm.name for lm in problem.landmarks]
    fig = plot_path_uncertainty(r.path, problem.uncertainty, landmark_names=names, trajectory=r.trajectory)
    fig.draw_without_rendering()
    labels = [t for t in fig.findobj(Text) if t.get_gid() == "portion-label"]
    assert len(labels) == sum(1 for p in r.path.portions if not p.dead_reckoning) >= 3
    boxes = [t.get_window_extent() for t in labels]
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            assert not a.overlaps(b), (a, b)
    ax = fig.axes[0]
    assert all(ax.bbox.contains(*b.corners()[0]) and ax.bbox.contains(*b.corners()[-1]) for b in boxes)
    legend = fig.legends[0] if fig.legends else ax.get_legend()
    assert not legend.get_window_extent().overlaps(ax.bbox)  # the legend covers no shading
    assert _outside(fig) == []


def test_a_failed_plan_says_and_draws_its_closest_approach(planned: tuple[Problem, object, object]) -> None:
    from roughnav.planning.path.approach import closest_approach
    from roughnav.plotting import plot_wavefront

    problem, r, blind = planned
    assert blind.path is None and not np.isfinite(blind.best_goal_uncertainty)
    near = closest_approach(blind, problem.terrain, problem.q_goal)
    assert near is not None and np.isfinite(near.uncertainty) and near.distance > 1.0
    assert near.uncertainty <= problem.uncertainty.max
    with pytest.raises(NoPathError, match=r"closest approach [\d.]+ m from the goal at .* with I = [\d.]+ m"):
        _plan_blind(problem, r.costmap)
    fig = plot_wavefront(blind, problem.terrain, start=problem.q_start, goal=problem.q_goal)
    (mark,) = fig.findobj(lambda a: a.get_gid() == "closest-approach")
    assert (mark.get_xdata()[0], mark.get_ydata()[0]) == (near.x, near.y)
    assert "inf" not in mark.get_label() and f"I = {near.uncertainty:.3g} m" in mark.get_label()
    assert fig.axes[0].images  # the wavefront is drawn


def test_plot_functions_draw_on_the_given_axes_and_return_the_figure(
    planned: tuple[Problem, object, object], tmp_path: Path
) -> None:
    from matplotlib.figure import Figure as Fig

    from roughnav.plotting import plot_path, plot_visibility

    problem, r, _ = planned
    fig = Fig(layout="constrained")
    ax = fig.add_subplot()
    assert plot_path(r.path, problem.terrain, r.regions, ax=ax) is fig
    assert ax.lines and ax.get_legend() is not None
    out = tmp_path / "v.png"
    drawn = plot_visibility(problem.terrain, r.regions, out)
    assert isinstance(drawn, Fig) and out.read_bytes()[:4] == b"\x89PNG"


def test_importing_plotting_chooses_no_backend() -> None:
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    code = (
        "import matplotlib; matplotlib.use('svg')\n"
        "import roughnav.plotting\n"
        "from roughnav import Terrain\n"
        "import numpy as np\n"
        "roughnav.plotting.plot_terrain(Terrain(np.zeros((4, 4)), 1.0))\n"
        "print(matplotlib.get_backend())\n"
    )
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "svg"
    src = (ROOT / "src" / "roughnav" / "plotting").glob("*.py")
    assert not [p.name for p in src if "matplotlib.use(" in p.read_text(encoding="utf-8")]
