"""Perceptual schemas over a robot: the sonar and encoder collector, obstacle distance in a
direction, bumper contact, laser, camera frames.

``SonarEncoders`` and ``ObstacleDistance`` are written in Python, as a user would write
perception; ``NativeSonarEncoders`` and ``NativeObstacleDistance`` publish the same stimuli
from Rust, with no Python call per iteration, for the in-process simulator."""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from dsh import _core
from dsh.robot import Robot, from_robot_frame, sonar_points, to_robot_frame
from dsh.robots import SimRobot
from dsh.schema import PerceptualSchema


def distance_in_direction(
    points: np.ndarray, direction: float, half_width: float, body_radius: float
) -> float:
    """Free distance (m) from the robot's body along ``direction`` (robot frame, rad) within a
    corridor of ``half_width``: how far the robot could drive that way. ``inf`` when clear."""
    if len(points) == 0:
        return math.inf
    c, s = math.cos(direction), math.sin(direction)
    forward = points[:, 0] * c + points[:, 1] * s
    lateral = -points[:, 0] * s + points[:, 1] * c
    ahead = (forward > 0.0) & (np.abs(lateral) < half_width)
    if not ahead.any():
        return math.inf
    return max(0.0, float(forward[ahead].min()) - body_radius)


def side_clearances(
    points: np.ndarray, direction: float, spread: float = 1.6, none: float = 5.0
) -> tuple[float, float]:
    """(left, right): the range (m, from the robot's centre) of the nearest echo on each side
    of ``direction``, within ``spread`` rad of it; ``none`` for a side with no echo. A detour
    goes round by the freer side."""
    if len(points) == 0:
        return none, none
    bearing = np.arctan2(points[:, 1], points[:, 0]) - direction
    bearing = np.arctan2(np.sin(bearing), np.cos(bearing))
    r = np.hypot(points[:, 0], points[:, 1])
    on_left = (bearing > 0) & (bearing < spread)
    on_right = (bearing <= 0) & (bearing > -spread)
    left = float(r[on_left].min()) if on_left.any() else none
    right = float(r[on_right].min()) if on_right.any() else none
    return left, right


class EchoMemory:
    """A short memory of sonar echoes in the odometry frame, as the Rust collector keeps
    (``dsh-schemas``' ``echoes.rs``, which says why): single-ray sonars miss what lies between
    their rays, but the rays swept over it a moment ago; and a disc's latest reading placed at
    the current pose is off by as much as the robot moved since the disc fired."""

    def __init__(self) -> None:
        self._last: np.ndarray | None = None
        self._heard: np.ndarray = np.zeros(0)  # when each disc last read something new
        self._echoes: list[tuple[float, float, float]] = []  # (time, x, y), oldest first

    def update(
        self,
        now: float,
        pose: tuple[float, float, float],
        ranges: np.ndarray,
        mounts: np.ndarray,
        memory: float,
        max_range: float = 4.9,
    ) -> np.ndarray:
        """The remembered echoes younger than ``memory`` s (oldest first), then this scan's
        echo points of the discs with nothing new within ``memory``, in the robot frame at
        ``pose`` (a reading that differs from its disc's previous one is new)."""
        self._echoes = [e for e in self._echoes if now - e[0] <= memory]
        if len(self._heard) != len(ranges):
            self._heard = np.full(len(ranges), -math.inf)
        same = self._last is not None and len(self._last) == len(ranges)
        new = ~(ranges == self._last) if same else np.ones(len(ranges), dtype=bool)
        self._heard[new] = now
        if memory > 0.0:
            heard = sonar_points(np.where(new, ranges, np.inf), mounts, max_range)
            self._echoes.extend((now, wx, wy) for wx, wy in from_robot_frame(heard, pose))
        self._last = np.array(ranges, dtype=np.float64)
        remembered = to_robot_frame([(e[1], e[2]) for e in self._echoes], pose)
        quiet = (now - self._heard > memory) if memory > 0.0 else np.ones(len(ranges), dtype=bool)
        scan = sonar_points(np.where(quiet, ranges, np.inf), mounts, max_range)
        return np.vstack((remembered, scan))


