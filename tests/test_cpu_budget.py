"""The trajectory's time budget runs on the planning thread's CPU time (roughnav._kernels.clock.budget_cpu_clock)."""

from __future__ import annotations

import threading
import time

from roughnav._kernels.clock import budget_cpu_clock


def _spin(seconds: float) -> None:
    t0 = time.thread_time()
    while time.thread_time() - t0 < seconds:
        pass


def test_cpu_clock_does_not_count_waiting() -> None:
    """Sleeping (a thread waiting, as for a core on a loaded machine) leaves the clock nearly still."""
    c0 = budget_cpu_clock()
    time.sleep(0.3)
    assert budget_cpu_clock() - c0 < 0.05


def test_cpu_clock_counts_this_threads_work_only() -> None:
    """Work in this thread advances it; the same work in another thread does not."""
    c0 = budget_cpu_clock()
    _spin(0.2)
    mine = budget_cpu_clock() - c0
    assert mine >= 0.2 * 0.95
    c1 = budget_cpu_clock()
    other = threading.Thread(target=_spin, args=(0.2,))
    other.start()
    other.join()
    assert budget_cpu_clock() - c1 < 0.05
