"""Perceptual schemas over a robot: the sonar and encoder collector, obstacle distance in a
direction, bumper contact, laser, camera frames.

``SonarEncoders`` and ``ObstacleDistance`` are written in Python, as a user would write
perception; ``NativeSonarEncoders`` and ``NativeObstacleDistance`` publish the same stimuli
from Rust, with no Python call per iteration, for the in-process simulator and a robot behind
the otos server."""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
import numpy.typing as npt

from dsh import _core
from dsh.errors import InvalidTypeError
from dsh.robot import Robot
from dsh.robot.native import OtosSource, Ros2Source, SimSource, source_of
from dsh.schema import ROBOT, Param, PerceptualSchema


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


#: How far (m) the body's corners swing per radian of turning on the spot: a turn counts as
#: that much motion for the memories that forget by motion (``Odometer``).
TURN_REACH = 0.33


class Odometer:
    """The way the robot has driven so far (m, turns counted by ``TURN_REACH``), from the poses
    it is given (``dsh-schemas``' ``odometer.rs``, which says why)."""

    def __init__(self) -> None:
        self._moved = 0.0
        self._pose: tuple[float, float, float] | None = None

    def advance(self, pose: tuple[float, float, float]) -> float:
        """Takes the robot's pose now (odometry) and gives the way driven so far."""
        if self._pose is not None:
            (x, y, theta), (px, py, pt) = pose, self._pose
            turned = math.atan2(math.sin(theta - pt), math.cos(theta - pt))
            self._moved += math.hypot(x - px, y - py) + TURN_REACH * abs(turned)
        self._pose = pose
        return self._moved


#: How far (m) the robot moves before the echo memory forgets an echo, by default
#: (``echoes.rs`` says why).
ECHO_MEMORY = 0.5
#: The echoes heard within this (s) are the recent ones, whose faces the guard continues.
ECHO_RECENT = 1.0
#: The echo memory (``EchoMemory``): a new reading's ray sees through a remembered echo within
#: ``ECHO_RAY_HALF_WIDTH`` m of it laterally and ``ECHO_SEE_THROUGH`` m short of what it met; a
#: disc's new echo replaces those it heard within ``ECHO_SAME_PLACE`` m of motion.
ECHO_RAY_HALF_WIDTH, ECHO_SEE_THROUGH, ECHO_SAME_PLACE = 0.04, 0.1, 0.01
#: A robot that has stood this long (s), within ``ECHO_STILL`` m of motion, keeps only what
#: it heard while standing (``echoes.rs`` says why).
ECHO_STANDING_PATIENCE, ECHO_STILL = 3.0, 0.05


