"""Compare the ratio columns of ``benchmarks/run.py`` outputs: runs before against runs after a change.

Usage: ``python benchmarks/compare.py BEFORE.md[,BEFORE2.md...] AFTER.md[,AFTER2.md...] [N]``. For every
table present in all runs, every row and every ratio column (a column named ``ratio``, ``... / ...``,
``vs ...``, ``speed-up ...``, ``... / this`` or ``placements/s``), it prints the change of the mean
over the "after" runs against the mean over the "before" runs, with the larger run-to-run spread of
the two sides (when each side has two runs), the N largest changes first, then a summary line.
"""

from __future__ import annotations

import re
import statistics
import sys

_RATIO = re.compile(r"ratio|/ |vs |speed-up|/ this|placements/s")


def tables(path: str) -> dict[str, dict[str, dict[str, str]]]:
    """``{table title: {row key (first two cells): {column: cell}}}`` of one run's Markdown output."""
    out: dict[str, dict[str, dict[str, str]]] = {}
    title, head = None, None
    with open(path, encoding="utf-8") as f:
        lines = f.read().splitlines()
    for line in lines:
        if line.startswith("### "):
            title, head = line[4:], None
        elif line.startswith("|") and title:
            cells = [c.strip() for c in line.strip("|").split("|")]
            if head is None:
                head = cells
            elif not set(line) <= set("|-"):
                out.setdefault(title, {})[" / ".join(cells[:2])] = dict(zip(head, cells))
    return out


def _spread(values: list[float]) -> float:
    return abs(values[0] / values[1] - 1) if len(values) == 2 and values[1] else 0.0


def main(argv: list[str]) -> int:
    if len(argv) < 2:
        print(__doc__)
        return 2
    before = [tables(f) for f in argv[0].split(",")]
    after = [tables(f) for f in argv[1].split(",")]
    most = int(argv[2]) if len(argv) > 2 else 30
    rows = []
    for title, table in before[0].items():
        for key, row in table.items():
            for col in row:
                if not _RATIO.search(col):
                    continue
                try:
                    b = [float(run[title][key][col]) for run in before]
                    a = [float(run[title][key][col]) for run in after]
                except (KeyError, ValueError):
                    continue
                mb, ma = statistics.mean(b), statistics.mean(a)
                if mb == 0 or mb != mb:
                    continue
                rows.append((ma / mb - 1, max(_spread(b), _spread(a)), title[:50], key, col, mb, ma))
    rows.sort(key=lambda r: -abs(r[0]))
    for ch, spread, title, key, col, mb, ma in rows[:most]:
        print(f"{ch:+7.1%} (run-to-run spread {spread:.0%})  {title} | {key} | {col}: {mb:.4g} -> {ma:.4g}")
    changes = [abs(r[0]) for r in rows]
    print(
        f"cells {len(rows)}, median |change| {statistics.median(changes):.1%}, "
        f"within 5%: {sum(c <= 0.05 for c in changes)}, within 10%: {sum(c <= 0.10 for c in changes)}; "
        f"median run-to-run spread {statistics.median([r[1] for r in rows]):.1%}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
