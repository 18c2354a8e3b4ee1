"""Type stub of the compiled module ``dsh._core`` (the Rust bindings).

Every class and function of the module is here, with no ``__getattr__`` fallback; ``make
lint`` checks the stub against the built module with ``python -m mypy.stubtest dsh._core``
(names, parameters, defaults; it needs no allowlist). Defaults written ``...`` are computed in
Rust (pi, the camera server's rate). User-facing documentation lives in the Python wrappers
(``dsh.Runtime``, ``dsh.sim``, ``dsh.robot.network`` ...); these are the bindings they call, in the
protocols' or the simulator's own units where the docstrings say so.
"""

import os
from collections.abc import Callable, Sequence
from typing import Any, Literal, final

import numpy as np
import numpy.typing as npt
from typing_extensions import Self

__all__ = [
    "__version__",
    "Area",
    "ClosedError",
    "ColourClassifier",
    "ConnectionFailedError",
    "DshError",
    "DshOSError",
    "DuplicateSchemaError",
    "EchoMemory",
    "FaultProxy",
    "FileFormatError",
    "InvalidArgumentError",
    "LocalizeOptions",
    "NativeCamera",
    "NativeDrive",
    "NativeGuard",
    "NativeSchema",
    "NoSuchRobotError",
    "NotAllowedError",
    "NotFoundError",
    "OculoConnection",
    "OtosConnection",
    "PioneerPort",
    "PortInUseError",
    "Recorder",
    "Ros2Connection",
    "Runtime",
    "SchemaBusyError",
    "SchemaHandle",
    "Servers",
    "SimWorld",
    "StoppedError",
    "TimedOutError",
    "Trigger",
    "UnknownSchemaError",
    "WallPoints",
    "above",
    "advance_command",
    "below",
    "bench_camera",
    "bench_decision",
    "bench_localize",
    "bench_servers",
    "bench_timed_wait_floor",
    "bench_wake_latency",
    "between",
    "continued",
    "distance_in_direction",
    "followwall_command",
    "holds",
    "native_advance",
    "native_backoff",
    "native_ball_tracker",
    "native_bumper_contact",
    "native_colour_blob",
    "native_followwall",
    "native_gotopoint",
    "native_known_walls",
    "native_localize",
    "native_localize_otos",
    "native_obstacle_distance",
    "native_sonar_encoders",
    "native_sonar_encoders_otos",
    "native_sonar_encoders_ros2",
    "native_stepper",
    "native_stop",
    "oculo_camera",
    "otos_drive",
    "plan_astar",
    "plan_clear_line",
    "plan_prune",
    "record_channels",
    "ros2_message_json",
    "ros2_drive",
    "ros2_camera",
    "serve_all",
    "serve_camera",
    "serve_robot",
    "serve_ros2",
    "side_clearances",
    "sim_bench",
    "sim_camera",
    "sim_drive",
]

__version__: str

# -- Exceptions (rust/dsh-py/src/errors.rs: the one map from Rust errors) ----------------------

class DshError(Exception):
    """Base class of every error dsh raises."""

class InvalidArgumentError(DshError, ValueError):
    """An argument is out of range or malformed (a period, a mode, an address ...)."""

class DuplicateSchemaError(DshError, ValueError):
    """A schema with that name is already in the pool."""

class UnknownSchemaError(DshError, KeyError):
    """No schema with that name in the pool."""

class NoSuchRobotError(DshError, IndexError):
    """No robot with that index in the world."""

class FileFormatError(DshError, ValueError):
    """A file (an ARIA map, a camera image) is malformed or too large."""

class SchemaBusyError(DshError):
    """A motor schema is already awake under another parent (one level at a time)."""

class NotAllowedError(DshError):
    """The schema may not do this in its current state (e.g. wake others while not ACTIVE)."""

class StoppedError(DshError):
    """The runtime has been stopped."""

class ClosedError(DshError, ValueError):
    """A server, a Pioneer port or a connection used after stop() or close()."""

