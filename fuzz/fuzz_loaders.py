"""Fuzz the problem loader and the elevation-file readers.

Targets: :meth:`roughnav.Problem.load` (TOML bytes; the problem's directory
holds a valid ``dem.npy`` and ``dem.asc`` to refer to) and
:meth:`roughnav.Terrain.load` for every raster format (``.npy``, ``.npz``,
``.asc``, ``.tif``, ``.png``, ``.pgm``). The first byte of an input selects
the target (``TARGETS[b % len(TARGETS)]``), the rest is the file content.

The contract: a clean result (a checked :class:`Terrain` or
:class:`Problem`) or a :class:`ValueError` (:class:`ProblemError`). Every
other exception is a finding: the input is saved as
``fuzz/crashes/<target>-<sha1>.bin`` (one per distinct exception type and
place) and the run continues; ``tests/test_fuzz_regressions.py`` loads every
saved input. A result that breaks the Terrain invariants is a finding too.

Usage::

    python fuzz/fuzz_loaders.py --seconds 600            # atheris (libFuzzer) when installed
    python fuzz/fuzz_loaders.py --seconds 60 --engine random   # seeded byte mutations, no atheris
    python fuzz/fuzz_loaders.py --make-corpus            # (re)write the seed inputs in fuzz/corpus/

It prints the number of executions and of findings at the end and exits 1
when there are findings.
"""

from __future__ import annotations

import argparse
import atexit
import hashlib
import os
import random
import sys
import tempfile
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent
CORPUS = HERE / "corpus"
CRASHES = HERE / "crashes"
TARGETS = ("problem", ".npy", ".npz", ".asc", ".tif", ".png", ".pgm")
RESOLUTION_NEEDED = {".npy", ".png", ".pgm"}

import inspect
import logging
import types

try:
    import atheris
except ImportError:  # pragma: no cover - the random engine needs no atheris
    atheris = None

import tomllib._parser

import numpy as np

import roughnav.io.problem
import roughnav.terrain.rasters

logging.getLogger("tifffile").setLevel(logging.CRITICAL)  # tifffile logs every malformed tag


def _instrument() -> int:
    """Coverage instrumentation of the loaders' plain Python functions (numba kernels left alone)."""
    n = 0
    for mod in (roughnav.io.problem, roughnav.terrain.rasters, tomllib._parser):
        for obj in list(vars(mod).values()):
            funcs = [obj] if isinstance(obj, types.FunctionType) else []
            if inspect.isclass(obj) and obj.__module__ == mod.__name__:
                funcs = [f for f in vars(obj).values() if isinstance(f, types.FunctionType)]
            for f in funcs:
                if f.__module__ == mod.__name__:
                    atheris.instrument_func(f)
                    n += 1
    return n


from roughnav import Terrain
from roughnav.io.problem import Problem

_WORK = Path(tempfile.mkdtemp(prefix="roughnav-fuzz-"))
_STATS = {"executions": 0, "findings": 0, "clean": 0, "refused": 0}
_SEEN: set[str] = set()


def _setup_workdir() -> None:
    z = np.linspace(0.0, 0.5, 30 * 40).reshape(30, 40)
    np.save(_WORK / "dem.npy", z, allow_pickle=False)
    from roughnav.terrain.rasters import write_asc

    write_asc(Terrain(z, 0.1), _WORK / "dem.asc")


def check_terrain(t: Terrain) -> None:
    """The invariants every loaded Terrain keeps (AssertionError otherwise)."""
    z = t.elevation
    assert z.ndim == 2 and z.shape[0] >= 2 and z.shape[1] >= 2 and z.dtype == np.float64
    assert not np.isinf(z).any()
    assert np.isfinite(t.resolution) and t.resolution > 0
    assert all(np.isfinite(v) for v in t.origin)
    assert t.known.any()


def run_one(target: str, content: bytes, workdir: Path | None = None) -> object:
    """Load ``content`` as ``target``; return the result or raise what the loader raised."""
    d = _WORK if workdir is None else workdir
    if target == "problem":
        f = d / "problem.toml"
        f.write_bytes(content)
        p = Problem.load(f)
        check_terrain(p.terrain)
        assert p.terrain.contains(p.q_start[0], p.q_start[1]) and p.terrain.contains(p.q_goal[0], p.q_goal[1])
        return p
    f = d / f"input{target}"
    f.write_bytes(content)
    t = Terrain.load(f, resolution=0.1 if target in RESOLUTION_NEEDED else None)
    check_terrain(t)
    return t


def split(data: bytes) -> tuple[str, bytes]:
    if not data:
        return TARGETS[0], b""
    return TARGETS[data[0] % len(TARGETS)], data[1:]


