"""``dsh demo``: the main job, a robot driving to a goal with navigate over gotopoint.

With the viewer (the default) the run is paced for a human under the virtual clock, and when a
goal ends the viewer stays up: set another goal there, or Ctrl-C to quit. ``--headless`` runs
as fast as it can and exits with the summary.
"""

from __future__ import annotations

import argparse
from typing import Any

from dsh.cli._options import add_robot_options, map_file, seconds, seed, whole
from dsh.cli.view import add_view_options, open_view
from dsh.experiments.demo import DEFAULT_GOAL, DemoResult, run_demo
from dsh.record import add_record_arguments


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "demo",
        help="drive a simulated robot to a goal with navigate over gotopoint",
        description="Drive a simulated Pioneer from its home to a goal: navigate plans the "
        "route, gotopoint (stop, followwall, advance) makes the detours.",
    )
    p.add_argument(
        "--map",
        metavar="FILE",
        type=map_file,
        help="an ARIA .map file (default: the built-in office)",
    )
    p.add_argument(
        "--goal",
        default=DEFAULT_GOAL,
        help=f"a goal's Cairn name, or X,Y in metres (default: {DEFAULT_GOAL!r})",
    )
    p.add_argument(
        "--headless", action="store_true", help="no viewer: exit when the run ends, with a summary"
    )
    p.add_argument(
        "--clock",
        choices=["virtual", "wall"],
        default="virtual",
        help="virtual: as fast as possible (default); wall: real time",
    )
    p.add_argument("--seed", type=seed, default=0, help="seed of the world and the runtime (0)")
    p.add_argument(
        "--limit", type=seconds, default=300.0, help="simulated seconds to give up after (300)"
    )
    p.add_argument(
        "--unmapped",
        type=whole(0),
        metavar="N",
        help="crates dropped on the route that the planner's map does not know "
        "(default: 1 in the built-in office, 0 on a map file); a passer-by robot also "
        "crosses the route there",
    )
    p.add_argument("--trace", metavar="FILE", help="write the trace as JSON Lines")
    add_record_arguments(p, help="record the run into an MCAP file (see dsh replay)")
    add_robot_options(p)
    add_view_options(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    options: dict[str, Any] = {}
    views: list[Any] = []
    if not args.headless:

        def attach(rt: Any, robot: Any) -> None:
            views.append(open_view(rt, robot, args, world=args.map))

        def again(result: DemoResult) -> bool:
            print(result.summary())
            print("set a new goal in the viewer, or Ctrl-C to quit", flush=True)
            return views[0].wait_for_goal()

        options = dict(on_start=attach, pace=lambda: views[0].until(), again=again)
    try:
        result = run_demo(
            map=args.map,
            goal=args.goal,
            clock=args.clock,
            seed=args.seed,
            limit=args.limit,
            trace=args.trace,
            record=args.record,
            record_profile=args.record_profile,
            localize=args.localize,
            odometry=args.odometry,
            sonar=args.sonar,
            unmapped=args.unmapped,
            **options,
        )
    except (KeyError, ValueError, OSError) as e:
        print(f"dsh demo: {e}")
        return 2
    finally:
        for view in views:
            view.close()
    print(result.summary())
    if args.record:
        print(f"recorded: {args.record}")
    return 0 if result.reached else 1
