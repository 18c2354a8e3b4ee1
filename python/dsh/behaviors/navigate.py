"""``navigate``: a deliberative level above gotopoint.

It plans a route on the map and keeps it as an internalized plan: every iteration it yields
the next waypoint to gotopoint (the paper asks deliberative schemas for an action proposal
each iteration). It plans again, having put the obstacles in view (and the point of a touch)
on the plan's grid: when gotopoint reports ``stuck`` or escalates its level's conflict, once
the robot has backed off after a touch, and when a detour took it more than ``off_route``
from the route or where a wall stands in the way to its waypoint (the rest of the old route
may lie behind a wall from there). When what it marked closes the way, it forgets the marks
once (what moved may be gone). When no way keeps the planner's clearance, it takes one that
keeps the body clear (``squeeze``): boxes the map does not know can leave gaps that the
clearance closes but the robot fits through, and the robot may be where only such gaps lead
(it came in by one, or they are all that is left); failing that, it goes back the way it came
(its trail) to the last place from where a route keeps the clearance. After ``max_replans``
replans for being stuck or touching something (leaving the route is upkeep, not a failure) it
gives up: the goal is ``unreachable``.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from dsh import sim
from dsh.behaviors.gotopoint import gotopoint_schemas
from dsh.behaviors.localize import LOCALIZE, Localize, localized, map_pose
from dsh.behaviors.planner import GridPlanner
from dsh.behaviors.walls import KnownWalls
from dsh.conflict import Conflict
from dsh.errors import InvalidArgumentError, UnknownGoalError, did_you_mean
from dsh.robot import Robot, from_robot_frame
from dsh.schema import MotorSchema, Param, Schema

#: navigate keeps the robot's positions this far apart (m): the way back out of a pocket.
TRAIL_STEP = 0.25
#: A waypoint within reach is passed only if the way on from here is open, or within this (m).
NEAR = 0.12
#: Seconds without 0.2 m of progress after which navigate holds bends within reach.
STILL = 3.0


class Navigate(MotorSchema):
    """Parameters: ``goal`` ([x, y], map frame), ``waypoint_tolerance`` (0.4 m),
    ``tolerance`` (0.15 m at the goal), ``max_replans`` (8), ``off_route`` (1.0 m),
    ``squeeze`` (0.25 m: the clearance, measured exactly, of a way taken when none keeps the
    planner's; the motion guard keeps echoes 0.22 m from the centre sideways).

    Publishes ``result`` ("running", "reached" or "unreachable"), ``waypoint``,
    ``waypoints_left`` and ``replans``.
    """

    period = 0.2

    publishes = ("result", "waypoint", "waypoints_left", "replans")
    parameters = {
        "goal": Param(
            None,
            "where to go: [x, y] in the map frame, or a goal's name on the map",
            "",
            (list, tuple, str),
        ),
        "waypoint_tolerance": Param(0.4, "how near a waypoint counts as passing it", "m", (float,)),
        "tolerance": Param(0.15, "how near the goal counts as reaching it", "m", (float,)),
        "max_replans": Param(8, "replans for being stuck or a touch before giving up", "", (int,)),
        "off_route": Param(1.0, "a detour this far off the route plans again", "m", (float,)),
        "squeeze": Param(
            0.25, "clearance of a way taken when none keeps the planner's", "m", (float,)
        ),
        "stuck_time": Param(
            15.0, "seconds without progress before gotopoint is stuck", "s", (float,)
        ),
    }

    def __init__(self, robot: Robot, planner: GridPlanner, name: str = "navigate") -> None:
        super().__init__(name)
        self.robot = robot
        self.planner = planner
        self.route: list[tuple[float, float]] | None = None
        self._goal: tuple[float, float] | None = None
        self._index = 0
        self._replan = False
        self._replanned_at = -math.inf
        self._touched: tuple[float, float] | None = None
        self._planned_from = (0.0, 0.0)
        self._failure = False  # a replan asked for because gotopoint failed (not upkeep)
        self._failed_replans = 0  # replans for being stuck or after a touch
        self._forgot = False  # the marks were forgotten once for this goal
        self._trail: list[tuple[float, float]] = []  # where the robot went for this goal
        self._moved_from, self._moved_at = (math.inf, math.inf), 0.0  # the last 0.2 m on
        self.replans = 0
        self.result = "running"

    def check_params(self, params: dict[str, Any]) -> dict[str, Any]:
        """A goal by its name on the planner's map becomes its ``[x, y]``; a name the map does
        not have, or a goal that is not two numbers, is refused here, where it is given."""
        params = super().check_params(params)
        goal = params.get("goal")
        if isinstance(goal, str):
            known = self.planner.goals
            if goal not in known:
                names = ", ".join(repr(n) for n in known) or "none"
                raise UnknownGoalError(
                    f"navigate: no goal named {goal!r} on the map{did_you_mean(goal, known)}"
                    f" (its goals: {names})"
                )
            params = {**params, "goal": list(known[goal])}
        elif goal is not None:
            try:
                x, y = (float(v) for v in goal)
            except (TypeError, ValueError):
                raise InvalidArgumentError(
                    f"navigate: a goal is [x, y] in metres or a goal's name, not {goal!r}"
                ) from None
            if not (math.isfinite(x) and math.isfinite(y)):
                raise InvalidArgumentError(f"navigate: goal {goal!r} is not a point")
        return params

    def iteration(self) -> None:
        p = self.params
        if "goal" not in p:
            return
        goal = (float(p["goal"][0]), float(p["goal"][1]))
        self.wake("sensors")
        if localized(self):
            self.wake(LOCALIZE)
        pose = map_pose(self)  # the goal, the route and the marks are in the map frame
        if pose is None:
            return
        here = (pose[0], pose[1])
        if goal != self._goal:
            self._goal, self.route, self.replans, self.result = goal, None, 0, "running"
            self._failed_replans, self._forgot, self._trail = 0, False, []
        if self.result != "running":
            return
        if not self._trail or _dist(here, self._trail[-1]) > TRAIL_STEP:
            self._trail.append(here)
        self._watch_gotopoint(pose, float(p.get("stuck_time", 15.0)))
        if self._replan:
            self._replan = False
            self._replanned_at = self.now
            self._note_obstacles(pose)
            self.route = None
            self.replans += 1
            self._failed_replans += 1 if self._failure else 0
            self._failure = False
        if self.route is None:
            if self._failed_replans > int(p.get("max_replans", 8)):
                return self._finish("unreachable")
            self.route = self._plan(here, goal)
            self._index, self._planned_from = 0, here
            if self.route is None:
                return self._finish("unreachable")
        # Yield the next waypoint: skip those already reached.
        reach = float(p.get("waypoint_tolerance", 0.4))
        # Held up (not 0.2 m on in STILL s), a bend within reach is passed only if
        # the way on from here is open (next_waypoint); moving, as before.
        if _dist(here, self._moved_from) > 0.2:
            self._moved_from, self._moved_at = here, self.now
        careful = self.now - self._moved_at > STILL
        self._index, near = next_waypoint(
            self.planner, self.route, self._index, here, reach, careful
        )
        final = self._index == len(self.route) - 1
        waypoint = self.route[self._index]
        leg_start = self.route[self._index - 1] if self._index else self._planned_from
        off = _off_segment(here, leg_start, waypoint)
        astray = off > float(p.get("off_route", 1.0)) or not self.planner.clear_line(here, waypoint)
        moved = _dist(here, self._planned_from) > 0.5
        if astray and moved and self.now - self._replanned_at > 5.0:
            # From the next iteration: plan from where a detour led (off the route, or where a
            # wall stands between the robot and its waypoint). Route upkeep, not a failure: it
            # does not count towards max_replans (being stuck does). Not from where it planned
            # last: the same route again would only restart gotopoint's watch for being stuck.
            self._replan = True
        tolerance = float(p.get("tolerance", 0.15)) if final else NEAR if near else reach
        done = self.stimulus("gotopoint", "done")
        if final and _dist(here, goal) < tolerance + 0.05 and done is not None and done.value:
            return self._finish("reached")
        if "walls" in self.runtime:
            self.wake("walls")  # the map's walls near the robot, for the motion guard
        # `plan`: after a replan gotopoint watches for being stuck afresh, even towards the same
        # waypoint (a replan from where it stood stuck found the same route, and every
        # escalation of the next turns counted as one more failed replan).
        self.wake("gotopoint", target=list(waypoint), tolerance=tolerance, plan=self.replans)
        self.publish(
            result="running",
            waypoint=list(waypoint),
            waypoints_left=len(self.route) - self._index,
            replans=self.replans,
            route=self.route,  # for observers: the viewer, a recording
        )

    def _plan(
        self, here: tuple[float, float], goal: tuple[float, float]
    ) -> list[tuple[float, float]] | None:
        """A route keeping the planner's clearance; failing that, one after forgetting the
        marks, one that keeps the body clear, or the way back to where one leads on."""
        route = self.planner.plan(here, goal)
        if route is None and self.replans and not self._forgot:
            # What it marked closes the way; marks of things that move may be stale. Once
            # per goal: a way that is really closed stays closed.
            self._forgot = True
            self.planner.forget_obstacles()
            route = self.planner.plan(here, goal)
        if route is None:
            # No way keeps the planner's clearance: before giving up, one that keeps the body
            # clear (the robot may have got here by such a gap, round a box).
            route = self.planner.plan(here, goal, float(self.params.get("squeeze", 0.25)))
        if route is None:
            # Even that closes on the grid the gap the robot came in by (its cells may all be
            # too near one side), but the robot fitted through it: back the way it came, to
            # the last place it passed from where a route keeps the clearance, then on.
            leads = self.planner.leading_to(goal, self._trail)
            for i in range(len(self._trail) - 1, -1, -1):
                if leads[i]:
                    on = self.planner.plan(self._trail[i], goal)
                    if on is not None:
                        return [*_way_back(self._trail[i:]), *on]
        return route

    def _watch_gotopoint(self, pose: tuple[float, float, float], stuck_time: float) -> None:
        """Asks for a replan when gotopoint is stuck (at most once per ``stuck_time``), and once
        the robot has backed off after a touch (remembering where the touch was)."""
        stuck = self.stimulus("gotopoint", "stuck")
        if stuck is not None and stuck.value and self.now - self._replanned_at > stuck_time:
            self._replan = self._failure = True
        if "bumpers" not in self.runtime:
            return
        self.wake("bumpers")
        recent = self.stimulus("bumpers", "recent")
        if recent is not None and recent.value and recent.age < 0.5:
            if self._touched is None:
                front = self.stimulus("bumpers", "front")
                ahead = 0.35 if front is None or front.value else -0.35
                x, y, theta = pose
                self._touched = (x + ahead * math.cos(theta), y + ahead * math.sin(theta))
        elif self._touched is not None:
            # The reflex is over: plan round what was touched.
            self.planner.add_obstacles([self._touched])
            self._touched = None
            self._replan = self._failure = True

    def _finish(self, result: str) -> None:
        self.result = result
        self.release_all()
        self.robot.stop()
        self.publish(result=result, replans=self.replans)

    def _note_obstacles(self, pose: tuple[float, float, float]) -> None:
        """Put what the robot senses now (the collector's ``recent_points``), and the map does
        not explain, on the plan's map, so the new route avoids it. (Echoes of known walls,
        smeared by the sonar and odometry, would grow the walls and close passages that are
        open; and so would the echoes the collector remembers, heard from many poses.)"""
        got = self.stimulus("sensors", "recent_points") or self.stimulus("sensors", "points")
        if got is None:
            return
        points = np.asarray(got.value, dtype=np.float64).reshape(-1, 2)
        near = points[np.hypot(points[:, 0], points[:, 1]) < 2.0]
        x, y, theta = pose
        self.planner.add_obstacles(self.planner.unknown(from_robot_frame(near, (x, y, theta))))

    def arbitrate(self, conflict: Conflict) -> str | None:
        if conflict.escalated_from == "gotopoint":
            # gotopoint's level is stuck: stop there, and plan again around what is in view.
            self._replan = self._failure = True
            return "stop"
        return None


def navigate_schemas(
    robot: Robot,
    planner: GridPlanner,
    *,
    native: bool | None = None,
    localize: str | None = None,
    map: str | os.PathLike[str] | sim.World | None = None,
) -> list[Schema]:
    """The pool of the three-level navigate hierarchy, in the order to add them (``native``
    as for ``gotopoint_schemas``); ``localize`` ("laser" or "sonar") adds a ``Localize`` of
    that model against ``map`` (which a network robot needs), so that the hierarchy steers by
    the localized pose."""
    walls = KnownWalls(planner, native=native is not False)
    pool = [*gotopoint_schemas(robot, native=native), walls, Navigate(robot, planner)]
    if localize is not None:
        pool.insert(0, Localize(robot, model=localize, map=map))
    return pool


def next_waypoint(
    planner: GridPlanner,
    route: list[tuple[float, float]],
    index: int,
    here: tuple[float, float],
    reach: float,
    careful: bool = True,
) -> tuple[int, bool]:
    """The waypoint to steer for, from ``index`` on: those within ``reach`` are passed, but
    when ``careful`` (navigate is held up) not one from where the way on to the next is not
    open (then it must be reached, to ``NEAR``: True). The route bends there round
    something, and steering for the next from here takes the body into it (a robot in a slot
    beside a box, the bend 0.24 m behind it, steered for past the box's corner and stood
    there). Moving, the corner is cut as before: the detour round it is gotopoint's."""
    while index < len(route) - 1 and _dist(here, route[index]) < reach:
        if (
            careful
            and _dist(here, route[index]) > NEAR
            and not planner.clear_line(here, route[index + 1])
        ):
            return index, True
        index += 1
    return index, False


def _way_back(trail: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """From the end of ``trail`` back to its start without its loops: from each point on to
    the oldest one of the trail beside it (closer than a robot's width: no wall between)."""
    k, back = len(trail) - 1, []
    while k > 0:
        k = next((j for j in range(k) if _dist(trail[j], trail[k]) <= 1.4 * TRAIL_STEP), k - 1)
        back.append(trail[k])
    return back


def _off_segment(p: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    """Distance from ``p`` to the segment from ``a`` to ``b``."""
    ab = (b[0] - a[0], b[1] - a[1])
    length2 = ab[0] ** 2 + ab[1] ** 2
    t = 0.0 if length2 == 0 else ((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / length2
    t = max(0.0, min(1.0, t))
    return _dist(p, (a[0] + t * ab[0], a[1] + t * ab[1]))


def _dist(a: tuple[float, float], b: tuple[float, float]) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])
