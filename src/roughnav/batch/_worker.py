"""Preloaded by the worker processes of :func:`roughnav.batch.engine.open_client`'s local cluster.

A Ctrl-C in a terminal sends SIGINT to the whole process group: the command
that started the cluster stops its workers itself (closing the cluster), so a
worker ignores SIGINT rather than print its own traceback on the way out.
"""

from __future__ import annotations

import signal
import threading
from typing import Any


def dask_setup(worker: Any) -> None:
    """Ignore SIGINT in this worker process (run by ``dask.distributed`` when the worker starts)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