class RobotPerception(PerceptualSchema):
    """A perceptual schema that reads a robot's ``streams``: it attends to them while awake
    (``Robot.attend``), so a network robot receives them only then."""

    streams: ClassVar[tuple[str, ...]] = ()
    robot: Robot

    def on_activate(self) -> None:
        self.robot.attend(self.name, self.streams)

    def on_deactivate(self) -> None:
        self.robot.ignore(self.name)


class SonarEncoders(RobotPerception):
    """The paper's first perceptual schema: collects sonar and encoder data.

    Publishes ``sonar`` (ranges, m), ``points`` (the echo points of this scan and the new
    echoes of the last ``memory`` s, 1.0, in the robot frame: see ``EchoMemory``) and ``pose``
    (odometry, [x, y, theta]). Bumpers have their own schema (``BumperContact``).
    """

    period = 0.1
    streams = ("sonar", "encoders")

    def __init__(self, robot: Robot, name: str = "sensors") -> None:
        super().__init__(name)
        self.robot = robot
        self._memory = EchoMemory()

    def iteration(self) -> None:
        ranges = np.asarray(self.robot.sonar(), dtype=np.float64)
        x, y, theta = self.robot.odometry()
        pose = (float(x), float(y), float(theta))
        points = self._memory.update(
            self.now,
            pose,
            ranges,
            np.asarray(self.robot.sonar_poses()),
            float(self.params.get("memory", 1.0)),
        )
        self.publish(sonar=ranges, points=points, pose=list(pose))


class ObstacleDistance(PerceptualSchema):
    """The paper's second perceptual schema: distance to the closest obstacle in a direction.

    The direction (robot frame, rad) is a modulation parameter its parent sets, as gotopoint
    sets it to the goal angle. Parameters: ``direction`` (0), ``half_width`` (0.3 m, the
    corridor the robot needs). Publishes ``distance`` (m, ``inf`` when clear), ``direction``,
    and ``left`` and ``right`` (``side_clearances``: the nearest echo on each side of the
    direction, for a detour). Reads the collector's stimuli, and holds it.
    """

    period = 0.1

    def __init__(self, robot: Robot, name: str = "obstacle", sensors: str = "sensors") -> None:
        super().__init__(name)
        self.sensors = sensors
        self.body_radius = _body_radius(robot)

    def iteration(self) -> None:
        self.wake(self.sensors)
        points = self.stimulus(self.sensors, "points")
        if points is None:
            return
        direction = float(self.params.get("direction", 0.0))
        half_width = float(self.params.get("half_width", 0.3))
        d = distance_in_direction(points.value, direction, half_width, self.body_radius)
        left, right = side_clearances(points.value, direction)
        self.publish(distance=d, direction=direction, left=left, right=right)


def _body_radius(robot: Robot) -> float:
    """The sonar ring sits on the body's edge: distances are measured from it."""
    poses = np.asarray(robot.sonar_poses())
    return float(np.hypot(poses[:, 0], poses[:, 1]).mean())


class NativeSonarEncoders(PerceptualSchema):
    """``SonarEncoders`` written in Rust: the same stimuli (``sonar``, ``points``, ``pose``),
    with no Python call per iteration. For the in-process simulator (a ``SimRobot``)."""

    period = 0.1

    def __init__(self, robot: SimRobot, name: str = "sensors") -> None:
        if not isinstance(robot, SimRobot):
            raise TypeError(
                f"NativeSonarEncoders reads the in-process simulator, not {robot!r}: "
                "use SonarEncoders for other robots"
            )
        super().__init__(name)
        self.robot = robot

    def _native(self) -> _core.NativeSchema:
        return _core.native_sonar_encoders(self.robot.world._core, self.robot.robot.index)


