"""Robot schemas on the in-process simulator, under the virtual clock (deterministic)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import dsh
from dsh.behaviors import GridPlanner, gotopoint_schemas, navigate_schemas
from dsh.robot import SimRobot, from_robot_frame, to_robot_frame

LEVEL = ("stop", "followwall", "advance")


class Recorder(dsh.PerceptualSchema):
    """Watches the run: contacts, stalls, and which child of gotopoint's level is ACTIVE."""

    period = 0.1

    def __init__(self, robot: SimRobot) -> None:
        super().__init__("recorder")
        self.robot = robot
        self.contacts = 0
        self.switches: list[str] = []

    def iteration(self) -> None:
        if self.robot.bumpers().any() or self.robot.stalled():
            self.contacts += 1
        active = [n for n in LEVEL if self.state_of(n) is dsh.State.ACTIVE]
        if active and (not self.switches or self.switches[-1] != active[0]):
            self.switches.append(active[0])


def run_gotopoint(robot: SimRobot, target: tuple[float, float], limit: float = 120.0, **params):
    rt = dsh.Runtime(clock="virtual", seed=0)
    robot.attach(rt)
    for s in gotopoint_schemas(robot):
        rt.add(s)
    rec = rt.add(Recorder(robot))
    rt.start("recorder")
    rt.start("gotopoint", target=list(target), **params)
    done = lambda: (s := rt["gotopoint"].stimulus("gotopoint", "done")) is not None and s.value  # noqa: E731
    rt.run(limit, until=done)
    return rt, rec, done()


def test_gotopoint_detours_around_an_obstacle_as_the_paper_describes() -> None:
    # Down the corridor of the default world, with its pillar (15.8-16.2, 5.8-6.2) in the way.
    robot = SimRobot.create(seed=0, pose=(13.5, 6.0, 0.0))
    goal = (18.5, 6.0)
    rt, rec, done = run_gotopoint(robot, goal)
    with rt:
        assert done, f"not reached: at {robot.true_pose()}"
        assert rec.contacts == 0
        pose = robot.true_pose()
        assert math.hypot(pose.x - goal[0], pose.y - goal[1]) < 0.3
        # advance -> followwall -> advance, in that order, in the trace
        seq = rec.switches
        i = seq.index("advance")
        j = seq.index("followwall", i)
        assert "advance" in seq[j:], seq
        assert rt.state("stop") is dsh.State.SLEPT, "over the target it released its children"
        assert not rt.errors


def test_stop_wins_when_an_obstacle_appears_within_20_cm() -> None:
    robot = SimRobot.create(seed=0, pose=(2.0, 6.0, 0.0))
    rt = dsh.Runtime(clock="virtual")
    with rt:
        robot.attach(rt)
        for s in gotopoint_schemas(robot):
            rt.add(s)
        rt.start("gotopoint", target=[9.0, 6.0])
        rt.run(3.0)
        assert rt.state("advance") is dsh.State.ACTIVE
        # A second robot steps in right in front of it.
        x, y, _ = robot.true_pose()
        robot.world.add_robot("p2dx", (x + 0.62, y, math.pi))
        since = len(rt.trace())
        rt.run(0.3)
        assert rt.state("stop") is dsh.State.ACTIVE
        arbs = [e for e in rt.trace(since) if e["type"] == "arbitration"]
        won = [e for e in arbs if e["decision"] == "stop" and e["decider"] == "gotopoint"]
        assert won and won[0]["situation"] == "overlap"
        assert {"stop", "followwall"} <= set(won[0]["candidates"])
        v0 = robot.body.velocity[0]
        rt.run(0.2)
        assert robot.body.velocity[0] < v0 - 0.05, "stop is braking the robot"
        # 0.62 m is too close to brake from 0.5 m/s: the bumper touches, and the reflex backs off
        # and turns. Once the robot stands still, followwall gets control to turn away on the spot.
        rt.run(3.0)
        assert rt.state("followwall") is dsh.State.ACTIVE
        switches = [
            e["schema"] for e in rt.trace(since) if e["type"] == "state" and e["to"] == "ACTIVE"
        ]
        assert switches.index("backoff") < len(switches) - 1 - switches[::-1].index("followwall")


def test_gotopoint_on_the_shared_maps(shared_maps: Path) -> None:
    for name, offset in (("office.map", (2.0, 0.0)), ("triangle.map", (1.0, 1.0))):
        robot = SimRobot.create(str(shared_maps / name), seed=0)
        home = robot.world.home
        target = (home.x + offset[0], home.y + offset[1])
        rt, rec, done = run_gotopoint(robot, target, limit=60.0)
        with rt:
            assert done, f"{name}: not reached, at {robot.true_pose()}"
            assert rec.contacts == 0, name


def run_navigate(robot: SimRobot, goal: tuple[float, float], limit: float = 300.0):
    rt = dsh.Runtime(clock="virtual", seed=0)
    robot.attach(rt)
    for s in navigate_schemas(robot, GridPlanner.from_world(robot.world)):
        rt.add(s)
    rec = rt.add(Recorder(robot))
    rt.start("recorder")
    rt.start("navigate", goal=list(goal))
    rt.run(limit, until=lambda: rt["navigate"].result != "running")
    return rt, rec


