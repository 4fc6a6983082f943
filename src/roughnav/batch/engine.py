"""The Dask engine that batches of plans and Monte Carlo runs share.

A caller opens a client with :func:`open_client` (by default an in-process
``dask.distributed.LocalCluster`` of one single-threaded worker process per
core, no dashboard, on the loopback address; or a client of an existing
scheduler), scatters what every task reads once to every worker and maps a
function over its items with :func:`map_tasks`; the results come back as
each task completes, with the index of its item, so a caller that needs
them in order sorts them (the results never depend on the worker count or
on the order in which tasks finish).

Closing the client's ``with`` block closes the cluster it started: on an
error and on :class:`KeyboardInterrupt` the worker processes are stopped.
On the command line a signal is handled by the main thread while the
command runs in a worker thread (:func:`roughnav.cli.in_worker`): it kills
the processes the command started (:func:`roughnav._abort.kill_descendants`)
before it exits with 130 or 143. While a client
is open, :func:`client_for` hands it to code below (``monte_carlo``), so
that one command starts one cluster.

This module imports nothing of roughnav's stages; ``dask.distributed`` is
imported on first use, so ``import roughnav`` does not load it.
"""

from __future__ import annotations

import logging
import os
import signal
import threading
import warnings
from collections.abc import Callable, Iterator, Sequence
from contextlib import ExitStack, contextmanager
from typing import Any

from roughnav.errors import InputError

__all__ = ["client_for", "cpu_count", "local_workers", "map_tasks", "open_client", "opening_client"]

#: Seconds to wait for the scheduler of ``--scheduler`` and for its first worker.
CONNECT_TIMEOUT_S = 30.0

#: The clients opened by :func:`open_client` and not yet closed (innermost last).
_OPEN: list[Any] = []


