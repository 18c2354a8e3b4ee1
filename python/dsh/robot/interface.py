"""The one robot interface every backend offers (``dsh.robot``'s: the in-process simulator,
the network servers, a ROS 2 robot), and the robot-frame geometry that goes with it.

Robot schemas only use this interface, so the same behaviour runs on the simulator in-process
(virtual or wall clock), on the simulator behind the socket servers, or on a real robot.
Units are SI: metres, radians, seconds; x forward, y left, angles counter-clockwise.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from dsh import _core
    from dsh.pool import Pool
    from dsh.robot.native import NativeSource

__all__ = [
    "Pose",
    "Robot",
    "from_robot_frame",
    "robot_of",
    "sonar_points",
    "to_robot_frame",
    "wrap",
]


class Pose(NamedTuple):
    """A planar pose: position (m) and heading (rad, counter-clockwise from +x)."""

    x: float
    y: float
    theta: float


class Robot(abc.ABC):
    """What robot schemas read and command."""

    @abc.abstractmethod
    def sonar(self) -> npt.NDArray[np.float64]:
        """The latest range (m) of each sonar disc; the maximum range where nothing echoed."""

    @abc.abstractmethod
    def sonar_poses(self) -> npt.NDArray[np.float64]:
        """The sonar mounts: an (N, 3) array of (x, y, heading) in the robot frame."""

    @abc.abstractmethod
    def odometry(self) -> Pose:
        """The dead-reckoned pose."""

    @abc.abstractmethod
    def bumpers(self) -> npt.NDArray[np.bool_]:
        """Bumper segments in contact: 5 front then 5 rear, as booleans."""

    @abc.abstractmethod
    def stalled(self) -> bool:
        """Whether a wheel is stalled (pushing against something)."""

    @abc.abstractmethod
    def laser(self) -> npt.NDArray[np.float64] | None:
        """A scan of ranges (m) from right to left, or None without a laser: the Pioneer's
        over 180 degrees; ``laser_angles()`` gives each beam's bearing on any robot."""

    def laser_geometry(self, readings: int) -> tuple[Pose, float, float]:
        """Where a scan of ``readings`` ranges (``laser()``) is taken from: the laser's mount
        (x, y, heading) in the robot frame, the bearing of the first range (rad, laser frame)
        and the step between ranges. By default the Pioneer's: at the centre, right to left
        over 180 degrees. A backend whose laser has another range or beam count (a ROS 2
        robot) overrides it."""
        return Pose(0.0, 0.0, 0.0), -math.pi / 2, math.pi / max(1, readings - 1)

    def laser_angles(self) -> npt.NDArray[np.float64] | None:
        """The bearing (rad, robot frame, counter-clockwise) of each of ``laser()``'s beams
        (from ``laser_geometry``)."""
        scan = self.laser()
        if scan is None:
            return None
        mount, start, step = self.laser_geometry(len(scan))
        return mount.theta + start + step * np.arange(len(scan))

    def body_radius(self) -> float:
        """How far (m) the body reaches from the centre towards an obstacle ahead, which
        obstacle distance counts from: the sonar ring's radius (it sits on the body's edge),
        or a Pioneer's 0.2 m for a robot without one."""
        poses = np.asarray(self.sonar_poses(), dtype=np.float64).reshape(-1, 3)
        return float(np.hypot(poses[:, 0], poses[:, 1]).mean()) if len(poses) else 0.2

    @abc.abstractmethod
    def camera(self) -> npt.NDArray[np.uint8] | None:
        """An (H, W, 3) RGB image, or None without a camera."""

    def camera_optics(self) -> CameraOptics:
        """Where the camera sits and looks, and its field of view: by default the simulated
        Pioneer's webcam (``CameraOptics()``). A backend with another camera overrides it."""
        return CameraOptics()

    @abc.abstractmethod
    def set_velocity(self, v: float, w: float) -> None:
        """Command the translational (m/s) and rotational (rad/s, CCW positive) velocity."""

    def stop(self) -> None:
        self.set_velocity(0.0, 0.0)

    def command(self) -> tuple[float, float] | None:
        """The last commanded (v, w); None when the backend does not keep it."""
        return None

    @property
    def connected(self) -> bool:
        """The link to the robot is up. A network backend is False during a cut, while it
        reconnects (its readings age and its commands are dropped meanwhile); a robot in the
        process is always connected."""
        return True

    @property
    def since_last_reading(self) -> float:
        """Seconds since the robot's last reading arrived (``math.inf`` before the first); 0
        for a robot in the process, whose readings are always current."""
        return 0.0

    def _native_drive(self) -> _core.NativeDrive | None:
        """The robot's motors as the library's Rust motor schemas command them (no Python
        call per command); None when the backend has no native path, and they run in
        Python."""
        return None

    def native_source(self) -> NativeSource | None:
        """Where the library's Rust schemas read this robot from (``dsh.robot.native``: the
        simulator's world, an otos connection, a ROS 2 one), so that they need no Python call
        per reading; None when the backend has none, and its readers run in Python."""
        return None

    def attach(self, runtime: Pool) -> None:  # noqa: B027 - most backends need nothing
        """Called when the robot is used in a runtime: a simulator follows its clock."""

    def attend(self, who: str, streams: Iterable[str]) -> None:  # noqa: B027 - free locally
        """``who`` (an awake perceptual schema) reads ``streams`` ("sonar", "encoders",
        "bumpers", "laser"): a network backend receives a stream only while someone attends
        to it (the paper's attention, section 3.3). Called again, it replaces ``who``'s set."""

    def trigger_on(self, who: str, trigger: _core.Trigger) -> None:  # noqa: B027 - untold
        """``who`` (an awake perceptual schema that follows the robot, ``Schema.follows``)
        is woken through ``trigger`` by each new reading of the streams it attends to, on a
        robot that tells (a ROS 2 robot does); here it runs on its period, as before. Until
        ``ignore``."""

    def ignore(self, who: str) -> None:  # noqa: B027 - free locally
        """``who`` went to sleep: it reads nothing any more."""

    def close(self) -> None:  # noqa: B027 - most backends hold nothing
        """Release the connection, if any."""


