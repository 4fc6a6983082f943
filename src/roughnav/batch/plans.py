"""Many starts and goals on one site: :func:`plan_many`, one task per query on Dask.

The site's preprocessing — the cost map, the dilated cost Γ(P, I) and the
landmarks' visibility regions (:func:`~roughnav.planning.pipeline.site_layers`)
— is computed once in this process and sent once to every worker
(:func:`roughnav.batch.engine.map_tasks`); each query is then one task that
plans its start and goal on those layers
(``plan_problem(..., site=...)``, the same plan as without them) and renders
its output files with the output registry
(:func:`roughnav.io.outputs.write_outputs`: ``plan.json``, ``path.csv``,
``trajectory.csv``, ``plan.geojson`` ...; ``plan.json`` alone when there is
no path, as ``roughnav plan`` writes). A task's result depends only on the
site and its query, so the files are the same bytes whatever the worker
count or the order in which the tasks finish (without timings).

:func:`write_summary` writes ``summary.csv`` (:data:`SUMMARY_COLUMNS`) and
``summary.geojson`` (every path; the start and the goal of a query without
one).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import os
import tempfile
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from roughnav.batch.queries import RESERVED, Query, check_queries, queries_of, read_queries
from roughnav.errors import NoPathError

__all__ = ["SUMMARY_COLUMNS", "BatchResult", "QueryResult", "plan_many", "write_summary"]

#: The columns of ``summary.csv``, one row per query in query order.
SUMMARY_COLUMNS = (
    "name",
    "status",
    "reason",
    "length_m",
    "potential_m",
    "goal_uncertainty_m",
    "trajectory_cost_m",
    "seconds",
)
_SUMMARY_HEADER = ",".join(SUMMARY_COLUMNS).encode("ascii")


@dataclass(frozen=True, eq=False)
class QueryResult:
    """The outcome of one query.

    Attributes
    ----------
    query : Query
    status : {"planned", "no_path"}
        As ``plan.json`` says it.
    reason : str or None
        Why there is no path (:class:`~roughnav.errors.NoPathError`'s reason), None when planned.
    message : str or None
        The no-path message in words.
    length_m, potential_m, goal_uncertainty_m : float or None
        The path's length [m], total potential Π [m] and uncertainty at the goal [m].
    trajectory_cost_m : float or None
        The trajectory's cost [m].
    seconds : float
        Wall time of planning and rendering the query [s].
    path : Path or None
    trajectory : Trajectory or None
    files : tuple of (str, bytes)
        The output files of the query's folder, in the order they are written
        (empty once :func:`plan_many` wrote them to ``out``).
    """

    query: Query
    status: str
    reason: str | None
    message: str | None
    length_m: float | None
    potential_m: float | None
    goal_uncertainty_m: float | None
    trajectory_cost_m: float | None
    seconds: float
    path: Any = None
    trajectory: Any = None
    files: tuple[tuple[str, bytes], ...] = ()

    @property
    def name(self) -> str:
        """The query's name (its folder)."""
        return self.query.name

    def row(self, timings: bool = True) -> tuple[Any, ...]:
        """The query's row of ``summary.csv`` (:data:`SUMMARY_COLUMNS`; ``seconds`` empty without timings)."""
        return (
            self.name,
            self.status,
            self.reason,
            self.length_m,
            self.potential_m,
            self.goal_uncertainty_m,
            self.trajectory_cost_m,
            self.seconds if timings else None,
        )


@dataclass(frozen=True, eq=False)
class BatchResult:
    """The queries of a batch, planned.

    Attributes
    ----------
    problem : Problem
        The site (terrain, robot, landmarks, parameters).
    results : tuple of QueryResult
        In query order.
    site_timings : dict of str to float
        Wall time [s] of the shared stages: ``"costmap"``, ``"dilation"``,
        ``"visibility"``.
    workers : int
        Worker threads that planned (1: in this process).
    seconds : float
        Wall time of the whole batch [s] (site, cluster and every query).
    """

    problem: Any
    results: tuple[QueryResult, ...]
    site_timings: dict[str, float] = field(default_factory=dict)
    workers: int = 1
    seconds: float = 0.0

    @property
    def all_planned(self) -> bool:
        """Whether every query has a plan."""
        return all(r.status == "planned" for r in self.results)


@dataclass(frozen=True, eq=False)
class _Site:
    """What every task reads: the problem, its site layers and how to render a query."""

    problem: Any
    layers: Any
    timings: bool
    options: Any
    memory_limit_mb: float | None
    time_limit_s: float | None


def plan_many(
    problem: Any,
    queries: str | PathLike[str] | Iterable[Query | Mapping[str, Any]],
    client: Any = None,
    *,
    workers: int | None = None,
    out: str | PathLike[str] | None = None,
    timings: bool = True,
    options: Any = None,
    memory_limit_mb: float | None = None,
    time_limit_s: float | None = None,
    progress: Callable[[int, int, QueryResult], None] | None = None,
) -> BatchResult:
    """Plan many starts and goals on one site, the site's preprocessing shared (one task per query on Dask).

    Parameters
    ----------
    problem : Problem or path-like
        The site: terrain, robot, landmarks and every parameter (a
        :class:`~roughnav.io.problem.Problem`, or its TOML file). Its own
        start and goal are not planned.
    queries : path-like or iterable of Query or mapping
        ``QUERIES.csv`` (see :mod:`roughnav.batch.queries`), or the queries
        themselves (mappings with its columns, thetas in degrees).
    client : dask.distributed.Client or str, optional
        The cluster to plan on: a client (left open), or the address of a
        running scheduler (e.g. ``"tcp://127.0.0.1:8786"``, connected to
        after the queries are checked). Default: a new local cluster of
        ``workers`` processes. A cluster this function starts or connects to
        is closed before it returns.
    workers : int, optional
        Worker processes of the local cluster [processes], capped at the
        cores this process may use (default: one per core); 1 plans in this
        process, without Dask. Ignored with ``client``.
    out : path-like, optional
        Write each query's files into ``out/<name>/`` as it completes, then
        ``summary.csv`` and ``summary.geojson`` (:func:`write_summary`),
        all into a staging folder swapped in for ``out`` whole at the end
        (:func:`roughnav.io.transaction.output_folder`: an error or an
        interruption leaves ``out`` as it was; an ``out`` holding the
        inputs or files roughnav did not write is refused before any
        work); without it the files stay in the results (``QueryResult.files``).
    timings : bool
        Wall-clock timings in ``plan.json`` and ``summary.csv`` (False: the
        same bytes on every run).
    options : OutputOptions, optional
        The optional outputs (``layers``, ``nav2``) and the pose lists'
        settings (:class:`~roughnav.io.outputs.OutputOptions`).
    memory_limit_mb, time_limit_s : float, optional
        The budgets of one plan [MiB], [s] (see :func:`~roughnav.planning.pipeline.plan`),
        checked once before any work.
    progress : callable, optional
        ``progress(done, total, result)`` after each query.

    Returns
    -------
    BatchResult
        Every query, planned or not (a query without a path is a result,
        not an error).

    Raises
    ------
    InputError
        Before any planning: a bad query (naming its line and column), a
        start or goal off the map or on unknown terrain, a problem over
        the memory bound or the time limit, a refused ``out``; an
        unreachable scheduler (once the site's layers are computed).

    Examples
    --------
    >>> import numpy as np
    >>> from roughnav import Problem, Robot, Terrain
    >>> site = Problem(Terrain(np.zeros((40, 80)), 0.1), Robot(), (), (1.5, 2.0, 0.0), (6.5, 2.0, 0.0))
    >>> queries = [{"name": "east", "start_x_m": 1.5, "start_y_m": 2.0, "goal_x_m": 6.5, "goal_y_m": 2.0},
    ...            {"name": "west", "start_x_m": 6.5, "start_y_m": 2.0, "start_theta_deg": 180,
    ...             "goal_x_m": 1.5, "goal_y_m": 2.0, "goal_theta_deg": 180}]
    >>> batch = plan_many(site, queries, workers=1)  # in this process; a Client or workers > 1: on Dask
    >>> [(r.name, r.status, round(r.length_m, 1)) for r in batch.results]
    [('east', 'planned', 5.0), ('west', 'planned', 5.0)]
    """
    from roughnav.planning.budget import check_memory, check_work, estimate_problem_memory, estimate_problem_work

    t_all = time.perf_counter()
    if isinstance(problem, (str, PathLike)):
        from roughnav.io.problem import Problem

        problem = Problem.load(problem)
    source = os.fspath(queries) if isinstance(queries, (str, PathLike)) else "<queries>"
    qs = read_queries(queries) if isinstance(queries, (str, PathLike)) else queries_of(queries)
    # refused before any work: every query's ends on the map, the budgets of one plan
    check_queries(problem.terrain, qs, source)
    check_memory(estimate_problem_memory(problem), memory_limit_mb)
    check_work(estimate_problem_work(problem), time_limit_s)
    n_local = 0 if client is not None else _local(workers)

    def site_of(layers: Any) -> _Site:
        return _Site(problem, layers, timings, options, memory_limit_mb, time_limit_s)

    if out is None:
        return _run_batch(problem, qs, client, n_local, t_all, site_of, None, progress)
    from roughnav.io.outputs import output_names
    from roughnav.io.transaction import output_folder, problem_reads

    reads = (*problem_reads(problem), source if isinstance(queries, (str, PathLike)) else None)
    # refused before any work: a DIR holding an input or files roughnav did not write (io/transaction.py);
    # every file goes to a staging folder, swapped in for ``out`` whole when the summary is written
    with output_folder(
        out, reads=reads, known=RESERVED, folders=output_names(), markers={"summary.csv": _is_summary}
    ) as stage:
        return _run_batch(problem, qs, client, n_local, t_all, site_of, stage, progress)


def _run_batch(
    problem: Any,
    qs: Sequence[Query],
    client: Any,
    n_local: int,
    t_all: float,
    site_of: Callable[[Any], _Site],
    out: FsPath | None,
    progress: Callable[[int, int, QueryResult], None] | None,
) -> BatchResult:
    """:func:`plan_many` once its inputs are checked: the site's layers, every query, the files into ``out``."""
    cluster: Callable[[], Any] | None = None  # None: in this process
    with contextlib.ExitStack() as stack:
        if client is None and n_local == 1:
            pass
        elif client is not None and not isinstance(client, str):
            cluster = functools.partial(_given, client)  # left open
        else:  # the cluster starts (its workers warm up) while this process computes the site's layers
            from roughnav.batch.engine import opening_client

            cluster = stack.enter_context(opening_client(n_local or None, scheduler=client))
        return _plan_site(problem, qs, cluster, t_all, site_of, out, progress)


def _given(client: Any) -> Any:
    return client


def _plan_site(
    problem: Any,
    qs: Sequence[Query],
    cluster: Callable[[], Any] | None,
    t_all: float,
    site_of: Callable[[Any], _Site],
    out: FsPath | None,
    progress: Callable[[int, int, QueryResult], None] | None,
) -> BatchResult:
    """The site's layers, then every query: in this process (``cluster`` None) or on ``cluster()``'s workers."""
    from roughnav.planning.pipeline import site_layers

    layers = site_layers(
        problem.terrain,
        problem.robot,
        problem.landmarks,
        cost=problem.cost,
        sensor=problem.sensor,
        uncertainty=problem.uncertainty,
    )
    site = site_of(layers)
    results: list[QueryResult | None] = [None] * len(qs)
    done = 0

    def finish(i: int, result: QueryResult) -> None:
        nonlocal done
        if out is not None:
            _write_query(out, result)
            result = dataclasses.replace(result, files=())
        results[i] = result
        done += 1
        if progress is not None:
            progress(done, len(qs), result)

    if cluster is None:
        for i, q in enumerate(qs):
            finish(i, _plan_query(site, q))
        n_workers = 1
    else:
        from roughnav.batch.engine import map_tasks

        c = cluster()
        for i, result in map_tasks(c, _plan_query_task, site, qs):
            finish(i, result)
        n_workers = sum(int(w.get("nthreads", 1)) for w in c.scheduler_info()["workers"].values())
    final = tuple(r for r in results if r is not None)
    batch = BatchResult(problem, final, dict(layers.timings), n_workers, time.perf_counter() - t_all)
    if out is not None:
        write_summary(out, batch, timings=site.timings)
    return batch


def _is_summary(path: FsPath) -> bool:
    """Whether ``path`` is a ``summary.csv`` roughnav wrote: its first line is :data:`SUMMARY_COLUMNS`."""
    try:
        with open(path, "rb") as f:
            first = f.read(len(_SUMMARY_HEADER) + 2)
    except OSError:
        return False
    return first.split(b"\n", 1)[0].rstrip(b"\r") == _SUMMARY_HEADER


def _local(workers: int | None) -> int:
    from roughnav.batch.engine import local_workers

    return local_workers(workers)


def _plan_query_task(site: _Site, query: Query) -> QueryResult:
    """:func:`_plan_query` in a worker process: one thread for the compiled kernels (one process per core).

    The worker's warm-up (:func:`roughnav.batch._worker.warm_up`) is waited
    for first: no two threads of a worker run kernels at once.
    """
    from roughnav.batch._worker import wait_for_warm_up

    wait_for_warm_up()
    try:
        import numba

        numba.set_num_threads(1)
    except Exception:  # pragma: no cover - numba without a threading layer
        pass
    return _plan_query(site, query)


def _plan_query(site: _Site, query: Query) -> QueryResult:
    """Plan one query on the site's layers and render its files."""
    from roughnav.io import outputs as rio
    from roughnav.planning.pipeline import plan_problem

    problem = dataclasses.replace(site.problem, q_start=query.start, q_goal=query.goal, name=query.name)
    t0 = time.perf_counter()
    try:
        plan = plan_problem(
            problem, memory_limit_mb=site.memory_limit_mb, time_limit_s=site.time_limit_s, site=site.layers
        )
    except NoPathError as exc:
        doc = rio.failure_document(problem, exc, timings=site.timings, elapsed=time.perf_counter() - t0)
        failed = (("plan.json", rio.dumps_json(doc).encode("utf-8")),)
        msg = " ".join(str(exc).split())
        return QueryResult(
            query, "no_path", str(exc.reason), msg, None, None, None, None, time.perf_counter() - t0, files=failed
        )
    with tempfile.TemporaryDirectory(prefix="roughnav-batch-") as tmp:
        names = rio.write_outputs(tmp, problem, plan, timings=site.timings, options=site.options)
        files = tuple((n, (FsPath(tmp) / n).read_bytes()) for n in names)
    path, tr = plan.path, plan.trajectory
    return QueryResult(
        query,
        "planned",
        None,
        None,
        float(path.length),
        float(path.total_potential),
        float(path.goal_uncertainty),
        float(tr.cost),
        time.perf_counter() - t0,
        path,
        tr,
        files,
    )


def _write_query(out: FsPath, result: QueryResult) -> None:
    """The query's files into ``out/<name>/``, atomically as one group (``plan.json`` last)."""
    from roughnav._abort import make_folder
    from roughnav.io.atomic import write_files

    folder = out / result.name
    make_folder(folder)  # not after an abort (the staging folder it would be in is removed)
    write_files([(folder / n, content) for n, content in result.files])


def summary_geojson(batch: BatchResult) -> dict[str, Any]:
    """``summary.geojson``: each query's path (LineString), or its start and goal (MultiPoint) without one.

    Properties: the columns of ``summary.csv`` but ``seconds``. Coordinates
    as in ``plan.geojson`` (:func:`roughnav.io.gis.geojson_frame`).
    """
    from roughnav.io.gis import GEOJSON_FRAME_MEMBER, geojson_frame

    geoms: list[dict[str, Any]] = []
    props: list[dict[str, Any]] = []
    for r in batch.results:
        if r.path is not None:
            geoms.append({"type": "LineString", "coordinates": np.column_stack([r.path.x, r.path.y])})
        else:
            q = r.query
            geoms.append({"type": "MultiPoint", "coordinates": [[q.start[0], q.start[1]], [q.goal[0], q.goal[1]]]})
        props.append(dict(zip(SUMMARY_COLUMNS[:-1], r.row()[:-1])))
    moved, frame = geojson_frame(batch.problem.terrain, geoms)
    return {
        "type": "FeatureCollection",
        GEOJSON_FRAME_MEMBER: frame,
        "features": [{"type": "Feature", "properties": p, "geometry": g} for g, p in zip(moved, props)],
    }


def write_summary(out: str | PathLike[str], batch: BatchResult, *, timings: bool = True) -> list[str]:
    """Write ``summary.csv`` and ``summary.geojson`` of a batch into ``out``, atomically.

    Parameters
    ----------
    out : path-like
        The batch's output folder (created when missing).
    batch : BatchResult
    timings : bool
        Fill the ``seconds`` column [s] (False: empty, the same bytes on every run).

    Returns
    -------
    list of str
        The file names written.
    """
    from roughnav._abort import make_folder
    from roughnav.io.atomic import write_files
    from roughnav.io.outputs import _csv, dumps_json

    folder = FsPath(os.fspath(out))
    make_folder(folder)
    csv_text = _csv(SUMMARY_COLUMNS, (r.row(timings) for r in batch.results))
    files: Sequence[tuple[FsPath, str]] = [
        (folder / "summary.csv", csv_text),
        (folder / "summary.geojson", dumps_json(summary_geojson(batch))),
    ]
    write_files(files)
    return [p.name for p, _ in files]
