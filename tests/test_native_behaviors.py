"""The library's behaviours in Rust against their Python reference: each callback on the same
inputs gives the same output, a seeded run gives the same trace, and what the Python classes
promise (a subclass's own callbacks, held parameters, copies of the planner) still holds."""

from __future__ import annotations

import copy
import math
import pickle
from pathlib import Path

import numpy as np
import pytest

import dsh
from dsh import _core
from dsh.behaviors import (
    Advance,
    BackOff,
    FollowWall,
    GridPlanner,
    Stop,
    gotopoint_schemas,
)
from dsh.behaviors.guard import Guard, continued
from dsh.behaviors.motion import advance_command, followwall_command
from dsh.behaviors.perception import EchoMemory, distance_in_direction, side_clearances
from dsh.robot import SimRobot


def _clouds(seed: int, count: int) -> list[np.ndarray]:
    """Echo clouds around a robot: some near the body, some ahead, some on a line."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        n = int(rng.integers(0, 40))
        pts = rng.uniform(-1.5, 2.5, size=(n, 2))
        if n and rng.random() < 0.5:  # a face slanting across the way
            t = np.linspace(0.0, 1.0, n)[:, None]
            pts = np.hstack((0.3 + 0.8 * t, -0.6 + 1.1 * t)) + rng.normal(0, 0.01, (n, 2))
        if n and rng.random() < 0.3:  # echoes hugging the body
            pts[: n // 2] = rng.uniform(-0.3, 0.3, size=(n // 2, 2))
        out.append(np.ascontiguousarray(pts))
    return out


def _rows(points: np.ndarray) -> np.ndarray:
    """``points`` (M x 2) in the order of their coordinates."""
    return points[np.lexsort((points[:, 1], points[:, 0]))]


def test_the_guard_in_rust_commands_what_the_python_reference_does() -> None:
    ours, theirs = _core.NativeGuard(), Guard()
    rng = np.random.default_rng(1)
    pose = np.zeros(3)
    compared = 0
    for cloud in _clouds(2, 400):
        pose = pose + rng.normal(0, 0.02, 3)
        p = (float(pose[0]), float(pose[1]), float(pose[2]))
        held_ours, held_theirs = ours.hold(cloud, p), theirs.hold(cloud, p)
        np.testing.assert_array_equal(held_ours, held_theirs)
        expected = continued(cloud)
        # The same points: in another order, as the guard takes them as a set.
        np.testing.assert_array_equal(_rows(_core.continued(cloud)), _rows(expected))
        v, w = float(rng.uniform(-0.1, 0.6)), float(rng.choice([0.0, rng.uniform(-1.2, 1.2)]))
        got = ours.command(v, w, held_ours, np.ascontiguousarray(expected))
        assert got == theirs(v, w, held_theirs, expected), (v, w)
        compared += 1
    assert compared == 400
    assert ours.held == len(theirs._held)


def test_the_commands_and_obstacle_distance_in_rust_equal_the_python_reference() -> None:
    rng = np.random.default_rng(3)
    for cloud in _clouds(4, 300):
        left = bool(rng.random() < 0.5)
        keep = float(rng.uniform(0.3, 0.8))
        cornering = bool(rng.random() < 0.5)
        assert _core.followwall_command(cloud, left, keep, 0.3, cornering) == followwall_command(
            cloud, left, keep, 0.3, cornering
        )
        direction, half = float(rng.uniform(-3, 3)), float(rng.uniform(0.1, 0.4))
        assert _core.distance_in_direction(cloud, direction, half, 0.2) == distance_in_direction(
            cloud, direction, half, 0.2
        )
        assert _core.side_clearances(cloud, direction) == side_clearances(cloud, direction)
        theta, heading = float(rng.uniform(-4, 4)), float(rng.uniform(-4, 4))
        free = float(rng.choice([math.inf, rng.uniform(0, 3)]))
        assert _core.advance_command(theta, heading, free, 0.5, 1.5) == advance_command(
            theta, heading, free, 0.5, 1.5
        )


def test_the_echo_memory_in_rust_remembers_what_the_python_one_does() -> None:
    robot = SimRobot.create(seed=0)
    mounts = np.ascontiguousarray(robot.sonar_poses())
    ours, theirs = _core.EchoMemory(), EchoMemory()
    rng = np.random.default_rng(5)
    ranges = rng.uniform(0.2, 5.0, len(mounts))
    pose = (0.0, 0.0, 0.0)
    for k in range(300):
        now = 0.1 * k
        # Some discs read something new (a little noise, or something else), the others
        # repeat their last reading; the robot drives and turns, or stands a while.
        new = rng.random(len(ranges)) < 0.3
        other = rng.random(len(ranges)) < 0.3
        fresh = np.where(other, rng.uniform(0.2, 5.0, len(ranges)), ranges + rng.normal(0, 0.01))
        ranges = np.where(new, fresh, ranges)
        if (k // 40) % 2 == 0:
            pose = (
                pose[0] + 0.03 * math.cos(pose[2]),
                pose[1] + 0.03 * math.sin(pose[2]),
                pose[2] + 0.05,
            )
        got = ours.update(now, pose, ranges, mounts, 1.0)
        want = theirs.update(now, pose, ranges, mounts, 1.0)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
        assert ours.recent_from == theirs.recent_from


def _gotopoint_trace(native: bool, target: tuple[float, float], seed: int) -> tuple[list, tuple]:
    robot = SimRobot.create(seed=seed)
    pool = gotopoint_schemas(robot, native=True)  # the same (Rust) perception either way
    if not native:
        g = Guard()
        python = {
            "backoff": BackOff(robot, native=False),
            "stop": Stop(robot, guard=g, native=False),
            "followwall": FollowWall(robot, guard=g, native=False),
            "advance": Advance(robot, guard=g, native=False),
        }
        pool = [python.get(s.name, s) for s in pool]
        pool[-1] = type(pool[-1])(robot, native=False)  # gotopoint itself
    with dsh.Runtime(clock="virtual", seed=seed) as rt:
        robot.attach(rt)
        for s in pool:
            rt.add(s)
        rt.start("gotopoint", target=list(target))
        done = lambda: bool(getattr(rt["gotopoint"].stimulus("gotopoint", "done"), "value", 0))  # noqa: E731
        rt.run(90.0, until=done)
        assert done(), "the goal is reached"
        return rt.trace_json(wall=False), tuple(robot.true_pose())


@pytest.mark.parametrize("seed", [0, 3])
def test_a_seeded_gotopoint_traces_the_same_in_rust_as_in_python(seed: int) -> None:
    # Down the built-in office's corridor, past the crate and the pillar: detours, stops.
    rust, rust_pose = _gotopoint_trace(True, (18.5, 6.0), seed)
    python, python_pose = _gotopoint_trace(False, (18.5, 6.0), seed)
    assert len(rust) > 1000
    assert rust == python
    assert rust_pose == python_pose


def test_a_subclass_that_overrides_a_callback_runs_its_python() -> None:
    robot = SimRobot.create(seed=0)

    class Careful(Advance):
        def iteration(self) -> None:
            super().iteration()

    assert Careful(robot)._native() is None
    assert Advance(robot)._native() is not None
    assert Advance(robot, native=False)._native() is None


def test_held_parameters_reach_the_children_of_a_rust_gotopoint() -> None:
    robot = SimRobot.create(seed=0, pose=(2.0, 6.0, 0.0))
    with dsh.Runtime(clock="virtual") as rt:
        robot.attach(rt)
        for s in gotopoint_schemas(robot):
            rt.add(s)
        assert rt["gotopoint"]._native() is not None
        rt.fix_params("advance", speed=0.3)
        rt.fix_params("followwall", distance=0.8)
        rt.start("gotopoint", target=[9.0, 6.0])
        rt.run(2.0)
        info = {s.name: s.params for s in rt.hierarchy()}
        assert info["advance"]["speed"] == 0.3
        assert info["followwall"]["distance"] == 0.8
        # gotopoint's own modulation still reaches them.
        assert "heading" in info["advance"]


def _obstacle_after_a_rust_wake(**held: float) -> tuple[dict, dsh.Stimulus | None]:
    """The Rust obstacle distance's parameters (from the hierarchy) and ``direction``
    stimulus after a Rust gotopoint woke it for a goal straight ahead, with ``held`` held."""
    robot = SimRobot.create(seed=0, pose=(2.0, 6.0, 0.0))
    with dsh.Runtime(clock="virtual") as rt:
        robot.attach(rt)
        for s in gotopoint_schemas(robot):
            rt.add(s)
        assert rt["gotopoint"].runs_in_rust and rt["obstacle"].runs_in_rust
        if held:
            rt.fix_params("obstacle", **held)
        rt.start("gotopoint", target=[9.0, 6.0])
        rt.run(1.0)
        info = {s.name: s.params for s in rt.hierarchy()}
        return info["obstacle"], rt.stimulus("obstacle", "direction")


def test_a_held_parameter_of_a_rust_perceptual_schema_reaches_it_through_a_rust_wake() -> None:
    # The core holds the parameters on the wake path (issue 27): gotopoint, in Rust, wakes
    # the obstacle distance, in Rust, with the goal's direction; the held one wins.
    params, direction = _obstacle_after_a_rust_wake()
    assert direction is not None and abs(direction.value) < 0.2, "the goal is ahead"
    params, direction = _obstacle_after_a_rust_wake(direction=1.0)
    assert params["direction"] == 1.0, "the hierarchy shows the held value"
    assert direction is not None and direction.value == 1.0, "and the schema looks there"


def test_a_copy_or_pickle_of_the_planner_knows_the_same_walls_and_keeps_its_own_marks() -> None:
    robot = SimRobot.create(seed=0)
    planner = GridPlanner.from_world(robot.world)
    planner.add_obstacles([(5.0, 5.0)])
    for other in (copy.deepcopy(planner), pickle.loads(pickle.dumps(planner))):
        np.testing.assert_array_equal(
            other.walls_near(5.0, 5.0, 1.0), planner.walls_near(5.0, 5.0, 1.0)
        )
        other.add_obstacles([(6.0, 6.0)])
        assert len(other.walls_near(6.0, 6.0, 0.01)) == 1
        assert len(planner.walls_near(6.0, 6.0, 0.01)) == 0


def test_navigate_in_rust_reaches_a_goal_on_a_shared_map_past_unmapped_boxes(
    shared_maps: Path,
) -> None:
    from dsh.experiments import sweep

    spec = sweep.RunSpec(map=str(shared_maps / "office.map"), seed=11, index=2, boxes=2)
    result = sweep.run(spec)
    assert result.result == "reached", result
    assert result.contacts == 0


def _laser_run(native: bool) -> tuple[list[str], tuple]:
    robot = SimRobot.create(seed=2, sonar=False)
    assert len(robot.sonar_poses()) == 0
    with dsh.Runtime(clock="virtual", seed=2) as rt:
        robot.attach(rt)
        for s in gotopoint_schemas(robot, native=native):
            rt.add(s)
        rt.start("gotopoint", target=[18.5, 6.0])
        done = lambda: bool(getattr(rt["gotopoint"].stimulus("gotopoint", "done"), "value", 0))  # noqa: E731
        rt.run(120.0, until=done)
        assert done(), "a robot with a laser and no sonar reaches the goal"
        return rt.trace_json(wall=False), tuple(robot.true_pose())


def test_a_laser_robot_without_sonar_drives_the_same_in_rust_as_in_python() -> None:
    rust, rust_pose = _laser_run(True)
    python, python_pose = _laser_run(False)
    assert rust_pose == python_pose
    assert rust == python


def test_the_laser_memory_keeps_what_went_out_of_view_and_forgets_what_a_beam_sees_through() -> (
    None
):
    from dsh.behaviors.perception import LaserMemory

    m = LaserMemory()
    geometry = ((0.0, 0.0, 0.0), -math.pi / 2, math.pi / 180)
    nothing = np.full(181, np.inf)
    m.update((0.0, 0.0, 0.0), np.array([[0.0, 0.5]]), nothing, geometry, 1.0)
    # Turned right: the point is behind, out of view, and kept while the robot stands.
    behind = m.update((0.0, 0.0, -math.pi / 2), np.zeros((0, 2)), nothing, geometry, 1.0)
    np.testing.assert_allclose(behind, [[-0.5, 0.0]], atol=1e-9)
    # Turned back, the beam at its bearing meets nothing: it has gone.
    assert len(m.update((0.0, 0.0, 0.0), np.zeros((0, 2)), nothing, geometry, 1.0)) == 0
