"""The paper's gotopoint (section 4.1): drive to a point, making detours around obstacles.

gotopoint wakes the sonar/encoder collector and the obstacle-distance schema (aimed at the
goal angle), and three motor children with activation regions: followwall when an obstacle
is closer than 1 m in the goal angle, stop when closer than 0.2 m (and on control absence),
advance otherwise. Down the built-in office's corridor, a crate and a pillar are in the way.

    python examples/gotopoint.py                           # in-process simulator, virtual clock
    python examples/gotopoint.py --robot otos://127.0.0.1:3000 --target 3,0   # on dsh serve
"""

from __future__ import annotations

import argparse

import dsh
from dsh.behaviors import gotopoint_schemas
from dsh.record import add_record_arguments
from dsh.robot import open_robot


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--robot", default="sim", help="sim, sim:MAPFILE, otos://HOST:PORT or ros2[:/NAMESPACE]"
    )
    p.add_argument("--target", default="18.5,6.0", help="X,Y in metres (odometry frame)")
    p.add_argument("--clock", choices=["virtual", "wall"], help="default: virtual on sim")
    p.add_argument("--duration", type=float, default=120.0, help="give up after (s)")
    add_record_arguments(p)
    args = p.parse_args(argv)
    target = [float(v) for v in args.target.split(",")]
    robot = open_robot(args.robot)
    clock = args.clock or ("virtual" if args.robot.startswith("sim") else "wall")
    with dsh.Runtime(clock=clock) as rt:
        if args.record:
            rt.record(args.record, profile=args.record_profile)
        robot.attach(rt)
        for schema in gotopoint_schemas(robot):
            rt.add(schema)
        rt.start("gotopoint", target=target)

        def done() -> bool:
            s = rt["gotopoint"].stimulus("gotopoint", "done")
            return s is not None and s.value

        rt.run(args.duration, until=done)
        switches = [
            e["schema"]
            for e in rt.trace()
            if e["type"] == "state"
            and e["to"] == "ACTIVE"
            and e["schema"] in ("stop", "followwall", "advance")
        ]
        print(
            f"{'reached' if done() else 'not reached'} after {rt.now:.1f} s at "
            f"{tuple(round(v, 2) for v in robot.odometry())}"
        )
        print("control went to: " + " -> ".join(switches))
        robot.close()
        return 0 if done() else 1


if __name__ == "__main__":
    raise SystemExit(main())
