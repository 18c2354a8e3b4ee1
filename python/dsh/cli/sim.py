"""``dsh sim``: run the simulator in real time and serve each robot over the Pioneer protocol.

Robot n listens on TCP ``--port`` + n (8101 by default, as MobileSim) on ``--bind``
(127.0.0.1 unless told otherwise). Robot 0 starts at the map's RobotHome, the others on the
nearest free spots around it. ARIA, RosAria and Player's p2os driver connect to it as they
connect to MobileSim (ARIA's ArSimUtil reads the true pose with SIM_STAT); the addresses are
printed once the port is listening.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

MODELS = ("p2dx", "p3dx", "p3at")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "sim",
        help="run the simulator with its Pioneer port (P2OS over TCP, robot n on port+n)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--map", type=Path, help="ARIA .map file (default: the built-in office)")
    p.add_argument(
        "--robots",
        type=int,
        default=1,
        help="number of robots (default 1), on free spots around the map's RobotHome",
    )
    p.add_argument(
        "--port", type=int, default=8101, help="TCP port of robot 0 (default 8101; 0: free ports)"
    )
    p.add_argument("--bind", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    p.add_argument("--model", choices=MODELS, default="p2dx", help="robot model (default p2dx)")
    p.add_argument("--seed", type=int, default=0, help="seed of sensor noise and odometry error")
    p.add_argument("--verbose", action="store_true", help="log clients coming and going")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from dsh._core import PioneerPort

    if args.robots < 1:
        print("dsh sim: --robots must be at least 1", file=sys.stderr)
        return 2
    if not 0 <= args.port <= 65535:
        print("dsh sim: --port must be 0..65535", file=sys.stderr)
        return 2
    try:
        port = PioneerPort(
            map=args.map,
            robots=args.robots,
            port=args.port,
            bind=args.bind,
            model=args.model,
            seed=max(args.seed, 0),
            verbose=args.verbose,
        )
    except (OSError, ValueError) as e:
        print(f"dsh sim: {e}", file=sys.stderr)
        return 1
    with port:
        for n, (host, number) in enumerate(port.addresses):
            print(f"robot {n} ({args.model}): {host}:{number}", flush=True)
        print("serving; Ctrl-C to stop", flush=True)
        port.wait()
    return 0
