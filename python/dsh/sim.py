"""The built-in Pioneer simulator, in process: ARIA maps, robots, sonar, laser, camera.

Everything is in SI units (metres, radians, seconds; x forward, y left, angles
counter-clockwise). The world advances in fixed steps and is deterministic for a seed.

    from dsh import sim

    world = sim.World()                     # the built-in office; or sim.World("my.map")
    robot = world.add_robot()               # a 2002 Pioneer 2-DX at the map's RobotHome
    robot.set_velocity(0.3, 0.1)            # m/s, rad/s
    world.run(2.0)                          # two simulated seconds
    print(robot.pose, robot.odometry, robot.sonar())
    image = robot.camera()                  # (240, 320, 3) uint8 RGB

A ``World`` is the binding's ``dsh._core.SimWorld`` with SI-typed results and checked
arguments; a ``Body`` is one robot in it, by index. ``dsh.robot.SimRobot`` puts a body
behind the robot interface (``dsh.robot.Robot``) that behaviours use; ``Pose`` is that
interface's.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from dsh import _core
from dsh._moved import warn
from dsh.errors import InvalidArgumentError, NoSuchRobotError, UnknownGoalError, did_you_mean
from dsh.robot.interface import Pose

__all__ = [
    "MODELS",
    "Ball",
    "Body",
    "Bumpers",
    "Goal",
    "Pose",
    "RayHit",
    "SonarReadings",
    "Stall",
    "World",
]

#: Robot model names: the 2002 Saphira-era Pioneer 2-DX (default), the ARIA P3-DX and P3-AT.
MODELS: tuple[str, ...] = ("p2dx", "p3dx", "p3at")

#: The colour (RGB) a ball has unless told otherwise: a red that no wall of the maps has.
BALL_COLOR = (230, 40, 30)

#: Bumper segments per ring (front and rear).
BUMPERS_PER_RING = 5


@dataclass(frozen=True)
class Goal:
    """A named place of the map (``Goal``, ``GoalWithHeading`` or ``Dock`` object)."""

    name: str
    pose: Pose
    has_heading: bool


@dataclass(frozen=True)
class Bumpers:
    """Which bumper segments touch something.

    ``front[i]`` is front segment i counted from the left (+54 degrees), ``rear[i]`` rear
    segment i counted from the right (-126 degrees), as ARIA numbers them.
    """

    front: tuple[bool, ...]
    rear: tuple[bool, ...]

    @classmethod
    def from_bits(cls, front: int, rear: int) -> Bumpers:
        """Builds the flags from the bit masks (bit i = segment i)."""
        return cls(
            front=tuple(bool(front >> i & 1) for i in range(BUMPERS_PER_RING)),
            rear=tuple(bool(rear >> i & 1) for i in range(BUMPERS_PER_RING)),
        )

    @property
    def any(self) -> bool:
        """True when any segment is pressed."""
        return any(self.front) or any(self.rear)


@dataclass(frozen=True)
class Stall:
    """Wheel stall flags: set while a commanded move is blocked."""

    left: bool
    right: bool

    @property
    def any(self) -> bool:
        """True when either wheel is stalled."""
        return self.left or self.right


@dataclass(frozen=True)
class SonarReadings:
    """Sonar readings fired since the previous query: disc indices, ranges (m), times (s)."""

    discs: npt.NDArray[np.int64]
    ranges: npt.NDArray[np.float64]
    times: npt.NDArray[np.float64]

    def __len__(self) -> int:
        return len(self.discs)


@dataclass(frozen=True)
class RayHit:
    """The nearest thing a ray met: its distance (m), ``"wall"``, ``"robot"`` or ``"ball"``,
    and the index of the wall segment, robot or ball."""

    distance: float
    kind: str
    index: int


#: Odometry error presets, by name: (translation factor, rotation factor, slip).
#:
#: ``worn_pioneer``: a Pioneer with worn, unevenly inflated tyres. Borenstein and Feng's UMBmark
#: (1996) found a differential-drive robot's systematic odometry error dominated by two
#: things: unequal wheel diameters (a curve on every straight) and an uncertain effective
#: wheelbase (every turn over- or under-counted), the second the larger on pneumatic tyres,
#: whose contact patch moves as they wear and deflate. Odometry here over-counts distance by 2%
#: and turns by 5%, the drift at which navigate without localization no longer arrives
#: (issue 14's measurements), and counts a third of the motion the wheels make while pushing
#: against an obstacle.
ODOMETRY_PRESETS: dict[str, tuple[float, float, float]] = {
    "worn_pioneer": (0.02, 0.05, 0.33),
}


class World:
    """A simulated world: one map (an ARIA ``.map`` file, or the built-in office when ``map`` is
    None) and any number of robots, advanced by :meth:`step`.

    ``seed`` fixes every noise stream; ``dt`` is the step length (s). Sonar: ``sonar_mode`` is
    ``"single"`` (one ray, as MobileSim), ``"cone"`` (closest of ``cone_rays`` rays over
    ``cone_fov`` rad) or ``"specular"`` (one ray whose echo is lost on surfaces met more than
    ``specular_incidence`` rad off their normal; an unsourced, tunable threshold);
    ``sonar_timing`` is ``"firmware"`` (one disc per array every 40 ms) or
    ``"every_step"``; ``sonar_noise`` is the uniform noise half-width (m). Odometry error:
    ``odometry_error`` is ``"each_update"`` (MobileSim), ``"random_init"`` (factors drawn once:
    systematic drift), ``"none"``, or ``"fixed"`` (``trans_error`` and ``rot_error`` are the
    factors themselves, signed), with relative magnitudes ``trans_error`` and ``rot_error``;
    ``odometry_slip`` (0..1) is the share of a blocked motion odometry still counts while the
    robot is stalled or a bumper is pressed (the wheels slip; 0 as MobileSim). The preset
    ``odometry_error="worn_pioneer"`` (``ODOMETRY_PRESETS``) is a worn Pioneer: see there.
    ``include_points`` makes the map's DATA points obstacles.

    Raises FileNotFoundError or OSError when the map cannot be read, ValueError (naming the
    line) when it is malformed or a setting is invalid.
    """

    def __init__(
        self,
        map: str | os.PathLike[str] | None = None,
        *,
        seed: int = 0,
        dt: float = 0.01,
        sonar_mode: str = "single",
        cone_rays: int = 5,
        cone_fov: float = math.radians(30.0),
        specular_incidence: float = math.radians(45.0),
        sonar_timing: str = "firmware",
        sonar_noise: float = 0.0005,
        odometry_error: str = "each_update",
        trans_error: float = 0.0075,
        rot_error: float = 0.0075,
        odometry_slip: float = 0.0,
        include_points: bool = False,
    ) -> None:
        preset = ODOMETRY_PRESETS.get(odometry_error)
        if preset is not None:
            odometry_error = "fixed"
            trans_error, rot_error, odometry_slip = preset
        self._core: Any = _core.SimWorld(
            None if map is None else os.fspath(map),
            seed=seed,
            dt=dt,
            sonar_mode=sonar_mode,
            cone_rays=cone_rays,
            cone_fov=cone_fov,
            specular_incidence=specular_incidence,
            sonar_timing=sonar_timing,
            sonar_noise=sonar_noise,
            odometry_error=odometry_error,
            trans_error=trans_error,
            rot_error=rot_error,
            odometry_slip=odometry_slip,
            include_points=include_points,
        )
        self._robots: list[Body] = []

    @property
    def core(self) -> Any:
        """The binding's world (``dsh._core.SimWorld``) this one wraps: what the library's
        Rust schemas are given (``dsh.robot.native.SimSource``)."""
        return self._core

    def __repr__(self) -> str:
        robots, segments = len(self._robots), self.segment_count
        return f"<World t={self.time:.3f} s, {robots} robots, {segments} segments>"

    def add_robot(
        self,
        model: str = "p2dx",
        pose: Pose | tuple[float, float, float] | None = None,
        *,
        sonar: bool = True,
    ) -> Body:
        """Adds a robot of ``model`` (one of :data:`MODELS`) at ``pose``, or at the map's home
        (first RobotHome, else Dock, else the origin) when None; ``sonar=False`` leaves out
        its sonar ring (a robot that senses by its laser alone)."""
        where = None if pose is None else tuple(_pose_floats(pose))
        index = self._core.add_robot(model, where, sonar)
        robot = Body(self, index)
        self._robots.append(robot)
        return robot

    @property
    def robots(self) -> list[Body]:
        """The robots, in the order they were added."""
        return list(self._robots)

    def robot(self, index: int) -> Body:
        """The robot with this index (NoSuchRobotError, an IndexError, if there is none)."""
        if not 0 <= index < len(self._robots):
            raise NoSuchRobotError(f"no robot {index}: the world has {len(self._robots)} robots")
        return self._robots[index]

    def poses(self) -> npt.NDArray[np.float64]:
        """The true poses of all robots, an (n, 3) array of (x, y, theta) by robot index."""
        return self._core.poses()

    def step(self, n: int = 1) -> None:
        """Advances ``n`` steps of :attr:`dt` seconds."""
        if n < 0:
            raise InvalidArgumentError(f"invalid step count: {n}")
        self._core.step(n)

    def run(self, seconds: float) -> None:
        """Advances by ``seconds`` of simulated time (rounded to whole steps)."""
        if not math.isfinite(seconds) or seconds < 0:
            raise InvalidArgumentError(f"invalid duration: {seconds}")
        self.step(round(seconds / self.dt))

    @property
    def time(self) -> float:
        """Simulated time (s) since creation or the last :meth:`reset`."""
        return float(self._core.time)

    @property
    def dt(self) -> float:
        """The step length (s)."""
        return float(self._core.dt)

    @property
    def steps(self) -> int:
        """Steps taken since creation or the last :meth:`reset`."""
        return int(self._core.steps)

    def reset(self) -> None:
        """Restores the world to just after the robots were added: time zero, start poses,
        fresh sensors and re-seeded noise, so a run replays exactly."""
        self._core.reset()

    @property
    def home(self) -> Pose:
        """The map's home pose, where :meth:`add_robot` puts robots by default."""
        return Pose(*self._core.home())

    def goals(self) -> list[Goal]:
        """The map's goals (``Goal``, ``GoalWithHeading``, ``Dock``), in file order."""
        return [Goal(name, Pose(x, y, t), bool(h)) for name, x, y, t, h in self._core.goals()]

    def goal(self, name: str) -> Goal:
        """The goal called ``name`` (KeyError if the map has none)."""
        for g in self.goals():
            if g.name == name:
                return g
        names = [g.name for g in self.goals()]
        raise UnknownGoalError(
            f"no goal named {name!r}{did_you_mean(name, names)}; the map has "
            + (", ".join(repr(n) for n in names) or "none")
        )

    def lines(self) -> npt.NDArray[np.float64]:
        """The map's wall segments, an (n, 4) array of (x1, y1, x2, y2)."""
        return self._core.lines()

    def boxes(self) -> npt.NDArray[np.float64]:
        """The map's solid boxes, an (n, 4, 2) array of corners (with those added since)."""
        return self._core.boxes()

    def add_box(
        self,
        x1: float,
        y1: float,
        x2: float,
        y2: float,
        *,
        color: tuple[int, int, int] | None = None,
    ) -> None:
        """Drops a solid box with opposite corners (x1, y1) and (x2, y2) (m) into the world: the
        sensors see it and the robots meet it from the next step on; the camera draws it in
        ``color`` (RGB; the boxes' green by default). A planner made from the world before
        (``GridPlanner.from_world``) does not know it. ValueError on bad corners."""
        rgb = None if color is None else (int(color[0]), int(color[1]), int(color[2]))
        self._core.add_box(float(x1), float(y1), float(x2), float(y2), rgb)

    def add_ball(
        self,
        x: float,
        y: float,
        *,
        radius: float = 0.1,
        color: tuple[int, int, int] = BALL_COLOR,
        path: Sequence[tuple[float, float]] | None = None,
        speed: float = 0.0,
    ) -> Ball:
        """Adds a coloured ball on the floor at (x, y) (m): the camera draws it (a shaded
        sphere of ``color``, RGB), the sonar and laser hear it, the robots meet it. With
        ``path`` (points, looped) and ``speed`` (m/s) it rolls from point to point, waiting
        while a robot is in its way. ValueError on a bad radius (0.01 to 1 m), speed (0 to 10
        m/s) or point."""
        points = [(float(px), float(py)) for px, py in path or ()]
        r, g, b = (int(c) for c in color)
        index = self._core.add_ball(float(x), float(y), float(radius), (r, g, b), points, speed)
        return Ball(self, index)

    def balls(self) -> list[Ball]:
        """The balls, in the order they were added."""
        return [Ball(self, i) for i in range(len(self._core.balls()))]

    @property
    def segment_count(self) -> int:
        """Static segments the sensors see (walls, box sides, points)."""
        return int(self._core.segment_count)

    def cast_ray(
        self,
        origin: tuple[float, float],
        theta: float,
        max_range: float = 30.0,
        exclude: Body | None = None,
    ) -> RayHit | None:
        """The nearest wall, robot or ball on the ray from ``origin`` at heading ``theta`` within
        ``max_range``, skipping ``exclude``; None when nothing is hit."""
        hit = self._core.cast_ray(
            float(origin[0]),
            float(origin[1]),
            theta,
            max_range,
            None if exclude is None else exclude.index,
        )
        return None if hit is None else RayHit(*hit)


