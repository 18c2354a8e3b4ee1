"""Vision (the paper's section 3.3, its webcam): a colour blob in the camera's image, and a
ball tracker built on it (the paper's compound stimuli).

``ColourBlob`` and ``BallTracker`` are written in Python with numpy, as a user would write
vision; ``NativeColourBlob`` and ``NativeBallTracker`` publish the same stimuli from Rust
(``dsh-schemas``' ``vision/``, which says why each step is as it is), with no Python call and
the camera's image never crossing into Python. Either takes an image only while awake: asleep,
the simulator renders nothing for it (attention)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from dsh import _core
from dsh.errors import InvalidTypeError
from dsh.robot import CameraOptics, Robot, wrap
from dsh.robot.native import OtosSource, Ros2Source, SimSource, source_of
from dsh.schema import PerceptualSchema
from dsh.sim import BALL_COLOR

#: The colour a ball of the library's examples has, and what a blob looks for by default.
RED = BALL_COLOR
#: The blob schema's name, which the tracker reads and follows.
BLOB = "blob"


@dataclass(frozen=True)
class ColourRange:
    """Hue (degrees, 0 red, 120 green, 240 blue) within ``hue_tolerance`` either side, and
    saturation and value (0 to 1) at least the minimums: the defaults a shaded ball needs."""

    hue: float
    hue_tolerance: float = 15.0
    min_saturation: float = 0.5
    min_value: float = 0.15

    @classmethod
    def around(cls, rgb: tuple[int, int, int]) -> ColourRange:
        """The range round the hue of ``rgb``."""
        return cls(hue=float(hsv(np.array([[rgb]], dtype=np.uint8))[0][0, 0]))

    @classmethod
    def of(cls, params: dict[str, Any]) -> ColourRange:
        """The range a parent asks for: ``color`` ([r, g, b]) or ``hue`` (red when neither),
        then ``hue_tolerance``, ``min_saturation`` and ``min_value``."""
        color = params.get("color", RED)
        base = cls.around((int(color[0]), int(color[1]), int(color[2])))
        return cls(
            hue=float(params.get("hue", base.hue)),
            hue_tolerance=float(params.get("hue_tolerance", base.hue_tolerance)),
            min_saturation=float(params.get("min_saturation", base.min_saturation)),
            min_value=float(params.get("min_value", base.min_value)),
        )


def hsv(image: npt.NDArray[np.uint8]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hue (degrees in [0, 360)), saturation and value (0 to 1) of each pixel of an (H, W, 3)
    RGB image, as OpenCV's ``COLOR_RGB2HSV`` defines them (at full precision)."""
    rgb = image.astype(np.float32)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    high = rgb.max(axis=2)
    delta = high - rgb.min(axis=2)
    safe = np.where(delta > 0, delta, 1.0)
    hue = np.where(
        high == r,
        60.0 * (g - b) / safe,
        np.where(high == g, 120.0 + 60.0 * (b - r) / safe, 240.0 + 60.0 * (r - g) / safe),
    )
    hue = np.where(delta > 0, np.mod(hue, 360.0), 0.0)
    saturation = np.where(high > 0, delta / np.where(high > 0, high, 1.0), 0.0)
    return hue, saturation, high / 255.0


def colour_mask(image: npt.NDArray[np.uint8], colour: ColourRange) -> npt.NDArray[np.bool_]:
    """Which pixels of an (H, W, 3) RGB image are of the colour."""
    hue, saturation, value = hsv(image)
    off = np.mod(hue - colour.hue, 360.0)
    near = np.minimum(off, 360.0 - off) <= colour.hue_tolerance
    return near & (saturation >= colour.min_saturation) & (value >= colour.min_value)


@dataclass(frozen=True)
class Blob:
    """The pixels of a colour: how many, their centroid (pixels from the top left corner),
    the box round them (``left:right``, ``top:bottom``)."""

    pixels: int
    x: float
    y: float
    left: int
    top: int
    right: int
    bottom: int


def blob_of(mask: npt.NDArray[np.bool_]) -> Blob | None:
    """The blob of a mask's pixels, None when it has none."""
    rows, cols = np.nonzero(mask)
    if len(rows) == 0:
        return None
    return Blob(
        pixels=len(rows),
        x=float(cols.mean()) + 0.5,
        y=float(rows.mean()) + 0.5,
        left=int(cols.min()),
        top=int(rows.min()),
        right=int(cols.max()) + 1,
        bottom=int(rows.max()) + 1,
    )


@dataclass(frozen=True)
class Sighting:
    """Where a blob puts a ball: ``bearing`` and ``distance`` of its centre from the robot's
    centre (rad, m), ``position`` (robot frame), ``size`` (apparent diameter, pixels), and
    ``cut``: the image's side cuts the blob or a part of the ball is hidden (its bearing is
    the centroid's of what is seen, no place to keep)."""

    bearing: float
    distance: float
    position: tuple[float, float]
    size: float
    cut: bool