class EchoMemory:
    """A memory of sonar echoes in the odometry frame, as the Rust collector keeps it
    (``dsh-schemas``' ``echoes.rs``, which says why, operation for operation): single-ray sonars
    miss what lies between their rays, but the rays swept over it a moment ago. An echo is
    forgotten by motion, not by time: once the robot has moved ``memory`` m since it was heard,
    or once a new reading's ray passes through where it lay; a disc's new echo replaces what it
    heard from the same place."""

    def __init__(self) -> None:
        self._last: list[float] = []
        self._heard: list[float | None] = []  # the way driven when each disc last read anew
        self._echoes: list[tuple[float, float, int, float, float]] = []  # x, y, disc, way, time
        self._odometer = Odometer()
        self._standing: tuple[float, float] | None = None  # way driven, standing since
        #: Where the echoes heard within the last ``ECHO_RECENT`` s begin in the last update's
        #: points (the guard continues the faces of these only: ``echoes.rs`` says why).
        self.recent_from = 0

    def update(
        self,
        now: float,
        pose: tuple[float, float, float],
        ranges: np.ndarray,
        mounts: np.ndarray,
        memory: float,
        max_range: float = 4.9,
    ) -> np.ndarray:
        """The remembered echoes (oldest first), then this scan's echo points of the discs
        whose last new echo is forgotten, in the robot frame at ``pose`` (a reading that
        differs from its disc's previous one is new); ``memory`` is how far (m) the robot
        moves before it forgets an echo."""
        moved = self._odometer.advance(pose)
        start, since = moved, now
        if self._standing is not None and moved - self._standing[0] < ECHO_STILL:
            start, since = self._standing
        self._standing = (start, since)
        if now - since >= ECHO_STANDING_PATIENCE:
            self._echoes = [e for e in self._echoes if e[3] >= start]
        x, y, theta = pose
        s, c = math.sin(theta), math.cos(theta)
        r = [float(v) for v in np.asarray(ranges, dtype=np.float64)]
        discs = np.asarray(mounts, dtype=np.float64).reshape(-1, 3).tolist()
        new = [i >= len(self._last) or self._last[i] != r[i] for i in range(len(r))]

        def robot(wx: float, wy: float) -> tuple[float, float]:
            dx, dy = wx - x, wy - y
            return c * dx + s * dy, -s * dx + c * dy

        def seen_through(px: float, py: float) -> bool:
            for ri, (mx, my, mt), is_new in zip(r, discs, new, strict=True):
                ms, mc = math.sin(mt), math.cos(mt)
                dx, dy = px - mx, py - my
                along, lateral = dx * mc + dy * ms, -dx * ms + dy * mc
                if (
                    is_new
                    and 0.0 < along < ri - ECHO_SEE_THROUGH
                    and abs(lateral) < ECHO_RAY_HALF_WIDTH
                ):
                    return True
            return False

        self._echoes = [
            e
            for e in self._echoes
            if moved - e[3] <= memory and not seen_through(*robot(e[0], e[1]))
        ]
        self._heard = (self._heard + [None] * len(r))[: len(r)]
        scan = [
            (mx + ri * math.cos(mt), my + ri * math.sin(mt))
            if math.isfinite(ri) and ri < max_range
            else None
            for ri, (mx, my, mt) in zip(r, discs, strict=True)
        ]
        for disc, p in enumerate(scan):
            if not new[disc]:
                continue
            self._heard[disc] = moved
            if memory > 0.0 and p is not None:
                self._echoes = [
                    e for e in self._echoes if e[2] != disc or moved - e[3] >= ECHO_SAME_PLACE
                ]
                wx, wy = x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]
                self._echoes.append((wx, wy, disc, moved, now))
        self._last = r
        out = [robot(e[0], e[1]) for e in self._echoes]
        self.recent_from = sum(1 for e in self._echoes if now - e[4] > ECHO_RECENT)
        out.extend(
            p
            for p, h in zip(scan, self._heard, strict=True)
            if p is not None and (memory <= 0.0 or h is None or moved - h > memory)
        )
        return np.array(out, dtype=np.float64).reshape(-1, 2)


#: How far apart (m) the laser's echo points are kept, at least (``dsh-schemas``' ``points.rs``).
LASER_SPACING = 0.05


def laser_points(
    ranges: npt.ArrayLike,
    mount: tuple[float, float, float],
    start: float,
    step: float,
    max_range: float = 4.9,
) -> np.ndarray:
    """The echo points (robot frame, an (M, 2) array) of a laser scan from ``mount``: ranges
    from ``start`` (rad, laser frame) every ``step``; those at or beyond ``max_range`` (or not
    finite) have none, and one within ``LASER_SPACING`` of the last one kept is left out (a
    laser's beams are dense, and the guard tests every point at every pose it drives)."""
    mx, my, mtheta = mount
    out: list[tuple[float, float]] = []
    for i, r in enumerate(np.asarray(ranges, dtype=np.float64).tolist()):
        if not (math.isfinite(r) and r < max_range):
            continue
        a = mtheta + start + step * i
        x, y = mx + r * math.cos(a), my + r * math.sin(a)
        if out and math.hypot(x - out[-1][0], y - out[-1][1]) < LASER_SPACING:
            continue
        out.append((x, y))
    return np.array(out, dtype=np.float64).reshape(-1, 2)


#: The laser memory (``LaserMemory``): how near the robot (m) points are kept, one a square
#: of ``LASER_CELL`` m; a beam sees through a point at least ``LASER_SEE_THROUGH`` m short of
#: what it met.
LASER_REACH, LASER_CELL, LASER_SEE_THROUGH = 1.0, 0.05, 0.1