def test_navigate_reaches_the_far_office_in_the_default_world() -> None:
    robot = SimRobot.create(seed=0)
    g = robot.world.goal("Far office").pose
    rt, rec = run_navigate(robot, (g.x, g.y))
    with rt:
        assert rt["navigate"].result == "reached"
        assert rec.contacts == 0
        assert {e["schema"] for e in rt.trace() if e["type"] == "param" and e["key"] == "target"}
        assert rt.state("gotopoint") is dsh.State.SLEPT


def test_navigate_reaches_named_goals_of_a_real_map(shared_maps: Path) -> None:
    for goal in ("room1", "room4"):
        robot = SimRobot.create(str(shared_maps / "AMROffice.map"), seed=0)
        g = robot.world.goal(goal).pose
        rt, rec = run_navigate(robot, (g.x, g.y))
        with rt:
            assert rt["navigate"].result == "reached", goal
            assert rec.contacts == 0, goal


def test_an_unreachable_goal_ends_with_a_clear_result() -> None:
    robot = SimRobot.create(seed=0)
    rt, _ = run_navigate(robot, (30.0, 30.0), limit=60.0)  # outside the building
    with rt:
        assert rt["navigate"].result == "unreachable"
        assert rt.now < 60.0, "it gave up, it did not hang"


def _trace(seed: int) -> list[str]:
    robot = SimRobot.create(seed=seed, pose=(13.5, 6.0, 0.0))
    rt, _, _ = run_gotopoint(robot, (18.5, 6.0), limit=20.0)
    with rt:
        return rt.trace_json(wall=False)


def test_same_seed_same_trace() -> None:
    assert _trace(5) == _trace(5)


def test_a_schema_that_raises_stops_the_robot_and_the_run_ends_cleanly() -> None:
    robot = SimRobot.create(seed=0, pose=(2.0, 6.0, 0.0))
    from dsh.behaviors import Advance

    class Faulty(Advance):
        calls = 0

        def iteration(self) -> None:
            Faulty.calls += 1
            if Faulty.calls > 15:
                raise RuntimeError("motor driver fault")
            super().iteration()

    with dsh.Runtime(clock="virtual") as rt:
        robot.attach(rt)
        for s in gotopoint_schemas(robot):
            rt.add(Faulty(robot) if s.name == "advance" else s)
        rt.start("gotopoint", target=[9.0, 6.0])
        rt.run(5.0)
        assert [e.callback for e in rt.errors] == ["iteration"]
        assert "motor driver fault" in rt.errors[0].traceback
        assert rt.state("stop") is dsh.State.ACTIVE, "stop wins on absence"
        v, _ = robot.body.velocity
        assert abs(v) < 0.05
    assert rt.stopped


def test_a_blocked_door_makes_navigate_replan_then_give_up_in_bounded_time() -> None:
    robot = SimRobot.create(seed=0)
    robot.world.add_robot("p2dx", (18.5, 7.0, -math.pi / 2))  # parked in the office's door
    g = robot.world.goal("Far office").pose
    rt, _ = run_navigate(robot, (g.x, g.y), limit=600.0)
    with rt:
        # gotopoint reports stuck (or escalates a conflict while stuck): navigate replans round
        # what it met, and gives up after max_replans, long before the limit.
        escalated = [e for e in rt.trace() if e["type"] == "arbitration" and e["escalated_by"]]
        assert all(
            e["escalated_by"] == ["gotopoint"] and e["decider"] == "navigate" for e in escalated
        )
        assert rt["navigate"].replans >= 1
        assert rt["navigate"].result == "unreachable", "the only door is blocked"
        assert rt.now < 300.0


def test_rust_and_python_perception_publish_the_same_stimuli() -> None:
    import numpy as np

    from dsh.behaviors import (
        BumperContact,
        NativeBumperContact,
        NativeObstacleDistance,
        NativeSonarEncoders,
        ObstacleDistance,
        SonarEncoders,
    )

    # Straight at the wall of the office's corridor, to touch it: every stimulus changes.
    robot = SimRobot.create(seed=0, pose=(3.0, 6.0, math.pi / 2))
    pairs = {
        "sensors": NativeSonarEncoders(robot, "sensors"),
        "py_sensors": SonarEncoders(robot, "py_sensors"),
        "obstacle": NativeObstacleDistance(robot, "obstacle", sensors="sensors"),
        "py_obstacle": ObstacleDistance(robot, "py_obstacle", sensors="py_sensors"),
        "bumpers": NativeBumperContact(robot, "bumpers"),
        "py_bumpers": BumperContact(robot, "py_bumpers"),
    }
    with dsh.Runtime(clock="virtual") as rt:
        robot.attach(rt)
        for s in pairs.values():
            rt.add(s)
        for name in pairs:
            rt.start(name, **({"direction": 0.3} if "obstacle" in name else {}))
        robot.set_velocity(0.3, 0.0)
        seen_contact = False
        for _ in range(60):
            rt.run(0.1)
            probe = pairs["py_sensors"]
            for rust, key in (
                ("sensors", "sonar"),
                ("sensors", "points"),
                ("sensors", "pose"),
                ("obstacle", "distance"),
                ("obstacle", "left"),
                ("obstacle", "right"),
                ("bumpers", "contact"),
                ("bumpers", "recent"),
                ("bumpers", "segments"),
                ("bumpers", "front"),
            ):
                a, b = probe.stimulus(rust, key), probe.stimulus(f"py_{rust}", key)
                assert a is not None and b is not None, (rust, key)
                assert np.allclose(a.value, b.value), (rust, key, a.value, b.value)
            contact = probe.stimulus("bumpers", "contact")
            seen_contact |= bool(contact and contact.value)
        assert seen_contact, "the robot reached the wall"


