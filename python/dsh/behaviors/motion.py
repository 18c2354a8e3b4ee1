"""Motor schemas that command the robot: stop, advance, followwall, and the backoff reflex.

Advance and followwall drive through the motion guard (``dsh.behaviors.guard``). On a robot
with a native drive (``Robot._native_drive``: the in-process simulator) each runs in Rust
(``dsh-schemas``' ``motion.rs``), with the same parameters, stimuli and trace and no Python
call per iteration; ``native=False`` runs the Python ``iteration`` below, the reference the
Rust one follows operation for operation."""

from __future__ import annotations

import math

import numpy as np

from dsh import _core
from dsh.behaviors.guard import BODY, Guard, continued, guard_points, seen
from dsh.errors import InvalidTypeError
from dsh.robot import Robot, wrap
from dsh.schema import MotorSchema, Param, runs_own_callbacks


def native_drive(robot: Robot, native: bool | None) -> _core.NativeDrive | None:
    """The drive a native motor schema commands ``robot`` through: the robot's when
    ``native`` is None (and it has one) or True; None for the Python reference."""
    if native is False:
        return None
    drive = robot._native_drive()
    if drive is None and native:
        raise InvalidTypeError(f"{robot!r} has no native drive: pass native=False (or None)")
    return drive


#: followwall goes through no gap narrower than this (m, the ranges of the nearest echoes on
#: each side, beside or ahead): twice the planner's clearance.
NARROW = 0.6


def faces(schema: MotorSchema, sensors: str, points: np.ndarray) -> np.ndarray:
    """The faces the guard expects beyond the echoes heard: continued from the collector's
    ``sonar_points`` (a laser hears a face all along, and its jagged walls, continued, came in
    across the way), or from all ``points`` of a collector that does not tell them apart."""
    sonar = schema.stimulus(sensors, "sonar_points")
    return continued(points if sonar is None else seen(schema, sensors, "sonar_points"))


def drive_guarded(
    schema: MotorSchema,
    robot: Robot,
    guard: Guard,
    sensors: str,
    pose: tuple[float, float, float],
    v: float,
    w: float,
) -> None:
    """Commands ``robot`` with (v, w) through ``guard``, over the echoes of the collector
    ``sensors`` (and those the body holds, at odometry ``pose``) that ``schema`` reads."""
    sensed = seen(schema, sensors)
    # Faces are continued from what the collector gives, not from the echoes held by the
    # body too: continued, those of a face the body has come along lie on beyond its end
    # (by a pillar's corner, they held examples/gotopoint.py's robot where it stood).
    echoes = guard_points(schema, guard.hold(sensed, pose))
    robot.set_velocity(*guard(v, w, echoes, faces(schema, sensors, sensed)))


def clamp(x: float, limit: float) -> float:
    return max(-limit, min(limit, x))


class Stop(MotorSchema):
    """Stops the robot: the default of gotopoint's level on control absence. With the level's
    ``guard``, it gives it the collector's echoes while the robot stands (``Guard.hold``)."""

    period = 0.1

    parameters = dict[str, Param]()  # none: it takes no parameter

    def __init__(
        self,
        robot: Robot,
        name: str = "stop",
        sensors: str = "sensors",
        guard: Guard | None = None,
        *,
        native: bool | None = None,
    ) -> None:
        super().__init__(name)
        self.robot, self.sensors, self.guard = robot, sensors, guard
        self._drive = native_drive(robot, native)

    def _native(self) -> _core.NativeSchema | None:
        if self._drive is None or runs_own_callbacks(self, Stop):
            return None
        guard = None if self.guard is None else self.guard._native()
        return _core.native_stop(self._drive, guard, self.sensors)

    def on_activate(self) -> None:
        self.robot.stop()

    def iteration(self) -> None:
        self.robot.stop()
        pose = self.stimulus(self.sensors, "pose")
        if self.guard is not None and pose is not None:
            self.guard.hold(seen(self, self.sensors), tuple(pose.value))


def advance_command(
    theta: float, heading: float, free: float, speed: float = 0.5, clear: float = 1.5
) -> tuple[float, float]:
    """(v, w) towards ``heading`` from ``theta``: faster when the way is clear (``free`` m
    ahead; top ``speed`` at ``clear`` m or more), turning on the spot when facing away."""
    error = wrap(heading - theta)
    facing = max(0.0, math.cos(error))
    v = speed * min(1.0, max(0.0, free / clear)) * (facing * facing)
    return v, clamp(1.5 * error, 1.2)


#: followwall turns away from an inside corner when the speed its rule gives falls under the
#: first (m/s), and goes on turning until that speed comes over the second (see
#: ``followwall_command``).
CORNER_SPEEDS = (0.05, 0.1)


