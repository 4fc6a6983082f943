"""One-line refusals for inputs that once crashed, hung or printed a usage block (reliability, round 2)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from roughnav.cli.app import main
from test_problem import GOOD, _write_dem

ROUGHNAV = str(Path(sys.executable).parent / "roughnav")


def _one_line(capsys: pytest.CaptureFixture[str], *words: str) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    for w in words:
        assert w in err[0], err[0]
    return err[0]


def test_toml_nested_too_deeply(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "deep.toml"
    f.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    assert main(["check", str(f)]) == 2
    _one_line(capsys, "deep.toml", "nested too deeply")


def test_a_byte_order_mark_is_accepted(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _write_dem(tmp_path)
    f = tmp_path / "problem.toml"
    f.write_bytes(b"\xef\xbb\xbf" + GOOD.encode())
    assert main(["check", str(f)]) == 0, capsys.readouterr().err


def test_a_loop_of_symbolic_links_as_terrain(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    os.symlink(tmp_path / "b.npy", tmp_path / "a.npy")
    os.symlink(tmp_path / "a.npy", tmp_path / "b.npy")
    f = tmp_path / "problem.toml"
    f.write_text(GOOD.replace('source = "dem.npy"', 'source = "a.npy"'))
    assert main(["check", str(f)]) == 2
    _one_line(capsys, "[terrain] source", "loop of symbolic links")


def test_an_ascii_grid_with_infinite_ncols(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "t.asc").write_text("ncols inf\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n")
    f = tmp_path / "problem.toml"
    f.write_text(GOOD.replace('source = "dem.npy"', 'source = "t.asc"'))
    assert main(["check", str(f)]) == 2
    _one_line(capsys, "t.asc", "ncols=inf", "positive integers")


@pytest.mark.parametrize("kind", ["fifo", "/dev/zero", "too deep"])
def test_figures_on_a_plan_json_that_is_not_a_plan(tmp_path: Path, kind: str) -> None:
    d = tmp_path / "plan"
    d.mkdir()
    if kind == "fifo":
        os.mkfifo(d / "plan.json")
    elif kind == "/dev/zero":
        os.symlink("/dev/zero", d / "plan.json")
    else:
        (d / "plan.json").write_text('{"schema": "roughnav.plan/1", "status": ' + "[" * 200000 + "]" * 200000 + "}")
    # in a child process: a blocked read must fail the test by its timeout, not hang the suite
    r = subprocess.run([ROUGHNAV, "figures", str(d)], capture_output=True, text=True, timeout=60)
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1, r.stderr
    assert "plan.json" in err[0] and ("not a regular file" in err[0] or "nested too deeply" in err[0])


def test_bad_arguments_are_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan"]) == 2
    _one_line(capsys, "roughnav plan: error:", "PROBLEM.toml", "--help")
    assert main(["plna"]) == 2
    _one_line(capsys, "invalid choice", "roughnav --help")
    assert main(["simulate", "x.toml", "--runs", "many"]) == 2
    _one_line(capsys, "--runs", "invalid int value")


def test_no_warnings_on_stderr_unless_asked(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import warnings

    import roughnav.cli.check as check

    real = check.run

    def noisy(args, progress):  # type: ignore[no-untyped-def]
        warnings.warn("overflow encountered in multiply", RuntimeWarning, stacklevel=1)
        return real(args, progress)

    monkeypatch.setattr(check, "run", noisy)
    _write_dem(tmp_path)
    f = tmp_path / "problem.toml"
    f.write_text(GOOD)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        assert main(["check", str(f), "--quiet"]) == 0
        assert not seen
        assert main(["check", str(f), "--quiet", "--debug"]) == 0
        assert [str(w.message) for w in seen] == ["overflow encountered in multiply"]


def test_plan_json_refusals_name_the_file(tmp_path: Path) -> None:
    from roughnav.errors import InputError
    from roughnav.io.outputs import read_plan

    (tmp_path / "plan.json").write_text(json.dumps({"schema": "roughnav.plan/1"}))
    with pytest.raises(InputError, match=r"plan\.json: missing 'status'"):
        read_plan(tmp_path)
    with pytest.raises(InputError, match="no such file"):
        read_plan(tmp_path / "nothing")


# ---------------------------------------------------------------------- refusals in numpy's words (item 7)
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fuzz"))
from fuzz_cli import LIBRARY_TEXTS, _npy, _npz


def _refusal(capsys: pytest.CaptureFixture[str], argv: list[str], *words: str) -> None:
    assert main(argv) == 2
    line = _one_line(capsys, *words)
    assert [t for t in LIBRARY_TEXTS if t in line] == [], line


@pytest.mark.parametrize(
    "name, content, words",
    [
        ("t.npy", _npy((-3, 4)), ["t.npy", "shape (-3, 4)", "dimensions >= 0"]),  # "negative dimensions ..."
        ("t.npz", _npz({"elevation.npy": _npy((3, -4))}), ["t.npz", "'elevation.npy'", "dimensions >= 0"]),
        ("t.npz", _npz({"elevation.npy": _npy((10**10, 10**10))}), ["t.npz", "cells roughnav reads"]),  # too big
        ("t.npz", _npz({"elevation.npy": _npy((2**62, 4))}), ["t.npz", "cells roughnav reads"]),  # cannot reshape
        ("t.npz", _npz({"elevation.npy": _npy((30, 40), payload=b"\0" * 10)}), ["t.npz", "truncated"]),
    ],
    ids=["npy negative", "npz negative", "npz array too big", "npz cannot reshape", "npz truncated"],
)
def test_impossible_array_headers_are_refused_in_words(
    tmp_path: Path, name: str, content: bytes, words: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / name).write_bytes(content)
    f = tmp_path / "problem.toml"
    f.write_text(GOOD.replace('source = "dem.npy"', f'source = "{name}"'))
    _refusal(capsys, ["check", str(f)], "problem.toml", "[terrain] source", *words)


def test_a_nul_byte_in_a_file_name_is_refused_in_words(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _write_dem(tmp_path)
    f = tmp_path / "problem.toml"
    f.write_text(GOOD.replace('source = "dem.npy"', 'source = "dem\\u0000.npy"'))
    _refusal(capsys, ["check", str(f)], "problem.toml", "[terrain] source", "NUL byte")  # "embedded null byte"
    f.write_text(GOOD)
    _refusal(capsys, ["batch", str(f), "q\0.csv", "--out", str(tmp_path / "o")], "q", "NUL byte", "queries CSV")


def test_a_multi_page_tiff_is_refused_not_read_as_its_first_page(tmp_path: Path) -> None:
    from PIL import Image

    from roughnav.terrain.rasters import RasterError, read_raster

    a = np.arange(400, dtype=np.float32).reshape(20, 20)
    pages = tmp_path / "pages.tif"
    Image.fromarray(a).save(pages, save_all=True, append_images=[Image.fromarray(2 * a)])
    with pytest.raises(RasterError, match=r"pages\.tif: holds 2 rasters .*GTIFF_DIR"):
        read_raster(pages, resolution=0.1)
    one = tmp_path / "one.tif"
    Image.fromarray(a).save(one)
    assert read_raster(one, resolution=0.1).shape == (20, 20)


@pytest.mark.parametrize("name", ["A;B", "two\nlines", "tab\there"])
def test_a_landmark_name_that_path_csv_cannot_hold_is_refused(name: str) -> None:
    from roughnav.sensing.visibility import Landmark

    with pytest.raises(ValueError, match="must not hold"):
        Landmark(1.0, 1.0, name=name)
    with pytest.raises(TypeError, match="string"):
        Landmark(1.0, 1.0, name=3)  # type: ignore[arg-type]


@pytest.mark.parametrize("runs", [2.7, True, "3"])
def test_monte_carlo_refuses_a_run_count_that_is_not_a_whole_number(runs: object) -> None:
    from roughnav.sim.runs import monte_carlo

    with pytest.raises(TypeError, match="runs must be a whole number"):
        monte_carlo(None, runs=runs)  # type: ignore[arg-type]


def test_the_api_raises_type_error_for_wrong_argument_types() -> None:
    import roughnav as rn
    from roughnav import Robot, Terrain

    t = Terrain(np.zeros((60, 60)), 0.1)
    with pytest.raises(TypeError, match="terrain must be a roughnav.Terrain"):
        rn.plan(np.zeros((60, 60)), Robot(), [], (1, 1, 0), (5, 5, 0))  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="landmarks must be a sequence of roughnav.Landmark, got a dict"):
        rn.plan(t, Robot(), {"a": (1, 2)}, (1, 1, 0), (5, 5, 0))  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="got an item tuple"):
        rn.plan(t, Robot(), [(1.0, 2.0)], (1, 1, 0), (5, 5, 0))  # type: ignore[list-item]
    with pytest.raises(TypeError, match="robot must be a roughnav.Robot"):
        rn.place(None, t, 3.0, 3.0, 0.0)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="terrain must be a roughnav.Terrain"):
        rn.place(Robot(), np.zeros((60, 60)), 3.0, 3.0, 0.0)  # type: ignore[arg-type]


def test_a_crs_with_a_line_break_is_refused_in_one_line_in_words(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _write_dem(tmp_path)
    f = tmp_path / "problem.toml"
    f.write_text(GOOD.replace("resolution_m = 0.1\n", 'resolution_m = 0.1\ncrs = "EPSG:4326\\nsecond line"\n', 1))
    assert main(["check", str(f)]) == 2
    line = _one_line(capsys, "problem.toml", "[terrain] crs", "unknown CRS", "expected e.g. 'EPSG:32617'")
    assert "invalid literal" not in line


def test_figures_refuses_a_plan_json_with_a_null_uncertainty(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # a finding of fuzz_cli: a null in path.uncertainty_m reached the viewer's colour scale (exit 3)
    _write_dem(tmp_path)
    (tmp_path / "problem.toml").write_text(GOOD)
    out = tmp_path / "out"
    assert main(["plan", str(tmp_path / "problem.toml"), "--out", str(out), "--no-figures", "--quiet"]) == 0
    doc = json.loads((out / "plan.json").read_text())
    doc["path"]["uncertainty_m"][2] = None
    (out / "plan.json").write_text(json.dumps(doc))
    capsys.readouterr()
    assert main(["figures", str(out)]) == 2
    _one_line(capsys, "plan.json", "not a finite number")