class LaserMemory:
    """What the laser saw near the robot, remembered out of view (``dsh-schemas``'
    ``laser_memory.rs``, which says why, operation for operation): the points of each scan
    within ``LASER_REACH`` of the robot, in the odometry frame, forgotten once the robot has
    moved ``memory`` m since (a turn counting as far as the body's corners swing) or once a
    beam passes through where they lay."""

    def __init__(self) -> None:
        self._points: list[tuple[float, float, float]] = []  # (x, y, way driven)
        self._odometer = Odometer()

    def update(
        self,
        pose: tuple[float, float, float],
        seen: np.ndarray,
        ranges: npt.ArrayLike,
        geometry: tuple[tuple[float, float, float], float, float],
        memory: float,
    ) -> np.ndarray:
        """The remembered points near the robot (the scan's among them), then the scan's
        points ``seen`` beyond the reach, robot frame; ``geometry`` is the scan's (mount,
        first bearing, step)."""
        moved = self._odometer.advance(pose)
        x, y, theta = pose
        s, c = math.sin(theta), math.cos(theta)
        r = [float(v) for v in np.asarray(ranges, dtype=np.float64)]
        (mx, my, mt), start, step = geometry

        def robot(wx: float, wy: float) -> tuple[float, float]:
            dx, dy = wx - x, wy - y
            return c * dx + s * dy, -s * dx + c * dy

        def see_through(p: tuple[float, float]) -> bool:
            dx, dy = p[0] - mx, p[1] - my
            b = math.atan2(dy, dx) - mt
            k = round((math.atan2(math.sin(b), math.cos(b)) - start) / step)
            if not 0 <= k < len(r):
                return False
            beam = r[k] if math.isfinite(r[k]) else math.inf
            return math.hypot(dx, dy) < beam - LASER_SEE_THROUGH

        self._points = [
            q for q in self._points if moved - q[2] <= memory and not see_through(robot(q[0], q[1]))
        ]
        points = [(float(px), float(py)) for px, py in np.asarray(seen).reshape(-1, 2)]
        near = [math.hypot(px, py) <= LASER_REACH for px, py in points]
        if memory > 0.0:

            def cell(wx: float, wy: float) -> tuple[int, int]:
                return round(wx / LASER_CELL), round(wy / LASER_CELL)

            for (px, py), n in zip(points, near, strict=True):
                if not n:
                    continue
                wx, wy = x + c * px - s * py, y + s * px + c * py
                key = cell(wx, wy)
                self._points = [q for q in self._points if cell(q[0], q[1]) != key]
                self._points.append((wx, wy, moved))
        out = [robot(q[0], q[1]) for q in self._points]
        out.extend(p for p, n in zip(points, near, strict=True) if memory <= 0.0 or not n)
        return np.array(out, dtype=np.float64).reshape(-1, 2)


def reads_laser(params: dict, sonar_discs: int) -> bool:
    """Whether a collector reads the laser: its ``laser`` parameter, else when the robot has
    no sonar ring to read."""
    return bool(params["laser"]) if "laser" in params else sonar_discs == 0


#: The collector's parameters and stimuli (``SonarEncoders``, ``NativeSonarEncoders``).
COLLECTOR_PARAMETERS = {
    "memory": Param(ECHO_MEMORY, "the motion after which an echo is forgotten", "m", (float,)),
    "laser": Param(None, "read the laser too (default: when the robot has no sonar)", "", (bool,)),
    "laser_range": Param(4.9, "the farthest laser reading that makes a point", "m", (float,)),
    "laser_memory": Param(
        1.0, "the motion after which a laser point out of view is forgotten", "m", (float,)
    ),
}
COLLECTOR_PUBLISHES = ("sonar", "points", "sonar_points", "recent_points", "pose", "link_age")
#: The obstacle distance's (``ObstacleDistance``, ``NativeObstacleDistance``).
OBSTACLE_PARAMETERS = {
    "direction": Param(0.0, "where to look, robot frame", "rad", (float,)),
    "half_width": Param(0.3, "half the width of the way looked along", "m", (float,)),
}
OBSTACLE_PUBLISHES = ("distance", "direction", "left", "right")
#: Bumper contact's (``BumperContact``, ``NativeBumperContact``).
BUMPER_PARAMETERS = {
    "stall_time": Param(0.5, "a stall this long counts as a contact", "s", (float,)),
    "memory": Param(1.5, "how long after a touch it is still recent", "s", (float,)),
}
BUMPER_PUBLISHES = ("contact", "segments", "front", "left", "recent")


class RobotPerception(PerceptualSchema):
    """A perceptual schema that reads a robot's ``streams``: it attends to them while awake
    (``Robot.attend``), so a network robot receives them only then. With ``"robot"`` in its
    ``follows``, each new reading of them makes its next turn due at once, on a robot that
    tells (``Robot.trigger_on``: a ROS 2 robot)."""

    streams: ClassVar[tuple[str, ...]] = ()
    robot: Robot

    def on_activate(self) -> None:
        self.robot.attend(self.name, self.streams)
        if ROBOT in self.follows:
            self.robot.trigger_on(self.name, self._h.trigger())

    def on_deactivate(self) -> None:
        self.robot.ignore(self.name)