class DshOSError(DshError, OSError):
    """An operating-system failure (a file, a socket): errno and filename set when known."""

class PortInUseError(DshOSError):
    """The address a server was to listen on is in use: ``host`` and ``port`` name it."""

    host: str | None
    port: int | None

class NotFoundError(DshOSError, FileNotFoundError):
    """A file (a map, an image) does not exist."""

class TimedOutError(DshOSError, TimeoutError):
    """A connection or a request got no answer in time."""

class ConnectionFailedError(DshOSError, ConnectionError):
    """A connection was refused, reset or closed by the other side."""

# -- The runtime ---------------------------------------------------------------------------------

@final
class SchemaHandle:
    @property
    def name(self) -> str: ...
    def wake(
        self,
        name: str,
        region: Area | Callable[[], object] | None = None,
        default: bool | None = None,
        period: float | None = None,
        params: dict[str, Any] | None = None,
    ) -> None: ...
    def trigger(self) -> Trigger: ...
    def release(self, name: str) -> None: ...
    def release_all(self) -> None: ...
    def params(self) -> dict[str, Any]: ...
    def period(self) -> float: ...
    def set_period(self, name: str, period: float) -> None: ...
    def state(self) -> str: ...
    def state_of(self, name: str) -> str: ...
    def now(self) -> float: ...
    def publish(self, stimuli: dict[str, Any]) -> None: ...
    def stimulus(self, schema: str, key: str) -> tuple[Any, float, float] | None: ...

@final
class Area:
    """An area of the stimulus space: an activation region evaluated with no Python call."""

    def __and__(self, value: Area, /) -> Area: ...
    def __or__(self, value: Area, /) -> Area: ...
    def __rand__(self, value: Area, /) -> Area: ...
    def __ror__(self, value: Area, /) -> Area: ...
    def __invert__(self) -> Area: ...
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: None  # type: ignore[assignment]
    @property
    def stimuli(self) -> list[tuple[str, str]]:
        """The stimuli the area reads, as ``(schema, key)`` pairs in the order they appear."""

def below(schema: str, key: str, limit: float) -> Area: ...
def above(schema: str, key: str, limit: float) -> Area: ...
def between(schema: str, key: str, low: float, high: float) -> Area: ...
def holds(schema: str, key: str) -> Area: ...

@final
class NativeSchema:
    """A schema written in Rust, added with ``Runtime.add_native``."""

def native_sonar_encoders(world: SimWorld, robot: int) -> NativeSchema: ...
def native_obstacle_distance(sensors: str, body_radius: float) -> NativeSchema: ...
def native_stepper(world: SimWorld, steps: int) -> NativeSchema: ...
def native_bumper_contact(world: SimWorld, robot: int) -> NativeSchema: ...

@final
class NativeCamera:
    """A robot's camera as the Rust colour schemas read it."""

    @property
    def frames(self) -> int: ...

def sim_camera(world: SimWorld, robot: int, pan: float = 0.0) -> NativeCamera: ...
def oculo_camera(
    connection: OculoConnection,
    robot: OtosConnection,
    origin: tuple[float, float, float],
    mount: tuple[float, float, float],
    height: float,
    hfov: float,
) -> NativeCamera: ...
def ros2_camera(
    connection: Ros2Connection,
    origin: tuple[float, float, float] | None,
    mount: tuple[float, float, float],
    height: float,
    hfov: float,
) -> NativeCamera: ...
def native_colour_blob(camera: NativeCamera) -> NativeSchema: ...
def native_ball_tracker(blob: str = "blob") -> NativeSchema: ...

@final
class ColourClassifier:
    """A colour range ready to find its blob in RGB images."""

    def __new__(
        cls,
        hue: float,
        *,
        hue_tolerance: float = 15.0,
        min_saturation: float = 0.5,
        min_value: float = 0.15,
    ) -> ColourClassifier: ...
    def blob(
        self, image: npt.NDArray[np.uint8]
    ) -> tuple[int, float, float, int, int, int, int] | None: ...

