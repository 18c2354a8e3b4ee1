"""``dsh bench record``: what recording costs the demo, with a run that does not record as the
baseline, in one command.

Wall-clock demo runs of ``--phase`` seconds alternate: not recording, recording, ... (so that
the machine's drift over the benchmark falls on both). The figures: p50 and p99 lateness of
every schema iteration (the trace's ``wall`` field), the process's CPU time over wall time,
and the file's size per simulated minute.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from typing import Any

from dsh.benchmarks._stats import header, quantile, row
from dsh.demo import run_demo
from dsh.record import recorder

# Imported once here, not inside the first recording run's figures.
recorder._jpeg(__import__("numpy").zeros((8, 8, 3), dtype="uint8"))


def _phase(seconds: float, record: str | None) -> tuple[list[float], float, float]:
    """One wall-clock demo run: the iterations' lateness (s), CPU share, simulated time."""
    runtimes: list[Any] = []
    cpu0, wall0 = time.process_time(), time.perf_counter()
    result = run_demo(
        clock="wall",
        limit=seconds,
        out=None,
        record=record,
        on_start=lambda rt, robot: runtimes.append(rt),
    )
    cpu = (time.process_time() - cpu0) / (time.perf_counter() - wall0)
    events = runtimes[0].trace()
    late = [e["wall"]["lateness"] for e in events if e["type"] == "iteration" and "wall" in e]
    return late, cpu, result.simulated


def run(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="dsh bench record", description=__doc__)
    p.add_argument("--phase", type=float, default=10.0, help="seconds per run (default 10)")
    p.add_argument("--cycles", type=int, default=2, help="off/on pairs (default 2)")
    args = p.parse_args(argv)
    late: dict[str, list[float]] = {"off": [], "on": []}
    cpu: dict[str, list[float]] = {"off": [], "on": []}
    size, simulated = 0, 0.0
    with tempfile.TemporaryDirectory(prefix="dsh-bench-record-") as tmp:
        for i in range(args.cycles):
            for phase in ("off", "on"):
                path = os.path.join(tmp, f"run{i}.mcap") if phase == "on" else None
                print(f"  run {2 * i + (phase == 'on') + 1}/{2 * args.cycles}: {phase}", flush=True)
                lateness, share, sim = _phase(args.phase, path)
                late[phase] += lateness
                cpu[phase].append(share)
                if path is not None:
                    size += os.path.getsize(path)
                    simulated += sim
    header("record: the demo's schema iterations, wall clock", "not recording")
    for q in (0.5, 0.99):
        on, off = quantile(late["on"], q) * 1e3, quantile(late["off"], q) * 1e3
        row(f"lateness p{round(q * 100)} (ms)", f"{on:.2f}", f"{off:.2f}", f"{on / off:.2f}x")
    on, off = sum(cpu["on"]) / len(cpu["on"]), sum(cpu["off"]) / len(cpu["off"])
    row("CPU (share of one core)", f"{on:.1%}", f"{off:.1%}", f"{on / off:.2f}x")
    row("file size per simulated minute (MB)", f"{size / 1e6 / (simulated / 60):.2f}")
    return 0
