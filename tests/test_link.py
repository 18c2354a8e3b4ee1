"""A robot over a link that breaks (issue 24): ``NetworkRobot`` on the simulator's Pioneer port,
otos and oculo, through dsh-net's fault-injecting proxy on 127.0.0.1. A schema that drives the
robot every cycle rides out a 3 s cut and a restart of the robot server: ``connected`` goes
False then True, the commands meanwhile are dropped and counted, never raised into the
schema, the robot stands still during the cut, readings age and then flow again, the camera's
frames come back, odometry does not jump, and the output stays short. Wall clock, about 15 s.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Iterator

import pytest

import dsh
from dsh import _core
from dsh.robot import NetworkRobot

WATCHDOG = 0.5


def _spec(address: tuple[str, int]) -> str:
    return f"{address[0]}:{address[1]}"


class Driver(dsh.MotorSchema):
    """Commands the robot every cycle and notes what it sees of the link."""

    period = 0.1

    def __init__(self, robot: NetworkRobot) -> None:
        super().__init__("driver")
        self.robot = robot
        self.seen: list[tuple[float, bool, float]] = []

    def iteration(self) -> None:
        self.robot.set_velocity(0.1, 0.0)
        self.seen.append((time.monotonic(), self.robot.connected, self.robot.since_last_reading))


@pytest.fixture
def pioneer() -> Iterator[_core.PioneerPort]:
    port = _core.PioneerPort(port=0, watchdog=None)
    yield port
    port.stop()


def _wait(cond: object, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():  # type: ignore[operator]
            return True
        time.sleep(0.02)
    return False


def test_a_schema_rides_out_a_cut_and_a_server_restart(
    pioneer: _core.PioneerPort, capfd: pytest.CaptureFixture[str], caplog: pytest.LogCaptureFixture
) -> None:
    sim = _spec(pioneer.addresses[0])
    otos = _core.serve_robot(f"tcp:{sim}", port=0, watchdog=WATCHDOG)
    otos_port = otos.addresses["robot"][1]
    camera = _core.serve_camera("pattern", port=0)
    robot_proxy = _core.FaultProxy(_spec(otos.addresses["robot"]))
    camera_proxy = _core.FaultProxy(_spec(camera.addresses["camera"]))
    robot = NetworkRobot(
        f"otos://{_spec(robot_proxy.address)}", f"oculo://{_spec(camera_proxy.address)}"
    )
    caplog.set_level(logging.INFO, logger="dsh")
    try:
        driver = Driver(robot)
        with dsh.Runtime() as rt:
            rt.add(driver)
            rt.start("driver")
            rt.run(1.5)
            assert robot.connected and robot.camera() is not None
            moving_from = pioneer.pose(0)
            before = robot.odometry()

            robot_proxy.cut(3.0)
            camera_proxy.cut(3.0)
            rt.run(1.0)
            assert not robot.connected, "the cut is seen"
            assert robot.camera() is None, "no frame, no wait, no error while the camera is cut"
            stood = pioneer.pose(0)
            rt.run(1.0)
            still = pioneer.pose(0)
            assert math.dist(stood[:2], still[:2]) < 0.005, "the robot moved during the cut"
            assert robot.since_last_reading > 1.5, "readings age"
            assert robot_proxy.wait_listening(5.0) and camera_proxy.wait_listening(5.0)
            rt.run(1.5)
            assert robot.connected, "reconnected"
            assert robot.since_last_reading < 0.3, "readings flow again"
            assert robot.camera() is not None, "frames flow again"
            assert math.dist(pioneer.pose(0)[:2], still[:2]) > 0.02, "the robot moves again"

            # The robot server restarts on its port: a new session with the Pioneer, whose
            # odometry starts again from zero; ours goes on.
            otos.stop()
            assert _wait(lambda: not robot.connected, 1.0)
            otos = _core.serve_robot(f"tcp:{sim}", port=otos_port, watchdog=WATCHDOG)
            rt.run(2.5)
            assert robot.connected, "reconnected to the restarted server"
            stats = robot.link_stats()["robot"]
            assert stats is not None and stats["reanchored"] == 1, stats
            after = robot.odometry()
            travelled = math.dist(pioneer.pose(0)[:2], moving_from[:2])
            odometry = math.dist((after.x, after.y), (before.x, before.y))
            assert abs(odometry - travelled) < 0.1, (odometry, travelled)
        assert rt.errors == [], "a link fault raised into a schema"
        assert stats["dropped_commands"] > 10, stats
        assert stats["drops"] >= 2 and stats["connections"] >= 3, stats
        states = [c for _, c, _ in driver.seen]
        changes = [s for i, s in enumerate(states) if i == 0 or s != states[i - 1]]
        # (The restart's short gap falls between runs, when the schema does not run.)
        assert changes[:3] == [True, False, True], changes
        assert changes[-1] is True
    finally:
        robot.close()
        robot_proxy.stop()
        camera_proxy.stop()
        otos.stop()
        camera.stop()
    out = capfd.readouterr()
    lines = (out.out + out.err).splitlines() + caplog.text.splitlines()
    assert len(lines) < 25, "\n".join(lines)


def test_a_parent_naming_a_child_that_cannot_win_is_warned_once(
    caplog: pytest.LogCaptureFixture,
) -> None:
    class Child(dsh.MotorSchema):
        period = 0.1

        def precondition(self) -> bool:
            return False

    class Parent(dsh.MotorSchema):
        period = 0.1

        def iteration(self) -> None:
            self.wake("a")
            self.wake("b")

        def arbitrate(self, conflict: dsh.Conflict) -> object:
            return "ghost"

    caplog.set_level(logging.INFO, logger="dsh")
    with dsh.Runtime(clock="virtual") as rt:
        rt.add(Parent("parent"))
        rt.add(Child("a"))
        rt.add(Child("b"))
        rt.start("parent")
        rt.run(25.0)
    warnings = [e for e in rt.errors if e.callback == "arbitration"]
    # Once whole, then summed up every 10 s (at 10 s and 20 s) and at the run's end.
    assert len(warnings) == 4, [str(w) for w in warnings]
    assert "not an awake child" in warnings[0].message
    assert "repeated" in warnings[1].message and "repeated" in warnings[-1].message
    assert "arbitrate raised" not in caplog.text
    assert len(caplog.records) == 4
    assert all(r.levelno == logging.WARNING for r in caplog.records)


class Link:
    """A robot server on the Pioneer port behind a fault proxy, and the network robot on it."""

    def __init__(self, pioneer: _core.PioneerPort) -> None:
        self.sim = _spec(pioneer.addresses[0])
        self.otos = _core.serve_robot(f"tcp:{self.sim}", port=0, watchdog=WATCHDOG)
        self.port = self.otos.addresses["robot"][1]
        self.proxy = _core.FaultProxy(_spec(self.otos.addresses["robot"]))
        self.robots: list[NetworkRobot] = []

    def robot(self, **options: object) -> NetworkRobot:
        robot = NetworkRobot(f"otos://{_spec(self.proxy.address)}", camera=None, **options)  # type: ignore[arg-type]
        self.robots.append(robot)
        return robot

    def restart(self) -> None:
        """The robot server restarts on its port: a new session, its odometry from zero."""
        self.otos.stop()
        self.otos = _core.serve_robot(f"tcp:{self.sim}", port=self.port, watchdog=WATCHDOG)

    def close(self) -> None:
        for robot in self.robots:
            robot.close()
        self.proxy.stop()
        self.otos.stop()


@pytest.fixture
def link(pioneer: _core.PioneerPort, capfd: pytest.CaptureFixture[str]) -> Iterator[Link]:
    """The link, closed after the test, whose output must stay short (one screenful)."""
    it = Link(pioneer)
    try:
        yield it
    finally:
        it.close()
    out = capfd.readouterr()
    lines = (out.out + out.err).splitlines()
    assert len(lines) < 10, "\n".join(lines)


def test_gotopoint_hands_control_to_stop_while_the_link_is_cut_and_reaches_its_goal(
    pioneer: _core.PioneerPort, link: Link
) -> None:
    from dsh.behaviors import gotopoint_schemas

    robot = link.robot()
    with dsh.Runtime() as rt:
        robot.attach(rt)
        for schema in gotopoint_schemas(robot):
            rt.add(schema)
        gotopoint = rt["gotopoint"]
        rt.start("gotopoint", target=[3.0, 0.0])
        rt.run(1.5)
        link.proxy.cut(3.0)
        cut_at = rt.now
        rt.run(1.0)
        stood = pioneer.pose(0)
        rt.run(1.5)
        assert math.dist(pioneer.pose(0)[:2], stood[:2]) < 0.01, "driven on old readings"

        def done() -> bool:
            s = gotopoint.stimulus("gotopoint", "done")
            return bool(s is not None and s.value)

        rt.run(20.0, until=done)
        assert done(), "the goal is reached once the link is back"
        active = [
            (e["t"], e["schema"])
            for e in rt.trace()
            if e["type"] == "state" and e["to"] == "ACTIVE" and e["schema"] != "gotopoint"
        ]
        during = [s for t, s in active if cut_at < t < cut_at + 1.0]
        after = [s for t, s in active if t > cut_at + 3.0]
        assert "stop" in during, active
        assert "advance" in after, active
        assert rt.errors == [], rt.errors


def test_navigate_over_otos_rides_out_a_cut_and_a_server_restart(
    pioneer: _core.PioneerPort, link: Link
) -> None:
    from dsh.behaviors import GridPlanner, navigate_schemas
    from dsh.sim import World

    # The office's home is (1.5, 6.0); the Kitchen (2.5, 2.0) lies round a wall from it.
    robot = link.robot(origin=pioneer.pose(0))
    goal = (2.5, 2.0)
    with dsh.Runtime() as rt:
        robot.attach(rt)
        for schema in navigate_schemas(robot, GridPlanner.from_world(World(None))):
            rt.add(schema)
        navigate = rt["navigate"]
        rt.start("navigate", goal=list(goal))
        rt.run(2.0)
        link.proxy.cut(3.0)
        rt.run(4.0)
        link.restart()
        rt.run(60.0, until=lambda: getattr(navigate, "result", "") != "running")
        assert getattr(navigate, "result", None) == "reached"
        x, y, _ = pioneer.pose(0)
        assert math.hypot(x - goal[0], y - goal[1]) < 0.4, (x, y)
        assert rt.errors == [], rt.errors
        stats = robot.link_stats()["robot"]
        assert stats is not None and stats["drops"] >= 2, stats
