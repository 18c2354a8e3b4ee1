"""followball: follow a red ball with the camera, as the paper's robot had a webcam.

followball wakes the colour blob (which colour, the ball's radius), the ball tracker built on
it, and a level of motor schemas chosen by activation regions over the tracker's stimuli:
advance towards the ball while it is far, keep (face it, hold 1.2 m) while it is near; lost,
advance to where it was last seen, then search (turn towards where it was last); followwall,
stop and backoff for obstacles. In the built-in office's north-east room the ball rolls round
the desk, which hides it at a corner of each lap.

    python examples/followball.py                 # in-process simulator, virtual clock
    dsh view examples/followball.py               # with the browser viewer
"""

from __future__ import annotations

import argparse

import dsh
from dsh.behaviors import followball_schemas
from dsh.experiments.ballroom import RANGE, Watch, ball_room
from dsh.record import add_record_arguments


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=60.0, help="simulated seconds")
    p.add_argument("--speed", type=float, default=0.2, help="the ball's speed (m/s)")
    p.add_argument("--clock", choices=["virtual", "wall"], default="virtual")
    add_record_arguments(p)
    args = p.parse_args(argv)
    robot, ball = ball_room(speed=args.speed)
    watch = Watch(robot, ball)
    with dsh.Runtime(clock=args.clock) as rt:
        if args.record:
            rt.record(args.record, profile=args.record_profile)
        robot.attach(rt)
        for schema in followball_schemas(robot):
            rt.add(schema)
        rt.start("followball")

        def score() -> bool:
            watch.sample(rt.now)
            return False

        rt.run(args.duration, until=score)
        lo, hi = RANGE
        print(
            f"ball within {lo}-{hi} m for {100 * watch.share:.0f}% of {rt.now:.0f} s; "
            f"nearest {watch.nearest:.2f} m; touches {watch.touches}"
        )
        robot.close()
    return 0 if watch.share > 0.8 and watch.touches == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
