"""Fuzz the command line: extreme values in every problem key, damaged ``plan.json`` for ``figures``.

Every case runs in this process through :func:`roughnav.cli.app.main` (the
libraries are imported and the kernels compiled once), in a fresh folder:

* ``key``: a small valid problem (a 8 m x 6 m map at 0.1 m, one landmark)
  with one key of one table (every key of :data:`roughnav.io.problem.TABLES`)
  set to an extreme value (0, negatives, 1e-308, 1e308, inf, nan, huge
  integers, wrong types, empty strings...), run as ``roughnav check`` or
  ``roughnav plan --no-figures``;
* ``figures``: the ``plan.json`` of that problem's plan with one value
  replaced (an index out of range, a list cut short or lengthened, a
  200000-deep array, a wrong type...), run as ``roughnav figures``;
* ``terrain``: that problem on an elevation file whose header declares an
  impossible grid (negative, huge or overflowing shapes in ``.npy``,
  ``.npz``, ``.asc`` and ``.pgm``) or named oddly (a NUL byte, a device),
  run as ``roughnav check``.

A finding is exit 3 (internal error), a traceback on stderr, more than one
line on stderr on a refusal (exit 1 or 2), a refusal in numpy's or the
operating system's words (:data:`LIBRARY_TEXTS`: "negative dimensions are
not allowed", "embedded null byte"...), a case using more CPU time than the
time limit or still running after :data:`WALL_FACTOR` times it (blocked),
or a file left beside the outputs (a staging folder, a lock, a temporary
file). The cases are listed deterministically (``--seed``): first every key
with every extreme value, then random pairs of them; ``--cases N`` runs the
first N of them (the fast sample of ``tests/test_fuzz_cli.py``), ``--seconds
S`` as many as fit in S seconds (``make fuzz``).

Usage::

    python fuzz/fuzz_cli.py --seconds 600
    python fuzz/fuzz_cli.py --cases 40 --seed 1

It prints the counts (cases, findings by kind) and exits 1 when there are findings.
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import io
import json
import random
import signal
import sys
import tempfile
import threading
import time
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

#: Values tried in every key (TOML text).
EXTREMES: tuple[str, ...] = (
    "0",
    "-1",
    "-1e308",
    "1e-308",
    "1e308",
    "inf",
    "-inf",
    "nan",
    "1e6",
    "9223372036854775807",
    "-9223372036854775808",
    "1e30",
    '""',
    '"x"',
    "true",
    "[]",
    "[1e308, -1e308, 1e308, -1e308]",
    "[-1e308, 1e308, -1e308, 1e308]",
    "[0, 0]",
    "{}",
)

#: The base problem, by table (TOML text of each value).
BASE: dict[str, dict[str, str]] = {
    "": {"name": '"fuzz"'},
    "terrain": {"source": '"dem.npy"', "resolution_m": "0.1"},
    "landmarks": {"name": '"mast"', "x_m": "4.0", "y_m": "3.0", "height_m": "0.8"},
    "sensor": {"d_max_m": "4.0"},
    "uncertainty": {"max_m": "1.0", "goal_max_m": "0.6", "floor_m": "0.1"},
    "start": {"x_m": "1.5", "y_m": "1.5", "theta_deg": "0.0"},
    "goal": {"x_m": "6.5", "y_m": "4.5", "theta_deg": "90.0"},
}

#: Tables whose keys matter only when planning (the cases run ``plan``; the others ``check``).
PLAN_TABLES = ("lattice", "planner")

DEFAULT_TIME_LIMIT_S = 20.0


class Hang(BaseException):
    """Raised by the alarm in the main thread: the case took too long (not an Exception: main lets it through)."""


@dataclass(frozen=True)
class Case:
    """One fuzz case: ``kind`` (``"key"``, ``"figures"`` or ``"terrain"``), a label, and its edits."""

    kind: str
    label: str
    edits: tuple[tuple[str, str, str], ...] = ()  # (table, key, TOML value) for "key" and "terrain"
    damage: tuple[Any, ...] = ()  # (json path, replacement) for "figures"; (file name, bytes) for "terrain"


def write_dem(d: Path) -> None:
    """The elevation grid of the base problem (60 x 80 cells at 0.1 m, a bump under the landmark)."""
    yy, xx = np.mgrid[0:60, 0:80] * 0.1
    np.save(d / "dem.npy", 0.3 * np.exp(-((xx - 4.0) ** 2 + (yy - 3.0) ** 2) / 0.72))


def problem_text(edits: tuple[tuple[str, str, str], ...] = ()) -> str:
    """The base problem with ``edits`` (table, key, TOML value) applied."""
    tables = {t: dict(v) for t, v in BASE.items()}
    for table, key, value in edits:
        tables.setdefault(table, {})[key] = value
    lines = [f"{k} = {v}" for k, v in tables.pop("").items()]
    for table, keys in tables.items():
        lines.append(f"[[{table}]]" if table == "landmarks" else f"[{table}]")
        lines.extend(f"{k} = {v}" for k, v in keys.items())
    return "\n".join(lines) + "\n"


def key_cases() -> list[Case]:
    """Every key of every table with every extreme value, in table order."""
    from roughnav.io.problem import TABLES

    out = []
    for table, keys in TABLES.items():
        for k in keys:
            for value in EXTREMES:
                out.append(Case("key", f"[{table}] {k.name} = {value}", ((table, k.name, value),)))
    return out


def _npy(shape: Any, descr: str = "<f8", payload: bytes = b"") -> bytes:
    """An ``.npy`` file of a (possibly impossible) declared ``shape`` and ``payload`` bytes of data."""
    header = f"{{'descr': {descr!r}, 'fortran_order': False, 'shape': {shape!r}, }}"
    header += " " * (117 - len(header)) + "\n"
    return b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header.encode() + payload


def _npz(members: dict[str, bytes]) -> bytes:
    import zipfile

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for name, content in members.items():
            z.writestr(name, content)
    return buf.getvalue()


def _asc(ncols: str, nrows: str, cells: str = "1 2 3 4") -> bytes:
    return f"ncols {ncols}\nnrows {nrows}\nxllcorner 0\nyllcorner 0\ncellsize 0.1\n{cells}\n".encode()


#: Shapes an elevation file's header may declare: negative, zero, huge, overflowing, of another rank.
_SHAPES: tuple[Any, ...] = ((-3, 4), (3, -4), (-1,), (0, 4), (10**10, 10**10), (2**62, 4), (2**40, 2**40), (3, 4, 5))


def terrain_cases() -> list[Case]:
    """The base problem on elevation files whose headers declare impossible grids, and on odd file names."""
    files: list[tuple[str, str, bytes]] = []  # (file name, what its header says, content)
    for shape in _SHAPES:
        for descr in ("<f8", "|u1", "|V0"):
            files.append(("t.npy", f"shape {shape} of {descr}", _npy(shape, descr, b"\0" * 64)))
            member = _npy(shape, descr, b"\0" * 64)
            files.append(("t.npz", f"elevation.npy shape {shape} of {descr}", _npz({"elevation.npy": member})))
    files.append(
        ("t.npz", "resolution.npy shape (-1,)", _npz({"elevation.npy": _npy((60, 80)), "resolution.npy": _npy((-1,))}))
    )
    for n in ("-3", "0", "1e12", "100000000000", "inf", "nan", "3.5", "x"):
        files.append(("t.asc", f"ncols {n}", _asc(n, "2")))
        files.append(("t.asc", f"nrows {n}", _asc("2", n)))
    for header in (b"P5\n-3 3\n255\n", b"P5\n100000000000 100000000000\n255\n", b"P2\n3 3\n65536\n", b"P5\n3 3\n0\n"):
        files.append(("t.pgm", repr(header), header + b"\0" * 9))
    source = ("terrain", "source")
    out = [
        Case("terrain", f"terrain {name}: {what}", ((*source, json.dumps(name)),), (name, content))
        for name, what, content in files
    ]
    for name in ("dem\u0000.npy", "dem.npy\u0000", "\u0000", "dem/../dem.npy", "/dev/null", "/proc/self/mem", "."):
        out.append(Case("terrain", f"terrain source {name!r}", ((*source, json.dumps(name)),)))
    return out


def _json_paths(doc: Any, prefix: tuple[Any, ...] = ()) -> Iterator[tuple[tuple[Any, ...], Any]]:
    yield prefix, doc
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _json_paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc[:3]):  # the first elements stand for the others
            yield from _json_paths(v, (*prefix, i))


def _damages(value: Any) -> list[Any]:
    """Replacements of one JSON value: wrong types, out-of-range numbers, changed lengths."""
    out: list[Any] = [None, "x", {}, [], True, -1, 10**9, 2**64, 1e308, -1e308, "NaN"]
    if isinstance(value, list):
        out += [value[:-1], value + value[-1:], value[::-1], [value], "DEEP"]
    elif isinstance(value, dict):
        out += [{k: v for k, v in list(value.items())[:-1]}]
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        out += [value + 10**6, -value - 1, 0]
    return out


def figure_cases(plan: dict[str, Any]) -> list[Case]:
    """Every JSON value of ``plan`` (first elements of lists) with every damage."""
    out = []
    for path, value in _json_paths(plan):
        if not path:
            continue
        for damage in _damages(value):
            out.append(
                Case("figures", f"plan.json {'/'.join(map(str, path))} = {str(damage)[:40]}", (), (path, damage))
            )
    return out


def damaged(plan: dict[str, Any], path: tuple[Any, ...], damage: Any) -> str:
    """The text of ``plan`` with the value at ``path`` replaced by ``damage`` ("DEEP": a 200000-deep array)."""
    doc = copy.deepcopy(plan)
    node = doc
    for p in path[:-1]:
        node = node[p]
    marker = "__roughnav_fuzz_deep__"
    node[path[-1]] = marker if damage == "DEEP" else damage
    text = json.dumps(doc)
    if damage == "DEEP":
        text = text.replace(json.dumps(marker), "[" * 200_000 + "]" * 200_000)
    return text


def cases(seed: int, plan: dict[str, Any]) -> Iterator[Case]:
    """Every single-key and single-damage case (interleaved, in a seeded order), then random pairs for ever."""
    rng = random.Random(seed)
    singles = key_cases()
    damages = figure_cases(plan)
    terrains = terrain_cases()
    for pool in (singles, damages, terrains):
        rng.shuffle(pool)
    for i in range(max(len(singles), len(damages), len(terrains))):
        for pool in (singles, damages, terrains):
            if i < len(pool):
                yield pool[i]
    while True:
        a, b = rng.sample(singles, 2)
        yield Case("key", a.label + "; " + b.label, a.edits + b.edits)


@contextlib.contextmanager
def _alarm(seconds: float) -> Iterator[None]:
    def ring(signum: int, frame: object) -> None:
        raise Hang

    previous = signal.signal(signal.SIGALRM, ring)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


#: A case still running after this many times the time limit of wall-clock time is a hang (it may be blocked,
#: burning no CPU); the limit itself is on CPU time, which a loaded machine does not stretch.
WALL_FACTOR = 10.0


def run_cli(argv: list[str], limit_s: float) -> tuple[int | str, str, float]:
    """``roughnav argv`` in this process: (exit status or ``"hang"``, stderr, CPU seconds of this process)."""
    from roughnav.cli.app import main

    err = io.StringIO()
    t0 = time.process_time()
    try:
        with (
            _alarm(WALL_FACTOR * limit_s),
            contextlib.redirect_stderr(err),
            contextlib.redirect_stdout(io.StringIO()),
        ):
            rc: int | str = main(argv)
    except Hang:
        rc = "hang"
    return rc, err.getvalue(), time.process_time() - t0


#: Texts of numpy and of the operating system that mean a check is missing when they reach a refusal: the
#: message should name the file, table and key and say what is expected instead.
LIBRARY_TEXTS = (
    "negative dimensions",
    "Maximum allowed size exceeded",
    "array is too big",
    "embedded null byte",
    "cannot reshape",
    "could not broadcast",
    "Unable to allocate",
    "is out of bounds for axis",
)


def judge(rc: int | str, stderr: str, seconds: float, limit_s: float, left: list[str]) -> str | None:
    """The kind of finding of one run, or None when it was handled well."""
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    if rc == "hang" or seconds > limit_s:
        return "hang"
    if rc == 3:
        return "exit 3"
    if "Traceback" in stderr:
        return "traceback"
    if rc not in (0, 1, 2):
        return f"exit {rc}"
    if rc != 0 and len(lines) > 1:
        return "stderr lines"
    if rc == 2 and not lines:  # (check's exit 1 is its summary on stdout)
        return "silent refusal"
    if rc in (1, 2) and any(t in stderr for t in LIBRARY_TEXTS):
        return "library text"
    if left:
        return "file left"
    return None


class Fuzzer:
    """The base problem and its plan in a scratch folder; :meth:`run` runs one case."""

    def __init__(self, root: Path, limit_s: float) -> None:
        self.root = root
        self.limit_s = limit_s
        base = root / "base"
        base.mkdir()
        write_dem(base)
        (base / "problem.toml").write_text(problem_text())
        rc, err, _ = run_cli(["plan", str(base / "problem.toml"), "--out", str(base / "out"), "--no-figures"], 600)
        if rc != 0:
            raise SystemExit(f"fuzz_cli: the base problem does not plan (exit {rc}): {err.strip()}")
        self.plan = json.loads((base / "out" / "plan.json").read_text())
        self.n = 0

    def run(self, case: Case) -> tuple[str | None, str]:
        """Run one case; (finding kind or None, stderr)."""
        self.n += 1
        d = self.root / f"case{self.n}"
        d.mkdir()
        write_dem(d)
        if case.kind in ("key", "terrain"):
            if case.damage:  # a terrain file
                name, content = case.damage
                (d / name).write_bytes(content)
            (d / "problem.toml").write_text(problem_text(case.edits))
            plans = any(t in PLAN_TABLES for t, _, _ in case.edits)
            argv = ["plan", str(d / "problem.toml"), "--out", str(d / "out"), "--no-figures"] if plans else []
            argv = argv or ["check", str(d / "problem.toml")]
            expected = {"dem.npy", "problem.toml", "out", *(case.damage[:1])}
        else:
            (d / "problem.toml").write_text(problem_text())
            out = d / "out"
            out.mkdir()
            path, damage = case.damage
            (out / "plan.json").write_text(damaged(self.plan, path, damage))
            argv = ["figures", str(out)]
            expected = {"dem.npy", "problem.toml", "out"}
        rc, err, seconds = run_cli(argv, self.limit_s)
        left = sorted(p.name for p in d.iterdir() if p.name not in expected)
        if (d / "out").is_dir():
            left += sorted(f"out/{p.name}" for p in (d / "out").iterdir() if p.name.startswith(".") or ".tmp" in p.name)
        if rc == "hang":
            _wait_for_command()
        return judge(rc, err, seconds, self.limit_s, left), err


def _wait_for_command(timeout_s: float = 120.0) -> None:
    """After a hang: wait for the abandoned command thread, or stop (its work would skew every later case)."""
    t_end = time.monotonic() + timeout_s
    for t in threading.enumerate():
        if t.name == "roughnav-command":
            t.join(max(0.0, t_end - time.monotonic()))
            if t.is_alive():
                raise SystemExit("fuzz_cli: a hung case's command is still running; stopping")


def fuzz(
    *, seconds: float | None = None, n_cases: int | None = None, seed: int = 0, limit_s: float = DEFAULT_TIME_LIMIT_S
) -> tuple[int, list[tuple[str, str, str]]]:
    """Run cases until ``seconds`` pass or ``n_cases`` ran: (cases run, findings as (kind, label, stderr))."""
    findings: list[tuple[str, str, str]] = []
    with tempfile.TemporaryDirectory(prefix="roughnav-fuzz-cli-") as tmp:
        fz = Fuzzer(Path(tmp), limit_s)
        t_end = time.monotonic() + seconds if seconds is not None else None
        for case in cases(seed, fz.plan):
            if n_cases is not None and fz.n >= n_cases:
                break
            if t_end is not None and time.monotonic() >= t_end:
                break
            kind, err = fz.run(case)
            if fz.n % 200 == 0:
                print(f"fuzz_cli: {fz.n} cases, {len(findings)} findings", file=sys.stderr, flush=True)
            if kind is not None:
                findings.append((kind, case.label, err.strip()[-400:]))
                print(f"FINDING {kind}: {case.label}: {err.strip()[-300:]}", file=sys.stderr, flush=True)
        return fz.n, findings


def main(argv: list[str] | None = None) -> int:
    """The command line of the fuzzer (see the module docstring)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    p.add_argument("--seconds", type=float, default=None, help="run for this long [s]")
    p.add_argument("--cases", type=int, default=None, help="run this many cases")
    p.add_argument("--seed", type=int, default=0, help="order of the cases")
    p.add_argument(
        "--limit-s", type=float, default=DEFAULT_TIME_LIMIT_S, help="a case using more CPU time is a finding [s]"
    )
    a = p.parse_args(argv)
    if a.seconds is None and a.cases is None:
        a.seconds = 60.0
    n, findings = fuzz(seconds=a.seconds, n_cases=a.cases, seed=a.seed, limit_s=a.limit_s)
    counts = Counter(kind for kind, _, _ in findings)
    by_kind = ", ".join(f"{k}: {v}" for k, v in sorted(counts.items())) or "none"
    print(f"fuzz_cli: {n} cases, {len(findings)} findings ({by_kind})")
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main())
