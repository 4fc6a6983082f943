"""Where a cold first run goes: numba compile time per kernel, beside the run's CPU and wall time.

Runs one ``roughnav`` command in this process with an empty numba cache (``NUMBA_CACHE_DIR`` set to a new
temporary folder before numba is imported, so the cache in ``__pycache__`` is not read) and records every
``numba:compile`` event (numba's event API): per kernel, the compile time with the kernels it compiles inside
it excluded ("own" seconds of CPU time: compiling runs in the calling thread), the number of specialisations
and their argument types.

    .venv/bin/python benchmarks/coldstart.py                  # roughnav demo
    .venv/bin/python benchmarks/coldstart.py plan examples/real-terrain/problem.toml --no-figures
    .venv/bin/python benchmarks/coldstart.py --warm demo      # the cache in __pycache__ (second run)

The table is Markdown (benchmarks/results-2026-12-20-coldstart.md quotes it). CPU time is user + system of
this process (the machine is shared: wall time moves with its load, CPU time much less).
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from collections import defaultdict


def main(argv: list[str]) -> int:
    """Run ``roughnav ARGV`` (default: ``demo --out TMP``) cold and print the compile table."""
    warm = "--warm" in argv
    argv = [a for a in argv if a != "--warm"]
    tmp = tempfile.mkdtemp(prefix="roughnav-coldstart-")
    if not warm:
        os.environ["NUMBA_CACHE_DIR"] = os.path.join(tmp, "numba-cache")
    if not argv:
        argv = ["demo", "--out", os.path.join(tmp, "out")]
    elif argv[0] in ("plan", "demo") and "--out" not in argv:
        argv = [*argv, "--out", os.path.join(tmp, "out")]

    t_wall0, t_cpu0 = time.perf_counter(), time.process_time()
    from numba.core import event

    own: dict[str, float] = defaultdict(float)
    total: dict[str, float] = defaultdict(float)
    sigs: dict[str, list[str]] = defaultdict(list)
    stack: list[list[float]] = []  # [start, time spent in nested compiles]

    class Recorder(event.Listener):
        def on_start(self, ev: event.Event) -> None:
            stack.append([time.process_time(), 0.0])

        def on_end(self, ev: event.Event) -> None:
            start, nested = stack.pop()
            dt = time.process_time() - start
            disp = ev.data["dispatcher"]
            name = f"{disp.py_func.__module__.removeprefix('roughnav.')}.{disp.py_func.__qualname__}"
            own[name] += dt - nested
            total[name] += dt
            sigs[name].append(", ".join(str(a) for a in ev.data["args"]))
            if stack:
                stack[-1][1] += dt

    event.register("numba:compile", Recorder())
    t_import0 = time.perf_counter()
    from roughnav.cli import main as cli_main

    t_import = time.perf_counter() - t_import0
    rc = cli_main(argv)
    wall, cpu = time.perf_counter() - t_wall0, time.process_time() - t_cpu0

    rows = sorted(own, key=lambda k: -own[k])
    print(f"\n### `roughnav {' '.join(argv)}` ({'warm' if warm else 'cold'} numba cache), exit {rc}\n")
    print(
        f"wall {wall:.1f} s, CPU {cpu:.1f} s; import roughnav.cli {t_import:.2f} s wall; compile (own, summed) "
        f"{sum(own.values()):.1f} s in {sum(len(s) for s in sigs.values())} specialisations of {len(own)} kernels\n"
    )
    print("| kernel | own compile s | incl. nested s | specialisations | argument types (distinct) |")
    print("|---|---|---|---|---|")
    for k in rows:
        distinct = sorted(set(sigs[k]))
        shown = "; ".join(f"`({s[:80]}{'…' if len(s) > 80 else ''})`" for s in distinct[:3])
        more = f" +{len(distinct) - 3}" if len(distinct) > 3 else ""
        print(f"| `{k}` | {own[k]:.2f} | {total[k]:.2f} | {len(sigs[k])} | {shown}{more} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
