"""Obstacles the planner's map does not know: boxes dropped onto a planned route (as a crate
left in a corridor), each leaving a way round it, for the demo and for sweeps.
"""

from __future__ import annotations

import copy
import math
import random

from dsh import sim
from dsh.behaviors import GridPlanner

#: The side of a box dropped onto a route (m).
BOX = 0.5
#: A box leaves a way round it at least twice the planner's clearance plus this on each side
#: (0.9 m with the default 0.3 m clearance): room for the robot to pass while keeping its
#: distance from both sides, not a gap it could only squeeze through.
PASSAGE_MARGIN = 0.15


def route_length(start: tuple[float, float], route: list[tuple[float, float]]) -> float:
    points = [start, *route]
    return sum(math.dist(a, b) for a, b in zip(points, points[1:], strict=False))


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
    points = [start, *route]
    legs = list(zip(points, points[1:], strict=False))
    total = route_length(start, route)
    knows = copy.deepcopy(planner)
    placed: list[tuple[float, float]] = []
    for _ in range(50 * max(1, count)):
        if len(placed) == count or total < 2 * 1.5:
            break
        s = rng.uniform(1.5, total - 1.5)
        for a, b in legs:
            length = math.dist(a, b)
            if s <= length:
                f = s / length if length > 0 else 0.0
                centre = (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]))
                break
            s -= length
        else:
            continue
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
