"""``dsh bench camera``: the camera server's pace under greedy clients, measured in Rust
(``dsh._core.bench_camera``).

One greedy client, then four, each asking for the next 320x240 colour frame (``1017 0``) the
moment the last has landed, as JDE's clients do, on the simulated robot's camera (``dsh
serve``'s); first at the camera's rate, then unpaced (rate 0, every request answered at once
with a frame of its own: the server before pacing) as the baseline. Figures: the server's CPU
share (the CPU time of its threads over wall time; 100% = one core, the clients' threads left
out), frames per second per client, frames a client missed (gaps in the frame tags every
client shares), frames rendered per second.

Targets from the issue: one greedy client under 10% of a core at 30 Hz, four under 15%, each
getting every frame.
"""

from __future__ import annotations

import argparse

from dsh import _core
from dsh.benchmarks._stats import header, row

TARGETS = {1: 0.10, 4: 0.15}


def _mean(values: list[float]) -> float:
    return sum(values) / len(values) if values else 0.0


def run(argv: list[str]) -> int:
    """Parses ``argv`` (``[--rate 30] [--budget 3] [--source sim|pattern]``), runs the
    benchmark and prints its figures."""
    p = argparse.ArgumentParser(prog="dsh bench camera", description=__doc__)
    p.add_argument("--rate", type=float, default=30.0, help="camera frames per second (30)")
    p.add_argument("--budget", type=float, default=3.0, help="seconds per run (3)")
    p.add_argument(
        "--source", choices=("sim", "pattern"), default="sim", help="frames (sim camera)"
    )
    args = p.parse_args(argv)
    try:
        runs = _core.bench_camera(
            source=args.source, rate=args.rate, clients=[1, 4], budget=args.budget
        )
    except (OSError, ValueError) as e:
        print(f"dsh bench camera: {e}")
        return 1
    for paced, unpaced in zip(runs[::2], runs[1::2], strict=True):
        n = paced["clients"]
        header(
            f"oculo, {n} greedy client{'s' if n > 1 else ''}, {args.source} camera",
            "unpaced (rate 0)",
        )
        cpu, base = paced["server_cpu"], unpaced["server_cpu"]
        ratio = f"{cpu / base:.3f}" if base > 0 else ""
        row(
            f"server CPU (one core = 100%), {paced['rate']:g} Hz",
            f"{cpu:.1%}",
            f"{base:.1%}",
            ratio,
        )
        fps, base_fps = _mean(paced["fps"]), _mean(unpaced["fps"])
        row("frames/s per client (mean)", f"{fps:.1f}", f"{base_fps:.0f}")
        row(
            "frames/s per client (slowest)",
            f"{min(paced['fps']):.1f}",
            f"{min(unpaced['fps']):.0f}",
        )
        row("frames missed per client (most)", f"{max(paced['missed'])}")
        row(
            "frames rendered/s",
            f"{paced['rendered_per_s']:.1f}",
            f"{unpaced['rendered_per_s']:.0f}",
        )
        row(
            "MB/s written",
            f"{paced['bytes_per_s'] / 1e6:.1f}",
            f"{unpaced['bytes_per_s'] / 1e6:.0f}",
        )
        if args.rate == 30 and n in TARGETS:
            row("target CPU at 30 Hz, every frame", f"< {TARGETS[n]:.0%}")
    return 0
