"""Every input the loader fuzzer kept (fuzz/crashes/) and every seed (fuzz/corpus/) loads or is refused cleanly.

An input is the target selector byte followed by the file content (see
``fuzz/fuzz_loaders.py``). The contract is the fuzzer's: a checked
Terrain/Problem or a ValueError naming the file, never another exception.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

FUZZ = Path(__file__).resolve().parents[1] / "fuzz"
sys.path.insert(0, str(FUZZ))
import fuzz_loaders

from roughnav import Terrain
from roughnav.terrain.rasters import write_asc

CRASHES = sorted(p for p in (FUZZ / "crashes").iterdir() if p.is_file() and not p.name.startswith("."))
SEEDS = sorted(p for p in (FUZZ / "corpus").iterdir() if p.is_file())


@pytest.fixture(scope="module")
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("fuzz")
    z = np.linspace(0.0, 0.5, 30 * 40).reshape(30, 40)
    np.save(d / "dem.npy", z)
    write_asc(Terrain(z, 0.1), d / "dem.asc")
    return d


@pytest.mark.parametrize("path", CRASHES, ids=[p.name for p in CRASHES])
def test_crashing_input_is_now_refused_or_loaded(path: Path, workdir: Path) -> None:
    target, content = fuzz_loaders.split(path.read_bytes())
    try:
        fuzz_loaders.run_one(target, content, workdir)
    except ValueError as exc:
        assert str(exc).startswith(str(workdir)), str(exc)  # names the file


@pytest.mark.parametrize("path", SEEDS, ids=[p.name for p in SEEDS])
def test_seed_inputs_load(path: Path, workdir: Path) -> None:
    target, content = fuzz_loaders.split(path.read_bytes())
    fuzz_loaders.run_one(target, content, workdir)


def test_there_are_regression_inputs() -> None:
    assert len(SEEDS) >= 7 and len(CRASHES) >= 1
