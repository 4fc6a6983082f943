"""Guards before work: the stages that grow as cells·(radius/resolution)² are counted and refused up front."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from roughnav import CostParams, InputError, Robot, Terrain, plan
from roughnav.cli.app import main
from roughnav.cost.plane import disc_offsets
from roughnav.planning import budget
from roughnav.planning.budget import (
    DEFAULT_TIME_LIMIT_S,
    WorkBudgetError,
    check_work,
    estimate_plan_work,
    estimate_work,
    time_limit_s,
)
from roughnav.sensing.uncertainty import UncertaintyParams
from roughnav.sensing.visibility import Landmark, SensorParams

ROUGHNAV = str(Path(sys.executable).parent / "roughnav")

#: A 10 m map at 1 cm with a 2 m disc CD: about 1.3e11 cell-disc operations (193 s on the record's machine).
HUGE_DISC = """
[terrain]
source = "flat.npy"
resolution_m = 0.01

[cost]
r_cd_m = 2.0

[start]
x_m = 3.0
y_m = 3.0
theta_deg = 0.0

[goal]
x_m = 7.0
y_m = 7.0
theta_deg = 0.0
"""


@pytest.fixture
def huge_disc(tmp_path: Path) -> Path:
    np.save(tmp_path / "flat.npy", np.zeros((1000, 1000)))
    f = tmp_path / "problem.toml"
    f.write_text(HUGE_DISC)
    return f


def _error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("roughnav: error: ") and "Traceback" not in err, err
    return lines[0]


@pytest.mark.parametrize("rho", [1.0, 1.5, 2.0, 7.3, 30.0, 200.0])
def test_the_plane_fit_counts_the_cells_of_the_disc_it_fits(rho: float) -> None:
    work = estimate_work((40, 30), 0.1, r_cd=rho * 0.1)[0]
    assert work.stage == "plane fit"
    assert work.operations == 40 * 30 * len(disc_offsets(rho)[0])


def test_the_stages_counted_follow_the_problem() -> None:
    assert [w.stage for w in estimate_work((50, 50), 0.1, r_cd=0.5)] == ["plane fit"]
    stages = estimate_work((50, 50), 0.1, r_cd=0.5, i_max=1.0, dilate_cost=True, n_landmarks=2, sensor_reach=3.0)
    assert [w.stage for w in stages] == ["plane fit", "dilation", "visibility"]
    # more reach, more work; the exact method samples every line of sight
    more = estimate_work((50, 50), 0.1, r_cd=0.5, i_max=2.0, dilate_cost=True, n_landmarks=4, sensor_reach=4.0)
    assert more[0].operations == stages[0].operations  # the same disc
    assert all(b.operations > a.operations for a, b in zip(stages[1:], more[1:]))
    exact = estimate_work((50, 50), 0.1, r_cd=0.5, n_landmarks=2, sensor_reach=3.0, method="exact")[1]
    assert exact.operations > stages[2].operations


def test_a_huge_disc_is_refused_with_the_stage_the_numbers_and_what_fits() -> None:
    works = estimate_work((1000, 1000), 0.01, r_cd=2.0)
    with pytest.raises(WorkBudgetError) as caught:
        check_work(works, 10.0)
    exc = caught.value
    assert isinstance(exc, InputError) and exc.work.stage == "plane fit" and exc.limit_s == 10.0
    msg = str(exc)
    assert "\n" not in msg
    for words in ("plane fit", f"{works[0].seconds:.3g} s", "1.26e+11 operations", "1000 x 1000 cells",
                  "r_cd = 2 m at 0.01 m", "time limit of 10 s", "--time-limit-s"):  # fmt: skip
        assert words in msg, msg
    # what the message offers does fit
    r_fit = float(re.search(r"r_cd <= ([0-9.e+-]+) m", msg).group(1))
    res_fit = float(re.search(r"a resolution >= ([0-9.e+-]+) m", msg).group(1))
    assert estimate_work((1000, 1000), 0.01, r_cd=r_fit)[0].seconds <= 10.0
    n = int(10.0 / (res_fit * 1.01))  # the same 10 m map, resampled a little coarser than the edge
    assert estimate_work((n, n), res_fit * 1.01, r_cd=2.0)[0].seconds <= 10.0
    assert estimate_work((1000, 1000), 0.01, r_cd=r_fit * 1.1)[0].seconds > 10.0


def test_dilation_and_visibility_refusals_name_their_stage() -> None:
    works = estimate_work((1000, 1000), 0.01, r_cd=0.05, i_max=2.0, dilate_cost=True)
    with pytest.raises(WorkBudgetError, match=r"the dilation stage .* I_max <= .* or dilate_cost = false would fit"):
        check_work(works, works[1].seconds / 2)
    works = estimate_work((500, 500), 0.01, r_cd=0.05, n_landmarks=3, sensor_reach=12.3, method="exact")
    with pytest.raises(WorkBudgetError, match=r"the visibility stage .* 3 landmark window"):
        check_work(works, works[1].seconds / 2)


def test_the_time_limit_comes_from_the_caller_the_environment_or_the_default(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.delenv("ROUGHNAV_TIME_LIMIT_S", raising=False)
    assert time_limit_s() == DEFAULT_TIME_LIMIT_S
    assert time_limit_s(5) == 5.0
    monkeypatch.setenv("ROUGHNAV_TIME_LIMIT_S", "7.5")
    assert time_limit_s() == 7.5
    monkeypatch.setenv("ROUGHNAV_TIME_LIMIT_S", "soon")
    with pytest.raises(InputError, match="ROUGHNAV_TIME_LIMIT_S"):
        time_limit_s()
    with pytest.raises(InputError, match="positive"):
        time_limit_s(0.0)


def test_plan_refuses_before_any_stage_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    import roughnav.planning.pipeline as pipeline

    def no_work(*args: object, **kwargs: object) -> None:
        raise AssertionError("a stage ran")

    monkeypatch.setattr(pipeline, "cost_map", no_work)
    t = Terrain(np.zeros((1000, 1000)), 0.01)
    with pytest.raises(WorkBudgetError, match="plane fit"):
        plan(t, Robot(), (), (3.0, 3.0, 0.0), (7.0, 7.0, 0.0), cost=CostParams(r_cd=2.0))
    # a limit that lets it through reaches the first stage
    with pytest.raises(AssertionError, match="a stage ran"):
        plan(t, Robot(), (), (3.0, 3.0, 0.0), (7.0, 7.0, 0.0), cost=CostParams(r_cd=2.0), time_limit_s=1e6)


def test_the_default_limit_never_refuses_the_built_in_example() -> None:
    from roughnav import two_landmarks

    ex = two_landmarks()
    works = estimate_plan_work(ex.terrain, ex.landmarks, ex.cost, ex.sensor, ex.uncertainty)
    assert [w.stage for w in works] == ["plane fit", "dilation", "visibility"]
    assert max(w.seconds for w in works) < DEFAULT_TIME_LIMIT_S / 100
    assert check_work(works) is works


def test_the_seconds_are_the_counts_at_the_rates() -> None:
    rates = budget.WORK_RATES
    assert all(r > 0 for r in rates.values())
    t = Terrain(np.zeros((60, 50)), 0.1)
    u = UncertaintyParams(max=1.0)
    fit, dilation, visibility = estimate_plan_work(t, (Landmark(3.0, 3.0),), CostParams(r_cd=0.3), SensorParams(), u)
    assert dilation.seconds == dilation.operations / rates["dilation"]
    assert visibility.seconds == visibility.operations / rates["visibility"]
    # the plane fit: a cost per cell, the discs inside the map (54 x 44 cells) and those at the border
    disc = len(disc_offsets(3.0)[0])
    inside, border = 54 * 44, 60 * 50 - 54 * 44
    assert fit.operations == (inside + border) * disc
    expected = 3000 / rates["plane fit cells"] + inside * disc / rates["plane fit inside"]
    assert fit.seconds == pytest.approx(expected + border * disc / rates["plane fit border"], rel=1e-12)


@pytest.mark.parametrize("command", ["check", "plan"])
def test_the_cli_refuses_a_huge_disc_with_one_line_and_exit_2(
    huge_disc: Path, command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    extra = ["--out", str(tmp_path / "out")] if command == "plan" else []
    assert main([command, str(huge_disc), *extra]) == 2
    captured = capsys.readouterr()
    line = _error_line(captured.err)
    for words in ("plane fit", "1000 x 1000 cells", "r_cd = 2 m", "time limit of 60 s", "would fit"):
        assert words in line, line
    assert captured.out == ""
    assert not (tmp_path / "out").exists()  # refused before anything is written


def test_a_real_process_answers_within_the_timeout(huge_disc: Path) -> None:
    # without the guard `check` ran the 1.3e11-operation plane fit (minutes); the timeout catches a hang
    for argv in (["check", str(huge_disc)], ["plan", str(huge_disc), "--out", str(huge_disc.parent / "out")]):
        r = subprocess.run([ROUGHNAV, *argv], capture_output=True, text=True, timeout=60)
        assert r.returncode == 2, r.stderr
        assert "plane fit" in _error_line(r.stderr)


def test_the_limit_flag_and_the_memory_bound_apply_to_check(
    huge_disc: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # the memory bound: check used to print "would REFUSE" and build the cost map anyway
    assert main(["check", str(huge_disc), "--memory-limit-mb", "1"]) == 2
    assert "memory limit of 1 mib" in _error_line(capsys.readouterr().err).lower()
    small = huge_disc.parent / "small.toml"
    np.save(huge_disc.parent / "flat.npy", np.zeros((100, 100)))
    small.write_text(HUGE_DISC.replace("0.01", "0.1").replace("r_cd_m = 2.0", "r_cd_m = 0.5"))
    assert main(["check", str(small)]) == 0
    assert "time         plane fit about" in capsys.readouterr().out
    assert main(["check", str(small), "--time-limit-s", "1e-9"]) == 2
    assert "time limit of 1e-09 s" in _error_line(capsys.readouterr().err)


def test_memory_refusal_names_a_crop_and_a_resolution_that_fit() -> None:
    from roughnav.planning.budget import MemoryBudgetError, check_memory, estimate_memory

    kw = dict(i_max=2.0, n_landmarks=19, sensor_reach=13.0)
    e = estimate_memory((4096, 4096), 0.1, **kw)
    with pytest.raises(MemoryBudgetError) as info:
        check_memory(e, limit_mb=8192)
    msg = str(info.value)
    assert "would fit" in msg and "crop of side <=" in msg and "resolution >=" in msg
    side = float(msg.split("crop of side <= ")[1].split(" m")[0])
    res = float(msg.split("resolution >= ")[1].split(" m")[0])
    n = int(side / 0.1)
    assert check_memory(estimate_memory((n, n), 0.1, **kw), limit_mb=8192)  # what it names fits
    assert estimate_memory((int(n * 1.1), int(n * 1.1)), 0.1, **kw).total_mb > 8192  # and is near the edge
    m = int(round(409.6 / res))
    assert check_memory(estimate_memory((m, m), res, **kw), limit_mb=8192)


def test_memory_estimate_takes_the_larger_search_and_the_gap() -> None:
    from roughnav.planning.budget import BASE_BYTES, estimate_memory

    e = estimate_memory((1024, 1024), 0.1, i_max=2.0, n_landmarks=5)
    assert e.total == BASE_BYTES + e.costmap + e.visibility + max(e.propagation, e.trajectory)
    assert e.propagation == max(e.fixes, e.dilation + e.search + e.labels)
    g = estimate_memory((1024, 1024), 0.1, i_max=2.0, n_landmarks=5, gap=0.05)
    assert g.labels < e.labels and g.dilation == e.dilation
    # the exact labels before the gap applies: counted when more than the incumbent's, the exact
    # search's estimate when they are unbounded
    kw = dict(i_max=2.0, n_landmarks=5, gap=0.05)
    assert estimate_memory((1024, 1024), 0.1, **kw, exact_labels=3e6).labels_bound == 3_000_000
    assert estimate_memory((1024, 1024), 0.1, **kw, exact_labels=10.0).labels_bound == g.labels_bound
    assert estimate_memory((1024, 1024), 0.1, **kw, exact_labels=math.inf).labels_bound == e.labels_bound
    # no landmarks: I = I_0 + k·Π on every path, a label or two per cell whatever the levels
    free = estimate_memory((1024, 1024), 0.1, i_max=2.0)
    assert free.labels_bound <= 2 * 1024 * 1024 < e.labels_bound
    assert estimate_memory((1024, 1024), 0.1, i_max=2.0, n_landmarks=5, max_labels=10).labels_bound == 10
