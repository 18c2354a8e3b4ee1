"""The robot backends behind ``dsh.robot.Robot``, and ``open_robot`` to pick one by
configuration: ``SimRobot`` (the in-process simulator), ``NetworkRobot`` (the otos and
oculo servers, or a real robot behind them) and ``Ros2Robot`` (a ROS 2 robot)."""

from __future__ import annotations

from dsh.robot import Robot
from dsh.robots.network import NetworkRobot
from dsh.robots.ros2 import Ros2Robot
from dsh.robots.sim import SimRobot

__all__ = ["NetworkRobot", "Ros2Robot", "SimRobot", "open_robot"]


def open_robot(
    spec: str = "sim", *, seed: int = 0, origin: tuple[float, float, float] | None = None
) -> Robot:
    """A robot by configuration: ``"sim"`` (the built-in office), ``"sim:MAPFILE"``, the
    network servers ``"otos://HOST:3000"`` optionally followed by ``"+oculo://HOST:3001"``,
    or a ROS 2 robot, ``"ros2"`` (topics at the root) or ``"ros2:/NAMESPACE"``.

    A network or ROS 2 robot's odometry is in its own frame; ``origin`` (its start pose in
    the map frame) puts it in the map frame, as the simulator's is."""
    if spec == "sim" or spec.startswith("sim:"):
        return SimRobot.create(spec[4:] or None, seed=seed)
    if spec.startswith("otos://"):
        robot, _, camera = spec.partition("+")
        return NetworkRobot(robot=robot, camera=camera or None, origin=origin or (0.0, 0.0, 0.0))
    if spec == "ros2" or spec.startswith("ros2:"):
        return Ros2Robot(spec[5:] or "/", origin=origin)
    raise ValueError(
        f"robot {spec!r}: expected sim, sim:MAPFILE, otos://HOST:PORT[+oculo://HOST:PORT], "
        "ros2 or ros2:/NAMESPACE"
    )