#: How far (a share of the distance) the size's and the top row's estimates may differ in a
#: whole view of a ball (``locate``).
AGREE = 0.25


def locate(blob: Blob, width: int, height: int, optics: CameraOptics, radius: float) -> Sighting:
    """Locates the ball of ``radius`` a blob shows (``dsh-schemas``' ``vision/blob.rs`` says
    why, step for step): a sphere's outline spans its centre's azimuth plus and minus
    asin(radius / horizontal distance), so a whole blob's first and last columns give both;
    its top row gives the distance too (``top_elevation``), which stands when the image's side
    or bottom cuts the blob or the two disagree by more than ``AGREE`` (a side hidden)."""
    f = optics.focal(width)
    cx, cy = width / 2.0, height / 2.0
    a0, a1 = math.atan((cx - blob.left) / f), math.atan((cx - blob.right) / f)
    by_size = radius / math.sin(max((a0 - a1) / 2.0, 1e-6))
    whole = (a0 + a1) / 2.0
    norm = math.sqrt(1.0 + math.tan(whole) ** 2)
    top = math.atan((cy - blob.top) / f / norm)
    by_top = floor_distance(top, optics.height - radius, radius)
    hidden = abs(by_size - by_top) > AGREE * by_top
    cut = blob.left == 0 or blob.right >= width or (hidden and blob.bottom < height)
    if cut:
        azimuth, horizontal = math.atan((cx - blob.x) / f), by_top
    else:
        azimuth, horizontal = whole, by_top if blob.bottom >= height else by_size
    heading = optics.mount.theta + optics.pan + azimuth
    x = optics.mount.x + horizontal * math.cos(heading)
    y = optics.mount.y + horizontal * math.sin(heading)
    size = float(max(blob.right - blob.left, blob.bottom - blob.top))
    return Sighting(math.atan2(y, x), math.hypot(x, y), (x, y), size, cut)


def top_elevation(horizontal: float, drop: float, radius: float) -> float:
    """The elevation (rad) of the top of a ball of ``radius`` on the floor ``horizontal`` m
    from a lens ``drop`` m above its centre: the centre's depression less its angular radius."""
    rng = math.hypot(horizontal, drop)
    return -math.atan(drop / horizontal) + math.asin(min(1.0, radius / rng))


def floor_distance(top: float, drop: float, radius: float) -> float:
    """The horizontal distance at which a ball's top is seen at elevation ``top`` (bisection
    between just off the lens and 50 m)."""
    lo, hi = radius + 0.01, 50.0
    for _ in range(48):
        mid = (lo + hi) / 2.0
        if top_elevation(mid, drop, radius) < top:
            lo = mid
        else:
            hi = mid
    return (lo + hi) / 2.0


class ColourBlob(PerceptualSchema):
    """Finds the pixels of one colour in the robot's camera image and locates the ball they
    show. Parameters (its parent's modulation): the colour (``ColourRange.of``: ``color``,
    ``hue``, ``hue_tolerance``, ``min_saturation``, ``min_value``), ``radius`` (0.1 m, the
    ball's, which its distance is estimated from), ``min_pixels`` (12).

    Publishes ``seen``, ``pixels``, ``pose`` (the odometry pose the frame was taken at) and,
    when seen, ``bearing``, ``distance``, ``position``, ``cut`` and ``size`` (``Sighting``),
    ``x`` and ``y`` (the centroid, pixels) and ``box`` ([left, top, right, bottom])."""

    period = 0.1
    # A camera over the network answers an image request with its next frame, up to a camera
    # period later: the wait blocks, so it is this schema's thread that waits, not the lane.
    own_thread = True

    def __init__(self, robot: Robot, name: str = BLOB) -> None:
        super().__init__(name)
        self.robot = robot

    def on_activate(self) -> None:
        self.robot.attend(self.name, ("camera",))

    def on_deactivate(self) -> None:
        self.robot.ignore(self.name)

    def iteration(self) -> None:
        image = self.robot.camera()
        if image is None:
            return
        pose = [float(v) for v in self.robot.odometry()]
        p = self.params
        blob = blob_of(colour_mask(image, ColourRange.of(p)))
        min_pixels = max(1, int(p.get("min_pixels", 12)))
        seen = blob is not None and blob.pixels >= min_pixels
        stimuli: dict[str, Any] = {
            "seen": seen,
            "pixels": 0 if blob is None else blob.pixels,
            "pose": pose,
        }
        if seen and blob is not None:
            height, width = image.shape[:2]
            optics = self.robot.camera_optics()
            s = locate(blob, width, height, optics, float(p.get("radius", 0.1)))
            stimuli.update(
                bearing=s.bearing,
                distance=s.distance,
                position=np.array(s.position),
                cut=s.cut,
                size=s.size,
                x=blob.x,
                y=blob.y,
                box=np.array([blob.left, blob.top, blob.right, blob.bottom], dtype=np.float64),
            )
        self.publish(**stimuli)


