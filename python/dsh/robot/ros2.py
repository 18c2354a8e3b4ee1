"""The ROS 2 backend: any robot that speaks ROS 2 (a TurtleBot, a Gazebo model, ``dsh serve
--ros2``) behind the same ``Robot`` interface as the simulator and the otos servers.

``Ros2Robot`` reads ``scan`` (``sensor_msgs/LaserScan``, any angle range and beam count),
``odom`` (``nav_msgs/Odometry``) and ``camera/image_raw`` (``sensor_msgs/Image``; or, with
``camera="compressed"``, ``camera/image_raw/compressed``, JPEG or PNG) and commands
``cmd_vel`` (``geometry_msgs/Twist``, or
``TwistStamped`` with ``stamped=True``) in its namespace, through ``dsh._core``'s
``Ros2Connection``: a DDS participant and threads of plain Rust, which never hold the GIL.
Topics are subscribed only while a perceptual schema attends to them. The participant stays
on the loopback interface unless ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` (or
``range="subnet"``); ``ROS_DOMAIN_ID`` picks the domain. docs/ros2.md has the details::

    robot = open_robot("ros2")            # topics at the root: /scan, /odom, /cmd_vel
    robot = open_robot("ros2:/robot1")    # /robot1/scan, ...
"""

from __future__ import annotations

import io
import math
from collections.abc import Iterable
from typing import Literal

import numpy as np
import numpy.typing as npt

from dsh import _core
from dsh.errors import InvalidArgumentError
from dsh.robot.interface import Pose, Robot, wrap
from dsh.robot.native import Ros2Source

#: The footprint of a robot nobody described: a disc of this radius (m), about a Pioneer's
#: or a TurtleBot 4's, so clearances are not too optimistic for common platforms.
DEFAULT_FOOTPRINT_RADIUS = 0.25
#: The streams a ROS 2 robot offers to perceptual schemas, and the topic each stands for (the
#: camera's is ``camera/image_raw/compressed`` with ``camera="compressed"``).
STREAMS = {"laser": "scan", "encoders": "odom", "camera": "camera/image_raw", "sonar": "sonar"}
#: A commanded speed (m/s) the odometry must follow for STALL_TIME, or the robot is stalled.
STALL_MIN_SPEED = 0.05
STALL_TIME = 0.5
#: Who attends to every stream until ``attach``: the program reading the robot directly.
_DIRECT = "(read directly)"