def cpu_count() -> int:
    """The number of cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - platforms without affinity
        return max(1, os.cpu_count() or 1)


def local_workers(workers: int | None) -> int:
    """The worker processes of a local cluster: ``workers`` capped at :func:`cpu_count` (default: one per core).

    Parameters
    ----------
    workers : int or None
        Requested worker processes [processes] (>= 1), or None.

    Returns
    -------
    int

    Raises
    ------
    InputError
        If ``workers`` is not a whole number >= 1.
    """
    if workers is None:
        return cpu_count()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"workers must be a whole number of processes >= 1, got {workers!r}")
    return min(workers, cpu_count())


@contextmanager
def open_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[Any]:
    """A ``dask.distributed.Client``: of a new local cluster, or of the scheduler at ``scheduler``.

    Parameters
    ----------
    workers : int, optional
        Worker processes of the local cluster [processes] (see
        :func:`local_workers`); each has one thread. Ignored with ``scheduler``.
    scheduler : str, optional
        Address of a running scheduler (e.g. ``tcp://127.0.0.1:8786``); its
        workers must have roughnav installed. The client waits for one
        worker at most :data:`CONNECT_TIMEOUT_S` seconds.

    Yields
    ------
    Client
        Closed on leaving the block, with the local cluster and its workers
        (on an error or an interruption too).

    Raises
    ------
    InputError
        If the scheduler cannot be reached or has no worker in time.
    """
    import dask
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S:g}s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"cannot reach the Dask scheduler at {scheduler!r}: {exc}") from None
        try:
            try:
                client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
            except TimeoutError:
                raise InputError(
                    f"the Dask scheduler at {scheduler!r} has no worker after {CONNECT_TIMEOUT_S:g} s"
                ) from None
            with _registered(client):
                yield client
        finally:
            client.close()
        return
    n = local_workers(workers)
    pending: list[int] = []
    with _deferred_signals(pending):  # a cluster half started cannot be closed: SIGINT/SIGTERM wait for it
        try:
            # no dashboard; the scheduler's own HTTP routes (health, metrics) listen on loopback, at 8787 or,
            # when another cluster has it, at a free port: not a reason to warn
            warnings.filterwarnings("ignore", message="Port 8787 is already in use", category=UserWarning)
            with dask.config.set({"distributed.worker.profile.enabled": False}):  # no stack sampling every 10 ms
                cluster = LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address=None,
                    silence_logs=logging.ERROR,
                    preload=["roughnav.batch._worker"],  # workers ignore SIGINT: this process stops them
                )
        except Exception:
            if not pending:
                raise
            cluster = None  # a worker interrupted while starting (a Ctrl-C reaches the whole process group)
    if cluster is None:
        signal.raise_signal(pending[0])  # the interruption, as it would have been raised
        raise KeyboardInterrupt  # pragma: no cover - a handler that did not raise
    try:
        for signum in pending:  # now delivered, the cluster is closed below
            signal.raise_signal(signum)
        client = Client(cluster)
        try:
            with _registered(client):
                yield client
        finally:
            client.close()
    finally:
        cluster.close()


@contextmanager
def opening_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[Callable[[], Any]]:
    """:func:`open_client` started in a background thread, so that the caller works while the cluster starts.

    The local cluster's processes start (import roughnav and load its
    kernels: :mod:`roughnav.batch._worker`) while the caller computes what
    its tasks share (``plan_many``: the site's layers).

    Parameters
    ----------
    workers, scheduler : optional
        As for :func:`open_client`.

    Yields
    ------
    callable
        ``client()``: the client, once started (an error of the start,
        e.g. an unreachable scheduler, is raised here). Leaving the block
        waits for the start to end and closes the client and its cluster.
    """
    stack = ExitStack()
    started: dict[str, Any] = {}

    def start() -> None:
        try:
            started["client"] = stack.enter_context(open_client(workers, scheduler))
        except BaseException as exc:  # handed to the caller
            started["error"] = exc

    thread = threading.Thread(target=start, name="roughnav-cluster-start", daemon=True)
    thread.start()

    def client() -> Any:
        thread.join()
        if "error" in started:
            raise started["error"]
        return started["client"]

    try:
        yield client
    finally:
        thread.join()
        stack.close()


@contextmanager
def _registered(client: Any) -> Iterator[None]:
    """``client`` is the open client of :func:`client_for` in the block."""
    _OPEN.append(client)
    try:
        yield
    finally:
        _OPEN.remove(client)


@contextmanager
def _deferred_signals(pending: list[int]) -> Iterator[None]:
    """SIGINT and SIGTERM recorded into ``pending`` in the block, their handlers restored after it (main thread)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    sigs = (signal.SIGINT, signal.SIGTERM)
    previous = {s: signal.signal(s, lambda signum, frame: pending.append(signum)) for s in sigs}
    try:
        yield
    finally:
        for s, handler in previous.items():
            if handler is not None:  # None: a handler not set from Python, which cannot be put back
                signal.signal(s, handler)


@contextmanager
def client_for(workers: int | None) -> Iterator[Any]:
    """The client open in an enclosing :func:`open_client` block, or a new local cluster of ``workers``.

    Parameters
    ----------
    workers : int or None
        Worker processes [processes] of the cluster started when none is open.

    Yields
    ------
    Client
    """
    if _OPEN:
        yield _OPEN[-1]
        return
    with open_client(workers) as client:
        yield client


def map_tasks(
    client: Any, function: Callable[[Any, Any], Any], shared: Any, items: Sequence[Any]
) -> Iterator[tuple[int, Any]]:
    """``function(shared, item)`` for every item, one task each on the client's workers.

    Parameters
    ----------
    client : Client
        A ``dask.distributed`` client.
    function : callable
        A module-level function (the workers import it by name).
    shared : object
        What every task reads: sent once to every worker
        (``client.scatter(..., broadcast=True)``), not once per task.
    items : sequence
        One task per item.

    Yields
    ------
    (int, object)
        The index of the item and its result, as each task completes. An
        exception of a task is raised here; leaving the loop early (an
        error, an interruption) cancels the tasks not yet done.
    """
    from distributed import as_completed

    if not items:
        return
    data = client.scatter(shared, broadcast=True, hash=False)
    futures = [client.submit(function, data, item, pure=False) for item in items]
    index = {f.key: i for i, f in enumerate(futures)}
    try:
        for fut in as_completed(futures):
            yield index[fut.key], fut.result()
    finally:
        client.cancel(futures + [data])
