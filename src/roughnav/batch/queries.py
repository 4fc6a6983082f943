"""The queries of a batch: a start and a goal each, read from ``QUERIES.csv`` and checked before any planning.

``QUERIES.csv`` has a header line and one query a line, columns in any order:

========================  ====================================================
``name``                  the query's folder under ``--out``: 1-64 characters
                          among letters, digits, ``.``, ``_`` and ``-``, not
                          starting with ``.`` or ``-``; unique (letter case
                          ignored, as on case-insensitive file systems)
``start_x_m``, ``start_y_m``  start position [m] in the terrain's coordinates
``start_theta_deg``       start heading [deg], counter-clockwise from +x
                          (optional column, empty cell: 0)
``goal_x_m``, ``goal_y_m``    goal position [m]
``goal_theta_deg``        goal heading [deg] (optional, empty: 0)
========================  ====================================================

:func:`read_queries` refuses the first mistake with one line naming the
file, the line and the column (an :class:`~roughnav.errors.InputError`);
:func:`check_queries` then checks every start and goal against the map as
``roughnav plan`` does (on the map, on known terrain, in two cells).
"""

from __future__ import annotations

import csv
import math
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from os import PathLike
from typing import Any

from roughnav.errors import InputError

__all__ = ["COLUMNS", "Query", "check_queries", "queries_of", "read_queries"]

#: The columns of ``QUERIES.csv``, in the order they are documented (the thetas are optional).
COLUMNS = ("name", "start_x_m", "start_y_m", "start_theta_deg", "goal_x_m", "goal_y_m", "goal_theta_deg")
_OPTIONAL = ("start_theta_deg", "goal_theta_deg")
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9._-]{0,63}")
#: Names the batch's own files take in the output folder.
RESERVED = ("summary.csv", "summary.geojson")
#: Largest ``QUERIES.csv`` read [bytes].
MAX_BYTES = 16 * 2**20


@dataclass(frozen=True)
class Query:
    """One start and goal of a batch.

    Attributes
    ----------
    name : str
        The folder of its outputs (a safe file name).
    start, goal : tuple of float
        ``(x [m], y [m], θ [rad])``.
    line : int
        Line of ``QUERIES.csv`` it was read from (0: given in Python).
    """

    name: str
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    line: int = 0


def read_queries(path: str | PathLike[str]) -> tuple[Query, ...]:
    """Read and check ``QUERIES.csv`` (the columns of the module docstring).

    Parameters
    ----------
    path : path-like
        The CSV file (UTF-8, a byte-order mark allowed).

    Returns
    -------
    tuple of Query
        In file order.

    Raises
    ------
    InputError
        On an unreadable file, a missing or unknown column, a cell that is
        not a finite number, a bad or repeated name, or no query; the
        message names the file, the line and the column.
    """
    from roughnav.io.files import read_regular

    shown = os.fspath(path)
    # a regular file only (not a FIFO, a device, a name with a NUL byte), of at most MAX_BYTES
    raw = read_regular(path, MAX_BYTES, "a queries CSV file")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"{shown}: not UTF-8 text at byte {exc.start} (expected a queries CSV file)") from None
    reader = csv.reader(text.splitlines())
    header = next(reader, None)
    if header is None:
        raise InputError(f"{shown}: empty; expected a header line {','.join(COLUMNS)}")
    header = [h.strip() for h in header]
    _check_header(header, shown)
    rows: list[tuple[str, int, dict[str, str]]] = []
    for cells in reader:
        line = reader.line_num
        if not any(c.strip() for c in cells):
            continue  # a blank line
        if len(cells) != len(header):
            raise InputError(
                f"{shown}: line {line}: {len(cells)} cells for the {len(header)} columns of the header "
                f"({','.join(header)})"
            )
        rows.append((f"{shown}: line {line}", line, dict(zip(header, cells))))
    return _queries(rows, shown)


def _check_header(header: Sequence[str], shown: str) -> None:
    """Every required column once, no unknown or repeated one."""
    for col in header:
        if col not in COLUMNS:
            raise InputError(f"{shown}: line 1: unknown column {col!r}; expected the columns {','.join(COLUMNS)}")
        if header.count(col) > 1:
            raise InputError(f"{shown}: line 1: column {col!r} given twice")
    missing = [c for c in COLUMNS if c not in header and c not in _OPTIONAL]
    if missing:
        raise InputError(
            f"{shown}: line 1: missing column(s) {','.join(missing)}; expected the columns {','.join(COLUMNS)} "
            f"({' and '.join(_OPTIONAL)} optional)"
        )