@final
class NativeDrive:
    """A robot's motors as the Rust motor schemas command them."""

def sim_drive(world: SimWorld, robot: int) -> NativeDrive: ...
def otos_drive(connection: OtosConnection) -> NativeDrive: ...
def ros2_drive(connection: Ros2Connection) -> NativeDrive: ...
def native_sonar_encoders_ros2(
    connection: Ros2Connection,
    laser_pose: tuple[float, float, float],
    origin: tuple[float, float, float] | None = None,
) -> NativeSchema: ...
def native_sonar_encoders_otos(
    connection: OtosConnection,
    robot_model: str = "p2dx",
    origin: tuple[float, float, float] = ...,
) -> NativeSchema: ...

@final
class NativeGuard:
    """The motion guard of one body, shared by the Rust motor schemas that drive it."""

    def __init__(self) -> None: ...
    @property
    def held(self) -> int: ...
    def hold(
        self, points: npt.NDArray[np.float64], pose: tuple[float, float, float]
    ) -> npt.NDArray[np.float64]: ...
    def command(
        self,
        v: float,
        w: float,
        points: npt.NDArray[np.float64],
        expected: npt.NDArray[np.float64],
    ) -> tuple[float, float]: ...

@final
class EchoMemory:
    """The collector's echo memory, as the Rust collector keeps it (forgotten by motion)."""

    def __init__(self) -> None: ...
    def update(
        self,
        now: float,
        pose: tuple[float, float, float],
        ranges: npt.NDArray[np.float64],
        mounts: npt.NDArray[np.float64],
        memory: float,
    ) -> npt.NDArray[np.float64]: ...
    @property
    def recent_from(self) -> int: ...

def distance_in_direction(
    points: npt.NDArray[np.float64], direction: float, half_width: float, body_radius: float
) -> float: ...
def side_clearances(points: npt.NDArray[np.float64], direction: float) -> tuple[float, float]: ...
def advance_command(
    theta: float, heading: float, free: float, speed: float = 0.5, clear: float = 1.5
) -> tuple[float, float]: ...
def followwall_command(
    points: npt.NDArray[np.float64],
    left: bool = True,
    keep: float = 0.5,
    speed: float = 0.3,
    cornering: bool = False,
) -> tuple[float, float, bool]: ...
def continued(points: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]: ...
def native_stop(
    drive: NativeDrive, guard: NativeGuard | None = None, sensors: str = "sensors"
) -> NativeSchema: ...
def native_advance(
    drive: NativeDrive,
    guard: NativeGuard,
    sensors: str = "sensors",
    obstacle: str = "obstacle",
    walls: str = "walls",
) -> NativeSchema: ...
def native_followwall(
    drive: NativeDrive, guard: NativeGuard, sensors: str = "sensors", walls: str = "walls"
) -> NativeSchema: ...
def native_backoff(drive: NativeDrive, bumpers: str = "bumpers") -> NativeSchema: ...
def native_gotopoint(drive: NativeDrive, sensors: str = "sensors") -> NativeSchema: ...

@final
class WallPoints:
    """A map's wall points (and what was added), shared with the Rust known-walls schema."""

    def __new__(cls, points: npt.NDArray[np.float64]) -> WallPoints: ...
    def add(self, points: npt.NDArray[np.float64]) -> None: ...
    def forget(self) -> None: ...
    def near(self, x: float, y: float, radius: float) -> npt.NDArray[np.float64]: ...

def native_known_walls(walls: WallPoints, sensors: str = "sensors") -> NativeSchema: ...
def plan_astar(
    blocked: npt.NDArray[np.bool_], start: tuple[int, int], goal: tuple[int, int]
) -> list[tuple[int, int]] | None: ...
def plan_prune(
    blocked: npt.NDArray[np.bool_], route: list[tuple[int, int]]
) -> list[tuple[int, int]]: ...
def plan_clear_line(
    blocked: npt.NDArray[np.bool_], a: tuple[int, int], b: tuple[int, int]
) -> bool: ...