class NativeObstacleDistance(PerceptualSchema):
    """``ObstacleDistance`` written in Rust: the same parameters and stimuli, over the echo
    points of a ``NativeSonarEncoders``."""

    period = 0.1

    def __init__(self, robot: Robot, name: str = "obstacle", sensors: str = "sensors") -> None:
        super().__init__(name)
        self.sensors = sensors
        self.body_radius = _body_radius(robot)

    def _native(self) -> _core.NativeSchema:
        return _core.native_obstacle_distance(self.sensors, self.body_radius)


class BumperContact(RobotPerception):
    """Publishes ``contact`` (a bumper pressed, or a wheel stalled for ``stall_time`` s, 0.5),
    ``segments`` (10 booleans: 5 front, then 5 rear), ``front`` (the contact is at the front),
    ``left`` (it is on the robot's left) and ``recent``: a contact within the last ``memory``
    seconds (1.5), the latch a reflex backs off on after the touch itself has ended. A stall
    must last a while because some robots only estimate it (the network robot, from its
    encoders, which lag behind a command while the robot accelerates)."""

    period = 0.1
    streams = ("bumpers", "encoders")  # the network robot estimates a stall from its encoders

    def __init__(self, robot: Robot, name: str = "bumpers") -> None:
        super().__init__(name)
        self.robot = robot
        self._last: float | None = None
        self._stalled_since: float | None = None
        self._front, self._left = True, False

    def iteration(self) -> None:
        segments = [bool(s) for s in self.robot.bumpers()]
        if not self.robot.stalled():
            self._stalled_since = None
        elif self._stalled_since is None:
            self._stalled_since = self.now
        stall_time = float(self.params.get("stall_time", 0.5))
        stalled = self._stalled_since is not None and self.now - self._stalled_since >= stall_time
        contact = any(segments) or stalled
        if contact:
            self._last = self.now
            front, rear = segments[:5], segments[5:]
            if any(segments):
                # Front segments count from the left, rear ones from the right (ARIA's order).
                self._front = any(front)
                self._left = any(front[:2]) if self._front else any(rear[3:])
        memory = float(self.params.get("memory", 1.5))
        recent = self._last is not None and self.now - self._last <= memory
        self.publish(
            contact=contact,
            segments=segments,
            front=self._front,
            left=self._left,
            recent=recent,
        )


class NativeBumperContact(PerceptualSchema):
    """``BumperContact`` written in Rust: the same parameters and stimuli, for the in-process
    simulator (a ``SimRobot``)."""

    period = 0.1

    def __init__(self, robot: SimRobot, name: str = "bumpers") -> None:
        if not isinstance(robot, SimRobot):
            raise TypeError(f"NativeBumperContact reads the in-process simulator, not {robot!r}")
        super().__init__(name)
        self.robot = robot

    def _native(self) -> _core.NativeSchema:
        return _core.native_bumper_contact(self.robot.world._core, self.robot.robot.index)


class LaserScan(RobotPerception):
    """Publishes ``ranges`` (m, right to left over 180 degrees) when the robot has a laser."""

    period = 0.1
    streams = ("laser",)

    def __init__(self, robot: Robot, name: str = "laser") -> None:
        super().__init__(name)
        self.robot = robot

    def iteration(self) -> None:
        scan = self.robot.laser()
        if scan is not None:
            self.publish(ranges=scan)


class CameraFrames(PerceptualSchema):
    """Publishes ``frame`` (H x W x 3 RGB). Only while someone holds it: images cost, and
    attention means nobody pays for stimuli nobody needs."""

    period = 0.2

    def __init__(self, robot: Robot, name: str = "camera") -> None:
        super().__init__(name)
        self.robot = robot

    def iteration(self) -> None:
        frame = self.robot.camera()
        if frame is not None:
            self.publish(frame=frame)
