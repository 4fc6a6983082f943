"""Shared timing helpers for the benchmarks: interleaved repeats, medians, ratios.

Each benchmark file times roughnav and its peers side by side in one process:
the candidates of one case run in turn, repeat after repeat, so that a slow
moment of the machine falls on all of them alike.
"""

from __future__ import annotations

import platform
import statistics
import time
from collections.abc import Callable


def interleaved(
    cases: dict[str, Callable[[], object]],
    repeats: int = 5,
    warmup: int = 1,
    clock: Callable[[], float] = time.perf_counter,
) -> dict[str, float]:
    """Median time [s] of each callable on ``clock`` (wall time unless told), run interleaved ``repeats`` times
    after ``warmup`` runs."""
    for _ in range(warmup):
        for fn in cases.values():
            fn()
    times: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(repeats):
        for name, fn in cases.items():
            t0 = clock()
            fn()
            times[name].append(clock() - t0)
    return {name: statistics.median(ts) for name, ts in times.items()}


def table(title: str, rows: list[dict[str, object]], columns: list[str]) -> str:
    """A plain-text (Markdown) table of ``rows`` with the given columns."""

    def fmt(v: object) -> str:
        if isinstance(v, float):
            return f"{v:.4g}"
        return str(v)

    head = "| " + " | ".join(columns) + " |"
    sep = "|" + "|".join("---" for _ in columns) + "|"
    body = ["| " + " | ".join(fmt(r.get(c, "")) for c in columns) + " |" for r in rows]
    return "\n".join([f"### {title}", "", head, sep, *body, ""])


def machine() -> str:
    """One line naming the machine, for the README's tables."""
    import os

    return (
        f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, {time.strftime('%Y-%m-%d')}"
    )
