"""``dsh bench sweep``: runs per second of one sweep with ``--jobs 1``, ``--jobs 2`` and
``--backend ray`` (a local Ray of 2 CPUs), in one run, and Ray's overhead per task.

Rates are steady-state: from the moment each worker has finished its first run (worker start
and imports behind it) to the last result, so that a Ray started once and a process pool
started per sweep are compared on the work, not on their start-up (printed apart); the three
are measured in rounds, in another order each round, and the medians compared. Targets:
Ray within 15% of local processes at the same parallelism, and 2 processes within 80% of
linear scaling (1.6x one). Needs Ray for its rows: pip install 'dsh-robotics[cluster]'.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import statistics
import time
from collections.abc import Iterable
from typing import Any

import dsh
from dsh.benchmarks._stats import Report
from dsh.experiments import runners as backends
from dsh.experiments import study
from dsh.experiments.sweep import RunResult


def _timed(stream: Iterable[tuple[int, RunResult]], workers: int) -> tuple[float, float, int]:
    """(steady runs per second, seconds to the first results, runs) of a stream of results."""
    t0 = time.perf_counter()
    stamps = [time.perf_counter() - t0 for _ in stream]
    warm = min(workers, len(stamps)) - 1  # each worker's first result: start-up behind it
    steady = (len(stamps) - 1 - warm) / max(1e-9, stamps[-1] - stamps[warm])
    return steady, stamps[warm], len(stamps)


def _noop() -> None:
    return None


def _overhead(ray: Any, n: int = 200) -> tuple[float, float]:
    """(round trip of one empty task, one at a time; seconds per empty task, 2 in flight)."""
    task = ray.remote(num_cpus=1)(_noop)
    ray.get([task.remote() for _ in range(4)])  # workers warm
    t0 = time.perf_counter()
    for _ in range(n // 4):
        ray.get(task.remote())
    serial = (time.perf_counter() - t0) / (n // 4)
    t0 = time.perf_counter()
    ray.get([task.remote() for _ in range(n)])
    return serial, (time.perf_counter() - t0) / n


def run(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="dsh bench sweep", description=__doc__)
    p.add_argument("--runs", type=int, default=30, help="runs in each sweep (30)")
    p.add_argument("--boxes", type=int, default=1, help="boxes per route (1)")
    p.add_argument("--rounds", type=int, default=3, help="rounds of the three, the median (3)")
    p.add_argument("--json", action="store_true", help="print one JSON object with every figure")
    args = p.parse_args(argv)
    if args.runs < 3 or args.rounds < 1:
        p.error(
            "--runs must be >= 3 (a rate needs results past each worker's first), --rounds >= 1"
        )
    specs = study.specs([None], args.runs, seed=0, boxes=args.boxes)
    r = Report(f"dsh {dsh.__version__} sweep benchmark: {args.runs} runs", args.json)
    try:
        backends.require("ray")
        has_ray = True
    except backends.BackendUnavailable as e:
        r.note(f"--backend ray: not measured ({e})")
        has_ray = False
    from dsh.experiments.runners.ray_tasks import session

    rates: dict[str, list[float]] = {"jobs1": [], "jobs2": [], "ray": []}
    starts: dict[str, list[float]] = {"jobs1": [], "jobs2": [], "ray": []}
    sweeps = {
        "jobs1": lambda: _timed(backends.results(specs, jobs=1), 1),
        "jobs2": lambda: _timed(backends.results(specs, jobs=2), 2),
        "ray": lambda: _timed(backends.results(specs, backend="ray"), 2),
    }
    order = [k for k in sweeps if has_ray or k != "ray"]
    t0 = time.perf_counter()
    with session(cpus=2) if has_ray else contextlib.nullcontext() as ray:
        ray_start = time.perf_counter() - t0
        for n in range(args.rounds):
            # Each round in another order: the machine's load drifts (it is shared).
            for k in order[n % len(order) :] + order[: n % len(order)]:
                rate, start, _ = sweeps[k]()
                rates[k].append(rate)
                starts[k].append(start)
        serial, flying = _overhead(ray) if has_ray else (math.nan, math.nan)
    one, two = statistics.median(rates["jobs1"]), statistics.median(rates["jobs2"])
    spread = {k: f"{min(v):.2f}-{max(v):.2f}" for k, v in rates.items() if v}
    r.header(f"runs per second (steady, start-up apart; median of {args.rounds})", "baseline")
    r.row("--jobs 1 (this process)", f"{one:.2f}/s", "", spread["jobs1"], {"runs_per_s_jobs1": one})
    r.row(
        "--jobs 2 (2 processes; target >= 1.6x)",
        f"{two:.2f}/s",
        f"{one:.2f}/s",
        f"{two / one:.2f}x",
        figures={"runs_per_s_jobs2": two, "scaling_jobs2": two / one},
    )
    if has_ray:
        theirs = statistics.median(rates["ray"])
        r.row(
            "--backend ray (2 CPUs; target >= 0.85x)",
            f"{theirs:.2f}/s",
            f"{two:.2f}/s",
            f"{theirs / two:.2f}x",
            figures={"runs_per_s_ray": theirs, "ray_vs_jobs2": theirs / two},
        )
        r.note(f"  spread over the rounds: {', '.join(f'{k} {v}' for k, v in spread.items())}")
        per_run = 2 / theirs - 2 / two  # what each run costs more on Ray, at 2 in flight
        r.header("Ray's overhead per task", "per run")
        r.row(
            "empty task, one at a time (round trip)",
            f"{serial * 1e3:.2f} ms",
            f"{2 / two * 1e3:.0f} ms",
            f"{serial * two / 2:.1%}",
            figures={"ray_task_round_trip_ms": serial * 1e3},
        )
        r.row(
            "empty tasks, 200 in flight (each)",
            f"{flying * 1e3:.2f} ms",
            figures={"ray_task_throughput_ms": flying * 1e3},
        )
        r.row(
            "a sweep's run on Ray beyond local (derived)",
            f"{per_run * 1e3:+.0f} ms",
            f"{2 / two * 1e3:.0f} ms",
            f"{per_run * two / 2:+.1%}",
            figures={"ray_extra_per_run_ms": per_run * 1e3},
        )
    r.header("start-up (s, median)", "")
    rows = [
        ("--jobs 1: first result", "jobs1", "start_jobs1_s"),
        ("--jobs 2: pool spawned, first results", "jobs2", "start_jobs2_s"),
        ("--backend ray: first results", "ray", "start_ray_s"),
    ]
    for label, k, key in rows:
        if starts[k]:
            seconds = statistics.median(starts[k])
            r.row(label, f"{seconds:.2f}", figures={key: seconds})
    if has_ray:
        r.row(
            "--backend ray: ray.init (local, 2 CPUs)",
            f"{ray_start:.2f}",
            figures={"start_ray_init_s": ray_start},
        )
    r.finish()
    return 0
