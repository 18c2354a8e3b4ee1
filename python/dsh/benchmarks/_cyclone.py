"""The other side of the ROS 2 tests and of ``dsh bench ros2``: Eclipse Cyclone DDS (the
library under ROS 2's ``rmw_cyclonedds_cpp``) through its Python binding (``cyclonedds``, a
test and benchmark dependency), with the ROS 2 message types written here from the ROS 2
interface definitions (common_interfaces, geometry2's tf2_msgs, rcl_interfaces'
builtin_interfaces, as on Jazzy), never from dsh's Rust types.

ROS 2 names a type ``package::msg::dds_::Name_`` and a topic ``rt/`` + its name, and sends
XCDR1 (``use_cdrv0_representation``); the QoS below are rmw's profiles. Nothing here may run
outside the loopback namespace (``loopback-netns``): ``participant()`` refuses to.
"""

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: The repository root of an editable install (``python/dsh/benchmarks/`` is three below).
REPO = Path(__file__).resolve().parents[3]

#: Cyclone on the loopback interface only: with its default it picks the machine's other
#: interface, where our loopback-only participant is not.
CYCLONE_ON_LOOPBACK = (
    "<CycloneDDS><Domain id='any'><General><Interfaces>"
    "<NetworkInterface name='lo' multicast='true'/>"
    "</Interfaces></General></Domain></CycloneDDS>"
)


def interfaces() -> set[str]:
    """The network interfaces of this process's namespace. Read from ``/proc/net/dev``, which
    is per namespace: ``/sys/class/net`` shows the namespace sysfs was mounted in, which
    ``unshare --net`` does not change."""
    with open("/proc/net/dev") as f:
        return {line.split(":")[0].strip() for line in f.readlines()[2:] if ":" in line}


def in_loopback_namespace() -> bool:
    """Whether this process runs in a network namespace whose only interface is ``lo``."""
    try:
        return interfaces() == {"lo"}
    except OSError:
        return False


def netns_tool() -> Path | None:
    """``loopback-netns``: ``$DSH_LOOPBACK_NETNS``, beside the clone (CI:
    ``../shared/tools``), else the workplace's."""
    named = os.environ.get("DSH_LOOPBACK_NETNS")
    for candidate in (
        *([Path(named)] if named else []),
        REPO.parent / "shared" / "tools" / "loopback-netns",
        Path("/work/shared/tools/loopback-netns"),
    ):
        if candidate.is_file():
            return candidate
    return None


os.environ.setdefault("CYCLONEDDS_URI", CYCLONE_ON_LOOPBACK)

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import (  # noqa: E402
    array,
    float32,
    float64,
    int8,
    int32,
    sequence,
    uint8,
    uint32,
)
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402


def _t(package: str, name: str) -> str:
    return f"{package}::msg::dds_::{name}_"


# builtin_interfaces, std_msgs
@dataclass
class Time(IdlStruct, typename=_t("builtin_interfaces", "Time")):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, typename=_t("std_msgs", "Header")):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class String(IdlStruct, typename=_t("std_msgs", "String")):
    data: str = ""


# geometry_msgs
@dataclass
class Vector3(IdlStruct, typename=_t("geometry_msgs", "Vector3")):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Point(IdlStruct, typename=_t("geometry_msgs", "Point")):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename=_t("geometry_msgs", "Quaternion")):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Pose(IdlStruct, typename=_t("geometry_msgs", "Pose")):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseWithCovariance(IdlStruct, typename=_t("geometry_msgs", "PoseWithCovariance")):
    pose: Pose = field(default_factory=Pose)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Twist(IdlStruct, typename=_t("geometry_msgs", "Twist")):
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class TwistStamped(IdlStruct, typename=_t("geometry_msgs", "TwistStamped")):
    header: Header = field(default_factory=Header)
    twist: Twist = field(default_factory=Twist)


@dataclass
class TwistWithCovariance(IdlStruct, typename=_t("geometry_msgs", "TwistWithCovariance")):
    twist: Twist = field(default_factory=Twist)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Transform(IdlStruct, typename=_t("geometry_msgs", "Transform")):
    translation: Vector3 = field(default_factory=Vector3)
    rotation: Quaternion = field(default_factory=Quaternion)


@dataclass
class TransformStamped(IdlStruct, typename=_t("geometry_msgs", "TransformStamped")):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    transform: Transform = field(default_factory=Transform)


