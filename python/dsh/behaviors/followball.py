"""``followball``: the classic first vision behaviour of this lineage, following a coloured
ball with the camera.

A parent motor schema that wakes the colour blob (modulated: which colour, the ball's radius)
and the ball tracker on it, the collector and obstacle distance towards the ball, and a level
of motor schemas chosen by activation regions over the tracker's stimuli: farther than
``near`` the ball is approached (``advance`` towards it, through the motion guard); nearer,
``keep`` faces it and holds ``distance`` from it; not seen whole for ``lost_after`` s, it is
gone after to where it was last seen (``advance`` again: the tracker keeps that place while
the ball is out of view), and once there, or when that place is older than ``recall``,
``search`` turns on the spot towards where it was last. Something within 0.5 m on
the way to it makes a ``followwall`` detour; the existing ``stop`` (the default on absence)
and ``backoff`` (after a touch) are gotopoint's, and the guard under every motor schema that
drives keeps the body off everything the sonar or laser hears, the ball included.
"""

from __future__ import annotations

import math

from dsh._core import above, below, holds
from dsh.behaviors.guard import Guard
from dsh.behaviors.motion import Advance, BackOff, FollowWall, Stop, clamp, drive_guarded
from dsh.behaviors.perception import (
    BumperContact,
    NativeBumperContact,
    NativeObstacleDistance,
    NativeSonarEncoders,
    ObstacleDistance,
    SonarEncoders,
    in_simulator,
    native_collector,
)
from dsh.behaviors.vision import (
    RED,
    BallTracker,
    ColourBlob,
    NativeBallTracker,
    NativeColourBlob,
    native_camera,
)
from dsh.conflict import Conflict
from dsh.robot import Robot
from dsh.schema import MotorSchema, Schema


class Search(MotorSchema):
    """Turns on the spot, at ``turn`` rad/s (0.6), towards where the tracker last saw the ball
    (to the left when it never did), through the motion guard (which creeps off before
    turning beside something). The side is chosen as it gets control and kept: turned past
    that bearing, a search that chose again would swing back and forth about it."""

    period = 0.1

    def __init__(
        self,
        robot: Robot,
        name: str = "search",
        sensors: str = "sensors",
        guard: Guard | None = None,
    ) -> None:
        super().__init__(name)
        self.robot, self.sensors = robot, sensors
        self.guard = Guard() if guard is None else guard
        self._side = 1.0

    def on_activate(self) -> None:
        bearing = self.stimulus("tracker", "bearing")
        self._side = 1.0 if bearing is None or bearing.value >= 0.0 else -1.0

    def iteration(self) -> None:
        pose = self.stimulus(self.sensors, "pose")
        if pose is None:
            return
        w = self._side * float(self.params.get("turn", 0.6))
        drive_guarded(self, self.robot, self.guard, self.sensors, tuple(pose.value), 0.0, w)


class Keep(MotorSchema):
    """Faces the ball (the tracker's bearing) and holds ``distance`` (1.2 m) from it: forward
    at up to ``speed`` (0.3 m/s) while farther, standing while nearer (a ball that rolls at the
    robot stops short of it), through the motion guard."""

    period = 0.1

    def __init__(
        self, robot: Robot, name: str = "keep", sensors: str = "sensors", guard: Guard | None = None
    ) -> None:
        super().__init__(name)
        self.robot, self.sensors = robot, sensors
        self.guard = Guard() if guard is None else guard

    def iteration(self) -> None:
        pose = self.stimulus(self.sensors, "pose")
        bearing = self.stimulus("tracker", "bearing")
        distance = self.stimulus("tracker", "distance")
        if pose is None or bearing is None or distance is None:
            return
        p = self.params
        gap = float(distance.value) - float(p.get("distance", 1.2))
        facing = max(0.0, math.cos(bearing.value))
        v = max(0.0, min(float(p.get("speed", 0.3)), 0.8 * gap)) * facing * facing
        w = clamp(2.0 * float(bearing.value), 1.0)
        drive_guarded(self, self.robot, self.guard, self.sensors, tuple(pose.value), v, w)


