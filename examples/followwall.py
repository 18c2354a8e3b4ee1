"""followwall reused alone: a wall-following behaviour (the paper's example of reuse).

The same FollowWall schema that makes gotopoint's detours is here the root of its own small
hierarchy: it wakes nothing but the sonar/encoder collector, and follows the walls of the
built-in office, keeping them on its left.

    python examples/followwall.py --duration 60
    python examples/followwall.py --robot otos://127.0.0.1:3000 --clock wall
"""

from __future__ import annotations

import argparse
import math

import dsh
from dsh.behaviors import FollowWall, SonarEncoders
from dsh.record import add_record_arguments
from dsh.robot import open_robot


class WallFollower(FollowWall):
    """FollowWall as a root: it needs the collector, so it wakes it itself."""

    def iteration(self) -> None:
        self.wake("sensors")
        super().iteration()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--robot", default="sim", help="sim, sim:MAPFILE, otos://HOST:PORT or ros2[:/NAMESPACE]"
    )
    p.add_argument("--side", choices=["left", "right"], default="left")
    p.add_argument("--clock", choices=["virtual", "wall"], help="default: virtual on sim")
    p.add_argument("--duration", type=float, default=60.0)
    add_record_arguments(p)
    args = p.parse_args(argv)
    robot = open_robot(args.robot)
    clock = args.clock or ("virtual" if args.robot.startswith("sim") else "wall")
    with dsh.Runtime(clock=clock) as rt:
        if args.record:
            rt.record(args.record, profile=args.record_profile)
        robot.attach(rt)
        rt.add(SonarEncoders(robot))
        rt.add(WallFollower(robot, name="followwall"))
        rt.start("followwall", side=args.side, distance=0.5)
        start = robot.odometry()
        travelled, last = 0.0, start
        while rt.now < args.duration:
            rt.run(1.0)
            here = robot.odometry()
            travelled += math.hypot(here.x - last.x, here.y - last.y)
            last = here
        print(
            f"followed walls for {rt.now:.0f} s: {travelled:.1f} m travelled, "
            f"bumpers {'touched' if robot.bumpers().any() else 'clear'}"
        )
        robot.close()
        return 0


if __name__ == "__main__":
    raise SystemExit(main())