def test_the_planner_routes_to_a_goal_in_the_start_cell_and_round_walls() -> None:
    world = SimRobot.create(seed=0).world
    planner = GridPlanner.from_world(world)
    assert planner.plan((3.0, 6.0), (3.02, 6.01)) == [(3.02, 6.01)]
    route = planner.plan((3.0, 6.0), (18.5, 6.0))
    assert route is not None and route[-1] == (18.5, 6.0)
    assert all(planner.free(x, y) for x, y in route[:-1])
    # Down the corridor the way is clear; from the corridor into the office behind its wall
    # it is not (navigate replans then rather than cut the corner).
    assert planner.clear_line((3.0, 6.0), (9.0, 6.0))
    assert not planner.clear_line((3.0, 6.0), (3.0, 9.0))
    # Starting inside a wall's band, a route leaves it first.
    hugging = (3.0, 5.2)
    assert not planner.free(*hugging)
    first = planner.plan(hugging, (9.0, 6.0))[0]  # type: ignore[index]
    assert planner.free(*first) and math.dist(first, hugging) < 0.5


def test_a_gap_narrower_than_the_clearance_is_open_to_a_squeeze() -> None:
    # A closed corridor 1.8 m wide with a box in it that leaves gaps of 0.6 and 0.7 m: wide
    # enough for the robot (0.38 m), closed by the planner's clearance (0.3 m, on 0.1 m cells);
    # a box that leaves two of 0.45 m closes the way to a squeeze too.
    corridor = [(0, 0, 10, 0), (10, 0, 10, 1.8), (10, 1.8, 0, 1.8), (0, 1.8, 0, 0)]

    def box(y0: float, y1: float) -> list[tuple[float, float, float, float]]:
        return [
            (4.75, y0, 5.25, y0),
            (5.25, y0, 5.25, y1),
            (5.25, y1, 4.75, y1),
            (4.75, y1, 4.75, y0),
        ]

    planner = GridPlanner([*corridor, *box(0.6, 1.1)])
    assert planner.plan((2.0, 0.9), (8.0, 0.9)) is None
    route = planner.plan((2.0, 0.9), (8.0, 0.9), clearance=0.25)
    assert route is not None and route[-1] == (8.0, 0.9)
    assert planner.plan((2.0, 0.9), (8.0, 0.9)) is None, "the planner's own clearance stays"
    narrow = GridPlanner([*corridor, *box(0.45, 1.35)])
    assert narrow.plan((2.0, 0.9), (8.0, 0.9), clearance=0.25) is None


def test_a_robot_beyond_the_grid_is_routed_from_its_nearest_cell() -> None:
    # The grid ends 1 m beyond the map's geometry; a detour round a box outside the building
    # can take the robot farther out.
    planner = GridPlanner([(0.0, 0.0, 4.0, 0.0)])
    route = planner.plan((2.0, 2.5), (2.0, -0.6))
    assert route is not None and route[-1] == (2.0, -0.6)
    assert route[0] == pytest.approx((2.0, 1.0)), "first to the grid's edge, above the wall"


def test_navigate_squeezes_out_where_only_a_narrow_gap_leads(shared_maps: Path) -> None:
    # columbia.map, seed 8, three boxes, run 48: the robot got past a box by a gap that the
    # planner's clearance closes, and the next box closes the corridor to the planner. With
    # no way out keeping the clearance, it ended unreachable.
    from dsh.experiments.sweep import RunSpec, run

    result = run(RunSpec(str(shared_maps / "columbia.map"), 48, seed=8, boxes=3))
    assert (result.result, result.contacts) == ("reached", 0), result


def test_marks_that_close_the_way_can_be_forgotten() -> None:
    world = SimRobot.create(seed=0).world
    planner = GridPlanner.from_world(world)
    # A wall of marks across the corridor (y 5-7 m at x = 8 m), as a passer-by leaves them.
    planner.add_obstacles((8.0, 5.0 + 0.05 * k) for k in range(41))
    assert planner.plan((3.0, 6.0), (12.0, 6.0)) is None
    assert len(planner.walls_near(8.0, 6.0, 0.5)) >= 10
    planner.forget_obstacles()
    assert planner.plan((3.0, 6.0), (12.0, 6.0)) is not None
    near = planner.walls_near(8.0, 6.0, 0.5)
    assert len(near) == 0 or np.hypot(near[:, 0] - 8.0, near[:, 1] - 6.0).min() > 0.4