class Ball:
    """A ball of a :class:`World` (from :meth:`World.add_ball`)."""

    def __init__(self, world: World, index: int) -> None:
        self.world = world
        self.index = index

    def pose(self) -> tuple[float, float]:
        """Where the ball truly is (m)."""
        x, y, _, _ = self.world._core.balls()[self.index]
        return (x, y)

    @property
    def radius(self) -> float:
        """Its radius (m)."""
        return self.world._core.balls()[self.index][2]

    @property
    def color(self) -> tuple[int, int, int]:
        """Its colour (RGB)."""
        return self.world._core.balls()[self.index][3]

    def __repr__(self) -> str:
        x, y = self.pose()
        return f"<dsh.sim.Ball {self.index} at ({x:.2f}, {y:.2f})>"


class Body:
    """A robot's body in a :class:`World`: commands in, sensors out, and the ground truth.
    Get one from :meth:`World.add_robot`; ``dsh.robot.SimRobot(body)`` is the robot
    behaviours drive."""

    def __init__(self, world: World, index: int) -> None:
        self.world = world
        self.index = index

    def __repr__(self) -> str:
        return f"<Body {self.index} {self.model} at {self.pose}>"

    @property
    def _w(self) -> Any:
        return self.world._core

    @property
    def model(self) -> str:
        """The model name ("p2dx", "p3dx" or "p3at")."""
        return str(self._w.model_name(self.index))

    def set_velocity(self, v: float, w: float) -> None:
        """Commands translational speed ``v`` (m/s) and rotational speed ``w`` (rad/s); they are
        clamped to the limits and reached at the acceleration limits."""
        self._w.set_velocity(self.index, v, w)

    def stop(self) -> None:
        """Commands zero speed; the robot decelerates at its limits."""
        self._w.stop(self.index)

    def set_heading(self, theta: float) -> None:
        """Turns to the absolute odometry heading ``theta`` (rad), then stops turning."""
        self._w.set_heading(self.index, theta)

    def move_by(self, distance: float) -> None:
        """Drives ``distance`` metres (negative: backwards), then stops."""
        self._w.move_by(self.index, distance)

    @property
    def limits(self) -> dict[str, float]:
        """Speed and acceleration limits: max_trans_vel, max_rot_vel, trans_accel, trans_decel,
        rot_accel, rot_decel (SI units)."""
        return dict(self._w.limits(self.index))

    def set_limits(self, **limits: float) -> None:
        """Changes some of the limits by name (see :attr:`limits`); each must be positive."""
        self._w.set_limits(self.index, **limits)

    @property
    def velocity(self) -> tuple[float, float]:
        """The actual translational (m/s) and rotational (rad/s) speed."""
        v, w = self._w.velocity(self.index)
        return float(v), float(w)

    def command(self) -> tuple[float, float] | None:
        """The commanded translational (m/s) and rotational (rad/s) speed, whoever gave it
        (a Python schema, a Rust one); None while an axis has a distance or heading target."""
        return self._w.command(self.index)

    @property
    def pose(self) -> Pose:
        """The true pose in the world (ground truth)."""
        return Pose(*self._w.pose(self.index))

    @property
    def odometry(self) -> Pose:
        """The dead-reckoned pose, with odometry error, in the robot's odometry frame (it starts
        at zero where the robot was added)."""
        return Pose(*self._w.odometry(self.index))

    def set_odometry(self, pose: Pose | tuple[float, float, float]) -> None:
        """Sets the odometry pose."""
        self._w.set_odometry(self.index, *_pose_floats(pose))

    def teleport(self, pose: Pose | tuple[float, float, float]) -> None:
        """Moves the true pose (odometry is untouched) and stops the wheels."""
        self._w.teleport(self.index, *_pose_floats(pose))

    def reset(self) -> None:
        """Puts the robot back at its start pose, stopped, with odometry zero."""
        self._w.reset_robot(self.index)

    @property
    def stall(self) -> Stall:
        """The wheel stall flags of the last step."""
        left, right = self._w.stall(self.index)
        return Stall(bool(left), bool(right))

    @property
    def bumpers(self) -> Bumpers:
        """The bumper segments touching something after the last step."""
        return Bumpers.from_bits(*self._w.bumpers(self.index))

    @property
    def battery_voltage(self) -> float:
        """Battery voltage (V); constant, the battery does not drain."""
        return float(self._w.battery_voltage(self.index))

    def sonar(self) -> npt.NDArray[np.float64]:
        """The latest range (m) of each of the 16 sonar discs (the maximum, 5 m, when nothing
        was hit or the disc has not fired yet)."""
        return self._w.sonar(self.index)

    def sonar_fresh(self) -> SonarReadings:
        """The readings fired since the previous call (one per disc, the newest): with the
        firmware timing, two discs every 40 ms."""
        discs, ranges, times = self._w.sonar_fresh(self.index)
        return SonarReadings(discs, ranges, times)

    def sonar_poses(self) -> npt.NDArray[np.float64]:
        """The sonar mounts, a (16, 3) array of (x, y, heading) in the robot frame ((0, 3)
        for a robot added without its sonar ring)."""
        return self._w.sonar_poses(self.index)

    @property
    def laser_pose(self) -> Pose:
        """The laser's mount (x, y, heading) in the robot frame."""
        return Pose(*self._w.laser_pose(self.index))

    def laser(
        self,
        readings: int = 181,
        fov: float = math.pi,
        max_range: float = 32.767,
        noise: float = 0.005,
    ) -> npt.NDArray[np.float64]:
        """A SICK LMS-200 style scan: ``readings`` ranges (m) from right to left over ``fov``."""
        return self._w.laser(self.index, readings, fov, max_range, noise)

    def camera(
        self,
        width: int = 320,
        height: int = 240,
        hfov: float = math.radians(48.0),
        pan: float = 0.0,
    ) -> npt.NDArray[np.uint8]:
        """The camera view, a (height, width, 3) uint8 RGB array; ``pan`` turns the camera
        relative to the robot (rad)."""
        return self._w.camera(self.index, width, height, hfov, pan)


