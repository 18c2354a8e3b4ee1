"""The robot side's one interface and its backends.

``Robot`` is what robot schemas read and command, ``Pose`` the one planar pose; the backends
are ``SimRobot`` (the in-process simulator, ``dsh.sim``), ``NetworkRobot`` (the otos and
oculo servers, or a real robot behind them) and ``Ros2Robot`` (a ROS 2 robot), and
``open_robot`` picks one by configuration. A backend whose readings the library's Rust
schemas can read directly says where through ``Robot.native_source()`` (``dsh.robot.native``).

The backends load when first named: ``dsh.sim`` builds on the interface, and a backend on
``dsh.sim``.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from dsh.robot.interface import (
    CameraOptics,
    Pose,
    Robot,
    from_robot_frame,
    robot_of,
    sonar_points,
    to_robot_frame,
    wrap,
)

if TYPE_CHECKING:
    from dsh.robot.network import NetworkRobot
    from dsh.robot.ros2 import Ros2Robot
    from dsh.robot.sim import SimRobot
    from dsh.robot.spec import (
        add_robot_arguments,
        open_robot,
        open_robot_on_map,
        robot_from_arguments,
    )

__all__ = [
    "CameraOptics",
    "NetworkRobot",
    "Pose",
    "Robot",
    "Ros2Robot",
    "SimRobot",
    "add_robot_arguments",
    "from_robot_frame",
    "open_robot",
    "open_robot_on_map",
    "robot_from_arguments",
    "robot_of",
    "sonar_points",
    "to_robot_frame",
    "wrap",
]

#: Where each backend name lives, loaded on first use.
_BACKENDS = {
    "NetworkRobot": "dsh.robot.network",
    "Ros2Robot": "dsh.robot.ros2",
    "SimRobot": "dsh.robot.sim",
    "add_robot_arguments": "dsh.robot.spec",
    "open_robot": "dsh.robot.spec",
    "open_robot_on_map": "dsh.robot.spec",
    "robot_from_arguments": "dsh.robot.spec",
}


def __getattr__(name: str) -> object:
    if name in _BACKENDS:
        return getattr(importlib.import_module(_BACKENDS[name]), name)
    raise AttributeError(f"module 'dsh.robot' has no attribute {name!r}")
