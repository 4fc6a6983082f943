"""A fast deterministic sample of ``fuzz/fuzz_cli.py`` (``make fuzz`` runs it for 10 minutes)."""

from __future__ import annotations

import sys
from pathlib import Path

FUZZ = Path(__file__).resolve().parents[1] / "fuzz"
sys.path.insert(0, str(FUZZ))
import fuzz_cli


def test_judge_counts_what_the_fuzzer_calls_a_finding() -> None:
    assert fuzz_cli.judge(2, "roughnav: error: x\n", 0.1, 20.0, []) is None
    assert fuzz_cli.judge(0, "", 0.1, 20.0, []) is None
    assert fuzz_cli.judge(3, "roughnav: internal error\n", 0.1, 20.0, []) == "exit 3"
    assert fuzz_cli.judge(2, "a\nb\n", 0.1, 20.0, []) == "stderr lines"
    assert fuzz_cli.judge(2, "Traceback (most recent call last):\n", 0.1, 20.0, []) == "traceback"
    assert fuzz_cli.judge("hang", "", 40.0, 20.0, []) == "hang"
    assert fuzz_cli.judge(2, "x\n", 25.0, 20.0, []) == "hang"
    assert fuzz_cli.judge(0, "", 0.1, 20.0, [".out.staging"]) == "file left"
    assert fuzz_cli.judge(2, "", 0.1, 20.0, []) == "silent refusal"
    assert fuzz_cli.judge(1, "", 0.1, 20.0, []) is None  # check: the start cannot be used, said on stdout
    numpy_words = "roughnav: error: t.npz: negative dimensions are not allowed\n"
    assert fuzz_cli.judge(2, numpy_words, 0.1, 20.0, []) == "library text"
    assert fuzz_cli.judge(2, "roughnav: error: x: embedded null byte\n", 0.1, 20.0, []) == "library text"


def test_terrain_cases_declare_impossible_grids() -> None:
    labels = [c.label for c in fuzz_cli.terrain_cases()]
    assert len(labels) == len(set(labels))
    assert any("-3, 4" in label and "t.npz" in label for label in labels)
    assert any("\\x00" in label for label in labels)  # a NUL byte in the terrain's name


def test_cases_cover_every_key_and_are_deterministic() -> None:
    from roughnav.io.problem import TABLES

    labels = {c.label.split(" = ")[0] for c in fuzz_cli.key_cases()}
    assert labels == {f"[{t}] {k.name}" for t, keys in TABLES.items() for k in keys}
    plan = {"path": {"row": [1, 2, 3]}, "status": "planned"}
    first = [c.label for c, _ in zip(fuzz_cli.cases(3, plan), range(50))]
    assert first == [c.label for c, _ in zip(fuzz_cli.cases(3, plan), range(50))]
    assert any(label.startswith("plan.json") for label in first)


def test_a_sample_of_cases_has_no_finding() -> None:
    n, findings = fuzz_cli.fuzz(n_cases=30, seed=16)
    assert n == 30
    assert findings == []
