"""Where the library's Rust schemas read a robot from: ``Robot.native_source()`` returns one
of these small descriptions, and a native schema passes its fields to its ``dsh._core``
constructor. A behaviour asks the robot for its source instead of checking the robot's type
or reaching into its backend, so a backend of one's own can offer one too."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, TypeAlias

if TYPE_CHECKING:
    from dsh import _core

__all__ = ["NativeSource", "OtosSource", "Ros2Source", "SimSource", "source_of"]


@dataclass(frozen=True)
class SimSource:
    """A robot of the in-process simulator: the binding's world and the robot's index in it."""

    world: _core.SimWorld
    index: int


@dataclass(frozen=True)
class OtosSource:
    """A robot behind the otos server: its connection, its model, the map-frame pose of its
    odometry frame (``origin``), and the oculo camera connection when it has a camera."""

    otos: _core.OtosConnection
    model: str
    origin: tuple[float, float, float]
    oculo: _core.OculoConnection | None = None


@dataclass(frozen=True)
class Ros2Source:
    """A ROS 2 robot: its connection, its laser's mount (x, y, heading in the robot frame)
    and the map-frame pose of its odometry frame (None: odometry stays in ``odom``)."""

    connection: _core.Ros2Connection
    laser_mount: tuple[float, float, float]
    origin: tuple[float, float, float] | None


#: Any of them.
NativeSource: TypeAlias = SimSource | OtosSource | Ros2Source


def source_of(robot: object) -> NativeSource | None:
    """``robot.native_source()``; None for a robot without one, and for anything that is no
    robot at all, which the schemas then refuse with a ``dsh`` error of their own."""
    method = getattr(robot, "native_source", None)
    return method() if callable(method) else None