def native_camera(robot: Robot) -> bool:
    """Whether the Rust colour blob reads ``robot``'s camera: the simulator's, oculo's behind
    otos, a ROS 2 robot's."""
    source = source_of(robot)
    if isinstance(source, OtosSource):
        return source.oculo is not None
    return source is not None


class NativeColourBlob(PerceptualSchema):
    """``ColourBlob`` written in Rust: the same parameters and stimuli, for the in-process
    simulator (a ``SimRobot``, with the camera ``pan``, rad), a robot behind the otos and
    oculo servers (a ``NetworkRobot`` with a camera) and a ROS 2 robot (a ``Ros2Robot``
    sending raw images). ``camera.frames`` counts the images
    rendered or received for it."""

    period = 0.1
    # Over the network a frame is a request answered up to a camera period later: the wait
    # blocks this schema's own thread, not the lane (on the simulator it costs a hand-off).
    own_thread = True

    def __init__(self, robot: Robot, name: str = BLOB, *, pan: float = 0.0) -> None:
        source = source_of(robot)
        if isinstance(source, SimSource):
            self.camera = _core.sim_camera(source.world, source.index, pan)
        elif isinstance(source, OtosSource) and source.oculo is not None:
            o = robot.camera_optics()
            self.camera = _core.oculo_camera(
                source.oculo,
                source.otos,
                source.origin,
                (float(o.mount.x), float(o.mount.y), float(o.mount.theta)),
                o.height,
                o.hfov,
            )
        elif isinstance(source, Ros2Source):
            o = robot.camera_optics()
            self.camera = _core.ros2_camera(
                source.connection,
                source.origin,
                (float(o.mount.x), float(o.mount.y), float(o.mount.theta)),
                o.height,
                o.hfov,
            )
        else:
            raise InvalidTypeError(
                f"NativeColourBlob reads the in-process simulator, oculo or a ROS 2 camera, not "
                f"{robot!r}: use ColourBlob for other robots"
            )
        super().__init__(name)
        self.robot = robot

    def _native(self) -> _core.NativeSchema:
        return _core.native_colour_blob(self.camera)


class BallTracker(PerceptualSchema):
    """Keeps where the blob schema (``BLOB``) last saw the ball whole, in the odometry frame.
    Publishes ``known``, ``seen`` and, once known, ``position`` ([x, y], odometry frame),
    ``age`` (s since it was last seen whole) and the ``bearing`` and ``distance`` of that place
    from the robot now (robot frame), which odometry carries on out of view. Holds the blob
    schema and takes a turn each time it publishes."""

    period = 0.1
    follows: ClassVar[tuple[str, ...]] = (BLOB,)

    def __init__(self, name: str = "tracker") -> None:
        super().__init__(name)
        self.blob = BLOB
        self._last: tuple[float, float, float] | None = None  # x, y (odometry), time

    def iteration(self) -> None:
        self.wake(self.blob)
        pose = self.stimulus(self.blob, "pose")
        if pose is None:
            return
        x, y, theta = (float(v) for v in pose.value)
        seen = self._flag("seen", pose.time)
        position = self.stimulus(self.blob, "position")
        if seen and not self._flag("cut", pose.time) and position is not None:
            px, py = (float(v) for v in position.value)
            c, s = math.cos(theta), math.sin(theta)
            self._last = (x + c * px - s * py, y + s * px + c * py, position.time)
        stimuli: dict[str, Any] = {"known": self._last is not None, "seen": seen}
        if self._last is not None:
            lx, ly, when = self._last
            stimuli.update(
                position=np.array([lx, ly]),
                age=self.now - when,
                bearing=wrap(math.atan2(ly - y, lx - x) - theta),
                distance=math.hypot(lx - x, ly - y),
            )
        self.publish(**stimuli)

    def _flag(self, key: str, time: float) -> bool:
        """The blob's boolean ``key`` in the same publication as its pose."""
        s = self.stimulus(self.blob, key)
        return s is not None and s.time == time and bool(s.value)


class NativeBallTracker(PerceptualSchema):
    """``BallTracker`` written in Rust: the same stimuli, over a native or Python blob."""

    period = 0.1
    follows: ClassVar[tuple[str, ...]] = (BLOB,)

    def __init__(self, name: str = "tracker") -> None:
        super().__init__(name)

    def _native(self) -> _core.NativeSchema:
        return _core.native_ball_tracker(BLOB)