def test_the_guard_stops_the_body_short_of_an_echo_on_its_arc() -> None:
    from dsh.behaviors.guard import BODY, free_arc, guarded

    wall = np.array([[0.6, y] for y in np.linspace(-0.5, 0.5, 11)])  # 0.6 m ahead
    free = free_arc(wall, 0.5, 0.0)
    assert abs(free - (0.6 - BODY[0])) <= 0.05, free
    v, _ = guarded(0.5, 0.0, wall)
    assert v < 0.5 and v == pytest.approx(math.sqrt(2 * 0.4 * (free - 0.05)))
    # Beside the robot, not on its arc: nothing to slow for; straight into it from 0.3 m: stop.
    assert guarded(0.5, 0.0, np.array([[0.0, 0.5], [1.0, 0.6]])) == (0.5, 0.0)
    assert guarded(0.5, 0.0, np.array([[0.3, 0.0]]))[0] == 0.0
    # Turning left on the spot, the front right corner would meet an echo: creep back, not
    # turning yet; the rear left one: creep forward; on the side the corner leaves: just turn.
    assert guarded(0.0, 1.0, np.array([[0.26, -0.19]])) == (-0.05, 0.0)
    assert guarded(0.0, 1.0, np.array([[-0.26, 0.19]])) == (0.05, 0.0)
    assert guarded(0.0, 1.0, np.array([[0.26, 0.19]])) == (0.0, 1.0)


def test_the_guard_checks_what_is_left_of_a_blocked_command_as_a_turn_on_the_spot() -> None:
    from dsh.behaviors.guard import CREEP, guarded

    # A wall 3 cm in front of the rectangle: driving on is blocked at once, and so is every
    # swerve. What is left of (0.3, 1.0) is a turn on the spot, which would swing the front
    # corners into the wall: the guard creeps back first, as for a turn asked on the spot. It
    # turned unchecked (columbia.map, seed 106, four boxes, run 40: followwall's turn took
    # the guard's echoes of a box 2 cm deeper into the rectangle, and the robot, wedged by the
    # box's unheard corner, touched it). Straight on, it stands.
    wall = np.array([[0.28, y] for y in np.linspace(-0.4, 0.4, 17)])
    assert guarded(0.3, 1.0, wall) == (-CREEP, 0.0)
    assert guarded(0.3, 0.0, wall) == (0.0, 0.0)


def test_the_guard_creeps_on_to_a_narrow_place_from_where_the_turn_is_clear() -> None:
    from dsh.behaviors.guard import CREEP, guarded

    # A left turn on the spot swings the front-left corner into the first echo, and from more
    # than 10.7 cm back the rear-right one into the second; the other two block creeping
    # forward and far back. The turn is clear only from a place 9.7 to 10.7 cm back: the
    # guard creeps back to it all the way (on coarser steps it lost the place after 1 cm and
    # turned into the echo, or rocked to a place the other way), and turns there.
    echoes = np.array([[0.1, 0.25], [-0.3, -0.26], [0.3, 0.0], [-0.45, 0.0]])
    for crept in (0.0, 0.012, 0.02, 0.05, 0.09):
        assert guarded(0.0, 1.2, echoes + [crept, 0.0], prefer=1.0) == (-CREEP, 0.0), crept
    assert guarded(0.0, 1.2, echoes + [0.1, 0.0]) == (0.0, 1.2)


def test_the_guard_keeps_creeping_to_its_place_when_a_nearer_one_appears_the_other_way() -> None:
    from dsh.behaviors.guard import CREEP, Guard

    # A left turn on the spot is clear from 13 cm forward or 21 cm back. With an echo ahead
    # blocking the way forward, the guard creeps back; when that echo is gone (the next
    # reading of a sonar), the place forward is nearer, but it keeps creeping back to its own
    # (AMROffice.map, seed 36, three boxes, run 20: turned round each time, it rocked there
    # until navigate gave up). A guard that was not creeping takes the nearer place.
    echoes = np.array([[0.1, 0.25], [-0.2, -0.26]])
    guard = Guard()
    assert guard(0.0, 1.2, np.vstack((echoes, [[0.3, 0.0]]))) == (-CREEP, 0.0)
    for _ in range(3):
        assert guard(0.0, 1.2, echoes) == (-CREEP, 0.0)
    assert Guard()(0.0, 1.2, echoes) == (CREEP, 0.0)
    # Once the turn is clear, it turns, and the next creep goes to the nearest place again.
    assert guard(0.0, 1.2, np.zeros((0, 2))) == (0.0, 1.2)
    assert guard(0.0, 1.2, echoes) == (CREEP, 0.0)


def test_followwall_and_advance_creep_the_way_the_body_creeps() -> None:
    from dsh.behaviors.guard import CREEP

    # A left turn on the spot is clear from 13 cm forward or 21 cm back. advance crept
    # forward (the way back blocked), then followwall back (the way forward blocked); when
    # advance has control again with neither blocked, it creeps back too: one guard for the
    # body. Each with a guard of its own, advance went on forward from where it left off,
    # followwall back, as gotopoint switched between them (AMROffice.map, seed 106, four
    # boxes, run 15: by a wall's end it rocked there until navigate gave up).
    pool = {s.name: s for s in gotopoint_schemas(SimRobot.create(seed=0))}
    advance, followwall = pool["advance"].guard, pool["followwall"].guard  # type: ignore[attr-defined]
    echoes = np.array([[0.1, 0.25], [-0.2, -0.26]])
    assert advance(0.0, 1.2, np.vstack((echoes, [[-0.45, 0.0]]))) == (CREEP, 0.0)
    assert followwall(0.0, 1.2, np.vstack((echoes, [[0.3, 0.0]]))) == (-CREEP, 0.0)
    assert advance(0.0, 1.2, echoes) == (-CREEP, 0.0)


