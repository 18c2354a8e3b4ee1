"""patrol: a finite-state-machine motor schema (paper, section 3.1) touring named goals
through navigate, over gotopoint.

    python examples/patrol.py --goals "Kitchen,Printer,Lab bench"
"""

from __future__ import annotations

import argparse

import dsh
from dsh.behaviors import GridPlanner, Patrol, patrol_schemas
from dsh.demo import parse_goal
from dsh.record import add_record_arguments
from dsh.robots import SimRobot


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--map", help="an ARIA .map file (default: the built-in office)")
    p.add_argument(
        "--goals", default="Kitchen,Printer,Lab bench", help="Cairn names or X,Y, comma-separated"
    )
    p.add_argument("--loops", type=int, default=1, help="tours (1; 0 forever)")
    p.add_argument("--clock", choices=["virtual", "wall"], default="virtual")
    p.add_argument("--duration", type=float, default=900.0)
    add_record_arguments(p)
    args = p.parse_args(argv)
    robot = SimRobot.create(args.map)
    names = [g.strip() for g in args.goals.split(",") if g.strip()]
    # "X,Y" goals would be split by the comma too: accept names here, or pairs of numbers.
    goals = []
    while names:
        name = names.pop(0)
        try:
            x = float(name)
            goals.append([x, float(names.pop(0))])
        except ValueError:
            goals.append(list(parse_goal(robot.world, name)))
    with dsh.Runtime(clock=args.clock) as rt:
        if args.record:
            rt.record(args.record, profile=args.record_profile)
        robot.attach(rt)
        for schema in patrol_schemas(robot, GridPlanner.from_world(robot.world)):
            rt.add(schema)
        rt.start("patrol", goals=goals, loops=args.loops)
        patrol = rt["patrol"]
        assert isinstance(patrol, Patrol)
        done = lambda: bool(getattr(patrol.stimulus("patrol", "done"), "value", False))  # noqa: E731
        rt.run(args.duration, until=done)
        print(f"patrol: {', '.join(patrol.visited) or 'nothing'} after {rt.now:.1f} s")
        return 0 if done() and all(v == "reached" for v in patrol.visited) else 1


if __name__ == "__main__":
    raise SystemExit(main())
