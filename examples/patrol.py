"""patrol: a finite-state-machine motor schema (paper, section 3.1) touring named goals
through navigate, over gotopoint.

    python examples/patrol.py --goals "Kitchen,Printer,Lab bench"
    python examples/patrol.py --robot ros2 --map ROOMS.map --start 1,1,0 --goals "7,1,1,3"

On a robot other than the simulator, ``--map`` is the map it is in and ``--start`` where it
stands on it (as for examples/navigate.py).
"""

from __future__ import annotations

import argparse
from typing import Literal

import dsh
from dsh.behaviors import GridPlanner, Patrol, patrol_schemas
from dsh.experiments.demo import parse_goal
from dsh.record import add_record_arguments
from dsh.robot import add_robot_arguments, robot_from_arguments


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_robot_arguments(p)
    p.add_argument(
        "--goals", default="Kitchen,Printer,Lab bench", help="Cairn names or X,Y, comma-separated"
    )
    p.add_argument("--loops", type=int, default=1, help="tours (1; 0 forever)")
    p.add_argument("--clock", choices=["virtual", "wall"], help="default: virtual on sim")
    p.add_argument("--duration", type=float, default=900.0)
    add_record_arguments(p)
    args = p.parse_args(argv)
    robot, world = robot_from_arguments(p, args)
    names = [g.strip() for g in args.goals.split(",") if g.strip()]
    # "X,Y" goals would be split by the comma too: accept names here, or pairs of numbers.
    goals = []
    while names:
        name = names.pop(0)
        try:
            x = float(name)
            goals.append([x, float(names.pop(0))])
        except ValueError:
            goals.append(list(parse_goal(world, name)))
    clock: Literal["virtual", "wall"] = args.clock or ("virtual" if args.robot == "sim" else "wall")
    try:
        with dsh.Runtime(clock=clock) as rt:
            if args.record:
                rt.record(args.record, profile=args.record_profile)
            robot.attach(rt)
            for schema in patrol_schemas(robot, GridPlanner.from_world(world)):
                rt.add(schema)
            rt.start("patrol", goals=goals, loops=args.loops)
            patrol = rt["patrol"]
            assert isinstance(patrol, Patrol)
            done = lambda: bool(getattr(patrol.stimulus("patrol", "done"), "value", False))  # noqa: E731
            rt.run(args.duration, until=done)
            print(f"patrol: {', '.join(patrol.visited) or 'nothing'} after {rt.now:.1f} s")
            return 0 if done() and all(v == "reached" for v in patrol.visited) else 1
    finally:
        robot.close()


if __name__ == "__main__":
    raise SystemExit(main())
