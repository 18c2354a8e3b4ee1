"""Motor schemas that command the robot: stop, advance, followwall."""

from __future__ import annotations

import math

import numpy as np

from dsh.robot import Robot, wrap
from dsh.schema import MotorSchema


def clamp(x: float, limit: float) -> float:
    return max(-limit, min(limit, x))


class Stop(MotorSchema):
    """Stops the robot: the default of gotopoint's level on control absence."""

    period = 0.1

    def __init__(self, robot: Robot, name: str = "stop") -> None:
        super().__init__(name)
        self.robot = robot

    def on_activate(self) -> None:
        self.robot.stop()

    def iteration(self) -> None:
        self.robot.stop()


class Advance(MotorSchema):
    """Moves towards a heading: faster when the way is clear, turning to get it if needed.

    Parameters: ``heading`` (rad, odometry frame), ``speed`` (0.5 m/s, the top speed),
    ``clear`` (1.5 m: at this free distance or more it goes at top speed). Reads ``pose`` from
    the collector and ``distance`` from the obstacle schema.
    """

    period = 0.1

    def __init__(
        self,
        robot: Robot,
        name: str = "advance",
        sensors: str = "sensors",
        obstacle: str = "obstacle",
    ) -> None:
        super().__init__(name)
        self.robot, self.sensors, self.obstacle = robot, sensors, obstacle

    def iteration(self) -> None:
        pose = self.stimulus(self.sensors, "pose")
        if pose is None:
            return
        p = self.params
        error = wrap(float(p.get("heading", pose.value[2])) - pose.value[2])
        free = self.stimulus(self.obstacle, "distance")
        d = math.inf if free is None else free.value
        top = float(p.get("speed", 0.5))
        clear = float(p.get("clear", 1.5))
        # Slow down as the way closes in, and turn on the spot when facing away.
        v = top * min(1.0, max(0.0, d / clear)) * max(0.0, math.cos(error)) ** 2
        w = clamp(1.5 * error, 1.2)
        self.robot.set_velocity(v, w)


class FollowWall(MotorSchema):
    """Moves the robot parallel to the closest obstacle, keeping it on one side.

    Parameters: ``side`` ("left" keeps the obstacle on the left, "right" on the right),
    ``distance`` (0.5 m to keep from it), ``speed`` (0.3 m/s). Reads the collector's echo
    points. Used alone it follows walls; under gotopoint it makes detours.
    """

    period = 0.1

    def __init__(self, robot: Robot, name: str = "followwall", sensors: str = "sensors") -> None:
        super().__init__(name)
        self.robot, self.sensors = robot, sensors

    def iteration(self) -> None:
        got = self.stimulus(self.sensors, "points")
        p = self.params
        speed = float(p.get("speed", 0.3))
        keep = float(p.get("distance", 0.5))
        left = p.get("side", "left") == "left"
        if got is None or len(got.value) == 0:
            # Nothing around: curve gently towards the side the wall was on to find it.
            self.robot.set_velocity(speed, 0.3 if left else -0.3)
            return
        points = got.value
        ranges = np.hypot(points[:, 0], points[:, 1])
        i = int(np.argmin(ranges))
        bearing = math.atan2(points[i, 1], points[i, 0])
        gap = float(ranges[i]) - keep
        # The wall runs perpendicular to the bearing of its closest point; steer along it,
        # and towards or away from it to hold the distance.
        along = wrap(bearing - math.pi / 2) if left else wrap(bearing + math.pi / 2)
        correction = clamp(0.8 * gap, 0.6) * (1.0 if left else -1.0)
        w = clamp(1.5 * wrap(along + correction), 1.0)
        front = float(
            min(ranges[np.abs(np.arctan2(points[:, 1], points[:, 0])) < 0.5], default=9.0)
        )
        v = speed * min(1.0, max(0.0, (front - 0.3) / 0.5)) * max(0.0, math.cos(along))
        self.robot.set_velocity(v, w)
