"""``Localize`` on a network robot: the simulator drifting as a worn Pioneer, served over P2OS
to the real otos robot server, and navigate steering a ``NetworkRobot`` by Monte Carlo
localization read from the otos client in Rust. Wall clock; the three runs (laser, sonar,
neither) go at once, each on servers of its own, to keep the test near 40 s."""

from __future__ import annotations

import math
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest

import dsh
from dsh import _core, sim
from dsh.behaviors import GridPlanner, Localize, navigate_schemas
from dsh.robot import NetworkRobot, open_robot

#: From RobotHome (facing south) a quarter turn east, then about 5 m: a worn Pioneer's 5% of
#: that turn alone puts its odometry half a metre off by the end.
GOAL = "room4"
#: Wall-clock seconds a run gets (the localized ones arrive in about 25).
LIMIT = 40.0


@dataclass
class Run:
    result: str
    error: float  # the true pose's distance to the goal (m)
    drift: float  # the raw odometry's distance to the true pose at the end (m)
    seconds: float
    attended: frozenset[str]  # every stream subscribed during the run
    awake: float = 0.0  # bytes/s with Localize alone awake, then asleep
    asleep: float = 0.0
    alone: frozenset[str] = frozenset()  # what Localize alone subscribes to


def _bytes_per_second(robot: NetworkRobot, rt: dsh.Runtime, seconds: float) -> float:
    before = robot.bytes_received
    rt.run(seconds)
    return (robot.bytes_received - before) / seconds


def drive(maps: Path, model: str | None) -> Run:
    """navigate from RobotHome to ``GOAL`` on AMROffice.map over otos, odometry drifting as a
    worn Pioneer's, with ``Localize`` of ``model`` (or none); then, for a localized run,
    ``Localize`` alone awake and asleep."""
    path = maps / "AMROffice.map"
    world = sim.World(path)  # the planner's map and the goal: the robot is in the port's world
    goal = world.goal(GOAL).pose
    trans, rot, slip = sim.ODOMETRY_PRESETS["worn_pioneer"]
    with _core.PioneerPort(
        map=path,
        port=0,
        seed=1,
        odometry_error="fixed",
        trans_error=trans,
        rot_error=rot,
        odometry_slip=slip,
    ) as port:
        host, number = port.addresses[0]
        with _core.serve_robot(f"tcp:{host}:{number}", port=0) as servers:
            otos = "otos://{}:{}".format(*servers.addresses["robot"])
            robot = open_robot(otos, origin=port.pose(0))
            assert isinstance(robot, NetworkRobot)
            try:
                with dsh.Runtime(clock="wall") as rt:
                    robot.attach(rt)
                    planner = GridPlanner.from_world(world)
                    for schema in navigate_schemas(robot, planner, localize=model, map=path):
                        rt.add(schema)
                    rt.start("navigate", goal=[goal.x, goal.y])
                    nav, attended = rt["navigate"], set()

                    def arrived() -> bool:
                        attended.update(robot.subscribed)
                        return nav.result != "running"

                    start = time.monotonic()
                    rt.run(LIMIT, until=arrived)
                    seconds = time.monotonic() - start
                    x, y, _ = port.pose(0)
                    odometry = robot.odometry()
                    run = Run(
                        nav.result,
                        math.hypot(x - goal.x, y - goal.y),
                        math.hypot(odometry.x - x, odometry.y - y),
                        seconds,
                        frozenset(attended),
                    )
                    if model is not None:
                        rt.release("navigate")
                        rt.run(0.5)
                        assert robot.subscribed == frozenset(), "everything asleep"
                        rt.start("localize")
                        rt.run(0.5)
                        run.alone = robot.subscribed
                        run.awake = _bytes_per_second(robot, rt, 1.0)
                        rt.release("localize")
                        rt.run(0.5)  # its last turn lets the streams go
                        assert robot.subscribed == frozenset(), "Localize asleep attends to nothing"
                        run.asleep = _bytes_per_second(robot, rt, 1.0)
                    assert not rt.errors, rt.errors
                    return run
            finally:
                robot.close()


def test_localize_brings_a_drifting_network_robot_to_its_goal(shared_maps: Path) -> None:
    with ThreadPoolExecutor(3) as pool:
        futures = {m: pool.submit(drive, shared_maps, m) for m in ("laser", "sonar", None)}
        runs = {m: f.result() for m, f in futures.items()}
    for model, run in runs.items():
        print(
            f"{model or 'odometry alone'}: {run.result} in {run.seconds:.1f} s, "
            f"{run.error:.3f} m from {GOAL}, odometry {run.drift:.3f} m off the true pose; "
            f"Localize alone awake {run.awake:.0f} B/s ({sorted(run.alone)}), "
            f"asleep {run.asleep:.0f}"
        )
    for model in ("laser", "sonar"):
        run = runs[model]
        assert run.result == "reached" and run.error < 0.3, (model, run)
        # The drift mattered on this route: the raw odometry ended well off the true pose.
        assert run.drift > 0.3 + run.error, (model, run)
        assert {"encoders", model} <= run.attended, run.attended
        assert run.alone == {"encoders", model}, run.alone
        assert run.awake > 500 and run.asleep < 0.02 * run.awake, run
    # The same run by odometry alone does not arrive: it wanders (the map's walls, put where the
    # odometry says, are not where the sonar sees them) and is still driving after LIMIT, or
    # it stops where the odometry says the goal is, about the drift (0.6 m) away from it.
    unlocalized = runs[None]
    assert not (unlocalized.result == "reached" and unlocalized.error < 0.3), unlocalized
    assert "laser" not in unlocalized.attended, "nobody reads the laser without Localize"


def test_bad_arguments_are_clear_errors(tmp_path: Path) -> None:
    with _core.serve_all(sim_port=0, robot_port=0, camera_port=0) as served:
        robot = open_robot("otos://{}:{}".format(*served.addresses["robot"]))
        assert isinstance(robot, NetworkRobot)
        with pytest.raises(ValueError, match="does not carry the map"):
            Localize(robot)
        missing = tmp_path / "missing.map"
        with dsh.Runtime(clock="wall") as rt, pytest.raises(dsh.NotFoundError, match="missing"):
            rt.add(Localize(robot, map=missing))
        office = sim.World()._core
        with pytest.raises(dsh.InvalidArgumentError, match="map"):
            _core.native_localize_otos(robot.otos, 42)
        with pytest.raises(dsh.InvalidArgumentError, match="robot model"):
            _core.native_localize_otos(robot.otos, office, robot_model="r2d2")
        with pytest.raises(dsh.InvalidArgumentError, match="laser"):
            _core.LocalizeOptions(model="radar")
        robot.close()
        with pytest.raises(dsh.ClosedError):
            _core.native_localize_otos(robot.otos, office)