@final
class LocalizeOptions:
    """The filter's settings for ``native_localize`` and ``native_localize_otos``: ``model``
    ``"laser"`` or ``"sonar"``; ``particles`` (min, max) defaults to (100, 5000); ``pose`` the
    map-frame start with Gaussian ``spread`` (default (0.3, 0.3, 0.2)), None to localize
    globally; ``seed`` the filter's random stream; ``laser_beams`` the scan's readings an update
    uses; ``sonar_cone`` a disc's cone width (rad) with ``sonar_cone_rays`` rays (0: continuous),
    None for one ray. Raises InvalidArgumentError for settings that make no sense."""

    def __new__(
        cls,
        *,
        model: str = "laser",
        particles: tuple[int, int] = ...,
        pose: tuple[float, float, float] | None = None,
        spread: tuple[float, float, float] = ...,
        seed: int = 0,
        laser_beams: int = ...,
        sonar_cone: float | None = None,
        sonar_cone_rays: int = 0,
    ) -> LocalizeOptions: ...

def native_localize(
    world: SimWorld,
    robot: int,
    *,
    map: str | os.PathLike[str] | SimWorld | None = None,
    options: LocalizeOptions | None = None,
) -> NativeSchema:
    """Monte Carlo localization of a simulated robot (rust/dsh-localize) against
    the world's map, or ``map`` (an ARIA map file or another world's), with the settings of
    ``options`` (``LocalizeOptions()`` when None): stimuli ``pose`` [x, y, theta] (map frame),
    ``covariance`` (3 x 3), ``confidence`` (0..1), ``particles`` (N x 3), ``odometry`` (the
    odometry pose ``pose`` goes with), ``updates``; parameter ``reset`` (a pose, or
    ``"global"``) with the options' ``spread``."""

def native_localize_otos(
    connection: OtosConnection,
    map: str | os.PathLike[str] | SimWorld,
    *,
    robot_model: str = "p2dx",
    origin: tuple[float, float, float] = ...,
    options: LocalizeOptions | None = None,
) -> NativeSchema:
    """``native_localize`` of the robot behind an otos ``connection``, a ``robot_model`` (the
    sensor mounts), against ``map`` (the map does not come over the network), its odometry put
    in the map frame by ``origin`` (default (0, 0, 0)). It reads the connection's latest
    readings in Rust, and has the encoders and the laser or sonar sent while it is awake (the
    connection's attention)."""

def bench_localize(
    map: str | os.PathLike[str] | None = None,
    *,
    model: str = "laser",
    particles: int = 1000,
    repeats: int = 200,
    seed: int = 0,
) -> dict[str, Any]:
    """One filter update timed ``repeats`` times (microseconds, ``micros``), with its inputs
    for a baseline to repeat (see ``dsh.benchmarks.localize``)."""

@final
class Trigger:
    """Makes one schema's next turn due at once, while it is awake (``Runtime.trigger``)."""

    def fire(self) -> bool: ...

