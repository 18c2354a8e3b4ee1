"""``open_robot``: a robot backend picked by configuration (``"sim"``, ``"otos://..."``,
``"ros2"``), and the command-line options that name one."""

from __future__ import annotations

import argparse

from dsh.errors import InvalidArgumentError
from dsh.robot.interface import Robot
from dsh.robot.network import NetworkRobot
from dsh.robot.ros2 import Ros2Robot
from dsh.robot.sim import SimRobot
from dsh.sim import World

__all__ = [
    "add_robot_arguments",
    "open_robot",
    "open_robot_on_map",
    "robot_from_arguments",
]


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
    raise InvalidArgumentError(
        f"robot {spec!r}: expected sim, sim:MAPFILE, otos://HOST:PORT[+oculo://HOST:PORT], "
        "ros2 or ros2:/NAMESPACE"
    )


def open_robot_on_map(
    spec: str,
    map: str | None = None,
    start: tuple[float, float, float] | None = None,
    *,
    seed: int = 0,
) -> tuple[Robot, World]:
    """A robot by configuration (``open_robot``'s ``spec``) and the world of its ``map`` (an
    ARIA file; None: the built-in office), for a planner and the goals' names. ``"sim"`` is
    the simulator on that map; any other robot stands at ``start`` (x, y, heading) on it, and
    its odometry is moved into the map frame from there (``ValueError`` without one)."""
    if spec == "sim":
        robot = SimRobot.create(map, seed=seed)
        return robot, robot.world
    if start is None:
        raise InvalidArgumentError(f"robot {spec!r} needs its start on the map: (x, y, heading)")
    world = World(map)  # the map the robot is in, read before anything connects
    return open_robot(spec, seed=seed, origin=start), world


def add_robot_arguments(parser: argparse.ArgumentParser) -> None:
    """``--map``, ``--robot`` and ``--start`` for a program that drives a robot on a map
    (``robot_from_arguments`` reads them)."""
    parser.add_argument("--map", help="an ARIA .map file (default: the built-in office)")
    parser.add_argument(
        "--robot", default="sim", help="sim (default), otos://HOST:PORT or ros2[:/NAMESPACE]"
    )
    parser.add_argument(
        "--start", help="X,Y,THETA: where a robot other than the simulator stands on the map"
    )


def robot_from_arguments(
    parser: argparse.ArgumentParser, args: argparse.Namespace
) -> tuple[Robot, World]:
    """The robot and its map's world from ``add_robot_arguments``' options; a bad or missing
    ``--start`` is the parser's error (exit 2), as argparse reports one."""
    start = None
    if args.start is not None:
        try:
            x, y, theta = (float(v) for v in args.start.split(","))
        except ValueError:
            parser.error(f"--start {args.start!r}: expected X,Y,THETA, three numbers")
        start = (x, y, theta)
    if args.robot != "sim" and start is None:
        parser.error(f"--robot {args.robot} needs --start X,Y,THETA: where it stands on the map")
    return open_robot_on_map(args.robot, args.map, start)