class Ros2Robot(Robot):
    """A ROS 2 robot in ``namespace``.

    ``footprint_radius`` (m) is the robot's size for the behaviours; ``laser_pose`` the
    laser's (x, y, heading) on the robot, since ``scan`` is in the laser's frame. The
    constructor waits up to ``timeout`` s for the first odometry, so readings are valid at
    once. Odometry is in the robot's ``odom`` frame; ``origin`` (its start pose in a map
    frame) puts it in that frame instead. ``sonar()`` reads ``sonar`` (``sensor_msgs/Range``,
    each in its disc's frame, placed by ``tf_static``: empty for a robot without); it has no
    bumpers (never pressed: ROS 2 has no standard type) unless a subclass reads them;
    ``camera()`` is the latest image of
    ``camera/image_raw`` while someone attends to ``"camera"`` (``camera="compressed"``:
    of ``camera/image_raw/compressed``, decoded with Pillow; ``images_dropped`` counts the
    files that did not decode).
    """

    def __init__(
        self,
        namespace: str = "/",
        *,
        stamped: bool = False,
        footprint_radius: float = DEFAULT_FOOTPRINT_RADIUS,
        laser_pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
        origin: tuple[float, float, float] | None = None,
        timeout: float = 5.0,
        domain: int | None = None,
        range: str | None = None,
        camera: Literal["raw", "compressed"] = "raw",
    ) -> None:
        from dsh._core import Ros2Connection

        if not footprint_radius > 0:
            raise InvalidArgumentError(f"footprint_radius must be positive, not {footprint_radius}")
        self.footprint_radius = float(footprint_radius)
        self.laser_pose = Pose(*laser_pose)
        if camera not in ("raw", "compressed"):
            raise InvalidArgumentError(f"camera must be 'raw' or 'compressed', not {camera!r}")
        self.images_dropped = 0
        self._file: bytes = b""  # the last compressed image decoded, and what it decoded to
        self._decoded_file: npt.NDArray[np.uint8] | None = None
        self.connection = Ros2Connection(
            namespace,
            stamped=stamped,
            domain=domain,
            range=range,
            compressed_camera=camera == "compressed",
        )
        try:
            self.attend(_DIRECT, STREAMS)
            start = self.connection.wait_odometry(timeout=timeout)
        except BaseException:
            self.connection.close()
            raise
        # The odometry frame's pose in the map frame: the start pose composed with the
        # inverse of the first odometry reading, so odometry() starts at ``origin``.
        self._origin = _origin_frame(origin, start[:3]) if origin is not None else None

    def attach(self, runtime: object) -> None:
        """From now on, receive only what awake perceptual schemas attend to; and publish the
        runtime's hierarchy and trace (JSON in ``std_msgs/String``) on ``dsh/hierarchy`` and
        ``dsh/trace`` in the robot's namespace."""
        self.ignore(_DIRECT)
        core = getattr(runtime, "_core", None)
        if core is not None:
            self.connection.publish_runtime(core)

    # Attention: the connection keeps what each reader attends to (Rust schemas reading it
    # too) and subscribes the union, as the otos connection does.

    def attend(self, who: str, streams: Iterable[str]) -> None:
        wanted = frozenset(s for s in streams if s in STREAMS)
        self.connection.attend(
            who,
            "laser" in wanted,
            "encoders" in wanted,
            "camera" in wanted,
            "sonar" in wanted,
        )

    @property
    def since_last_reading(self) -> float:
        """Seconds since the latest ``odom`` came in (ROS 2 tells of no link: a robot whose
        odometry stopped is one whose link is down); ``math.inf`` before the first."""
        age = self.connection.since_odometry
        return math.inf if age is None else age

    def trigger_on(self, who: str, trigger: _core.Trigger) -> None:
        # The connection's threads fire it as each message of `who`'s topics is in.
        self.connection.trigger_on(who, trigger)

    def ignore(self, who: str) -> None:
        self.connection.ignore(who)

    @property
    def subscribed(self) -> frozenset[str]:
        """The topics subscribed now (``scan``, ``odom``, the camera's, ``sonar`` with
        ``tf_static`` for its discs' mounts)."""
        scan, odom, camera, sonar = self.connection.attended
        on = {"scan": scan, "odom": odom, self.connection.camera_topic: camera}
        on |= {"sonar": sonar, "tf_static": sonar}
        return frozenset(topic for topic, yes in on.items() if yes)

    def sonar(self) -> npt.NDArray[np.float64]:
        """The latest range (m) of each disc known so far (``sonar``: ``sensor_msgs/Range``
        in its disc's frame, no echo read as ``max_range``; its mount from ``tf_static``), in
        frame order (``sonar_2`` before ``sonar_10``); empty for a robot without sonar."""
        return self.connection.sonar()[0]

    def sonar_poses(self) -> npt.NDArray[np.float64]:
        """The mounts (x, y, heading) of the discs ``sonar()`` reads, in the same order."""
        return self.connection.sonar()[1]

    def odometry(self) -> Pose:
        reading = self.connection.odometry()
        if reading is None:  # pragma: no cover - the constructor waited for one
            return Pose(0.0, 0.0, 0.0)
        x, y, theta = reading[:3]
        if self._origin is None:
            return Pose(x, y, theta)
        ox, oy, ot = self._origin
        c, s = math.cos(ot), math.sin(ot)
        return Pose(ox + c * x - s * y, oy + s * x + c * y, wrap(ot + theta))

    def bumpers(self) -> npt.NDArray[np.bool_]:
        return np.zeros(10, dtype=bool)

    def stalled(self) -> bool:
        """Commanded at least ``STALL_MIN_SPEED`` for ``STALL_TIME`` while the odometry's
        twist shows under a fifth of it: what a robot pushing a wall looks like."""
        (v_cmd, _), unchanged_for = self.connection.command
        reading = self.connection.odometry()
        if reading is None or abs(v_cmd) < STALL_MIN_SPEED or unchanged_for is None:
            return False
        slow = abs(reading[3]) < 0.2 * abs(v_cmd)
        return slow and unchanged_for >= STALL_TIME

    def laser(self) -> npt.NDArray[np.float64] | None:
        """The latest scan's ranges (m) in the order received (ROS: counter-clockwise, so
        right to left); a beam with no return (``inf``, NaN, outside the scan's
        ``[range_min, range_max]``) reads ``range_max``. None before the first scan."""
        scan = self.connection.scan()
        if scan is None:
            return None
        _, _, lo, hi, ranges, _, _ = scan
        r = ranges.astype(np.float64)
        r[~np.isfinite(r) | (r < lo) | (r > hi)] = hi
        return r

    def laser_geometry(self, readings: int) -> tuple[Pose, float, float]:
        """The laser's mount (``laser_pose``) and the latest scan's ``angle_min`` and
        ``angle_increment``: any range, any beam count."""
        scan = self.connection.scan()
        if scan is None:
            return super().laser_geometry(readings)
        angle_min, step, *_ = scan
        return self.laser_pose, float(angle_min), float(step)

    def body_radius(self) -> float:
        return self.footprint_radius

    def camera(self) -> npt.NDArray[np.uint8] | None:
        """The latest image as (H, W, 3) RGB: ``rgb8``, ``bgr8`` and ``mono8`` images are
        converted, a compressed one decoded; None before the first image, or for another
        encoding."""
        image = self.connection.image()
        if image is None:
            return None
        height, width, step, encoding, data, compressed = image
        if compressed:
            return self._decoded(data)
        channels = {"rgb8": 3, "bgr8": 3, "mono8": 1}.get(encoding)
        if channels is None or step < width * channels:
            return None
        rows = data[: height * step].reshape(height, step)[:, : width * channels]
        pixels = rows.reshape(height, width, channels)
        if encoding == "bgr8":
            pixels = pixels[:, :, ::-1]
        elif encoding == "mono8":
            pixels = np.repeat(pixels, 3, axis=2)
        return np.ascontiguousarray(pixels)

    def _decoded(self, data: npt.NDArray[np.uint8]) -> npt.NDArray[np.uint8] | None:
        """A JPEG or PNG file as (H, W, 3) RGB; None, counted, when it does not decode. The
        same file read again is not decoded again (images come slower than schemas read)."""
        from PIL import Image, UnidentifiedImageError

        file = data.tobytes()
        if file == self._file:
            return self._decoded_file
        self._file, self._decoded_file = file, None
        try:
            with Image.open(io.BytesIO(file)) as image:
                self._decoded_file = np.asarray(image.convert("RGB"), dtype=np.uint8)
        except (UnidentifiedImageError, OSError, ValueError):
            self.images_dropped += 1
        return self._decoded_file

    def set_velocity(self, v: float, w: float) -> None:
        self.connection.drive(float(v), float(w))

    def command(self) -> tuple[float, float]:
        """The last command, whoever gave it: the connection keeps it (a Rust motor schema
        drives through it too, ``_native_drive``)."""
        return self.connection.command[0]

    def native_source(self) -> Ros2Source:
        x, y, theta = self.laser_pose
        return Ros2Source(self.connection, (float(x), float(y), float(theta)), self._origin)

    def _native_drive(self) -> _core.NativeDrive:
        return _core.ros2_drive(self.connection)

    def close(self) -> None:
        self.connection.close()

    def __enter__(self) -> Ros2Robot:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _origin_frame(
    origin: tuple[float, float, float], first: tuple[float, float, float]
) -> tuple[float, float, float]:
    """The pose of the odometry frame in the map frame, such that the first odometry reading
    ``first`` lands on ``origin``."""
    ox, oy, ot = origin
    fx, fy, ft = first
    theta = wrap(ot - ft)
    c, s = math.cos(theta), math.sin(theta)
    return (ox - (c * fx - s * fy), oy - (s * fx + c * fy), theta)
