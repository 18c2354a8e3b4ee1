"""navigate: a third level above gotopoint, planning on the map and handing it waypoints.

navigate keeps its plan as a resource (an internalized plan): each iteration it yields the
next waypoint to gotopoint. When gotopoint stays stopped, it escalates its level's conflict;
navigate adds what the sonar sees to its map and plans again.

    python examples/navigate.py --goal "Far office"
    python examples/navigate.py --map ../shared/maps/AMROffice.map --goal room4
    python examples/navigate.py --robot ros2 --map ROOM.map --start 1,1,0 --goal 7,1

On a robot other than the simulator (``otos://...``, ``ros2``), ``--map`` is the map it is
in and ``--start`` where it stands on it (x, y in metres, heading in radians): its odometry
is moved into the map frame from there.
"""

from __future__ import annotations

import argparse
from typing import Literal

import dsh
from dsh.behaviors import GridPlanner, Navigate, navigate_schemas
from dsh.experiments.demo import parse_goal
from dsh.record import add_record_arguments
from dsh.robot import add_robot_arguments, robot_from_arguments


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_robot_arguments(p)
    p.add_argument("--goal", default="Far office", help="a Cairn name, or X,Y in metres")
    p.add_argument("--clock", choices=["virtual", "wall"], help="default: virtual on sim")
    p.add_argument("--duration", type=float, default=300.0)
    add_record_arguments(p)
    args = p.parse_args(argv)
    robot, world = robot_from_arguments(p, args)
    goal = parse_goal(world, args.goal)
    clock: Literal["virtual", "wall"] = args.clock or ("virtual" if args.robot == "sim" else "wall")
    try:
        with dsh.Runtime(clock=clock) as rt:
            if args.record:
                rt.record(args.record, profile=args.record_profile)
            robot.attach(rt)
            for schema in navigate_schemas(robot, GridPlanner.from_world(world)):
                rt.add(schema)
            rt.start("navigate", goal=list(goal))
            navigate = rt["navigate"]
            assert isinstance(navigate, Navigate)
            rt.run(args.duration, until=lambda: navigate.result != "running")
            arbitrations = [e for e in rt.trace() if e["type"] == "arbitration"]
            escalations = sum(1 for e in arbitrations if e["escalated_by"])
            control = sorted({e["decision"] for e in arbitrations if e["level"] == "gotopoint"})
            print(
                f"{navigate.result} after {rt.now:.1f} s, {navigate.replans} replans, "
                f"{escalations} escalations; route had {len(navigate.route or [])} waypoints; "
                f"gotopoint's level gave control to {', '.join(control) or 'nobody'}"
            )
            return 0 if navigate.result == "reached" else 1
    finally:
        robot.close()


if __name__ == "__main__":
    raise SystemExit(main())
