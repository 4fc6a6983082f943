"""Preloaded by the worker processes of :func:`roughnav.batch.engine.open_client`'s local cluster.

A Ctrl-C in a terminal sends SIGINT to the whole process group: the command
that started the cluster stops its workers itself (closing the cluster), so a
worker ignores SIGINT rather than print its own traceback on the way out.

A worker also warms up as it starts, in a thread of its own: it imports the
planner and the output writers and loads their compiled kernels from numba's
cache by planning one small query (:func:`warm_up`), while the process that
started the cluster still computes the site's layers. The first task then
finds them loaded (or waits for the warm-up to end: :func:`wait_for_warm_up`)
instead of paying for them itself.
"""

from __future__ import annotations

import signal
import threading
from typing import Any

#: Name of the warm-up thread of a worker.
WARM_UP_THREAD = "roughnav-warm-up"


def dask_setup(worker: Any) -> None:
    """Ignore SIGINT in this worker process and start its warm-up (run by ``dask.distributed`` at the start)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=warm_up, name=WARM_UP_THREAD, daemon=True).start()


def wait_for_warm_up() -> None:
    """Wait for this worker's warm-up thread, if it still runs (called by a task before it plans)."""
    for t in threading.enumerate():
        if t.name == WARM_UP_THREAD and t is not threading.current_thread():
            t.join()


def warm_up() -> float:
    """Plan and render one small query (one landmark, the default model) in this process; its wall time [s].

    Loads what a batch task uses: roughnav's stages, the output writers
    (GDAL's included) and the compiled kernels of the cost map, the
    visibility regions, the path and trajectory searches. An error is
    ignored: the first task then loads what it needs itself.

    Returns
    -------
    float
        Wall time of the warm-up [s] (0 after an error).
    """
    import time

    t0 = time.perf_counter()
    try:
        import numba
        import numpy as np

        numba.set_num_threads(1)  # as a task does: one process per core
        from roughnav import Problem, Robot, Terrain
        from roughnav.batch.plans import _plan_query, _Site
        from roughnav.batch.queries import queries_of
        from roughnav.planning.pipeline import site_layers
        from roughnav.sensing.visibility import Landmark

        yy, xx = np.mgrid[0:40, 0:80] * 0.1
        terrain = Terrain(0.2 * np.exp(-((xx - 4.0) ** 2 + (yy - 2.0) ** 2) / 0.5), 0.1)
        site = Problem(terrain, Robot(), (Landmark(4.0, 2.0, name="m", height=0.8),), (1.0, 2.0, 0.0), (7.0, 2.0, 0.0))
        layers = site_layers(site.terrain, site.robot, site.landmarks, cost=site.cost, sensor=site.sensor)
        query = queries_of([{"name": "w", "start_x_m": 1.0, "start_y_m": 2.0, "goal_x_m": 7.0, "goal_y_m": 2.0}])[0]
        _plan_query(_Site(site, layers, False, None, None, None), query)
    except Exception:  # pragma: no cover - the first task loads what it needs
        return 0.0
    return time.perf_counter() - t0
