"""``dsh serve``: the robot side of the paper's platform, as socket servers.

``dsh serve`` starts, in one process, the simulator with its Pioneer port (P2OS, as
``dsh sim``), the robot server (otos) connected to that port over TCP, as it would connect to a
real robot, and the camera server (oculo) fed by the simulated robot's camera; it prints the
three addresses. ``dsh serve robot --robot tcp:HOST:PORT`` (or ``serial:/dev/ttyS0``) runs the
robot server alone, ``dsh serve camera --source sim|FILE|pattern`` the camera server alone.
``dsh serve --ros2`` serves the simulator over ROS 2 instead of otos and oculo: every robot
(``--robots N``) publishes ``scan``, ``odom``, ``tf``, ``tf_static``, ``sonar``,
``camera/image_raw`` and obeys
``cmd_vel`` with the watchdog, at the root for one robot or under ``/robotN`` for several,
with the world's ``map`` latched; the P2OS ports stay open beside it (docs/ros2.md).
Everything binds 127.0.0.1 unless ``--bind`` says otherwise; a port of 0 picks a free one.
The ROS 2 participant stays on the loopback interface unless ``--ros2-range subnet`` (or
``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET``); ``ROS_DOMAIN_ID`` picks the domain.
The camera serves ``--rate`` frames per second (30; 0 answers every request at once) and the
laser JDE's 180 readings (``--laser-181`` for all of them). ``--ball X,Y`` puts a red ball of
0.1 m in the simulated world, ``--ball X,Y>X1,Y1>X2,Y2@SPEED`` one that rolls that looped path
at SPEED m/s (repeatable). ``--camera /dev/video0`` serves a webcam instead of the simulated
camera (through ffmpeg's V4L2 input), ``--camera 'cmd:COMMAND'`` the raw 320x240 RGB frames a
program writes (``ffmpeg ... -f rawvideo -pix_fmt rgb24 -``), at the same pace; ``dsh serve
camera --source`` takes the same. Protocols and units: docs/servers.md.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from dsh.errors import InvalidArgumentError

MODELS = ("p2dx", "p3dx", "p3at")
#: A served ball: x, y, radius, colour, path, speed (``_core.serve_all``'s ``balls``).
Ball = tuple[float, float, float, tuple[int, int, int], list[tuple[float, float]], float]


def parse_ball(text: str) -> Ball:
    """``X,Y[>X,Y...][@SPEED]``: a red ball of 0.1 m at X,Y rolling the looped path at SPEED
    (m/s, 0.2 when a path is given)."""

    def point(p: str) -> tuple[float, float]:
        x, y = (float(v) for v in p.split(","))
        return x, y

    try:
        where, _, speed = text.partition("@")
        start, *path = where.split(">")
        x, y = point(start)
        return (x, y, 0.1, (230, 40, 30), [point(p) for p in path], float(speed or 0.2))
    except ValueError:
        raise argparse.ArgumentTypeError(f"a ball is X,Y[>X,Y...][@SPEED], not {text!r}") from None


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "serve",
        help="run the robot (otos) and camera (oculo) servers, over the simulator or a robot",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "part",
        nargs="?",
        choices=("all", "robot", "camera"),
        default="all",
        help="all three (default), the robot server alone, or the camera server alone",
    )
    p.add_argument("--bind", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    p.add_argument("--port", type=int, help="port of 'robot' (3000) or 'camera' (3001) alone")
    p.add_argument("--robot-port", type=int, default=3000, help="otos port (default 3000)")
    p.add_argument("--camera-port", type=int, default=3001, help="oculo port (default 3001)")
    p.add_argument("--sim-port", type=int, default=8101, help="Pioneer port (default 8101)")
    p.add_argument("--robot", help="robot link of 'robot': tcp:HOST:PORT or serial:DEVICE[:BAUD]")
    p.add_argument(
        "--source",
        default="sim",
        help="frames of 'camera': sim, pattern, an image file, /dev/videoN or 'cmd:COMMAND'",
    )
    p.add_argument("--map", type=Path, help="ARIA .map file (default: the built-in office)")
    p.add_argument("--model", choices=MODELS, default="p2dx", help="robot model (default p2dx)")
    p.add_argument("--seed", type=int, default=0, help="seed of sensor noise and odometry error")
    p.add_argument(
        "--watchdog", type=float, default=1.0, help="stop a silent commander after S s (1)"
    )
    p.add_argument(
        "--rate",
        type=float,
        default=30.0,
        help="camera frames per second; a request waits for a newer frame (30; 0: unpaced)",
    )
    p.add_argument(
        "--laser-181",
        action="store_true",
        help="send all 181 laser readings (default 180: JDE clients keep int[180])",
    )
    p.add_argument(
        "--ros2",
        action="store_true",
        help="serve the simulator over ROS 2 (instead of otos and oculo): docs/ros2.md",
    )
    p.add_argument(
        "--robots", type=int, default=1, help="simulated robots of --ros2 (1; each /robotN)"
    )
    p.add_argument(
        "--ros2-range",
        choices=("localhost", "subnet"),
        help="ROS 2 discovery: the loopback interface (default) or the LAN",
    )
    p.add_argument(
        "--ros2-stamped", action="store_true", help="read cmd_vel as TwistStamped, not Twist"
    )
    p.add_argument(
        "--ros2-no-map-tf",
        action="store_true",
        help="do not publish the ground truth map -> odom (to run a localizer of your own)",
    )
    p.add_argument(
        "--camera",
        metavar="SOURCE",
        help="what oculo serves instead of the simulated camera: /dev/videoN (through ffmpeg), "
        "'cmd:COMMAND' (raw 320x240 rgb24 frames on its stdout), pattern or an image file",
    )
    p.add_argument(
        "--ball",
        type=parse_ball,
        action="append",
        default=[],
        metavar="X,Y[>X,Y...][@SPEED]",
        help="a red ball in the simulated world, rolling a looped path (repeatable)",
    )
    p.add_argument("--verbose", action="store_true", help="log clients coming and going")
    p.set_defaults(func=_run)


def _ports_ok(*ports: int) -> bool:
    return all(0 <= p <= 65535 for p in ports)


_LABELS = {"sim": "sim ({model}, P2OS)", "robot": "robot (otos)", "camera": "camera (oculo)"}


def _start(args: argparse.Namespace):
    from dsh import _core

    if args.ros2:
        if args.part != "all":
            raise InvalidArgumentError(
                "--ros2 serves the simulator: leave out 'robot' and 'camera'"
            )
        return _core.serve_ros2(
            map=args.map,
            model=args.model,
            robots=args.robots,
            seed=max(args.seed, 0),
            bind=args.bind,
            sim_port=args.sim_port,
            watchdog=args.watchdog,
            range=args.ros2_range,
            map_tf=not args.ros2_no_map_tf,
            stamped=args.ros2_stamped,
            verbose=args.verbose,
            balls=args.ball,
        )
    if args.part == "robot":
        if not args.robot:
            raise InvalidArgumentError(
                "'dsh serve robot' needs --robot tcp:HOST:PORT or serial:DEVICE"
            )
        port = args.robot_port if args.port is None else args.port
        return _core.serve_robot(
            args.robot,
            port=port,
            bind=args.bind,
            watchdog=args.watchdog,
            laser_181=args.laser_181,
            verbose=args.verbose,
        )
    if args.part == "camera":
        port = args.camera_port if args.port is None else args.port
        return _core.serve_camera(
            args.source, port=port, bind=args.bind, rate=args.rate, verbose=args.verbose
        )
    return _core.serve_all(
        map=args.map,
        model=args.model,
        seed=max(args.seed, 0),
        bind=args.bind,
        sim_port=args.sim_port,
        robot_port=args.robot_port,
        camera_port=args.camera_port,
        watchdog=args.watchdog,
        camera_rate=args.rate,
        laser_181=args.laser_181,
        verbose=args.verbose,
        balls=args.ball,
        camera=args.camera,
    )


def _run(args: argparse.Namespace) -> int:
    ports = [args.robot_port, args.camera_port, args.sim_port]
    if args.port is not None:
        ports.append(args.port)
    if not _ports_ok(*ports):
        print("dsh serve: ports must be 0..65535", file=sys.stderr)
        return 2
    if args.watchdog <= 0:
        print("dsh serve: --watchdog must be positive", file=sys.stderr)
        return 2
    if args.robots != 1 and not args.ros2:
        print("dsh serve: --robots is for --ros2 (otos serves one robot)", file=sys.stderr)
        return 2
    if not 0 <= args.rate <= 1000:
        print("dsh serve: --rate must be 0 (unpaced) to 1000 Hz", file=sys.stderr)
        return 2
    try:
        servers = _start(args)
    except (OSError, ValueError) as e:
        print(f"dsh serve: {e}", file=sys.stderr)
        return 1
    with servers:
        model = args.model if args.part == "all" else "p2dx"
        for part, (host, number) in servers.addresses.items():
            print(f"{_LABELS[part].format(model=model)}: {host}:{number}", flush=True)
        for namespace in servers.namespaces:
            domain = servers.stats()["ros2"]["domain"]
            print(f"ros2 (domain {domain}): {namespace}", flush=True)
        print("serving; Ctrl-C to stop", flush=True)
        servers.wait()
    return 0