def _pose_floats(pose: Pose | tuple[float, float, float]) -> tuple[float, float, float]:
    """A pose-like triple as three floats (ValueError if it is not three numbers)."""
    values = tuple(float(v) for v in pose)
    if len(values) != 3:
        raise InvalidArgumentError(f"a pose needs (x, y, theta), got {pose!r}")
    return values[0], values[1], values[2]


def _bench(
    map: str | os.PathLike[str] | None = None,
    *,
    budget: float = 1.0,
    robot_counts: tuple[int, ...] = (1, 100, 1000),
    step_lengths: tuple[float, ...] = (0.01, 0.1),
) -> dict[str, Any]:
    """What ``dsh.sim.bench`` did: ``dsh._core.sim_bench``'s figures."""
    return dict(
        _core.sim_bench(
            None if map is None else os.fspath(map),
            budget=budget,
            robot_counts=list(robot_counts),
            step_lengths=list(step_lengths),
        )
    )


def __getattr__(name: str) -> object:
    # The body's old name, which made it a second Robot class beside dsh.robot.Robot.
    if name == "Robot":
        warn("dsh.sim.Robot", "dsh.sim.Body")
        return Body
    # The benchmark is no part of the simulator's API.
    if name == "bench":
        warnings.warn(
            "dsh.sim.bench is deprecated: the simulator benchmark moved to `dsh bench sim` "
            "(dsh.benchmarks.sim, over dsh._core.sim_bench)",
            DeprecationWarning,
            stacklevel=2,
        )
        return _bench
    raise AttributeError(f"module 'dsh.sim' has no attribute {name!r}")
