"""``dsh sweep``: many seeded navigation runs, headless under the virtual clock, over maps,
random start/goal pairs and boxes the planner does not know; judged by the TRUE pose.

Prints success rate, contacts, time to goal and replans per map, and a last line
``sweep: R/N reached, C contacts``; exits 0 only when every run reached its goal with no
contact.
"""

from __future__ import annotations

import argparse
import csv
import math
import statistics
import sys
import time
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

from dsh.sweep import RunResult, RunSpec, map_label, run

CSV_FIELDS = (
    "map",
    "start_x",
    "start_y",
    "goal_x",
    "goal_y",
    "result",
    "error_m",
    "contacts",
    "sim_time_s",
    "replans",
    "arbitrations",
    "boxes",
)


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "sweep",
        help="many seeded navigation runs, judged by the true pose",
        description=__doc__.replace("``", "").split(": ", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--map",
        action="append",
        metavar="FILE",
        help="an ARIA .map file; repeat for several (default: the built-in office)",
    )
    p.add_argument("--runs", type=int, default=10, help="start/goal pairs per map (10)")
    p.add_argument(
        "--boxes", type=int, default=0, help="boxes of 0.5 m dropped on each planned route (0)"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the draws and the worlds (0)")
    p.add_argument("--jobs", type=int, default=1, help="local processes (1)")
    p.add_argument("--limit", type=float, default=600.0, help="simulated seconds per run (600)")
    p.add_argument("--csv", metavar="FILE", help="write one row per run to FILE")
    p.set_defaults(func=_run)


def _specs(args: argparse.Namespace) -> list[RunSpec]:
    maps: list[str | None] = list(args.map) if args.map else [None]
    for m in maps:
        if m is not None and not Path(m).is_file():
            raise SystemExit(f"dsh sweep: no map file {m!r}")
    return [
        RunSpec(m, i, args.seed, args.boxes, args.limit) for m in maps for i in range(args.runs)
    ]


def _results(specs: list[RunSpec], jobs: int) -> Iterator[RunResult]:
    if jobs <= 1:
        yield from map(run, specs)
        return
    # Fresh interpreters: a runtime's threads do not survive a fork.
    with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as pool:
        yield from pool.map(run, specs)


def _progress(done: int, total: int, reached: int, started: float) -> None:
    width = 30
    filled = width * done // max(1, total)
    rate = done / max(1e-9, time.monotonic() - started)
    left = (total - done) / rate if rate > 0 else math.inf
    eta = f"{left:4.0f} s left" if math.isfinite(left) else ""
    bar = "#" * filled + "." * (width - filled)
    line = f"[{bar}] {done}/{total} runs, {reached} reached {eta}"
    if sys.stderr.isatty():
        print(f"\r{line}", end="\n" if done == total else "", file=sys.stderr, flush=True)
    elif done == total or done * 10 // total != (done - 1) * 10 // total:
        print(line, file=sys.stderr)  # a log file gets a line every tenth, not a redraw


def _row(r: RunResult) -> list[object]:
    boxes = " ".join(f"{x:.2f},{y:.2f}" for x, y in r.boxes)
    return [
        r.map,
        *r.start,
        *r.goal,
        r.result,
        f"{r.error:.3f}",
        r.contacts,
        f"{r.sim_time:.1f}",
        r.replans,
        r.arbitrations,
        boxes,
    ]


def _summary(results: list[RunResult]) -> None:
    print(f"{'map':28s} {'reached':>9s} {'contacts':>8s} {'time (s)':>9s} {'replans':>8s}")
    for label in dict.fromkeys(r.map for r in results):
        rs = [r for r in results if r.map == label]
        ok = [r for r in rs if r.ok]
        times = [r.sim_time for r in ok]
        median = f"{statistics.median(times):9.1f}" if times else f"{'-':>9s}"
        print(
            f"{label:28s} {len(ok):4d}/{len(rs):<4d} {sum(r.contacts for r in rs):8d} "
            f"{median} {sum(r.replans for r in rs):8d}"
        )
    failures = [r for r in results if not r.ok]
    for r in failures[:20]:
        print(f"  {r.map}: {r.start} -> {r.goal}: {r.result}, {r.error:.2f} m off")
    if len(failures) > 20:
        print(f"  ... and {len(failures) - 20} more")


def _run(args: argparse.Namespace) -> int:
    if args.runs < 1 or args.jobs < 1 or args.boxes < 0 or not args.limit > 0:
        print("dsh sweep: --runs and --jobs must be >= 1, --boxes >= 0, --limit > 0")
        return 2
    specs = _specs(args)
    labels = ", ".join(dict.fromkeys(map_label(s.map) for s in specs))
    print(f"sweep: {len(specs)} runs over {labels}, {args.boxes} boxes per route, seed {args.seed}")
    results: list[RunResult] = []
    started = time.monotonic()
    out = open(args.csv, "w", newline="") if args.csv else None  # noqa: SIM115
    try:
        writer = csv.writer(out) if out else None
        if writer:
            writer.writerow(CSV_FIELDS)
        for r in _results(specs, args.jobs):
            results.append(r)
            if writer and out:
                writer.writerow(_row(r))
                out.flush()  # a long sweep cut short keeps its rows
            _progress(len(results), len(specs), sum(x.ok for x in results), started)
    finally:
        if out:
            out.close()
    _summary(results)
    reached = sum(r.ok for r in results)
    contacts = sum(r.contacts for r in results)
    print(f"sweep: {reached}/{len(results)} reached, {contacts} contacts")
    return 0 if reached == len(results) and contacts == 0 else 1
