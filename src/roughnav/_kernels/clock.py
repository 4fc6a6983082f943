"""A budget clock that stops while numba loads or compiles kernels.

A time budget (the trajectory search's ``time_budget``) must not depend on
whether the kernels were already compiled: on a cold cache the first call
of a kernel spends seconds in numba's compiler, and a search whose budget
counted that time would give up on one run and succeed on the next, so the
same input would give different plans. Nor may it depend on the machine's
load. :func:`budget_cpu_clock` is the CPU time of the calling thread
(``time.thread_time()``) minus the CPU time that thread spent holding
numba's compiler lock (compiling, or loading a kernel from the on-disk
cache): it advances neither while numba compiles nor while the thread waits
for a core. :func:`compile_seconds` is the wall time spent holding the lock
since this module was imported (the ``compile_s`` of ``plan.json``'s timings).

numba broadcasts ``"numba:compiler_lock"`` events around every acquisition of
its global compiler lock (nested acquisitions included); the listener below
counts the outermost ones only.
"""

from __future__ import annotations

import threading
import time

from numba.core import event as _ev

__all__ = ["budget_cpu_clock", "compile_seconds"]


class _CompileClock(_ev.Listener):
    """Total time [s] spent inside numba's compiler lock (outermost acquisitions)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._depth = 0
        self._t0 = 0.0
        self.total = 0.0
        self._cpu = threading.local()  # per thread: depth, CPU time at the outermost start, CPU total

    def on_start(self, event: object) -> None:
        cpu = self._cpu
        if getattr(cpu, "depth", 0) == 0:
            cpu.t0 = time.thread_time()
        cpu.depth = getattr(cpu, "depth", 0) + 1
        with self._lock:
            if self._depth == 0:
                self._t0 = time.perf_counter()
            self._depth += 1

    def on_end(self, event: object) -> None:
        cpu = self._cpu
        cpu.depth = getattr(cpu, "depth", 1) - 1
        if cpu.depth == 0:
            cpu.total = getattr(cpu, "total", 0.0) + time.thread_time() - cpu.t0
        with self._lock:
            self._depth -= 1
            if self._depth == 0:
                self.total += time.perf_counter() - self._t0

    def thread_cpu_seconds(self) -> float:
        """CPU time [s] the calling thread spent so far, the compilation in progress included."""
        cpu = self._cpu
        running = time.thread_time() - cpu.t0 if getattr(cpu, "depth", 0) > 0 else 0.0
        return getattr(cpu, "total", 0.0) + running

    def seconds(self) -> float:
        """Time [s] spent so far, the compilation in progress included."""
        with self._lock:
            running = time.perf_counter() - self._t0 if self._depth > 0 else 0.0
            return self.total + running


_CLOCK = _CompileClock()
_ev.register("numba:compiler_lock", _CLOCK)


def compile_seconds() -> float:
    """Time [s] this process has spent loading or compiling numba kernels.

    Returns
    -------
    float
        Seconds inside numba's compiler lock since :mod:`roughnav` was imported.
    """
    return _CLOCK.seconds()


def budget_cpu_clock() -> float:
    """``time.thread_time()`` [s] of the calling thread with its kernel loading and compiling time taken out.

    Returns
    -------
    float
        A clock [s] for CPU-time budgets of work done in one thread:
        differences of two readings in that thread count neither the time
        spent compiling kernels nor the time the thread waited for a core.
    """
    return time.thread_time() - _CLOCK.thread_cpu_seconds()