def _signature(exc: BaseException) -> str:
    tb = traceback.extract_tb(exc.__traceback__)
    last = tb[-1] if tb else None
    where = f"{Path(last.filename).name}:{last.lineno}" if last else "?"
    return f"{type(exc).__name__}@{where}"


_DEADLINE = [float("inf")]  # atheris: libFuzzer exits without running atexit handlers, so we stop ourselves


def one_input(data: bytes) -> None:
    if time.monotonic() > _DEADLINE[0]:
        _summary()
        os._exit(1 if _STATS["findings"] else 0)
    target, content = split(data)
    _STATS["executions"] += 1
    try:
        run_one(target, content)
        _STATS["clean"] += 1
    except ValueError:
        _STATS["refused"] += 1
    except Exception as exc:
        sig = f"{target}:{_signature(exc)}"
        if sig not in _SEEN:
            _SEEN.add(sig)
            _STATS["findings"] += 1
            CRASHES.mkdir(exist_ok=True)
            name = f"{target.strip('.')}-{hashlib.sha1(data).hexdigest()[:12]}.bin"
            (CRASHES / name).write_bytes(data)
            print(
                f"\nFINDING {sig}: {type(exc).__name__}: {str(exc)[:200]} -> fuzz/crashes/{name}",
                file=sys.stderr,
                flush=True,
            )


def _summary() -> None:
    print(
        f"\n\nroughnav fuzz: {_STATS['executions']} executions, {_STATS['clean']} loaded, "
        f"{_STATS['refused']} refused with ValueError, {_STATS['findings']} findings\n",
        file=sys.stderr,
        flush=True,
    )


# ---------------------------------------------------------------------- seed corpus


def make_corpus() -> list[Path]:
    """Write one valid seed per target into fuzz/corpus/ (the selector byte first)."""
    from roughnav.terrain.rasters import write_asc, write_geotiff, write_npy, write_npz, write_pgm, write_png_heightmap

    CORPUS.mkdir(exist_ok=True)
    z = np.linspace(0.0, 0.3, 6 * 5).reshape(6, 5)
    z[2, 3] = np.nan
    t = Terrain(z, 0.25, (1.0, 2.0), "EPSG:32631")
    full = Terrain(np.nan_to_num(z), 0.25)
    tmp = Path(tempfile.mkdtemp())
    writers = {
        ".npy": lambda p: write_npy(t, p),
        ".npz": lambda p: write_npz(t, p),
        ".asc": lambda p: write_asc(t, p),
        ".tif": lambda p: write_geotiff(t, p),
        ".png": lambda p: write_png_heightmap(t, p, z_scale=0.01),
        ".pgm": lambda p: write_pgm(full, p, z_scale=0.01, bit_depth=8),
    }
    out = []
    for target, write in writers.items():
        p = tmp / f"seed{target}"
        write(p)
        f = CORPUS / f"seed-{target.strip('.')}"
        f.write_bytes(bytes([TARGETS.index(target)]) + p.read_bytes())
        out.append(f)
    write_pgm(full, tmp / "a.pgm", z_scale=0.01, bit_depth=16, ascii=True)
    (CORPUS / "seed-pgm-p2").write_bytes(bytes([TARGETS.index(".pgm")]) + (tmp / "a.pgm").read_bytes())
    write_asc(t, tmp / "c.asc", corner=True)
    (CORPUS / "seed-asc-corner").write_bytes(bytes([TARGETS.index(".asc")]) + (tmp / "c.asc").read_bytes())
    for name, text in PROBLEM_SEEDS.items():
        f = CORPUS / f"seed-problem-{name}"
        f.write_bytes(bytes([0]) + text.encode())
        out.append(f)
    return out


PROBLEM_SEEDS = {
    "full": """name = "fuzz"
description = "seed"
[terrain]
source = "dem.npy"
resolution_m = 0.1
origin_m = [0.0, 0.0]
z_scale = 1.0
crop_m = [0.0, 3.9, 0.0, 2.9]
[[landmarks]]
name = "mast"
x_m = 2.0
y_m = 1.5
height_m = 0.8
[[landmarks]]
name = "rock"
x_m = 3.0
y_m = 2.0
z_m = 1.0
[sensor]
d_max_m = 4.0
d_min_m = 0.5
[cost]
slope_max_deg = 25.0
r_cd_m = 0.3
[uncertainty]
k_m_per_m = 0.05
max_m = 1.0
goal_max_m = 0.6
floor_m = 0.1
[lattice]
spot_turn_angle_deg = 30.0
heading_bins = 36
curvatures_per_m = [0.0, 0.5, -0.5]
[robot]
track_m = 0.8
[start]
x_m = 0.5
y_m = 0.5
theta_deg = 0.0
[goal]
x_m = 3.5
y_m = 2.5
theta_deg = 90.0
[planner]
mode = "exact"
max_labels = 100000
""",
    "asc": """[terrain]
source = "dem.asc"
resample_m = 0.2
[start]
x_m = 0.5
y_m = 0.5
[goal]
x_m = 3.0
y_m = 2.0
""",
}