@final
class Runtime:
    def __new__(cls, clock: str = "wall", seed: int = 0, executor: str = "lanes") -> Self: ...
    @property
    def clock(self) -> str: ...
    @property
    def executor(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def stopped(self) -> bool: ...
    def now(self) -> float: ...
    def add(
        self,
        name: str,
        kind: str,
        period: float,
        obj: object,
        iteration: bool = True,
        precondition: bool = False,
        arbitrate: bool = False,
        on_activate: bool = False,
        on_deactivate: bool = False,
        own_thread: bool = False,
    ) -> SchemaHandle: ...
    def add_native(
        self, name: str, kind: str, period: float, native: NativeSchema, own_thread: bool = False
    ) -> SchemaHandle: ...
    def start(self, name: str, **params: Any) -> None: ...
    def trigger(self, name: str) -> Trigger: ...
    def follow(self, follower: str, publisher: str) -> None: ...
    def fix_params(
        self, name: str, params: dict[str, Any] | None, period: float | None = None
    ) -> None: ...
    def release(self, name: str) -> None: ...
    def state(self, name: str) -> str: ...
    def run(
        self,
        duration: float | None = None,
        until: Callable[[], object] | None = None,
        on_error: Callable[[dict[str, Any]], object] | None = None,
    ) -> None: ...
    def stop(self) -> None: ...
    def names(self) -> list[str]: ...
    def hierarchy(self) -> list[dict[str, Any]]: ...
    def trace(self, since: int = 0) -> list[dict[str, Any]]: ...
    def trace_json(self, since: int) -> list[str]: ...
    def trace_to(self, path: str | os.PathLike[str]) -> None: ...
    def flush_trace(self) -> None: ...

def bench_wake_latency(rounds: int, executor: str = "lanes") -> tuple[list[float], list[float]]: ...
def bench_decision(siblings: int, rounds: int) -> float: ...
def bench_timed_wait_floor(
    threads: int, period: float, seconds: float
) -> tuple[int, list[float]]: ...

# -- The simulator (SI units: metres, radians, seconds) ------------------------------------------

@final
class SimWorld:
    def __new__(
        cls,
        map: str | os.PathLike[str] | None = None,
        *,
        seed: int = 0,
        dt: float = 0.01,
        sonar_mode: str = "single",
        cone_rays: int = 5,
        cone_fov: float = 0.5235987755982988,
        specular_incidence: float = ...,
        sonar_timing: str = "firmware",
        sonar_noise: float = 0.0005,
        odometry_error: str = "each_update",
        trans_error: float = 0.0075,
        rot_error: float = 0.0075,
        odometry_slip: float = 0.0,
        include_points: bool = False,
    ) -> Self: ...
    def add_robot(
        self,
        model: str = "p2dx",
        pose: tuple[float, float, float] | None = None,
        sonar: bool = True,
    ) -> int: ...
    @property
    def robot_count(self) -> int: ...
    @property
    def time(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def segment_count(self) -> int: ...
    def step(self, n: int = 1) -> None: ...
    def reset(self) -> None: ...
    def reset_robot(self, robot: int) -> None: ...
    def teleport(self, robot: int, x: float, y: float, theta: float) -> None: ...
    def set_velocity(self, robot: int, v: float, w: float) -> None: ...
    def stop(self, robot: int) -> None: ...
    def set_heading(self, robot: int, theta: float) -> None: ...
    def move_by(self, robot: int, distance: float) -> None: ...
    def limits(self, robot: int) -> dict[str, float]: ...
    def set_limits(
        self,
        robot: int,
        *,
        max_trans_vel: float | None = None,
        max_rot_vel: float | None = None,
        trans_accel: float | None = None,
        trans_decel: float | None = None,
        rot_accel: float | None = None,
        rot_decel: float | None = None,
    ) -> None: ...
    def poses(self) -> npt.NDArray[np.float64]: ...
    def pose(self, robot: int) -> tuple[float, float, float]: ...
    def odometry(self, robot: int) -> tuple[float, float, float]: ...
    def set_odometry(self, robot: int, x: float, y: float, theta: float) -> None: ...
    def velocity(self, robot: int) -> tuple[float, float]: ...
    def command(self, robot: int) -> tuple[float, float] | None: ...
    def laser_pose(self, robot: int) -> tuple[float, float, float]: ...
    def stall(self, robot: int) -> tuple[bool, bool]: ...
    def bumpers(self, robot: int) -> tuple[int, int]: ...
    def battery_voltage(self, robot: int) -> float: ...
    def model_name(self, robot: int) -> str: ...
    def sonar_poses(self, robot: int) -> npt.NDArray[np.float64]: ...
    def sonar(self, robot: int) -> npt.NDArray[np.float64]: ...
    def sonar_fresh(
        self, robot: int
    ) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def laser(
        self,
        robot: int,
        readings: int = 181,
        fov: float = ...,
        max_range: float = 32.767,
        noise: float = 0.005,
    ) -> npt.NDArray[np.float64]: ...
    def camera(
        self, robot: int, width: int = 320, height: int = 240, hfov: float = ..., pan: float = 0.0
    ) -> npt.NDArray[np.uint8]: ...
    def cast_ray(
        self, x: float, y: float, theta: float, max_range: float = 30.0, exclude: int | None = None
    ) -> tuple[float, str, int] | None: ...
    def home(self) -> tuple[float, float, float]: ...
    def goals(self) -> list[tuple[str, float, float, float, bool]]: ...
    def lines(self) -> npt.NDArray[np.float64]: ...
    def add_box(
        self,
        x1: float,
        y1: float,
        x2: float,
        y2: float,
        color: tuple[int, int, int] | None = None,
    ) -> None: ...
    def add_ball(
        self,
        x: float,
        y: float,
        radius: float,
        color: tuple[int, int, int],
        path: Sequence[tuple[float, float]],
        speed: float,
    ) -> int: ...
    def balls(self) -> list[tuple[float, float, float, tuple[int, int, int]]]: ...
    def boxes(self) -> npt.NDArray[np.float64]: ...

def sim_bench(
    map: str | os.PathLike[str] | None = None,
    *,
    budget: float = 1.0,
    robot_counts: Sequence[int] = ...,
    step_lengths: Sequence[float] = ...,
) -> dict[str, Any]: ...

# -- The simulator's Pioneer port (P2OS) ---------------------------------------------------------

# -- Recording (MCAP) ------------------------------------------------------------------------------

@final
class Recorder:
    """Records a runtime and a robot into an MCAP file (``dsh.record.Recorder``)."""

    def __new__(
        cls,
        path: str | os.PathLike[str],
        runtime: Runtime,
        robot: int | Any,
        *,
        world: SimWorld | None = None,
        rate: float = 10.0,
        laser_rate: float | None = None,
        hierarchy_rate: float = 2.5,
        camera_rate: float = 0.2,
        navigate: str = "navigate",
        backlog: int = 1000,
        jpeg_quality: int = 80,
        metadata: dict[str, str] = ...,
        profile: str = "json",
    ) -> Self: ...
    @property
    def path(self) -> str: ...
    def counts(self) -> dict[str, int]: ...
    @property
    def dropped(self) -> int: ...
    @property
    def busy(self) -> float: ...
    @property
    def errors(self) -> int: ...
    def close(self) -> None: ...

def record_channels(profile: str = "json") -> list[tuple[str, str, str]]: ...
def ros2_message_json(type_name: str, data: bytes) -> str: ...

@final
class PioneerPort:
    def __new__(
        cls,
        *,
        map: str | os.PathLike[str] | None = None,
        robots: int = 1,
        port: int = 8101,
        bind: str = "127.0.0.1",
        model: str = "p2dx",
        seed: int = 0,
        watchdog: float | None = ...,
        verbose: bool = False,
        odometry_error: str = "each_update",
        trans_error: float = 0.0075,
        rot_error: float = 0.0075,
        odometry_slip: float = 0.0,
    ) -> Self: ...
    @property
    def addresses(self) -> list[tuple[str, int]]: ...
    @property
    def running(self) -> bool: ...
    def stats(self, robot: int) -> list[tuple[str, int]]: ...
    def pose(self, robot: int) -> tuple[float, float, float]: ...
    def wait(self, timeout: float | None = None) -> bool: ...
    def stop(self) -> None: ...
    def __enter__(self) -> Self: ...
    def __exit__(self, *_exc: object) -> bool: ...

# -- The socket servers (otos, oculo) and their clients ------------------------------------------

@final
class Servers:
    """Running socket servers, made by ``serve_all``, ``serve_robot`` or ``serve_camera``."""

    @property
    def addresses(self) -> dict[str, tuple[str, int]]: ...
    def stats(self) -> dict[str, dict[str, Any]]: ...
    @property
    def namespaces(self) -> list[str]:
        """The ROS 2 namespace of each simulated robot; empty when ROS 2 is not served."""
    def pose(self, robot: int = 0) -> tuple[float, float, float]: ...
    def wait(self, timeout: float | None = None) -> bool: ...
    def stop(self) -> None: ...
    def __enter__(self) -> Self: ...
    def __exit__(self, *_exc: object) -> bool: ...

def serve_all(
    *,
    map: str | os.PathLike[str] | None = None,
    model: str = "p2dx",
    seed: int = 0,
    bind: str = "127.0.0.1",
    sim_port: int = 8101,
    robot_port: int = 3000,
    camera_port: int = 3001,
    watchdog: float = 1.0,
    camera_rate: float = ...,
    laser_181: bool = False,
    verbose: bool = False,
    balls: Sequence[
        tuple[float, float, float, tuple[int, int, int], Sequence[tuple[float, float]], float]
    ] = ...,
    camera: str | None = None,
) -> Servers: ...
def serve_ros2(
    *,
    map: str | os.PathLike[str] | None = None,
    model: str = "p2dx",
    robots: int = 1,
    seed: int = 0,
    bind: str = "127.0.0.1",
    sim_port: int = 8101,
    watchdog: float = 1.0,
    domain: int | None = None,
    range: str | None = None,
    map_tf: bool = True,
    stamped: bool = False,
    verbose: bool = False,
    balls: Sequence[
        tuple[float, float, float, tuple[int, int, int], Sequence[tuple[float, float]], float]
    ] = ...,
) -> Servers:
    """The simulator (P2OS on ``sim_port`` + n) with every robot published over ROS 2:
    docs/ros2.md. ``range`` is ``"localhost"`` (the default) or ``"subnet"``."""

def serve_robot(
    robot: str,
    *,
    port: int = 3000,
    bind: str = "127.0.0.1",
    watchdog: float = 1.0,
    laser_181: bool = False,
    verbose: bool = False,
) -> Servers: ...
def serve_camera(
    source: str = "pattern",
    *,
    port: int = 3001,
    bind: str = "127.0.0.1",
    rate: float = ...,
    verbose: bool = False,
) -> Servers: ...

@final
class Ros2Connection:
    """The topics of a ROS 2 robot: ``scan``, ``odom``, ``camera/image_raw`` while attended,
    ``cmd_vel``."""

    def __new__(
        cls,
        namespace: str = "/",
        *,
        stamped: bool = False,
        domain: int | None = None,
        range: str | None = None,
        compressed_camera: bool = False,
    ) -> Self: ...
    @property
    def namespace(self) -> str: ...
    @property
    def camera_topic(self) -> str: ...
    @property
    def since_odometry(self) -> float | None: ...
    def attend(
        self, who: str, scan: bool, odom: bool, camera: bool = False, sonar: bool = False
    ) -> None: ...
    def trigger_on(self, who: str, trigger: Trigger) -> None: ...
    def ignore(self, who: str) -> None: ...
    @property
    def attended(self) -> tuple[bool, bool, bool, bool]: ...
    def sonar(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """``(ranges, mounts)`` of the discs known so far, in frame order."""
    @property
    def command(self) -> tuple[tuple[float, float], float | None]: ...
    def image(self) -> tuple[int, int, int, str, npt.NDArray[np.uint8], bool] | None:
        """``(height, width, step, encoding, data, compressed)``, as received."""
    def scan(
        self,
    ) -> tuple[float, float, float, float, npt.NDArray[np.float32], float, str] | None:
        """``(angle_min, angle_increment, range_min, range_max, ranges, stamp, frame_id)``."""
    def odometry(self) -> tuple[float, float, float, float, float, float] | None:
        """``(x, y, theta, v, w, stamp)``."""
    def wait_odometry(
        self, after: int = 0, timeout: float = 5.0
    ) -> tuple[float, float, float, float, float, float]: ...
    def drive(self, v: float, w: float) -> None: ...
    def stats(self) -> dict[str, int]: ...
    def publish_runtime(self, runtime: Runtime) -> None:
        """``runtime``'s hierarchy and trace as JSON on ``dsh/hierarchy``, ``dsh/trace``."""
    def close(self) -> None: ...

@final
class OtosConnection:
    """A client of an otos server; readings in the protocol's units (mm, degrees, us, volts).
    It reconnects when the link breaks: ``connected`` is False meanwhile and commands are
    dropped and counted (``link_stats``), never raised or queued."""

    def __new__(cls, address: str, *, name: str = "dsh", timeout: float = 5.0) -> Self: ...
    def subscribe(self, streams: Sequence[str]) -> None: ...
    def unsubscribe(self, streams: Sequence[str]) -> None: ...
    def attend(self, who: str, streams: Sequence[str]) -> None:
        """``who`` reads ``streams`` from now on; the server sends a stream while anyone
        attends to it (a Python schema, or a Rust one reading this connection)."""
    def ignore(self, who: str) -> None: ...
    @property
    def subscribed(self) -> list[str]:
        """The streams attention has the server send now."""
    @property
    def bytes_received(self) -> int: ...
    @property
    def connected(self) -> bool:
        """The link is up now."""
    @property
    def since_last_reading(self) -> float | None:
        """Seconds since the last reading arrived (None before the first)."""
    def link_stats(self) -> dict[str, Any]: ...
    def drive(self, v_mm_s: float, w_deg_s: float) -> None: ...
    def resend(self) -> None: ...
    @property
    def command(self) -> tuple[float, float, float]: ...
    def limp(self) -> None: ...
    def state(self, after: int = 0, timeout: float = 0.0) -> dict[str, Any]: ...
    def close(self) -> None: ...

@final
class OculoConnection:
    """A client of an oculo server."""

    def __new__(cls, address: str, *, name: str = "dsh", timeout: float = 5.0) -> Self: ...
    def image(
        self, kind: str = "sif", device: int = 0, timeout: float = 5.0
    ) -> tuple[int, npt.NDArray[np.uint8]]: ...
    def pantilt(
        self, pan_deg: float, tilt_deg: float, speeds: tuple[float, float] | None = None
    ) -> None: ...
    def pantilt_reading(
        self, after: int = 0, timeout: float = 1.0
    ) -> tuple[int, float, float] | None: ...
    @property
    def connected(self) -> bool: ...
    def link_stats(self) -> dict[str, Any]: ...
    def close(self) -> None: ...

@final
class FaultProxy:
    """A TCP proxy on 127.0.0.1 that cuts the link, or drops or delays one direction."""

    def __new__(cls, upstream: str) -> Self: ...
    @property
    def address(self) -> tuple[str, int]: ...
    def cut(self, seconds: float) -> None: ...
    @property
    def is_cut(self) -> bool: ...
    def wait_listening(self, timeout: float = 10.0) -> bool: ...
    def set_fault(
        self,
        direction: Literal["to_server", "to_client"],
        fault: Literal["pass", "drop", "delay"],
        delay: float = 0.0,
    ) -> None: ...
    def stats(self) -> dict[str, int]: ...
    def stop(self) -> None: ...
    def __enter__(self) -> Self: ...
    def __exit__(self, *_exc: object) -> bool: ...

def bench_servers(
    *,
    clients: int = 64,
    readings: int = 200,
    period: float = 0.005,
    budget: float = 1.0,
    memory_clients: int = 200,
) -> dict[str, Any]: ...
def bench_camera(
    *, source: str = "sim", rate: float = 30.0, clients: Sequence[int] = ..., budget: float = 3.0
) -> list[dict[str, Any]]: ...
