"""Batches of plans on one site, on Dask: :func:`plan_many` and the engine it shares with the simulator.

* :mod:`~roughnav.batch.queries`: ``QUERIES.csv`` (:class:`Query`,
  :func:`read_queries`), checked before any planning;
* :mod:`~roughnav.batch.plans`: :func:`plan_many` (the site's layers once,
  one task per query), :class:`BatchResult`, ``summary.csv`` and
  ``summary.geojson``;
* :mod:`~roughnav.batch.engine`: the ``dask.distributed`` client (a local
  cluster of one process per core, or an existing scheduler) and the task
  map that ``plan_many`` and ``monte_carlo`` run on.

``dask.distributed`` is imported when a cluster is first used.
"""

from roughnav.batch.plans import SUMMARY_COLUMNS, BatchResult, QueryResult, plan_many, write_summary
from roughnav.batch.queries import COLUMNS, Query, check_queries, read_queries

__all__ = [
    "COLUMNS",
    "SUMMARY_COLUMNS",
    "BatchResult",
    "Query",
    "QueryResult",
    "check_queries",
    "plan_many",
    "read_queries",
    "write_summary",
]