@dataclass(frozen=True)
class CameraOptics:
    """A camera's geometry: ``mount`` (robot frame, looking along its heading before the
    pan), ``height`` (m above the floor), ``hfov`` (horizontal field of view, rad) and
    ``pan`` (rad, counter-clockwise). The defaults are the simulator's P2-DX webcam."""

    mount: Pose = Pose(0.19, 0.0, 0.0)
    height: float = 0.40
    hfov: float = math.radians(48.0)
    pan: float = 0.0

    def focal(self, width: int) -> float:
        """The focal length (pixels) of an image ``width`` pixels wide."""
        return (width / 2.0) / math.tan(self.hfov / 2.0)


def wrap(angle: float) -> float:
    """An angle in (-pi, pi]."""
    return math.atan2(math.sin(angle), math.cos(angle))


def to_robot_frame(points: npt.ArrayLike, pose: tuple[float, float, float]) -> np.ndarray:
    """Points (an (M, 2) array, odometry or map frame) in the frame of a robot at ``pose``."""
    x, y, theta = pose
    c, s = math.cos(theta), math.sin(theta)
    d = np.asarray(points, dtype=np.float64).reshape(-1, 2) - (x, y)
    return np.column_stack((c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]))


def from_robot_frame(points: npt.ArrayLike, pose: tuple[float, float, float]) -> np.ndarray:
    """Points (an (M, 2) array) in the frame of a robot at ``pose``, back in the frame of the
    pose (odometry or map)."""
    x, y, theta = pose
    c, s = math.cos(theta), math.sin(theta)
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return np.column_stack((x + c * p[:, 0] - s * p[:, 1], y + s * p[:, 0] + c * p[:, 1]))


def sonar_points(ranges: npt.ArrayLike, poses: npt.ArrayLike, max_range: float = 4.9) -> np.ndarray:
    """The echo points of the sonar readings in the robot frame, an (M, 2) array; readings at
    or beyond ``max_range`` (no echo) are left out."""
    r = np.asarray(ranges, dtype=np.float64)
    p = np.asarray(poses, dtype=np.float64)
    keep = np.isfinite(r) & (r < max_range)
    r, p = r[keep], p[keep]
    return np.column_stack((p[:, 0] + r * np.cos(p[:, 2]), p[:, 1] + r * np.sin(p[:, 2])))


def robot_of(runtime: Pool) -> Robot | None:
    """The robot the runtime's schemas use, if any (behaviour schemas keep it as ``.robot``)."""
    for schema in runtime:
        robot = getattr(schema, "robot", None)
        if isinstance(robot, Robot):
            return robot
    return None