def test_the_guard_slows_for_a_face_that_slides_in_towards_its_way() -> None:
    from dsh.behaviors.guard import WARY, continued, guarded

    # A box face 0.6 m ahead heard from 0.5 m down to 0.26 m right of the robot's axis, its
    # end (in the blind wedge of the front rays) not heard yet: what was heard is off the
    # body's way; the face continued a little further is not.
    face = np.array([[0.6, -y] for y in (0.5, 0.42, 0.34, 0.26)])
    assert guarded(0.5, 0.0, face) == (0.5, 0.0)
    v, _ = guarded(0.5, 0.0, face, expected=continued(face))
    assert WARY <= v < 0.45
    # Along a wall the robot passes, the continuation stays on the wall: no slowing.
    wall = np.array([[x, 0.3] for x in np.arange(-0.5, 1.5, 0.08)])
    assert guarded(0.5, 0.0, wall, expected=continued(wall)) == (0.5, 0.0)
    # A guess never stops the robot, however close.
    assert guarded(0.5, 0.0, face, expected=np.array([[0.3, 0.0]]))[0] == WARY
    assert len(continued(np.array([[1.0, 0.0]]))) == 0


def test_the_guard_keeps_the_body_off_a_face_that_ends_unheard_beside_it() -> None:
    from dsh.behaviors.guard import continued, free_arc, guarded

    # A box's face on the left, coming in towards the robot's way at about 30 degrees, heard
    # by the side rays from 0.41 m out to 0.29 m; its end, the box's corner, 10 cm further on
    # by the body's front corner, is not heard (no ray meets a corner passed obliquely). Its
    # continuation is there, also when all but one of its echoes lie behind the robot's
    # centre; and a turn to the left that would meet the corner does not happen, where a
    # guess only slowed the robot before, to 0.1 m/s (columbia.map, seed 26, three boxes,
    # run 5: a contact with a box's corner in a 0.7 m gap). Driving straight on, the
    # corner stays off the body's way: no slowing for it.
    along = np.array([0.85, -0.52]) / math.hypot(0.85, -0.52)
    for corner in (np.array([0.24, 0.235]), np.array([0.17, 0.235]), np.array([0.1, 0.235])):
        face = np.array([corner - along * k for k in (0.1, 0.18, 0.26, 0.34)])
        guess = continued(face)
        assert len(guess) and np.hypot(*(guess - corner).T).min() < 0.02, corner
        assert guarded(0.3, 0.0, face, expected=guess) == (0.3, 0.0)
        if corner[0] > 0.15:
            v, w = guarded(0.3, 0.6, face, expected=guess)
            assert free_arc(corner[None], v, w) > 0.1, (corner, v, w)


def test_a_face_continued_into_the_body_itself_holds_nothing() -> None:
    from dsh.behaviors.guard import continued, guarded

    # A face ahead on the right coming straight in, heard to 0.28 m right of the axis: its
    # continuation lies 4 cm inside the body, where no surface can be (the bumpers would feel
    # it). It does not hold the robot off a turn to the right (office.map, seed 112, three
    # boxes, run 9: such guesses by a box's corner held the robot there, creeping, until it
    # turned onto the corner). One in the rectangle's margin still does.
    face = np.array([[0.15, -0.38], [0.15, -0.28]])
    assert guarded(0.2, -0.5, face, expected=continued(face)) == (0.2, -0.5)
    face = np.array([[0.12, -0.40], [0.14, -0.30]])
    assert guarded(0.2, -0.5, face, expected=continued(face)) != (0.2, -0.5)


def test_a_turn_on_the_spot_counts_only_what_was_heard() -> None:
    from dsh.behaviors.guard import continued, guarded

    # Echoes of a box's two faces round its corner, on the robot's right: the lines through
    # one echo of each face are continued off the box, onto the free floor beside the body.
    # A turn on the spot to the left, clear of every echo heard, is not held off by those
    # guesses (ActivMediaLab.map, seed 116, three boxes, run 29: in a pocket by a box, such
    # guesses kept the robot from turning round until navigate gave up); driving on an arc
    # onto one still is.
    echoes = np.array([[-0.11, -0.45], [0.11, -0.27], [0.35, -0.42]])
    guess = continued(echoes)
    assert guarded(0.0, 1.2, echoes) == (0.0, 1.2)
    assert guarded(0.0, 1.2, echoes, expected=guess) == (0.0, 1.2)
    assert guarded(0.2, -0.5, echoes) == (0.2, -0.5)
    assert guarded(0.2, -0.5, echoes, expected=guess) != (0.2, -0.5)


