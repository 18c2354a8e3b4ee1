"""The main job: a robot at home in the built-in office drives to a goal with ``navigate``.

``navigate`` plans a route on the map and hands waypoints to the paper's ``gotopoint``, whose
level (stop, followwall, advance, backoff) makes the local detours. In the built-in office a
crate stands on the route that the planner's map does not know and a second robot crosses it,
so the run shows the paper's mechanism: advance, followwall round the crate, advance again,
stop when the passer-by is suddenly close, arbitrations. The run
prints its progress (the ACTIVE branch and each switch of control) and ends with a summary;
``run_demo`` returns it for tests and other front ends (the viewer).
"""

from __future__ import annotations

import collections
import dataclasses
import math
import sys
from collections.abc import Callable
from random import Random
from typing import TextIO

import dsh
from dsh.behaviors import GridPlanner, Navigate, navigate_schemas
from dsh.behaviors.gotopoint import LEVEL
from dsh.errors import InvalidArgumentError
from dsh.experiments.obstacles import Crosser, drop_boxes, place_crosser
from dsh.experiments.odometer import Odometer
from dsh.robot import SimRobot

DEFAULT_GOAL = "Lab bench"


@dataclasses.dataclass
class DemoResult:
    result: str
    """"reached", "unreachable" or "timeout"."""
    goal: tuple[float, float]
    simulated: float
    path_length: float
    collisions: int
    arbitrations: dict[str, int]
    errors: int
    switches: dict[str, int] = dataclasses.field(default_factory=dict)
    """Times each motor schema took control."""
    replans: int = 0
    """Times navigate planned again on the way."""
    error: float = math.nan
    """The distance (m) from the robot's true pose to the goal at the end."""
    error_odometry: float = math.nan
    """The same by its odometry: what it believes without localization (with it, navigate
    steers by the map-frame estimate, and the two may differ by the drift)."""

    @property
    def reached(self) -> bool:
        return self.result == "reached"

    def summary(self) -> str:
        per_level = ", ".join(f"{k}: {v}" for k, v in sorted(self.arbitrations.items())) or "none"
        return "\n".join(
            [
                f"result: {self.result} (goal at {self.goal[0]:.2f}, {self.goal[1]:.2f})",
                f"simulated time: {self.simulated:.1f} s",
                f"error to the goal: {self.error:.2f} m true, "
                f"{self.error_odometry:.2f} m by odometry",
                f"path length: {self.path_length:.2f} m",
                f"collisions: {self.collisions}",
                f"arbitrations per level: {per_level}",
                f"replans: {self.replans}",
                "control switches: "
                + (", ".join(f"{k}: {v}" for k, v in sorted(self.switches.items())) or "none"),
                f"callback errors: {self.errors}",
            ]
        )


def parse_goal(world: object, goal: str) -> tuple[float, float]:
    """A goal by its ``Cairn:`` name, or as ``X,Y`` in metres."""
    if "," in goal:
        try:
            x, y = (float(v) for v in goal.split(","))
        except ValueError:
            raise InvalidArgumentError(f"goal {goal!r}: expected a name or X,Y in metres") from None
        return (x, y)
    pose = world.goal(goal).pose  # type: ignore[attr-defined]
    return (pose.x, pose.y)


def active_branch(rt: dsh.Runtime) -> str:
    return " > ".join(
        i.name for i in rt.hierarchy() if i.kind == "motor" and i.state is dsh.State.ACTIVE
    )


