"""``dsh bench record``: what recording costs the demo, with a run that does not record as the
baseline, in one command.

Wall-clock demo runs of ``--phase`` seconds alternate: not recording, recording, ... (so that
the machine's drift over the benchmark falls on both). The figures: p50 and p99 lateness of
every schema iteration (the trace's ``wall`` field); the process's CPU time over wall time
from the start of the run (the world and the planner's map are built before it, and are the
same either way), the median of the phases; and the file's size per simulated minute. The
recorder's defaults are measured (readings and laser scans at 10 Hz, the hierarchy at 2.5 Hz,
a camera frame every 5 s) unless ``--laser-rate``, ``--hierarchy-rate`` or ``--camera-rate``
say otherwise.

Target from issue 12: under 5% more CPU than not recording, and no change in p99 lateness.
On a machine that others share, run it with nothing else busy: the CPU share of one demo run
moves by several percent from run to run, which is why the phases alternate.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from typing import Any

from dsh.benchmarks._stats import header, quantile, row
from dsh.experiments.demo import run_demo

TARGET_CPU_RATIO = 1.05


def _phase(
    seconds: float, record: str | None, rates: dict[str, Any]
) -> tuple[list[float], float, float, float]:
    """One wall-clock demo run: the iterations' lateness (s), CPU share, the recorder's own
    work as a share of the run's time (0 when not recording), simulated time."""
    runtimes: list[Any] = []
    recorders: list[Any] = []
    start: list[float] = []

    def started(rt: Any, robot: Any) -> None:
        runtimes.append(rt)
        if record is not None:
            recorders.append(rt.record(record, robot, **rates))
        start.extend((time.process_time(), time.perf_counter()))

    result = run_demo(clock="wall", limit=seconds, out=None, on_start=started)
    wall = time.perf_counter() - start[1]
    cpu = (time.process_time() - start[0]) / wall
    events = runtimes[0].trace()
    late = [e["wall"]["lateness"] for e in events if e["type"] == "iteration" and "wall" in e]
    busy = recorders[0].busy / wall if recorders else 0.0
    return late, cpu, busy, result.simulated


def run(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="dsh bench record", description=__doc__)
    p.add_argument("--phase", type=float, default=15.0, help="seconds per run (default 15)")
    p.add_argument("--cycles", type=int, default=4, help="off/on pairs (default 4)")
    p.add_argument("--laser-rate", type=float, help="laser scans recorded per second (default 10)")
    p.add_argument("--hierarchy-rate", type=float, help="hierarchy snapshots per second (2.5)")
    p.add_argument("--camera-rate", type=float, help="camera frames per second (0.2)")
    args = p.parse_args(argv)
    # The recorder's own defaults unless given.
    rates = {
        name: value
        for name, value in (
            ("laser_rate", args.laser_rate),
            ("hierarchy_rate", args.hierarchy_rate),
            ("camera_rate", args.camera_rate),
        )
        if value is not None
    }
    late: dict[str, list[float]] = {"off": [], "on": []}
    cpu: dict[str, list[float]] = {"off": [], "on": []}
    busy: list[float] = []
    size, simulated = 0, 0.0
    with tempfile.TemporaryDirectory(prefix="dsh-bench-record-") as tmp:
        for i in range(args.cycles):
            for phase in ("off", "on"):
                path = os.path.join(tmp, f"run{i}.mcap") if phase == "on" else None
                lateness, share, work, sim = _phase(args.phase, path, rates)
                print(
                    f"  run {2 * i + (phase == 'on') + 1}/{2 * args.cycles}: {phase:3s}"
                    f" CPU {share:.2%}" + (f", the recorder's own work {work:.3%}" if path else ""),
                    flush=True,
                )
                if path is not None:
                    busy.append(work)
                late[phase] += lateness
                cpu[phase].append(share)
                if path is not None:
                    size += os.path.getsize(path)
                    simulated += sim
    header("record: the demo's schema iterations, wall clock", "not recording")
    for q in (0.5, 0.99):
        on, off = quantile(late["on"], q) * 1e3, quantile(late["off"], q) * 1e3
        row(f"lateness p{round(q * 100)} (ms)", f"{on:.2f}", f"{off:.2f}", f"{on / off:.2f}x")
    on, off = statistics.median(cpu["on"]), statistics.median(cpu["off"])
    row("CPU (share of one core, median)", f"{on:.2%}", f"{off:.2%}", f"{on / off:.3f}x")
    work = statistics.median(busy)
    row("the recorder's own work (share of one core)", f"{work:.3%}", "", f"+{work / off:.1%}")
    row("file size per simulated minute (MB)", f"{size / 1e6 / (simulated / 60):.2f}")
    ratios = (("the process's CPU", on / off), ("the recorder's own work", 1 + work / off))
    for what, ratio in ratios:
        verdict = "met" if ratio < TARGET_CPU_RATIO else "not met"
        print(f"target under {TARGET_CPU_RATIO - 1:.0%} more CPU, by {what}: {verdict}")
    return 0
