"""The same gotopoint program on the network backend: ``dsh serve`` (simulator, Pioneer port,
robot and camera servers) and ``NetworkRobot``. A short wall-clock run that checks the robot
moves towards its target; no timing assertions."""

from __future__ import annotations

import math

from test_servers import serve_process

import dsh
from dsh.behaviors import gotopoint_schemas
from dsh.robot import open_robot

FREE_PORTS = ["--sim-port", "0", "--robot-port", "0", "--camera-port", "0"]


def test_gotopoint_runs_unchanged_on_the_network_servers() -> None:
    for served in serve_process(FREE_PORTS, 3):
        (rh, rp), (ch, cp) = served.addresses["robot"], served.addresses["camera"]
        robot = open_robot(f"otos://{rh}:{rp}+oculo://{ch}:{cp}")
        try:
            start = robot.odometry()
            target = (start.x + 2.0, start.y)  # down the office's corridor from home
            with dsh.Runtime(clock="wall") as rt:
                robot.attach(rt)
                for schema in gotopoint_schemas(robot):
                    rt.add(schema)
                rt.start("gotopoint", target=list(target))
                rt.run(5.0)
                end = robot.odometry()
                assert not rt.errors, rt.errors
                assert rt.state("gotopoint") is dsh.State.ACTIVE
            before = math.hypot(target[0] - start.x, target[1] - start.y)
            after = math.hypot(target[0] - end.x, target[1] - end.y)
            assert after < before - 0.5, f"from {start} to {end}, target {target}"
            assert robot.camera() is not None and robot.camera().shape == (240, 320, 3)
        finally:
            robot.close()
