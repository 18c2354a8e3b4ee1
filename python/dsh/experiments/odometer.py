"""``Odometer``: a schema that watches a run, for the demo and the sweeps alike: the path
length by odometry and the contact episodes (a bumper pressed or a wheel stalled)."""

from __future__ import annotations

import math

from dsh.robot import Robot
from dsh.schema import PerceptualSchema


class Odometer(PerceptualSchema):
    """Watches the run: the path length (m, by odometry) and the contacts (episodes)."""

    period = 0.1

    def __init__(self, robot: Robot) -> None:
        super().__init__("odometer")
        self.robot = robot
        self.length = 0.0
        self.contacts = 0
        self._last: tuple[float, float] | None = None
        self._touching = False

    def iteration(self) -> None:
        x, y, _ = self.robot.odometry()
        if self._last is not None:
            self.length += math.hypot(x - self._last[0], y - self._last[1])
        self._last = (x, y)
        touching = bool(self.robot.bumpers().any() or self.robot.stalled())
        if touching and not self._touching:
            self.contacts += 1
        self._touching = touching