def followwall_command(
    points: np.ndarray,
    left: bool = True,
    keep: float = 0.5,
    speed: float = 0.3,
    cornering: bool = False,
) -> tuple[float, float, bool]:
    """(v, w) along the closest obstacle among the echo ``points`` (robot frame) on the left
    (or right) side, keeping it ``keep`` m away there: less in a gap narrower than twice
    ``keep``, whose middle it takes (following the other side there would turn the robot back
    along it). The guard keeps the body off everything. ``cornering``: it was turning away
    from an inside corner last time (``CORNER_SPEEDS``); the third value says whether it
    turns so now."""
    sign = 1.0 if left else -1.0
    front = 9.0  # the nearest echo within 0.5 rad of the heading, on either side
    ranges = np.hypot(points[:, 0], points[:, 1])
    if len(points):
        ahead = np.abs(np.arctan2(points[:, 1], points[:, 0])) < 0.5
        front = float(ranges[ahead].min(initial=9.0))
        # Follow the chosen side, and in a gap narrower than twice ``keep`` (beside or ahead)
        # keep to its middle. Only where the other side comes within 0.4 m in a gap too
        # narrow to go through does it steer by the nearest echo of either side: by one of
        # the other side, this side's rule points backwards, and in a gap wide enough to pass,
        # or by a corner left behind, that turned the robot back the way it came, or on the
        # spot.
        own = points[:, 1] * sign > -0.05
        other = ~own & (points[:, 0] > -0.1)
        near_own, near_other = ranges[own].min(initial=9.0), ranges[other].min(initial=9.0)
        # Already inside a gap that narrow (the nearest echo of each side beside the body),
        # it goes on along its side: there the guard lets it turn neither way, and the
        # nearest echo flipped from side to side by a creep of a few millimetres, followwall
        # asking a turn back, then to drive on, and the robot stood rocking between a box and
        # a pillar for good (columbia.map, seed 757575, run 13).
        inside = (
            own.any()
            and other.any()
            and abs(points[own][np.argmin(ranges[own]), 0]) <= BODY[0]
            and abs(points[other][np.argmin(ranges[other]), 0]) <= BODY[0]
        )
        if own.any() and (near_other > 0.4 or near_own + near_other > NARROW or inside):
            keep = min(keep, (near_own + near_other) / 2)
            points, ranges = points[own], ranges[own]
    if len(points) == 0:
        # Nothing around: curve gently towards the side the wall was on to find it.
        return speed, 0.3 if left else -0.3, False
    i = int(np.argmin(ranges))
    bearing = math.atan2(points[i, 1], points[i, 0])
    gap = float(ranges[i]) - keep
    # The wall runs perpendicular to the bearing of its closest point; steer along it, and
    # towards or away from it to hold the distance.
    along = wrap(bearing - math.pi / 2) if left else wrap(bearing + math.pi / 2)
    correction = clamp(0.8 * gap, 0.6) * sign
    w = clamp(1.5 * wrap(along + correction), 1.0)
    v = speed * min(1.0, max(0.0, (front - 0.3) / 0.5)) * max(0.0, math.cos(along))
    blocked = front < 0.5 and v < CORNER_SPEEDS[0]
    turning = blocked or (cornering and front < 0.5 and v < CORNER_SPEEDS[1])
    if turning:
        # Blocked ahead (an inside corner): turn away from the followed side, always. The
        # closest echo flips between the two walls as the robot turns, and steering along
        # it would turn the robot back and forth on the spot. A turn begun goes on until the
        # rule's speed comes over the band's top: the guard, to swing the body clear, creeps
        # back first, and that creep opened the way just enough to drive on, into the corner
        # again; rocking so on the threshold, a robot stood for good by a wall's corner
        # (AMROffice.map, seed 767676, run 152). A turn that went on until the way opened
        # wide kept a laser robot turning round in a pocket between two boxes (office.map,
        # seed 787878, run 21).
        w = -sign * max(abs(w), 0.5)
        if not blocked:
            v = 0.0
    return v, w, turning


class Advance(MotorSchema):
    """Moves towards a heading: faster when the way is clear, turning to get it if needed.

    Parameters: ``heading`` (rad, odometry frame), ``speed`` (0.5 m/s, the top speed),
    ``clear`` (1.5 m: at this free distance or more it goes at top speed). Reads ``pose`` from
    the collector and ``distance`` from the obstacle schema. ``guard``: its motion guard, which
    gotopoint's level shares with followwall.
    """

    period = 0.1

    parameters = {
        "heading": Param(None, "the heading to move towards, odometry frame", "rad", (float,)),
        "speed": Param(0.5, "the top speed", "m/s", (float,)),
        "clear": Param(1.5, "at this free distance or more it goes at top speed", "m", (float,)),
    }

    def __init__(
        self,
        robot: Robot,
        name: str = "advance",
        sensors: str = "sensors",
        obstacle: str = "obstacle",
        guard: Guard | None = None,
        *,
        native: bool | None = None,
    ) -> None:
        super().__init__(name)
        self.robot, self.sensors, self.obstacle = robot, sensors, obstacle
        self.guard = Guard() if guard is None else guard
        self._drive = native_drive(robot, native)

    def _native(self) -> _core.NativeSchema | None:
        if self._drive is None or runs_own_callbacks(self, Advance):
            return None
        return _core.native_advance(self._drive, self.guard._native(), self.sensors, self.obstacle)

    def iteration(self) -> None:
        pose = self.stimulus(self.sensors, "pose")
        if pose is None:
            return
        p = self.params
        theta = pose.value[2]
        free = self.stimulus(self.obstacle, "distance")
        v, w = advance_command(
            theta,
            float(p.get("heading", theta)),
            math.inf if free is None else free.value,
            float(p.get("speed", 0.5)),
            float(p.get("clear", 1.5)),
        )
        drive_guarded(self, self.robot, self.guard, self.sensors, tuple(pose.value), v, w)


