"""navigate on a robot whose odometry drifts: with ``Localize`` (laser or sonar alone) it
arrives, by the true pose; without, the same runs end far off. Virtual clock throughout."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

import dsh
from dsh import sim
from dsh.behaviors import GridPlanner, Localize, navigate_schemas
from dsh.cli import main
from dsh.robot import SimRobot

GOALS = ("Far Away", "room1", "room2", "Outside")


def navigate(
    maps: Path, goal_name: str, localize: str | None, kidnap: float | None = None
) -> tuple[str, float]:
    """navigate from RobotHome to a named goal of AMROffice.map, odometry drifting as a worn
    Pioneer's (2% of the distance, 5% of every turn); the result and the true pose's error.
    ``kidnap``: at that time the robot is carried 5 m away, odometry untouched."""
    world = sim.World(str(maps / "AMROffice.map"), seed=1, odometry_error="worn_pioneer")
    home = world.home
    robot = SimRobot(world.add_robot("p2dx", (home.x, home.y, home.theta)))
    planner = GridPlanner.from_world(world)
    goal = next(g for g in world.goals() if g.name == goal_name).pose
    with dsh.Runtime(clock="virtual", seed=1) as rt:
        robot.attach(rt)
        for schema in navigate_schemas(robot, planner, localize=localize):
            rt.add(schema)
        rt.start("navigate", goal=[goal.x, goal.y])
        nav = rt["navigate"]
        if kidnap is not None:
            rt.run(kidnap)
            p = robot.true_pose()
            spots = GridPlanner.from_world(world, clearance=0.5)
            away = next(
                (p.x + 5 * math.cos(a), p.y + 5 * math.sin(a))
                for a in (k * math.pi / 12 for k in range(24))
                if spots.free(p.x + 5 * math.cos(a), p.y + 5 * math.sin(a))
            )
            robot.body.teleport((*away, p.theta))
        rt.run(400, until=lambda: nav.result != "running")
        end = robot.true_pose()
        return nav.result, math.hypot(end.x - goal.x, end.y - goal.y)


def test_localize_brings_a_drifting_robot_to_its_goals(shared_maps: Path) -> None:
    unlocalized = []
    for goal in GOALS:
        for model in ("laser", "sonar"):
            result, error = navigate(shared_maps, goal, model)
            assert result == "reached" and error < 0.3, (goal, model, result, error)
        result, error = navigate(shared_maps, goal, None)
        assert error > 0.3, f"{goal} without localization: {error:.2f} m off ({result})"
        unlocalized.append(error)
    # Without it the same runs end far off: more than a metre on average (the shortest trip,
    # to room2, about half a metre).
    assert sum(unlocalized) / len(unlocalized) > 1.0, unlocalized


def test_a_kidnapped_robot_is_found_again(shared_maps: Path) -> None:
    result, error = navigate(shared_maps, "Far Away", "laser", kidnap=15.0)
    assert result == "reached" and error < 0.3, (result, error)


def test_the_sweep_with_drift_passes_with_localize(
    shared_maps: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["sweep", "--map", str(shared_maps / "AMROffice.map"), "--runs", "6", "--boxes", "1"]
    args += ["--odometry", "worn_pioneer", "--jobs", "2"]
    assert main([*args, "--localize", "laser"]) == 0
    assert capsys.readouterr().out.strip().endswith("sweep: 6/6 reached, 0 contacts")
    assert main(args) == 1, "the same runs without localization do not all arrive"
    assert main(["sweep", "--odometry", "sloppy"]) == 2


def test_localize_wants_the_simulator() -> None:
    class Elsewhere(dsh.robot.Robot):  # as a network robot: no world to read
        pass

    for method in Elsewhere.__abstractmethods__:
        setattr(Elsewhere, method, lambda self, *a: None)
    Elsewhere.__abstractmethods__ = frozenset()
    with pytest.raises(TypeError, match="simulator"):
        Localize(Elsewhere())  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="laser"):
        Localize(SimRobot.create(), model="radar")