class Heard(dsh.PerceptualSchema):
    """A scripted collector (``sensors``): echoes fixed in the odometry frame, given in the
    robot's frame, ``first`` until ``until`` s, then ``then`` (what the collector's memory
    still gives)."""

    period = 0.1

    def __init__(self, robot: SimRobot, first: np.ndarray, then: np.ndarray, until: float):
        super().__init__("sensors")
        self.robot, self.first, self.then, self.until = robot, first, then, until

    def iteration(self) -> None:
        pose = tuple(self.robot.odometry())
        points = to_robot_frame(self.first if self.now < self.until else self.then, pose)
        self.publish(points=points.tolist(), pose=list(pose))


class Blocked(dsh.PerceptualSchema):
    """A scripted obstacle schema: something 0.1 m ahead in the goal's corridor until
    ``until`` s, then clear for 2 m."""

    period = 0.1

    def __init__(self, until: float) -> None:
        super().__init__("obstacle")
        self.until = until

    def iteration(self) -> None:
        self.publish(distance=0.1 if self.now < self.until else 2.0, left=5.0, right=5.0)


def test_the_guard_holds_a_corner_by_the_body_after_the_collector_forgot_it() -> None:
    from dsh.behaviors.guard import BODY, HOLD, MARGIN

    # A box on the robot's left, its near face at 31 degrees to the heading, its corner by
    # the body's front-left corner, 2 cm out from the rectangle's side. The corner was heard
    # once, as the robot stopped for it; it stood for longer than the collector's memory
    # (1 s), the face still heard from 15 cm short of the corner back, the corner not (the
    # ray that heard it reads the face now). Then the way to a waypoint past the corner is
    # clear, and advance turns left towards it: the guard still holds the corner, and the
    # body goes round it (columbia.map, seed 147, one box, run 35: it was forgotten, and the
    # robot turned onto it).
    robot = SimRobot.create(seed=0, pose=(13.5, 6.0, 0.55))
    start = tuple(robot.odometry())
    cx, cy = from_robot_frame([[0.24, 0.24]], start)[0]
    robot.world.add_box(cx - 0.5, cy, cx, cy + 0.5)
    face = np.array([[cx - d, cy] for d in (0.15, 0.17, 0.3, 0.43)])
    waypoint = from_robot_frame([[0.59, 0.16]], start)[0]
    with dsh.Runtime(clock="virtual", seed=0) as rt:
        robot.attach(rt)
        rt.add(Heard(robot, np.vstack((face, [[cx, cy]])), face, until=0.4))
        rt.add(Blocked(until=1.2))  # stopped, for longer than the collector's memory
        for schema in gotopoint_schemas(robot):
            if schema.name not in ("sensors", "obstacle"):
                rt.add(schema)
        rec = rt.add(Recorder(robot))
        rt.start("recorder")
        rt.start("gotopoint", target=list(waypoint), settle_time=2.0)
        rt.run(4.2)
        moved = math.dist(tuple(robot.true_pose())[:2], start[:2])
        guard = rt["advance"].guard  # type: ignore[attr-defined]
    assert rec.contacts == 0
    assert moved > 0.5, moved  # on round the corner
    # The body gone from it, it is let go. Held: an echo within HOLD of the rectangle, not
    # one within the body itself (it is gone, or never was).
    assert len(guard.hold(np.zeros((0, 2)), (start[0] + 5.0, start[1], 0.0))) == 0
    near = np.array([[BODY[0] - MARGIN - 0.01, 0.0], [BODY[0] + HOLD - 0.01, 0.0]])
    assert np.allclose(guard.hold(near, (0.0, 0.0, 0.0)), near)
    assert np.allclose(guard.hold(np.zeros((0, 2)), (0.0, 0.0, 0.0)), near[1:])


def test_the_echo_memory_keeps_what_a_ray_saw_until_the_robot_drives_on() -> None:
    from dsh.behaviors.perception import EchoMemory

    mounts = np.array([[0.2, 0.0, 0.0]])
    memory = EchoMemory()
    out = memory.update(0.0, (0.0, 0.0, 0.0), np.array([0.8]), mounts, 1.0)
    assert np.allclose(out, [[1.0, 0.0]])
    # Turned by 90 degrees to the left, no echo: the remembered one is on the right, for as
    # long as the robot stands there (forgotten by motion, not by time).
    for _ in range(50):
        out = memory.update(0.0, (0.0, 0.0, math.pi / 2), np.array([5.0]), mounts, 1.0)
        assert np.allclose(out, [[0.0, -1.0]], atol=1e-9)
    # Driven half a metre on (the turn counted 0.52 m): forgotten.
    assert len(memory.update(0.0, (0.0, 0.5, math.pi / 2), np.array([5.0]), mounts, 1.0)) == 0
    # A standing robot's noisy readings of one surface do not pile up: one echo a disc.
    memory = EchoMemory()
    for k in range(100):
        r = 0.8 - 0.001 * (k % 7)
        out = memory.update(0.0, (0.0, 0.0, 0.0), np.array([r]), mounts, 1.0)
        assert np.allclose(out, [[0.2 + r, 0.0]])
    # What a new reading's ray passes through has gone.
    out = memory.update(0.0, (-0.05, 0.0, 0.0), np.array([3.0]), mounts, 1.0)
    assert np.allclose(out, [[3.2, 0.0]])