class FollowWall(MotorSchema):
    """Moves the robot parallel to the closest obstacle, keeping it on one side.

    Parameters: ``side`` ("left" keeps the obstacle on the left, "right" on the right),
    ``distance`` (0.5 m to keep from it), ``speed`` (0.3 m/s). Reads the collector's echo
    points. Used alone it follows walls; under gotopoint it makes detours.
    """

    period = 0.1

    parameters = {
        "side": Param(
            "left", '"left" keeps the obstacle on the left, "right" on the right', "", (str,)
        ),
        "distance": Param(0.5, "the distance to keep from it", "m", (float,)),
        "speed": Param(0.3, "the speed along it", "m/s", (float,)),
    }

    def __init__(
        self,
        robot: Robot,
        name: str = "followwall",
        sensors: str = "sensors",
        guard: Guard | None = None,
        *,
        native: bool | None = None,
    ) -> None:
        super().__init__(name)
        self.robot, self.sensors = robot, sensors
        self.guard = Guard() if guard is None else guard
        self._drive = native_drive(robot, native)
        self._cornering = False  # turning away from an inside corner (followwall_command)

    def _native(self) -> _core.NativeSchema | None:
        if self._drive is None or runs_own_callbacks(self, FollowWall):
            return None
        return _core.native_followwall(self._drive, self.guard._native(), self.sensors)

    def on_activate(self) -> None:
        self._cornering = False

    def iteration(self) -> None:
        p = self.params
        points = seen(self, self.sensors)
        expected = faces(self, self.sensors, points)
        pose = self.stimulus(self.sensors, "pose")
        held = points if pose is None else self.guard.hold(points, tuple(pose.value))
        echoes = guard_points(self, held)  # faces continued as advance does
        # Along what the guard keeps the body off (motion.rs says why).
        v, w, self._cornering = followwall_command(
            echoes,
            left=p.get("side", "left") == "left",
            keep=float(p.get("distance", 0.5)),
            speed=float(p.get("speed", 0.3)),
            cornering=self._cornering,
        )
        self.robot.set_velocity(*self.guard(v, w, echoes, expected))


class BackOff(MotorSchema):
    """The reflex after a touch (as ARIA's bumper action): back away from the contact, then
    turn away from its side, for as long as the contact is recent.

    Parameters: ``speed`` (0.15 m/s), ``turn`` (0.8 rad/s), ``reverse_time`` (0.8 s of backing
    before turning). Reads the bumper schema's ``front`` and ``left``.
    """

    period = 0.1

    parameters = {
        "speed": Param(0.15, "the backing speed", "m/s", (float,)),
        "turn": Param(0.8, "the turning rate after backing", "rad/s", (float,)),
        "reverse_time": Param(0.8, "seconds of backing before turning", "s", (float,)),
    }

    def __init__(
        self,
        robot: Robot,
        name: str = "backoff",
        bumpers: str = "bumpers",
        *,
        native: bool | None = None,
    ) -> None:
        super().__init__(name)
        self.robot, self.bumpers = robot, bumpers
        self._since = 0.0
        self._front, self._left = True, False
        self._drive = native_drive(robot, native)

    def _native(self) -> _core.NativeSchema | None:
        if self._drive is None or runs_own_callbacks(self, BackOff):
            return None
        return _core.native_backoff(self._drive, self.bumpers)

    def on_activate(self) -> None:
        self._since = self.now
        front = self.stimulus(self.bumpers, "front")
        left = self.stimulus(self.bumpers, "left")
        self._front = True if front is None else bool(front.value)
        self._left = False if left is None else bool(left.value)

    def iteration(self) -> None:
        p = self.params
        speed, turn = float(p.get("speed", 0.15)), float(p.get("turn", 0.8))
        if self.now - self._since < float(p.get("reverse_time", 0.8)):
            self.robot.set_velocity(-speed if self._front else speed, 0.0)
        else:
            # Turn the contact's side away: a touch on the left turns right (clockwise).
            self.robot.set_velocity(0.0, -turn if self._left else turn)

    def on_deactivate(self) -> None:
        self.robot.stop()