class SonarEncoders(RobotPerception):
    """The paper's first perceptual schema: collects sonar and encoder data.

    Publishes ``sonar`` (ranges, m), ``points`` (the echo points of this scan and the new
    echoes heard within the last ``memory`` m of motion, 0.5, in the robot frame: see
    ``EchoMemory``) and ``pose`` (odometry, [x, y, theta]). With ``laser`` (a parameter; by
    default when the robot has no sonar ring) the points of the laser's latest scan within
    ``laser_range`` (4.9 m) come after the sonar's (``laser_points``), those near the robot
    remembered out of view for ``laser_memory`` m of motion (1.0; ``LaserMemory``).
    ``sonar_points`` are the sonar's echoes of the last second alone (the guard continues
    their faces, not a laser's, which it hears all along); ``recent_points`` are those and the
    laser's (what the robot senses now: navigate marks them on its plan). Bumpers have their
    own schema (``BumperContact``).
    """

    period = 0.1
    parameters = COLLECTOR_PARAMETERS
    publishes = COLLECTOR_PUBLISHES
    streams = ("sonar", "encoders")

    def __init__(self, robot: Robot, name: str = "sensors") -> None:
        super().__init__(name)
        self.robot = robot
        self._memory = EchoMemory()
        self._laser = LaserMemory()

    def on_activate(self) -> None:
        # The laser stream only for a collector that reads it: attention costs on the wire.
        laser = reads_laser(self.params, len(self.robot.sonar_poses()))
        self.robot.attend(self.name, (*self.streams, "laser") if laser else self.streams)

    def iteration(self) -> None:
        ranges = np.asarray(self.robot.sonar(), dtype=np.float64)
        x, y, theta = self.robot.odometry()
        pose = (float(x), float(y), float(theta))
        mounts = np.asarray(self.robot.sonar_poses(), dtype=np.float64).reshape(-1, 3)
        params = self.params
        memory = float(params.get("memory", ECHO_MEMORY))
        points = self._memory.update(self.now, pose, ranges, mounts, memory)
        # The guard continues the faces of the recent ones only (see echoes.rs).
        sonar_points = points[self._memory.recent_from :]
        scan = self.robot.laser() if reads_laser(params, len(mounts)) else None
        recent = sonar_points  # what the robot senses now: these, and the laser's
        if scan is not None:
            mount, start, step = self.robot.laser_geometry(len(scan))
            max_range = float(params.get("laser_range", 4.9))
            seen = laser_points(scan, mount, start, step, max_range)
            memory = float(params.get("laser_memory", 1.0))
            where = (float(mount[0]), float(mount[1]), float(mount[2]))
            near = self._laser.update(pose, seen, scan, (where, start, step), memory)
            points, recent = np.vstack((points, near)), np.vstack((sonar_points, near))
        # How old the robot's news is: infinite while its link is down (gotopoint stops it).
        link_age = self.robot.since_last_reading if self.robot.connected else math.inf
        self.publish(
            sonar=ranges,
            points=points,
            sonar_points=sonar_points,
            recent_points=recent,
            pose=list(pose),
            link_age=float(link_age),
        )


class ObstacleDistance(PerceptualSchema):
    """The paper's second perceptual schema: distance to the closest obstacle in a direction.

    The direction (robot frame, rad) is a modulation parameter its parent sets, as gotopoint
    sets it to the goal angle. Parameters: ``direction`` (0), ``half_width`` (0.3 m, the
    corridor the robot needs). Publishes ``distance`` (m, ``inf`` when clear), ``direction``,
    and ``left`` and ``right`` (``side_clearances``: the nearest echo on each side of the
    direction, for a detour). Reads the collector's ``recent_points`` (or ``points``, from a
    collector without them: what the robot senses now, so a detour ends when the way is
    clear; the guard keeps the body off what the memory holds), and holds it.
    """

    period = 0.1
    parameters = OBSTACLE_PARAMETERS
    publishes = OBSTACLE_PUBLISHES

    def __init__(self, robot: Robot, name: str = "obstacle", sensors: str = "sensors") -> None:
        super().__init__(name)
        self.sensors = sensors
        self.body_radius = _body_radius(robot)

    def iteration(self) -> None:
        self.wake(self.sensors)
        sensors = self.sensors
        points = self.stimulus(sensors, "recent_points") or self.stimulus(sensors, "points")
        if points is None:
            return
        direction = float(self.params.get("direction", 0.0))
        half_width = float(self.params.get("half_width", 0.3))
        d = distance_in_direction(points.value, direction, half_width, self.body_radius)
        left, right = side_clearances(points.value, direction)
        self.publish(distance=d, direction=direction, left=left, right=right)


