"""Run every benchmark (benchmarks/bench_*.py) in turn and print their tables.

Usage: ``python benchmarks/run.py [NAME ...] [--quick]``; NAME selects
``bench_NAME.py``. Each file defines ``main(quick: bool) -> str`` returning
its Markdown tables.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _timing import machine


def main(argv: list[str]) -> int:
    quick = "--quick" in argv
    names = [a for a in argv if not a.startswith("--")]
    here = Path(__file__).parent
    files = sorted(here.glob("bench_*.py"))
    if names:
        files = [f for f in files if f.stem.removeprefix("bench_") in names]
    print(f"Machine: {machine()}\n")
    for f in files:
        spec = importlib.util.spec_from_file_location(f.stem, f)
        assert spec is not None and spec.loader is not None
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        print(mod.main(quick), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
