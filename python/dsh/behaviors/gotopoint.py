"""The paper's ``gotopoint`` (section 4.1): reach a point, making detours around obstacles.

A parent motor schema that activates two perceptual schemas (the sonar and encoder collector,
and obstacle distance in the goal angle) and three motor ones with activation regions:
obstacle closer than 1.0 m in the goal angle -> ``followwall``; closer than 0.2 m ->
``stop`` (which also wins their overlap, and is the default on control absence); otherwise
``advance``. It computes distance and angle to the target from odometry, and when the robot is
over the target it releases its children and reports ``done``.
"""

from __future__ import annotations

import math

from dsh.behaviors.motion import Advance, FollowWall, Stop
from dsh.behaviors.perception import ObstacleDistance, SonarEncoders
from dsh.conflict import ESCALATE, Conflict, _Escalate
from dsh.robot import Robot, wrap
from dsh.schema import MotorSchema, Schema
from dsh.state import State


class GoToPoint(MotorSchema):
    """Parameters: ``target`` ([x, y], odometry frame), ``tolerance`` (0.15 m),
    ``follow_distance`` (1.0 m), ``stop_distance`` (0.2 m), ``speed`` (0.5 m/s),
    ``stuck_time`` (4 s: stopped this long, it escalates to its parent).

    Publishes ``done``, ``distance`` (to the target, m) and ``stuck``.
    """

    period = 0.1

    def __init__(self, robot: Robot, name: str = "gotopoint") -> None:
        super().__init__(name)
        self.robot = robot
        self._target: tuple[float, float] | None = None
        self._stopped_since: float | None = None
        self._side = "left"

    def _obstacle(self) -> float:
        s = self.stimulus("obstacle", "distance")
        return math.nan if s is None else s.value

    def iteration(self) -> None:
        p = self.params
        if "target" not in p:
            self.robot.stop()
            return
        target = (float(p["target"][0]), float(p["target"][1]))
        if target != self._target:
            self._target, self._stopped_since = target, None
        self.wake("sensors")
        pose = self.stimulus("sensors", "pose")
        if pose is None:
            return
        x, y, theta = pose.value
        distance = math.hypot(target[0] - x, target[1] - y)
        if distance < float(p.get("tolerance", 0.15)):
            # Over the target: suspend every child and stand still.
            self.release_all()
            self.robot.stop()
            self.publish(done=True, distance=distance, stuck=False)
            return
        goal_angle = math.atan2(target[1] - y, target[0] - x)
        relative = wrap(goal_angle - theta)
        follow = float(p.get("follow_distance", 1.0))
        stop = float(p.get("stop_distance", 0.2))
        if self.state_of("followwall") is not State.ACTIVE:
            self._side = self._detour_side(relative)
        # How long the level has been stopped: a stop that lasts is a conflict it cannot solve.
        if self.state_of("stop") is State.ACTIVE:
            self._stopped_since = self.now if self._stopped_since is None else self._stopped_since
        else:
            self._stopped_since = None
        self.wake("obstacle", direction=relative)
        self.wake("stop", region=lambda: self._obstacle() < stop, default=True)
        self.wake("followwall", region=lambda: self._obstacle() < follow, side=self._side)
        self.wake(
            "advance",
            region=lambda: self._obstacle() >= follow,
            heading=goal_angle,
            speed=float(p.get("speed", 0.5)),
        )
        stuck = self._stopped_since is not None and (
            self.now - self._stopped_since > float(p.get("stuck_time", 4.0))
        )
        self.publish(done=False, distance=distance, stuck=stuck)

    def _detour_side(self, relative: float) -> str:
        """Go round by the freer side: keep the obstacle on the other one."""
        points = self.stimulus("sensors", "points")
        if points is None or len(points.value) == 0:
            return "left"
        bearings = [wrap(math.atan2(py, px) - relative) for px, py in points.value]
        ranges = [math.hypot(px, py) for px, py in points.value]
        left = min((r for b, r in zip(bearings, ranges, strict=True) if 0 < b < 1.6), default=5.0)
        right = min(
            (r for b, r in zip(bearings, ranges, strict=True) if -1.6 < b <= 0), default=5.0
        )
        return "left" if right >= left else "right"

    def arbitrate(self, conflict: Conflict) -> str | None | _Escalate:
        # Safety first where followwall and stop overlap, and stop on absence of control;
        # if stopping lasts, the level cannot solve it: escalate (reconfigure from above).
        if conflict.overlap and "stop" not in conflict.candidates:
            keep = conflict.active in conflict.candidates
            return conflict.active if keep else conflict.candidates[0]
        stuck_time = float(self.params.get("stuck_time", 4.0))
        if self._stopped_since is not None and self.now - self._stopped_since > stuck_time:
            return ESCALATE
        return "stop"

    def on_deactivate(self) -> None:
        self.robot.stop()


def gotopoint_schemas(robot: Robot) -> list[Schema]:
    """The pool of the paper's gotopoint hierarchy, in the order to add them."""
    return [
        SonarEncoders(robot),
        ObstacleDistance(robot),
        Stop(robot),
        FollowWall(robot),
        Advance(robot),
        GoToPoint(robot),
    ]