def _body_radius(robot: Robot) -> float:
    """Distances are measured from the body's edge (``Robot.body_radius``)."""
    return robot.body_radius()


class NativeSonarEncoders(PerceptualSchema):
    """``SonarEncoders`` written in Rust: the same stimuli (``sonar``, ``points``, ``pose``)
    and parameters, with no Python call per iteration. For the in-process simulator (a
    ``SimRobot``), a robot behind the otos server (a ``NetworkRobot``) and a ROS 2 robot (a
    ``Ros2Robot``): it reads the connection's latest readings, and attends to its streams
    while awake."""

    period = 0.1
    parameters = COLLECTOR_PARAMETERS
    publishes = COLLECTOR_PUBLISHES

    def __init__(self, robot: Robot, name: str = "sensors") -> None:
        if not native_collector(robot):
            raise InvalidTypeError(
                f"NativeSonarEncoders reads the in-process simulator or an otos server, not "
                f"{robot!r}: use SonarEncoders for other robots"
            )
        super().__init__(name)
        self.robot = robot

    def _native(self) -> _core.NativeSchema:
        source = self.robot.native_source()
        if isinstance(source, SimSource):
            return _core.native_sonar_encoders(source.world, source.index)
        if isinstance(source, Ros2Source):
            return _core.native_sonar_encoders_ros2(
                source.connection, source.laser_mount, source.origin
            )
        assert isinstance(source, OtosSource)
        return _core.native_sonar_encoders_otos(source.otos, source.model, source.origin)


def native_collector(robot: Robot) -> bool:
    """Whether the Rust collector reads ``robot``: one with a native source (the simulator,
    a robot behind otos, a ROS 2 robot)."""
    return source_of(robot) is not None


class NativeObstacleDistance(PerceptualSchema):
    """``ObstacleDistance`` written in Rust: the same parameters and stimuli, over the echo
    points of a ``NativeSonarEncoders``."""

    period = 0.1
    parameters = OBSTACLE_PARAMETERS
    publishes = OBSTACLE_PUBLISHES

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
    parameters = BUMPER_PARAMETERS
    publishes = BUMPER_PUBLISHES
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
    parameters = BUMPER_PARAMETERS
    publishes = BUMPER_PUBLISHES

    def __init__(self, robot: Robot, name: str = "bumpers") -> None:
        if not in_simulator(robot):
            raise InvalidTypeError(
                f"NativeBumperContact reads the in-process simulator, not {robot!r}"
            )
        super().__init__(name)
        self.robot = robot

    def _native(self) -> _core.NativeSchema:
        source = self.robot.native_source()
        assert isinstance(source, SimSource)
        return _core.native_bumper_contact(source.world, source.index)


def in_simulator(robot: Robot) -> bool:
    """Whether ``robot`` is read in the in-process simulator (its native source is a world)."""
    return isinstance(source_of(robot), SimSource)


class LaserScan(RobotPerception):
    """Publishes ``ranges`` (m, right to left over 180 degrees) when the robot has a laser."""

    publishes = ("ranges",)

    period = 0.1
    streams = ("laser",)

    def __init__(self, robot: Robot, name: str = "laser") -> None:
        super().__init__(name)
        self.robot = robot

    def iteration(self) -> None:
        scan = self.robot.laser()
        if scan is not None:
            self.publish(ranges=scan)


class CameraFrames(RobotPerception):
    """Publishes ``frame`` (H x W x 3 RGB). Only while someone holds it: images cost, and
    attention means nobody pays for stimuli nobody needs (a ROS 2 robot subscribes to its
    camera only then)."""

    publishes = ("frame",)

    period = 0.2
    streams = ("camera",)

    def __init__(self, robot: Robot, name: str = "camera") -> None:
        super().__init__(name)
        self.robot = robot

    def iteration(self) -> None:
        frame = self.robot.camera()
        if frame is not None:
            self.publish(frame=frame)