def test_over_its_target_gotopoint_is_quiet_and_its_pose_stays_fresh() -> None:
    robot = SimRobot.create(seed=0, pose=(13.5, 6.0, 0.0))
    rt, _, done = run_gotopoint(robot, (14.5, 6.0))
    with rt:
        assert done
        since = rt.trace()[-1]["seq"] + 1
        rt.run(5.0)
        changes = [e for e in rt.trace(since) if e["type"] == "state"]
        assert changes == [], "nothing wakes and sleeps at the goal"
        for child in ("stop", "followwall", "advance", "backoff", "obstacle", "bumpers"):
            assert rt.state(child) is dsh.State.SLEPT, child
        pose = rt["gotopoint"].stimulus("sensors", "pose")
        assert pose is not None and pose.age < 0.2, "the collector is still held"


def test_the_papers_thresholds_and_the_reflex_are_pinned() -> None:
    # followwall below 1.0 m, stop below 0.2 m, advance from 1.0 m on (paper, section 4.1),
    # and the backoff reflex while a touch is recent.
    robot = SimRobot.create(seed=0)
    rt, _, _ = run_gotopoint(robot, (18.5, 6.0), limit=1.0)
    with rt:
        regions = {i.name: i.region for i in rt.hierarchy()}
        # And stop alone while the robot's readings are stale (its link is down).
        stale = "sensors.link_age >= 0.5"
        assert regions["stop"] == f"obstacle.distance < 0.2 | {stale}"
        assert regions["followwall"] == f"obstacle.distance < 1.0 & ~{stale}"
        assert regions["advance"] == f"obstacle.distance >= 1.0 & ~{stale}"
        assert regions["backoff"] == f"bumpers.recent & ~{stale}"
        assert {i.name: i.default for i in rt.hierarchy()}["stop"], "stop wins on absence"


def test_patrol_moves_through_its_states_and_wakes_navigate_with_each_goal() -> None:
    from dsh.behaviors import Patrol, patrol_schemas

    robot = SimRobot.create(seed=0)
    world = robot.world
    goals = [list(world.goal(n).pose[:2]) for n in ("Kitchen", "Printer")]
    with dsh.Runtime(clock="virtual") as rt:
        robot.attach(rt)
        for s in patrol_schemas(robot, GridPlanner.from_world(world)):
            rt.add(s)
        rt.start("patrol", goals=goals)
        patrol = rt["patrol"]
        assert isinstance(patrol, Patrol)
        rt.run(600.0, until=lambda: bool(getattr(patrol.stimulus("patrol", "done"), "value", 0)))
        assert patrol.visited == ["reached", "reached"]
        woken = [e["value"] for e in rt.trace() if e["type"] == "param" and e["key"] == "goal"]
        assert woken == [pytest.approx(g) for g in goals], "one goal per state, in order"
        assert rt.state("navigate") is dsh.State.SLEPT, "released when the tour ends"


def test_followwall_turns_away_from_its_side_in_an_inside_corner() -> None:
    from dsh.behaviors.motion import followwall_command

    # A wall 0.36 m ahead, and the closest echo behind on the followed side (the corner the
    # robot turned past): steering along that echo would turn it back towards its side; it
    # turns away from the side it follows, whichever echo is closest.
    ahead = [[0.36, y] for y in np.linspace(-0.2, 0.2, 5)]
    for side, sign in (("left", 1.0), ("right", -1.0)):
        for behind in ([-0.15, sign * 0.25], [0.0, sign * 0.3], [0.1, sign * 0.32]):
            v, w, cornering = followwall_command(np.array([*ahead, behind]), left=side == "left")
            assert v < 0.05 and w * sign < 0 and cornering, (side, behind, v, w)
            # Crept back 5 cm by the guard to swing clear: where a fresh look would drive on,
            # the turn begun goes on (on the threshold, the two rocked a robot for good).
            moved = np.array([*ahead, behind]) + [0.05, 0.0]
            assert not followwall_command(moved, left=side == "left")[2]
            v, w, cornering = followwall_command(moved, left=side == "left", cornering=True)
            assert v == 0.0 and w * sign < 0 and cornering, (side, behind, v, w)


def test_followwall_follows_its_own_side_through_a_gap_wide_enough() -> None:
    from dsh.behaviors.motion import NARROW, followwall_command

    # Steering along the other side's echo by this side's rule points backwards: in a 0.65 m
    # gap with the other side nearer, the robot turned back the way it came (AMROffice.map,
    # seed 24, two boxes, run 10 of that map); in a passage under a box, by a wall's corner
    # left behind on the other side and nearer than the box's face ahead, it turned on the
    # spot (columbia.map, seed 37, four boxes, run 38). It drives on, either side.
    tight = [[0.2, -0.32], [0.28, -0.27], [0.29, -0.26], [-0.33, 0.12], [-0.36, 0.08]]
    xs = np.linspace(-0.5, 0.8, 14)
    gap = [[x, -0.35] for x in xs] + [[x, 0.3] for x in xs]
    assert 0.35 + 0.3 > NARROW
    for scene in (tight, gap):
        for side, flip in (("right", 1.0), ("left", -1.0)):
            v, w, _ = followwall_command(np.array(scene) * [1.0, flip], left=side == "left")
            assert v > 0.1, (scene, side, v, w)


