"""The followball scene, shared by its example, its tests and its benchmark: the built-in
office's north-east room (13-20 m by 7-12 m, its desk at 15-16 by 9-11), a red ball rolling
round the desk on a loop 0.6 m or more from the walls, and the robot in the room, facing it.
The loop hugs the desk's east and north sides (0.4 m off), so the ball going round its
north-east corner goes behind it for a robot following from the south.

``Watch`` keeps score of a run by the simulator's true poses: how long the ball was within
the range followball keeps it in, the nearest the body came to it, and every touch."""

from __future__ import annotations

import math
from dataclasses import dataclass

from dsh import sim
from dsh.behaviors.vision import RED
from dsh.robot import SimRobot

#: The ball's loop round the desk (m), from where it starts, and where the robot starts (x, y,
#: theta): east of the loop, facing the ball 1.2 m away.
LOOP = ((16.4, 9.0), (16.4, 11.4), (14.0, 11.4), (14.0, 8.0), (16.4, 8.0))
START = (17.6, 9.0, math.pi)
#: The range (m, centre to centre) followball is to keep the ball in.
RANGE = (0.4, 2.0)


def ball_room(
    *, speed: float = 0.2, seed: int = 0, color: tuple[int, int, int] = RED
) -> tuple[SimRobot, sim.Ball]:
    """The scene: a robot (a ``SimRobot``, odometry without error) and its ball, which sets
    off round ``LOOP`` at ``speed`` m/s."""
    robot = SimRobot.create(seed=seed, pose=START, odometry_error="none")
    ball = robot.world.add_ball(
        *LOOP[0], radius=0.1, color=color, path=LOOP[1:] + LOOP[:1], speed=speed
    )
    return robot, ball


@dataclass
class Watch:
    """The score of a followball run, sampled by ``sample`` every ``every`` s."""

    robot: SimRobot
    ball: sim.Ball
    every: float = 0.1
    next_at: float = 0.0
    samples: int = 0
    in_range: int = 0
    nearest: float = math.inf
    touches: int = 0

    def sample(self, now: float) -> None:
        """Takes a sample at ``now`` (s) when one is due."""
        if now < self.next_at:
            return
        self.next_at = now + self.every
        x, y, _ = self.robot.body.pose
        bx, by = self.ball.pose()
        d = math.hypot(bx - x, by - y)
        self.samples += 1
        self.in_range += RANGE[0] <= d <= RANGE[1]
        self.nearest = min(self.nearest, d)
        self.touches += self.robot.body.bumpers.any or self.robot.stalled()

    @property
    def share(self) -> float:
        """The share of the samples with the ball in ``RANGE``."""
        return self.in_range / max(1, self.samples)