def run_demo(
    *,
    map: str | None = None,
    goal: str = DEFAULT_GOAL,
    clock: str = "virtual",
    seed: int = 0,
    limit: float = 300.0,
    progress_every: float = 2.0,
    out: TextIO | None | bool = True,
    trace: str | None = None,
    record: str | None = None,
    record_profile: str = "json",
    on_start: Callable[[dsh.Runtime, SimRobot], None] | None = None,
    pace: Callable[[], bool] | None = None,
    again: Callable[[DemoResult], bool] | None = None,
    unmapped: int | None = None,
    passerby: bool | None = None,
    localize: str | None = None,
    odometry: str = "each_update",
    sonar: bool = True,
) -> DemoResult:
    """Run the demo, printing progress to ``out`` (True: standard output; None: nowhere).

    ``record`` is an MCAP file to record the run into (``Runtime.record``, in
    ``record_profile``: "json" or "ros2"). ``odometry`` is
    the simulator's odometry error (a preset such as ``"worn_pioneer"`` drifts as a worn robot
    does); ``localize`` ("laser" or "sonar") steers by Monte Carlo localization;
    ``sonar=False`` drives a robot with its laser and no sonar ring.
    ``on_start`` is called with the runtime and robot before the clock runs (the viewer
    attaches there). ``pace`` is passed to ``Runtime.run`` as ``until`` (the viewer's pacing).
    When a goal ends, ``again(result)`` may wait for a new goal (set on navigate meanwhile)
    and return True to drive there, with ``limit`` seconds more; the last result is returned.
    ``unmapped``: crates dropped on the route that the planner does not know (1 in the
    built-in office, none on a map file, by default). ``passerby``: a second robot crosses the
    route in front of this one (by default in the built-in office).
    """
    if out is True:
        out = sys.stdout
    elif out is False:
        out = None
    robot = SimRobot.create(map, seed=seed, odometry_error=odometry, sonar=sonar)
    target = parse_goal(robot.world, goal)
    planner = GridPlanner.from_world(robot.world)
    count = (1 if map is None else 0) if unmapped is None else unmapped
    if passerby is None:
        passerby = map is None
    start = robot.true_pose()
    # The planner knows neither the crates nor the passer-by: one route serves to place both.
    route = planner.plan((start.x, start.y), target) if count or passerby else None
    if route and count:
        drop_boxes(robot.world, planner, (start.x, start.y), target, route, count, Random(seed))
    crosser = None
    if route and passerby:
        placed = place_crosser(robot.world, planner, (start.x, start.y), route)
        if placed is not None:
            crosser = Crosser(placed[0], robot.body, placed[1], placed[2])
    with dsh.Runtime(clock=clock, seed=seed) as rt:  # type: ignore[arg-type]
        if trace:
            rt.trace_to(trace)
        if record:
            rt.record(record, robot, profile=record_profile)
        robot.attach(rt)
        for schema in navigate_schemas(robot, planner, localize=localize):
            rt.add(schema)
        odometer = rt.add(Odometer(robot))
        if crosser is not None:
            rt.start(rt.add(crosser).name)
        navigate = rt["navigate"]
        assert isinstance(navigate, Navigate)
        rt.start("odometer")
        rt.start("navigate", goal=list(target))
        if on_start is not None:
            on_start(rt, robot)
        deadline = limit
        seen = 0
        # Read from the trace once, as the run goes: switches of control in gotopoint's
        # level, and arbitrations per level.
        switches: collections.Counter[str] = collections.Counter()
        arbitrations: collections.Counter[str] = collections.Counter()
        while True:
            while rt.now < deadline and navigate.result == "running":
                rt.run(min(progress_every, deadline - rt.now), until=pace)
                events = rt.trace(seen)
                seen = events[-1]["seq"] + 1 if events else seen
                for e in events:
                    if e["type"] == "arbitration":
                        arbitrations[e["level"]] += 1
                    elif e["type"] == "state" and e["to"] == "ACTIVE" and e["schema"] in LEVEL:
                        switches[e["schema"]] += 1
                        if out is not None:
                            print(f"t={e['t']:6.1f} s  control: {e['schema']}", file=out)
                if out is not None:
                    true, by_odometry = _errors(robot, _goal_of(navigate, target))
                    print(
                        f"t={rt.now:6.1f} s  to goal {true:5.2f} m (odometry {by_odometry:5.2f} m)"
                        f"  active: {active_branch(rt)}",
                        file=out,
                        flush=True,
                    )
            result = navigate.result
            final, final_odometry = _errors(robot, _goal_of(navigate, target))
            summary = DemoResult(
                result="timeout" if result == "running" else result,
                goal=_goal_of(navigate, target),
                simulated=rt.now,
                path_length=odometer.length,
                collisions=odometer.contacts,
                arbitrations=dict(arbitrations),
                errors=len(rt.errors),
                switches=dict(switches),
                replans=navigate.replans,
                error=final,
                error_odometry=final_odometry,
            )
            if again is None or not again(summary):
                return summary
            # navigate notices its new goal on its next iteration: until then it still
            # reports how the last one ended.
            navigate.result = "running"
            deadline = rt.now + limit


def _errors(robot: SimRobot, goal: tuple[float, float]) -> tuple[float, float]:
    """The distance to ``goal`` from the robot's true pose, and by its odometry."""
    true, odometry = robot.true_pose(), robot.odometry()
    return (
        math.hypot(goal[0] - true.x, goal[1] - true.y),
        math.hypot(goal[0] - odometry.x, goal[1] - odometry.y),
    )


def _goal_of(navigate: dsh.Schema, default: tuple[float, float]) -> tuple[float, float]:
    """navigate's current goal (the viewer may have changed it)."""
    goal = navigate.params.get("goal")
    return (float(goal[0]), float(goal[1])) if goal else default