def queries_of(queries: Iterable[Query | Mapping[str, Any]], source: str = "<queries>") -> tuple[Query, ...]:
    """Queries given in Python: :class:`Query` objects, or mappings with the columns of ``QUERIES.csv``.

    Parameters
    ----------
    queries : iterable of Query or mapping
        A mapping has the keys of :data:`COLUMNS` (thetas [deg] optional);
        a :class:`Query` has its thetas in radians.
    source : str
        How messages name where the queries came from.

    Returns
    -------
    tuple of Query
        Checked as :func:`read_queries` checks a file (messages name item i + 1).

    Raises
    ------
    InputError
        As :func:`read_queries`.
    """
    rows: list[tuple[str, int, dict[str, Any]]] = []
    for i, q in enumerate(queries):
        if isinstance(q, Query):
            row: dict[str, Any] = {"name": q.name, "start_x_m": q.start[0], "start_y_m": q.start[1]}
            row.update({"start_theta_deg": math.degrees(q.start[2]), "goal_x_m": q.goal[0], "goal_y_m": q.goal[1]})
            row["goal_theta_deg"] = math.degrees(q.goal[2])
        elif isinstance(q, Mapping):
            unknown = sorted(str(k) for k in q if k not in COLUMNS)
            if unknown:
                raise InputError(f"{source}: item {i + 1}: unknown key(s) {unknown}; expected {list(COLUMNS)}")
            row = dict(q)
        else:
            raise InputError(f"{source}: item {i + 1}: expected a Query or a mapping of {list(COLUMNS)}, got {q!r}")
        rows.append((f"{source}: item {i + 1}", 0, row))
    return _queries(rows, source)


def _queries(rows: Sequence[tuple[str, int, Mapping[str, Any]]], shown: str) -> tuple[Query, ...]:
    """The checked queries of ``(where, line, cells)`` rows (``where`` names the row in messages)."""
    if not rows:
        raise InputError(f"{shown}: no query; expected one line per query under the header")
    seen: dict[str, str] = {}
    out = []
    for where, line, cells in rows:
        name = _name(cells.get("name"), where)
        key = name.casefold()
        if key in seen:
            raise InputError(
                f"{where}, column name: {name!r} is the name of {seen[key].rsplit(': ', 1)[-1]} too; "
                "expected unique names (letter case ignored)"
            )
        seen[key] = where
        vals = {c: _number(cells.get(c), c, where) for c in COLUMNS[1:]}
        start = (vals["start_x_m"], vals["start_y_m"], math.radians(vals["start_theta_deg"]))
        goal = (vals["goal_x_m"], vals["goal_y_m"], math.radians(vals["goal_theta_deg"]))
        out.append(Query(name, start, goal, line))
    return tuple(out)


def _name(value: Any, where: str) -> str:
    """A safe folder name (see the module docstring)."""
    name = "" if value is None else str(value).strip()
    if not _NAME.fullmatch(name) or name.casefold() in RESERVED:
        raise InputError(
            f"{where}, column name: {name!r} is not a usable folder name; expected 1-64 letters, digits, '.', "
            "'_' or '-', not starting with '.' or '-'" + f", other than {' and '.join(RESERVED)}"
        )
    return name


def _number(value: Any, column: str, where: str) -> float:
    """The finite number of a cell (an empty optional theta: 0)."""
    if isinstance(value, str):
        value = value.strip()
    if value is None or value == "":
        if column in _OPTIONAL:
            return 0.0
        raise InputError(f"{where}, column {column}: empty; expected a number of metres")
    try:
        v = math.nan if isinstance(value, bool) else float(value)
    except (TypeError, ValueError):
        v = math.nan
    if not math.isfinite(v):
        unit = "degrees" if column.endswith("_deg") else "metres"
        raise InputError(f"{where}, column {column}: {value!r} is not a finite number; expected a number of {unit}")
    return v


def check_queries(terrain: Any, queries: Sequence[Query], source: str = "<queries>") -> None:
    """Check every query's start and goal against the map, as ``roughnav plan`` does.

    Parameters
    ----------
    terrain : Terrain
        The site's map.
    queries : sequence of Query
    source : str
        How messages name the queries' file.

    Raises
    ------
    InputError
        The first start or goal off the map, on unknown terrain, or in the
        same cell as the other end, naming the line and the columns.
    """
    from roughnav.planning.endpoints import validate_endpoints

    for q in queries:
        try:
            validate_endpoints(terrain, q.start, q.goal, names=("start", "goal"))
        except InputError as exc:
            end = "start" if str(exc).startswith("start") else "goal"
            where = f"{source}: line {q.line} ({q.name})" if q.line else f"{source}: query {q.name!r}"
            raise InputError(f"{where}, columns {end}_x_m,{end}_y_m: {exc}") from None
