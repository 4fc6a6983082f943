"""docs/data.md: every Python block runs from the repository root and prints what its comments say."""

from __future__ import annotations

import contextlib
import io
import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "data.md").read_text(encoding="utf-8"), re.S)


def test_the_page_has_python_blocks() -> None:
    assert len(BLOCKS) >= 4


@pytest.mark.parametrize("i", range(len(BLOCKS)))
def test_python_block_runs_and_prints_what_it_says(i: int, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("rioxarray")
    monkeypatch.chdir(ROOT)
    code = BLOCKS[i]
    expected = [m.group(1).strip() for m in re.finditer(r"^print\(.*\)\s+# (.*)$", code, re.M)]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, f"docs/data.md block {i}", "exec"), {"__name__": "__doc__"})
    printed = out.getvalue().splitlines()
    assert len(printed) == len(expected), printed
    for got, want in zip(printed, expected):
        if want.endswith("..."):
            assert got.startswith(want[:-3]), (got, want)
        else:
            assert got == want, (got, want)
    assert os.getcwd() == str(ROOT)
