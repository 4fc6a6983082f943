"""Progress of a plan as events for a caller's callback: stages, portions, kernel compilation.

The library reports, the caller draws: :func:`roughnav.planning.pipeline.plan`
(and :func:`~roughnav.planning.pipeline.plan_problem`) take
``progress=callback`` and call it with one :class:`ProgressEvent` at a time,
from the thread that plans. Nothing here writes to a terminal; the command
line turns the events into live bars (:class:`roughnav.cli._shared.Progress`,
with rich).

The events of one stage, in order: ``"start"``; any number of ``"advance"``
(``done`` of ``total`` units: the trajectory's portions) and of
``"compiling"`` / ``"compiled"`` pairs (numba compiling kernels for want of a
cached copy: the first run only); ``"end"``, whose ``note`` says what the
stage did (e.g. ``"41,230 labels expanded"``). Compilation is detected with
numba's event API: a ``"numba:compile"`` event is broadcast around every
compilation of a dispatcher and never when a kernel is loaded from the on-disk
cache.

Examples
--------
>>> events = []
>>> with stage(events.append, "costmap"):
...     pass
>>> [(e.stage, e.kind) for e in events]
[('costmap', 'start'), ('costmap', 'end')]
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Literal

from numba.core import event as _ev

__all__ = ["STAGE_LABELS", "ProgressCallback", "ProgressEvent", "advance", "stage"]

#: What each stage of a plan is called on a screen, by the ``stage`` of its events.
STAGE_LABELS = {
    "reading": "reading the problem",
    "costmap": "cost map",
    "dilation": "dilated cost",
    "visibility": "visibility regions",
    "propagation": "path (dilated cost, propagation)",
    "trajectory": "trajectory",
    "outputs": "writing the outputs",
    "figures": "figures",
}

#: The kind of an event: a stage starts, advances, compiles kernels, or ends.
EventKind = Literal["start", "advance", "compiling", "compiled", "end"]


@dataclass(frozen=True)
class ProgressEvent:
    """One step of a stage, sent to a :data:`ProgressCallback`.

    Attributes
    ----------
    stage : str
        The stage: ``"costmap"``, ``"visibility"``, ``"propagation"``,
        ``"trajectory"`` (a replanning round repeats the last two), and on
        the command line ``"reading"``, ``"outputs"``, ``"figures"``
        (:data:`STAGE_LABELS`).
    kind : {"start", "advance", "compiling", "compiled", "end"}
        What happened (see the module's description).
    done : int
        Units finished [-] (``"advance"``: portions of the trajectory).
    total : int or None
        Units in all [-], when known.
    note : str
        For ``"end"``: what the stage did, e.g. ``"41,230 labels expanded"``.
    """

    stage: str
    kind: EventKind
    done: int = 0
    total: int | None = None
    note: str = ""


#: A callable that receives the events of a plan (called from the planning thread; must be quick).
ProgressCallback = Callable[[ProgressEvent], None]


class _CompileWatch(_ev.Listener):
    """Sends ``"compiling"`` and ``"compiled"`` around the outermost numba compilations to the stage watching."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._depth = 0
        self._watchers: list[tuple[str, ProgressCallback]] = []

    def on_start(self, event: object) -> None:
        with self._lock:
            self._depth += 1
            first = self._depth == 1
            watcher = self._watchers[-1] if self._watchers else None
        if first and watcher is not None:
            watcher[1](ProgressEvent(watcher[0], "compiling"))

    def on_end(self, event: object) -> None:
        with self._lock:
            self._depth -= 1
            last = self._depth == 0
            watcher = self._watchers[-1] if self._watchers else None
        if last and watcher is not None:
            watcher[1](ProgressEvent(watcher[0], "compiled"))

    @contextlib.contextmanager
    def watching(self, name: str, callback: ProgressCallback) -> Iterator[None]:
        entry = (name, callback)
        with self._lock:
            self._watchers.append(entry)
        try:
            yield
        finally:
            with self._lock:
                self._watchers.remove(entry)


_WATCH = _CompileWatch()
_ev.register("numba:compile", _WATCH)


@contextlib.contextmanager
def stage(callback: ProgressCallback | None, name: str, total: int | None = None) -> Iterator[Callable[[str], None]]:
    """Report the stage ``name`` to ``callback``: ``"start"`` now, ``"end"`` when the block ends.

    While the block runs, numba compilations are reported as ``"compiling"``
    and ``"compiled"`` events of this stage. The ``"end"`` event is sent
    only when the block ends normally.

    Parameters
    ----------
    callback : ProgressCallback or None
        Where the events go (None: nowhere, and nothing is watched).
    name : str
        The stage (:data:`STAGE_LABELS`).
    total : int, optional
        Units of work the stage will report with ``"advance"`` events [-].

    Yields
    ------
    callable
        ``note(text)``: the text of the ``"end"`` event (what the stage did).
    """
    if callback is None:
        yield lambda text: None
        return
    notes: list[str] = []
    callback(ProgressEvent(name, "start", 0, total))
    with _WATCH.watching(name, callback):
        yield notes.append
    callback(ProgressEvent(name, "end", total or 0, total, " ".join(notes)))


def advance(callback: ProgressCallback | None, name: str, done: int, total: int | None) -> None:
    """Send ``callback`` the ``"advance"`` event of stage ``name``: ``done`` of ``total`` units [-] finished."""
    if callback is not None:
        callback(ProgressEvent(name, "advance", done, total))