# ---------------------------------------------------------------------- engines


def _seeds() -> list[bytes]:
    files = sorted(p for p in CORPUS.iterdir() if p.is_file()) if CORPUS.exists() else []
    if not files:
        files = make_corpus()
    return [p.read_bytes() for p in files]


def _mutate(rng: random.Random, data: bytes, pool: list[bytes]) -> bytes:
    b = bytearray(data)
    for _ in range(rng.randint(1, 8)):
        op = rng.randrange(8)
        n = len(b)
        if op == 0 and n:  # flip bits
            i = rng.randrange(n)
            b[i] ^= 1 << rng.randrange(8)
        elif op == 1 and n:  # random byte
            b[rng.randrange(n)] = rng.randrange(256)
        elif op == 2:  # insert bytes
            i = rng.randrange(n + 1)
            b[i:i] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 8)))
        elif op == 3 and n > 1:  # delete a range
            i = rng.randrange(n)
            del b[i : i + rng.randint(1, max(1, n // 8))]
        elif op == 4 and n > 1:  # truncate
            del b[rng.randrange(1, n) :]
        elif op == 5 and n:  # interesting values
            i = rng.randrange(n)
            v = rng.choice(
                [
                    b"\x00",
                    b"\xff",
                    b"\x7f",
                    b"\x80",
                    b"\xff\xff\xff\xff",
                    b"\x00\x00\x00\x00",
                    b"-1",
                    b"0",
                    b"nan",
                    b"inf",
                    b"1e308",
                    b"-0",
                    b"99999999999",
                ]
            )
            b[i : i + len(v)] = v
        elif op == 6 and n > 2:  # duplicate a chunk
            i = rng.randrange(n)
            j = min(n, i + rng.randint(1, 64))
            k = rng.randrange(n)
            b[k:k] = b[i:j]
        elif op == 7 and pool:  # splice with another seed
            other = rng.choice(pool)
            if len(other) > 1:
                i = rng.randrange(1, len(other))
                b = b[: rng.randrange(n + 1)] + bytearray(other[i:])
    return bytes(b)


def run_random(seconds: float, seed: int) -> None:
    """Seeded byte mutations of the seed corpus for ``seconds`` of wall time."""
    rng = random.Random(seed)
    pool = _seeds()
    queue = list(pool)
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        data = _mutate(rng, rng.choice(queue), pool)
        one_input(data)
        if rng.random() < 0.05 and len(queue) < 2000:
            queue.append(data)  # keep some mutants as parents (no coverage feedback in this engine)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="wall-time budget (default 60)")
    ap.add_argument("--engine", choices=("atheris", "random"), default="atheris" if atheris else "random")
    ap.add_argument("--seed", type=int, default=0, help="seed of the random engine")
    ap.add_argument("--make-corpus", action="store_true", help="write the seed inputs and exit")
    args, rest = ap.parse_known_args(argv)
    if args.make_corpus:
        print("\n".join(str(p) for p in make_corpus()))
        return 0
    _setup_workdir()
    atexit.register(_summary)
    if args.engine == "atheris":
        if atheris is None:
            print("atheris is not installed; use --engine random", file=sys.stderr)
            return 2
        _instrument()
        _seeds()  # make sure the corpus exists
        work_corpus = Path(tempfile.mkdtemp(prefix="roughnav-fuzz-corpus-"))
        CRASHES.mkdir(exist_ok=True)
        # libFuzzer writes its own findings (oom-*, timeout-*, crash-*) into fuzz/crashes/ too
        _DEADLINE[0] = time.monotonic() + args.seconds
        fuzz_args = [
            sys.argv[0],
            f"-max_total_time={int(args.seconds) + 30}",
            "-timeout=20",
            "-rss_limit_mb=4096",
            f"-seed={args.seed or 1}",
            "-print_final_stats=1",
            "-max_len=16384",
            f"-artifact_prefix={CRASHES}/",
            *rest,
            str(work_corpus),
            str(CORPUS),
        ]
        atheris.Setup(fuzz_args, one_input)
        atheris.Fuzz()  # exits the process at the end of the budget (the summary runs at exit)
        return 0
    run_random(args.seconds, args.seed)
    return 1 if _STATS["findings"] else 0


if __name__ == "__main__":
    sys.exit(main())
