"""Every range has a bound: the values of the reliability review that reached exit 3 are one-line refusals.

Each case sets one key of a small valid problem (``fuzz/fuzz_cli.py``'s base problem) and
checks the refusal names the file, the table, the key and the admissible range.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from roughnav.cli.app import main
from roughnav.io.problem import Problem, ProblemError

FUZZ = Path(__file__).resolve().parents[1] / "fuzz"
sys.path.insert(0, str(FUZZ))
import fuzz_cli

#: (table, key, TOML value, text the refusal must contain: the admissible range or the reason)
CASES = [
    ("robot", "wheel_radius_m", "1e308", "(0, 5] m"),
    ("sensor", "mount_height_m", "1e308", "[0, 100] m"),
    ("sensor", "mast_height_m", "1e308", "moved; use [sensor] mount_height_m"),
    ("sensor", "d_max_m", "1e308", "(0, 5000] m"),
    ("uncertainty", "max_m", "1e308", "[0, 1000] m"),
    ("lattice", "join_length_m", "1e308", "[0, 1000] m"),
    ("planner", "max_labels", "1e30", "an integer"),
    ("planner", "max_labels", "9223372036854775807", "[1, 1e+12]"),
    ("sensor", "margin_m", "1e30", "[0, 100] m"),
    ("lattice", "step_m", "1e308", "[0.001, 500] m"),
    ("lattice", "step_m", "1e6", "[0.001, 500] m"),
    ("uncertainty", "max_m", "1e6", "[0, 1000] m"),
    ("cost", "r_cd_m", "1e6", "(0, 1000] m"),
    ("terrain", "z_scale", "1e308", "(0, 10000] m per stored unit"),
    ("terrain", "resample_m", "1e-308", "[0.0001, 100000] m"),
    ("terrain", "crop_m", "[-1e308, 1e308, -1e308, 1e308]", "[-1e+09, 1e+09] m"),
    ("sensor", "mount_x_m", "1e6", "[-20, 20] m"),
    ("lattice", "area_alpha", "9.2e18", "[0, 100]"),
    ("lattice", "heading_bins", "9223372036854775807", "[4, 3600]"),
    ("lattice", "step_m", "20", "at most the longer side of the map"),
    ("terrain", "resample_m", "0.0001", "at most 1e+09 cells"),
    ("cost", "r_cd_m", "1e-308", "at least the terrain's cell size"),
]


@pytest.mark.parametrize(("table", "key", "value", "expected"), CASES, ids=[f"{c[1]}={c[2]}" for c in CASES])
def test_out_of_range_is_refused(tmp_path: Path, table: str, key: str, value: str, expected: str) -> None:
    fuzz_cli.write_dem(tmp_path)
    toml = tmp_path / "problem.toml"
    toml.write_text(fuzz_cli.problem_text(((table, key, value),)))
    with pytest.raises(ProblemError) as info:
        Problem.load(toml)
    msg = str(info.value)
    assert str(toml) in msg and f"[{table}] {key}" in msg and expected in msg, msg


@pytest.mark.parametrize(("table", "key", "value", "expected"), CASES[:3], ids=[c[1] for c in CASES[:3]])
def test_cli_refuses_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], table: str, key: str, value: str, expected: str
) -> None:
    fuzz_cli.write_dem(tmp_path)
    toml = tmp_path / "problem.toml"
    toml.write_text(fuzz_cli.problem_text(((table, key, value),)))
    assert main(["check", str(toml)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0], err


def test_bounds_admit_the_defaults_and_the_examples() -> None:
    for toml in sorted((Path(__file__).resolve().parents[1] / "examples").glob("*/problem.toml")):
        Problem.load(toml)  # raises on a bound that refuses a shipped problem


@pytest.fixture(scope="module")
def plan_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("plan")
    fuzz_cli.write_dem(d)
    (d / "problem.toml").write_text(fuzz_cli.problem_text())
    assert main(["plan", str(d / "problem.toml"), "--out", str(d / "out"), "--no-figures"]) == 0
    return d / "out"


@pytest.mark.parametrize(
    ("where", "damage"),
    [
        (("path", "col", 0), 2**64),  # an index beyond int64
        (("path", "col", 0), 10**9),  # an index out of the map
        (("path", "row"), [0]),  # lengths that do not match
        (("path", "col"), "DEEP"),  # a 200000-deep array
        (("trajectory", "arcs", "control", 0), -1e308),
        (("path", "row"), "x"),  # a wrong type
        (("portions", 0, "start"), 10**9),  # a portion beyond the path
        (("portions", 0, "start"), None),
        (("trajectory", "landmark"), []),  # a trajectory column cut short
        (("trajectory", "uncertainty_m"), [0.1] * 500),  # ... or lengthened
        (("portions", 0, "start"), True),  # a bool for an index
        (("path", "y_m", 1), None),  # a position read as NaN
        (("path", "x_m", 2), -1e308),  # a position far off the map
        (("portions", 0, "landmarks", 0), 10**9),  # a landmark name that is no string
    ],
    ids=[
        "int64",
        "out-of-map",
        "lengths",
        "deep",
        "huge-float",
        "type",
        "portion",
        "portion-null",
        "column",
        "long",
        "bool",
        "nan",
        "off-map",
        "name",
    ],
)
def test_figures_refuse_an_inconsistent_plan(
    tmp_path: Path, plan_dir: Path, capsys: pytest.CaptureFixture[str], where: tuple, damage: object
) -> None:
    plan = json.loads((plan_dir / "plan.json").read_text())
    node = plan
    for p in where[:-1]:
        node = node[p]
    out = tmp_path / "out"
    out.mkdir()
    (out / "plan.json").write_text(fuzz_cli.damaged(plan, where, damage))
    for name in ("dem.npy", "problem.toml"):
        (tmp_path / name).write_bytes((plan_dir.parent / name).read_bytes())
    rc = main(["figures", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, (rc, err)


def test_simulate_refuses_runs_beyond_the_memory_bound(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    fuzz_cli.write_dem(tmp_path)
    toml = tmp_path / "problem.toml"
    toml.write_text(fuzz_cli.problem_text())
    assert main(["simulate", str(toml), "--runs", "1000000000", "--out", str(tmp_path / "sim")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--runs 1000000000" in err[0] and "--runs <= " in err[0], err
    assert not (tmp_path / "sim").exists()


def test_planning_area_work_is_refused_before_the_cost_map(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A planning area whose discs take longer than the stage limit: check and plan refuse it first."""
    from roughnav.planning.budget import estimate_area_work, estimate_problem_work

    fuzz_cli.write_dem(tmp_path)
    toml = tmp_path / "problem.toml"
    edits = (
        ("lattice", "area_alpha", "100"),
        ("uncertainty", "initial_m", "1000"),
        ("uncertainty", "max_m", "1000"),
        ("uncertainty", "dilate_cost", "false"),  # the dilation up to I_max would be refused first
    )
    toml.write_text(fuzz_cli.problem_text(edits))
    works = estimate_problem_work(Problem.load(toml))
    assert works[-1].stage == "planning area"
    # 51 path cells x 60 rows x a disc of (r_robot + 1e5 m) / 0.1 m: 6e9 cell tests
    assert works[-1].operations > 6e9 and works[-1].seconds > 1
    small = estimate_area_work((60, 80), 0.1, path_cells=51, radius=1.0)
    assert small.seconds < 1e-3 and small.operations == 51 * 21 * 21
    for cmd in (["check", str(toml)], ["plan", str(toml), "--out", str(tmp_path / "o")]):
        assert main([*cmd, "--time-limit-s", "1"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "the planning area stage" in err[0] and "would fit" in err[0], err