def test_followwall_goes_on_through_a_narrow_gap_it_is_already_inside() -> None:
    from dsh.behaviors.motion import NARROW, followwall_command

    # Between a box and a pillar 0.59 m apart, the other side 4 mm nearer: steered by that
    # side's echo, followwall asked a turn back that the guard could not allow, crept, and
    # the nearest echo flipped sides, for good (columbia.map, seed 757575, run 13).
    xs = np.linspace(-0.25, 0.25, 6)
    own, other = [[x, 0.297] for x in xs], [[x, -0.293] for x in xs]
    assert 0.297 + 0.293 < NARROW
    for side, flip in (("left", 1.0), ("right", -1.0)):
        v, w, _ = followwall_command(np.array(own + other) * [1.0, flip], left=side == "left")
        assert v > 0.1 and abs(w) < 0.3, (side, v, w)
    # Not yet inside (the gap ahead): it still steers by the nearest echo, not straight in.
    ahead = np.array(own + other) + [0.6, 0.0]
    v, w, _ = followwall_command(ahead, left=True)
    assert abs(w) >= 0.5, (v, w)


def test_the_planner_knows_where_a_way_leads_from() -> None:
    # Two rooms joined by a door 1 m wide at y 1-2 m; a box closes it.
    walls = [(0, 0, 10, 0), (10, 0, 10, 3), (10, 3, 0, 3), (0, 3, 0, 0), (5, 0, 5, 1), (5, 2, 5, 3)]
    planner = GridPlanner(walls)
    here = [(2.0, 1.5), (4.9, 0.5), (7.0, 1.5)]
    assert planner.leading_to((8.0, 1.5), here) == [True, False, True], "a wall's band is not free"
    planner.add_obstacles([(5.0, 1.0 + 0.05 * k) for k in range(21)])
    assert planner.leading_to((8.0, 1.5), here) == [False, False, True]
    assert planner.leading_to((30.0, 1.5), here) == [False, False, False], "off the grid"


def test_the_way_back_leaves_out_the_loops_of_the_trail() -> None:
    from dsh.behaviors.navigate import _way_back

    # Out along x to (2, 0), up, and back west above the way out: back from there, the way
    # rejoins the way out beside it and leaves out the loop.
    out = [(0.25 * k, 0.0) for k in range(9)]
    back = _way_back([*out, (2.0, 0.3), (1.7, 0.3)])
    assert back == out[-2::-1]


def test_the_planner_tells_new_obstacles_from_known_walls() -> None:
    planner = GridPlanner.from_world(dsh.sim.World())
    wall = planner.walls_near(8.0, 7.0, 0.5)[0]  # a point of a known wall
    echoes = np.array([wall + (0.05, 0.0), (8.0, 6.0), wall + (0.0, 0.3)])
    new = planner.unknown(echoes)
    assert new.tolist() == echoes[1:].tolist(), "the wall's echo is explained by the map"
    planner.add_obstacles(new)
    assert len(planner.unknown(echoes)) == 0, "and what was added is known from then on"


def test_a_waypoint_within_reach_is_passed_only_when_the_way_on_is_open() -> None:
    # columbia.map, --boxes 4 --seed 113, run 27 of that map (and --boxes 3 --seed 139, run 28):
    # in a slot under a box, the bend of the route 0.24 m behind the robot was passed as
    # reached and gotopoint steered for the next waypoint, past the box's corner: stop won,
    # the robot rocked there and navigate gave up. Held up, navigate now holds such a bend.
    from dsh.behaviors.navigate import NEAR, next_waypoint

    room = [(0, 0, 6, 0), (6, 0, 6, 4), (6, 4, 0, 4), (0, 4, 0, 0)]
    box = [(2.5, 1.0, 3.5, 1.0), (3.5, 1.0, 3.5, 2.0), (3.5, 2.0, 2.5, 2.0), (2.5, 2.0, 2.5, 1.0)]
    planner = GridPlanner([*room, *box])
    route = [(4.0, 0.6), (4.0, 2.5), (5.0, 3.0)]  # round the box's lower right corner
    # Under the box, 0.25 m short of the bend: the way to (4.0, 2.5) crosses the corner.
    assert next_waypoint(planner, route, 0, (3.75, 0.6), 0.4) == (0, True)
    assert next_waypoint(planner, route, 0, (4.0 - NEAR / 2, 0.6), 0.4) == (1, False)
    # Past the corner, within reach of the bend, the way on is open: passed as before.
    assert next_waypoint(planner, route, 0, (4.2, 0.9), 0.4) == (1, False)
    assert next_waypoint(planner, route, 0, (1.0, 0.6), 0.4) == (0, False), "out of reach"
    # Moving (not careful), a bend within reach is passed as before.
    assert next_waypoint(planner, route, 0, (3.75, 0.6), 0.4, careful=False) == (1, False)
