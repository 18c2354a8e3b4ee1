"""Obstacles the planner's map does not know: boxes dropped onto a planned route (as a crate
left in a corridor), each leaving a way round it, for the demo and for sweeps; and a passer-by
that crosses the route in front of the robot (the demo's sudden obstacle).
"""

from __future__ import annotations

import copy
import math
import random

from dsh import sim
from dsh.behaviors import GridPlanner
from dsh.robot import wrap
from dsh.schema import PerceptualSchema

#: The side of a box dropped onto a route (m).
BOX = 0.5
#: A box leaves a way round it at least twice the planner's clearance plus this on each side
#: (0.9 m with the default 0.3 m clearance): room for the robot to pass while keeping its
#: distance from both sides, not a gap it could only squeeze through.
PASSAGE_MARGIN = 0.15


def route_length(start: tuple[float, float], route: list[tuple[float, float]]) -> float:
    points = [start, *route]
    return sum(math.dist(a, b) for a, b in zip(points, points[1:], strict=False))


def point_along(
    start: tuple[float, float], route: list[tuple[float, float]], s: float
) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]] | None:
    """The point ``s`` m along the route from ``start``, with the ends of its leg; None past
    the route's end."""
    points = [start, *route]
    for a, b in zip(points, points[1:], strict=False):
        length = math.dist(a, b)
        if s <= length:
            f = s / length if length > 0 else 0.0
            return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])), a, b
        s -= length
    return None


def _box_points(cx: float, cy: float, side: float) -> list[tuple[float, float]]:
    """Points along the outline of a box of ``side`` m centred at (cx, cy)."""
    h, n = side / 2, 8
    edge = [(-h + side * i / n) for i in range(n + 1)]
    return [(cx + u, cy + v) for u in edge for v in (-h, h)] + [
        (cx + u, cy + v) for u in (-h, h) for v in edge
    ]


def drop_boxes(
    world: sim.World,
    planner: GridPlanner,
    start: tuple[float, float],
    goal: tuple[float, float],
    route: list[tuple[float, float]],
    count: int,
    rng: random.Random,
) -> list[tuple[float, float]]:
    """Drops ``count`` boxes onto the route, away from the start and goal, each leaving a way
    round it (a plan that knows the boxes, grown by ``PASSAGE_MARGIN``, still reaches the goal).
    Returns their centres."""
    total = route_length(start, route)
    knows = copy.deepcopy(planner)
    placed: list[tuple[float, float]] = []
    for _ in range(50 * max(1, count)):
        if len(placed) == count or total < 2 * 1.5:
            break
        along = point_along(start, route, rng.uniform(1.5, total - 1.5))
        if along is None:
            continue
        centre = along[0]
        if math.dist(centre, start) < 1.2 or math.dist(centre, goal) < 1.2:
            continue
        if any(math.dist(centre, c) < 1.5 for c in placed):
            continue
        trial = copy.deepcopy(knows)
        trial.add_obstacles(_box_points(*centre, BOX + 2 * PASSAGE_MARGIN))
        if trial.plan(start, goal) is None:
            continue  # it would close the way: no run could reach the goal
        knows = trial
        h = BOX / 2
        world.add_box(centre[0] - h, centre[1] - h, centre[0] + h, centre[1] + h)
        placed.append(centre)
    return placed


class Crosser(PerceptualSchema):
    """A passer-by: a second robot that waits beside the route and crosses it in front of the
    ``watched`` robot once that one comes within ``trigger`` m of the crossing, as a person
    stepping out of a door does; it waits while something is close in front of it, and parks
    on the other side. Scenery for the demo, not part of the hierarchy."""

    period = 0.1

    def __init__(
        self,
        robot: sim.Body,
        watched: sim.Body,
        crossing: tuple[float, float],
        to: tuple[float, float],
        trigger: float = 2.0,
        speed: float = 0.5,
    ) -> None:
        super().__init__("crosser")
        self.robot, self.watched = robot, watched
        self.crossing, self.to, self.trigger, self.speed = crossing, to, trigger, speed
        self.crossed = False
        self._going = False

    def iteration(self) -> None:
        x, y, theta = self.robot.pose
        w = self.watched.pose
        if not self._going:
            self._going = math.dist((w[0], w[1]), self.crossing) < self.trigger
            return
        if self.crossed or math.dist((x, y), self.to) < 0.1:
            self.crossed = True
            self.robot.set_velocity(0.0, 0.0)
            return
        front = self.robot.sonar()[3:5].min()
        v = self.speed if front > 0.3 else 0.0
        heading = math.atan2(self.to[1] - y, self.to[0] - x)
        error = wrap(heading - theta)
        self.robot.set_velocity(v * max(0.0, math.cos(error)), 1.5 * error)


def place_crosser(
    world: sim.World,
    planner: GridPlanner,
    start: tuple[float, float],
    route: list[tuple[float, float]],
    at: float = 0.3,
    offset: float = 0.7,
) -> tuple[sim.Body, tuple[float, float], tuple[float, float]] | None:
    """A robot parked ``offset`` m beside the route, about ``at`` of its length from the
    start, facing across it; with the crossing point and where it parks on the other side.
    None when no place near there has room across the route."""
    total = route_length(start, route)
    for f in (at, at + 0.1, at - 0.1, at + 0.2, at + 0.3):
        along = point_along(start, route, f * total)
        if along is None:
            continue
        c, a, b = along
        length = math.dist(a, b)
        if length == 0:
            continue
        nx, ny = -(b[1] - a[1]) / length, (b[0] - a[0]) / length
        one = (c[0] + offset * nx, c[1] + offset * ny)
        other = (c[0] - offset * nx, c[1] - offset * ny)
        across = [
            (one[0] + (other[0] - one[0]) * k / 20, one[1] + (other[1] - one[1]) * k / 20)
            for k in range(21)
        ]
        if all(planner.free(*p) for p in across):
            facing = math.atan2(other[1] - one[1], other[0] - one[0])
            return world.add_robot("p2dx", (one[0], one[1], facing)), c, other
    return None
