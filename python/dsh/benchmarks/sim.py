"""``dsh bench sim``: sonar rays/s, laser scans/s, robot-steps/s as a real-time factor, camera
frames/s, each beside a baseline measured in the same run (in Rust): a brute-force loop over
every segment and robot, and for the laser its 181 rays cast one by one."""

from __future__ import annotations

import argparse

from dsh import _core


def _ints(text: str) -> tuple[int, ...]:
    return tuple(int(t) for t in text.split(",") if t.strip())


def _floats(text: str) -> tuple[float, ...]:
    return tuple(float(t) for t in text.split(",") if t.strip())


def run(argv: list[str]) -> int:
    """Parses ``argv`` (``[MAP] [--budget S] [--robots 1,100,1000] [--dt 0.01,0.1]``), runs the
    benchmark and prints its figures; returns the exit status."""
    p = argparse.ArgumentParser(prog="dsh bench sim", description=__doc__)
    p.add_argument("map", nargs="?", help="an extra ARIA .map file for the ray and camera figures")
    p.add_argument("--budget", type=float, default=1.0, help="seconds per measurement (default 1)")
    p.add_argument(
        "--robots", type=_ints, default=(1, 100, 1000), help="robot counts (default 1,100,1000)"
    )
    p.add_argument(
        "--dt", type=_floats, default=(0.01, 0.1), help="step lengths in s (default 0.01,0.1)"
    )
    args = p.parse_args(argv)
    try:
        report = _core.sim_bench(
            args.map, budget=args.budget, robot_counts=args.robots, step_lengths=args.dt
        )
    except (OSError, ValueError) as e:
        print(f"dsh bench sim: {e}")
        return 1
    print(report["text"], end="")
    return 0