class FollowBall(MotorSchema):
    """Parameters: ``color`` ([r, g, b], red), ``radius`` (0.1 m, the ball's), ``distance``
    (1.2 m, kept from it: the camera, 0.4 m up and looking level, loses a ball on the floor
    below its view within 0.8 m), ``near`` (1.6 m: nearer, keep; farther, advance), ``speed``
    (0.4 m/s, advance's top speed), ``lost_after`` (1.5 s without a whole sighting: the ball
    is lost), ``recall`` (10 s: a lost ball's last place is worth going to for so long) and
    ``arrive`` (0.8 m: that near it, search on the spot),
    ``follow_distance`` (0.5 m: something nearer on the way to the ball, followwall makes a
    detour), ``stop_distance`` (0.2 m). Publishes ``seen`` and ``distance`` (the tracker's)."""

    period = 0.1

    def __init__(
        self, robot: Robot, name: str = "followball", *, color: tuple[int, int, int] = RED
    ) -> None:
        super().__init__(name)
        self.robot = robot
        self.color = color  # when started without a ``color``

    def iteration(self) -> None:
        p = self.params
        color = [int(c) for c in p.get("color", self.color)]
        self.wake("blob", color=color, radius=float(p.get("radius", 0.1)))
        self.wake("tracker")
        self.wake("sensors")
        pose = self.stimulus("sensors", "pose")
        bearing = self.stimulus("tracker", "bearing")
        toward = 0.0 if bearing is None else float(bearing.value)
        self.wake("obstacle", direction=toward, half_width=0.25)
        # The activation regions, over the tracker's stimuli (evaluated in Rust): a far ball is
        # approached, a near one kept; one not seen whole lately is gone after to where it was
        # last seen (a box or a corner hides it: it went on from there), and searched for on
        # the spot once the robot is there, or when that place is too old to be worth it.
        fresh = below("tracker", "age", float(p.get("lost_after", 1.5)))
        recalled = below("tracker", "age", float(p.get("recall", 10.0)))
        there = below("tracker", "distance", float(p.get("arrive", 0.8)))
        goto = ~fresh & recalled & ~there
        near = float(p.get("near", 1.6))
        # Obstacle distance looks towards the ball: with no ball to go to, nothing is in the
        # way of turning on the spot, which the guard sees to. Something in the way makes a
        # detour by the freer side; at stop's distance the two overlap and followwall, which
        # turns away on the spot, has it.
        stop = below("obstacle", "distance", float(p.get("stop_distance", 0.2)))
        going = fresh | goto  # driving somewhere: what is in the way matters
        self.wake("stop", region=stop & going, default=True)
        blocked = below("obstacle", "distance", float(p.get("follow_distance", 0.5)))
        self.wake("followwall", region=blocked & going, side=self._detour_side())
        self.wake("search", region=~fresh & ~goto & ~blocked)
        if pose is not None:
            # Advance turns by odometry: the heading of the ball's last place from here.
            self.wake(
                "advance",
                region=~blocked & ((fresh & above("tracker", "distance", near)) | goto),
                heading=float(pose.value[2]) + toward,
                speed=float(p.get("speed", 0.4)),
            )
        self.wake(
            "keep",
            region=fresh & ~blocked & below("tracker", "distance", near),
            distance=float(p.get("distance", 1.2)),
        )
        if "backoff" in self.runtime and "bumpers" in self.runtime:
            self.wake("bumpers")
            self.wake("backoff", region=holds("bumpers", "recent"))
        seen = self.stimulus("tracker", "seen")
        distance = self.stimulus("tracker", "distance")
        self.publish(
            seen=bool(seen is not None and seen.value),
            distance=math.inf if distance is None else float(distance.value),
        )

    def _detour_side(self) -> str:
        """Go round by the freer side: keep the obstacle on the other one."""
        left = self.stimulus("obstacle", "left")
        right = self.stimulus("obstacle", "right")
        if left is None or right is None:
            return "left"
        return "left" if right.value >= left.value else "right"

    def arbitrate(self, conflict: Conflict) -> str | None:
        if "backoff" in conflict.candidates:
            return "backoff"  # a touch comes first
        if "followwall" in conflict.candidates:
            return "followwall"  # it turns away on the spot
        if conflict.absence or "stop" in conflict.candidates:
            return "stop"
        return conflict.active if conflict.active in conflict.candidates else conflict.candidates[0]

    def on_deactivate(self) -> None:
        self.robot.stop()


def followball_schemas(
    robot: Robot, *, color: tuple[int, int, int] = RED, native: bool | None = None
) -> list[Schema]:
    """The pool of the followball hierarchy, in the order to add them; start it with
    ``runtime.start("followball")`` (a ``color`` parameter there overrides ``color``).

    ``native``: the collector, obstacle distance, stop, advance and backoff in Rust, as
    ``gotopoint_schemas`` has them (by default on a robot with a native drive), and the
    colour blob and the tracker too on the simulator and behind oculo (bumper contact on the
    simulator); search, keep and followball itself are Python's."""
    if native is None:
        native = native_collector(robot) and robot._native_drive() is not None
    guard = Guard()
    perception: list[Schema] = (
        [NativeSonarEncoders(robot), NativeObstacleDistance(robot)]
        if native
        else [SonarEncoders(robot), ObstacleDistance(robot)]
    )
    if native and in_simulator(robot):
        perception.append(NativeBumperContact(robot))
    else:
        perception.append(BumperContact(robot))  # a network robot's stall is Python's
    if native and native_camera(robot):
        perception += [NativeColourBlob(robot), NativeBallTracker()]
    else:
        perception += [ColourBlob(robot), BallTracker()]
    parent = FollowBall(robot, color=color)
    return [
        *perception,
        BackOff(robot, native=native),
        Stop(robot, guard=guard, native=native),
        Search(robot, guard=guard),
        FollowWall(robot, guard=guard, native=native),
        Advance(robot, guard=guard, native=native),
        Keep(robot, guard=guard),
        parent,
    ]