# tf2_msgs, nav_msgs, sensor_msgs
@dataclass
class TFMessage(IdlStruct, typename=_t("tf2_msgs", "TFMessage")):
    transforms: sequence[TransformStamped] = field(default_factory=list)


@dataclass
class Odometry(IdlStruct, typename=_t("nav_msgs", "Odometry")):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


@dataclass
class MapMetaData(IdlStruct, typename=_t("nav_msgs", "MapMetaData")):
    map_load_time: Time = field(default_factory=Time)
    resolution: float32 = 0.0
    width: uint32 = 0
    height: uint32 = 0
    origin: Pose = field(default_factory=Pose)


@dataclass
class OccupancyGrid(IdlStruct, typename=_t("nav_msgs", "OccupancyGrid")):
    header: Header = field(default_factory=Header)
    info: MapMetaData = field(default_factory=MapMetaData)
    data: sequence[int8] = field(default_factory=list)


@dataclass
class LaserScan(IdlStruct, typename=_t("sensor_msgs", "LaserScan")):
    header: Header = field(default_factory=Header)
    angle_min: float32 = 0.0
    angle_max: float32 = 0.0
    angle_increment: float32 = 0.0
    time_increment: float32 = 0.0
    scan_time: float32 = 0.0
    range_min: float32 = 0.0
    range_max: float32 = 0.0
    ranges: sequence[float32] = field(default_factory=list)
    intensities: sequence[float32] = field(default_factory=list)


@dataclass
class Range(IdlStruct, typename=_t("sensor_msgs", "Range")):
    header: Header = field(default_factory=Header)
    radiation_type: uint8 = 0
    field_of_view: float32 = 0.0
    min_range: float32 = 0.0
    max_range: float32 = 0.0
    range: float32 = 0.0
    variance: float32 = 0.0


@dataclass
class Image(IdlStruct, typename=_t("sensor_msgs", "Image")):
    header: Header = field(default_factory=Header)
    height: uint32 = 0
    width: uint32 = 0
    encoding: str = ""
    is_bigendian: uint8 = 0
    step: uint32 = 0
    data: sequence[uint8] = field(default_factory=list)


@dataclass
class CompressedImage(IdlStruct, typename=_t("sensor_msgs", "CompressedImage")):
    header: Header = field(default_factory=Header)
    format: str = ""
    data: sequence[uint8] = field(default_factory=list)


def full_turn_scan(ranges: list[float], range_min: float, range_max: float) -> LaserScan:
    """A 360-degree scan in frame ``laser``, counter-clockwise from behind (-pi)."""
    step = 2 * math.pi / len(ranges)
    return LaserScan(
        header=Header(frame_id="laser"),
        angle_min=-math.pi,
        angle_max=math.pi - step,
        angle_increment=step,
        range_min=range_min,
        range_max=range_max,
        ranges=ranges,
    )


# rmw's QoS profiles, each with ROS 2's XCDR1.
_XCDR1 = Policy.DataRepresentation(use_cdrv0_representation=True)
SENSOR_DATA = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5), _XCDR1)
DEFAULT = Qos(
    Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)),
    Policy.History.KeepLast(10),
    _XCDR1,
)
LATCHED = Qos(
    Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)),
    Policy.Durability.TransientLocal,
    Policy.History.KeepLast(1),
    _XCDR1,
)


class Peer:
    """A Cyclone participant with readers and writers on ROS 2 topics."""

    def __init__(self, domain: int = 0) -> None:
        if not in_loopback_namespace():
            raise RuntimeError("a DDS participant outside the loopback namespace: refused")
        self.participant = DomainParticipant(domain)
        self._topics: dict[str, Topic] = {}

    def _topic(self, name: str, kind: type) -> Topic:
        if name not in self._topics:
            self._topics[name] = Topic(self.participant, f"rt{name}", kind)
        return self._topics[name]

    def reader(self, name: str, kind: type, qos: Qos) -> DataReader:
        return DataReader(self.participant, self._topic(name, kind), qos=qos)

    def writer(self, name: str, kind: type, qos: Qos) -> DataWriter:
        return DataWriter(self.participant, self._topic(name, kind), qos=qos)


def wait_for(
    reader: DataReader,
    timeout: float = 5.0,
    accept: Callable[[Any], bool] = lambda _: True,
) -> Any:
    """The first sample ``reader`` takes that ``accept`` accepts, within ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for sample in reader.take(N=64):
            if accept(sample):
                return sample
        time.sleep(0.02)
    raise TimeoutError(f"nothing accepted on {reader.topic.name} within {timeout} s")


def yaw(q: Quaternion) -> float:
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
