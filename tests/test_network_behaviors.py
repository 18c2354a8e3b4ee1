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


def test_gotopoint_runs_unchanged_on_the_network_servers_in_rust() -> None:
    for served in serve_process(FREE_PORTS, 3):
        (rh, rp), (ch, cp) = served.addresses["robot"], served.addresses["camera"]
        robot = open_robot(f"otos://{rh}:{rp}+oculo://{ch}:{cp}")
        try:
            start = robot.odometry()
            target = (start.x + 2.0, start.y)  # down the office's corridor from home
            with dsh.Runtime(clock="wall") as rt:
                robot.attach(rt)
                pool = gotopoint_schemas(robot)
                # The Rust behaviours read and drive the robot behind otos too; only the
                # bumper schema, which estimates a stall from the encoders, is Python's.
                python = [s.name for s in pool if s._native() is None]
                assert python == ["bumpers"], python
                for schema in pool:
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


def test_the_network_robot_receives_streams_only_while_perception_attends() -> None:
    # The paper's attention (3.3) across the network: with gotopoint awake the collector and the
    # bumper schema attend to sonar, encoders and bumpers; released, nothing is subscribed and
    # the wire goes quiet.
    for served in serve_process(FREE_PORTS, 3):
        (rh, rp) = served.addresses["robot"]
        robot = open_robot(f"otos://{rh}:{rp}")
        try:
            with dsh.Runtime(clock="wall") as rt:
                robot.attach(rt)
                assert robot.subscribed == frozenset(), "no schema is awake yet"
                for schema in gotopoint_schemas(robot):
                    rt.add(schema)
                rt.start("gotopoint", target=[robot.odometry().x + 2.0, robot.odometry().y])
                rt.run(0.5)
                assert robot.subscribed == {"sonar", "encoders", "bumpers"}
                awake = _bytes_per_second(robot, rt, 2.0)
                rt.release("gotopoint")
                rt.run(0.5)  # the children go to sleep, and the unsubscriptions arrive
                assert robot.subscribed == frozenset()
                asleep = _bytes_per_second(robot, rt, 2.0)
                print(f"otos bytes/s with gotopoint awake {awake:.0f}, asleep {asleep:.0f}")
                assert awake > 1000, awake
                assert asleep < 0.02 * awake, (awake, asleep)
                assert not rt.errors, rt.errors
        finally:
            robot.close()


def _bytes_per_second(robot: object, rt: dsh.Runtime, seconds: float) -> float:
    before = robot.bytes_received  # type: ignore[attr-defined]
    rt.run(seconds)
    return (robot.bytes_received - before) / seconds  # type: ignore[attr-defined]
