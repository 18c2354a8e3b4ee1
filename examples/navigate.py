"""navigate: a third level above gotopoint, planning on the map and handing it waypoints.

navigate keeps its plan as a resource (an internalized plan): each iteration it yields the
next waypoint to gotopoint. When gotopoint stays stopped, it escalates its level's conflict;
navigate adds what the sonar sees to its map and plans again.

    python examples/navigate.py --goal "Far office"
    python examples/navigate.py --map ../shared/maps/AMROffice.map --goal room4
"""

from __future__ import annotations

import argparse

import dsh
from dsh.behaviors import GridPlanner, navigate_schemas
from dsh.demo import parse_goal
from dsh.record import add_record_arguments
from dsh.robots import SimRobot


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--map", help="an ARIA .map file (default: the built-in office)")
    p.add_argument("--goal", default="Far office", help="a Cairn name, or X,Y in metres")
    p.add_argument("--clock", choices=["virtual", "wall"], default="virtual")
    p.add_argument("--duration", type=float, default=300.0)
    add_record_arguments(p)
    args = p.parse_args(argv)
    robot = SimRobot.create(args.map)
    goal = parse_goal(robot.world, args.goal)
    with dsh.Runtime(clock=args.clock) as rt:
        if args.record:
            rt.record(args.record, profile=args.record_profile)
        robot.attach(rt)
        for schema in navigate_schemas(robot, GridPlanner.from_world(robot.world)):
            rt.add(schema)
        rt.start("navigate", goal=list(goal))
        navigate = rt["navigate"]
        rt.run(args.duration, until=lambda: navigate.result != "running")
        escalations = sum(1 for e in rt.trace() if e["type"] == "arbitration" and e["escalated_by"])
        print(
            f"{navigate.result} after {rt.now:.1f} s, {navigate.replans} replans, "
            f"{escalations} escalations; route had {len(navigate.route or [])} waypoints"
        )
        return 0 if navigate.result == "reached" else 1


if __name__ == "__main__":
    raise SystemExit(main())
