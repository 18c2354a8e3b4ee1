"""Navigation sweeps: many seeded runs of ``navigate`` over ``gotopoint``, headless under the
virtual clock, judged by the simulator's TRUE pose.

Each run draws a start and a goal on a map (free, inside the building, a route of at least
3 m between them), optionally drops boxes of 0.5 m onto the planned route that the planner's
map does not know, runs the hierarchy until navigate ends or a time limit, and records the
result, the error to the goal by the true pose, contacts (bumper or stall episodes), the
simulated time, replans and arbitrations. ``dsh sweep`` is the command line over it.
"""

from __future__ import annotations

import dataclasses
import math
import random
from pathlib import Path

import numpy as np

import dsh
from dsh import sim
from dsh.behaviors import GridPlanner, Navigate, navigate_schemas
from dsh.demo import Odometer
from dsh.robot import SimRobot
from dsh.unmapped import drop_boxes, route_length

#: A run reached its goal when the true pose ends this close to it (m), with no contact.
REACHED_WITHIN = 0.5
#: Start and goal keep this far from walls (m): the robot must fit there, turning.
SPOT_CLEARANCE = 0.5
#: The shortest route between a start and its goal (m).
MIN_ROUTE = 3.0


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One run: where (``map``, None for the built-in office) and which draw of it."""

    map: str | None
    index: int
    seed: int
    boxes: int = 0
    limit: float = 600.0


@dataclasses.dataclass(frozen=True)
class RunResult:
    map: str
    start: tuple[float, float]
    goal: tuple[float, float]
    result: str
    """``reached``, ``missed`` (navigate said reached; the true pose is not there),
    ``contact`` (reached, after touching something), ``unreachable``, ``timeout`` or
    ``error`` (the run could not be set up)."""
    error: float
    """Distance from the true pose to the goal at the end (m)."""
    contacts: int
    sim_time: float
    replans: int
    arbitrations: int
    boxes: tuple[tuple[float, float], ...] = ()
    """Centres of the boxes dropped on the route."""

    @property
    def ok(self) -> bool:
        return self.result == "reached"


def map_label(map_path: str | None) -> str:
    return "office (built-in)" if map_path is None else Path(map_path).name


def _enclosed(world: sim.World, x: float, y: float) -> bool:
    """Inside the building: walls all round within 40 m (the outside of a map is open)."""
    return all(world.cast_ray((x, y), k * math.pi / 4, 40.0) is not None for k in range(8))


def draw_pair(
    world: sim.World, planner: GridPlanner, rng: random.Random, tries: int = 50000
) -> tuple[tuple[float, float], tuple[float, float], list[tuple[float, float]]]:
    """A start, a goal and the planned route between them, drawn with ``rng``."""
    spots = GridPlanner.from_world(world, clearance=SPOT_CLEARANCE)
    rows, cols = planner.shape
    lo = planner.origin
    hi = lo + planner.resolution * np.array([cols, rows], dtype=np.float64)
    x0, y0, x1, y1 = float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])
    for _ in range(tries):
        a = (round(rng.uniform(x0, x1), 3), round(rng.uniform(y0, y1), 3))
        b = (round(rng.uniform(x0, x1), 3), round(rng.uniform(y0, y1), 3))
        if not (spots.free(*a) and spots.free(*b)):
            continue
        if not (_enclosed(world, *a) and _enclosed(world, *b)):
            continue
        route = planner.plan(a, b)
        if route is not None and route_length(a, route) >= MIN_ROUTE:
            return a, b, route
    raise RuntimeError(f"no start and goal {MIN_ROUTE} m apart found in {tries} draws")


def run(spec: RunSpec) -> RunResult:
    """One run of the sweep; never raises for a run that could not be set up (``error``)."""
    label = map_label(spec.map)
    rng = random.Random(f"{spec.seed}:{label}:{spec.index}")
    try:
        world = sim.World(spec.map, seed=spec.seed + spec.index)
        planner = GridPlanner.from_world(world)
        start, goal, route = draw_pair(world, planner, rng)
        boxes = drop_boxes(world, planner, start, goal, route, spec.boxes, rng)
    except Exception as e:  # a run that cannot be set up is reported, not the sweep's end
        why = f"error: {type(e).__name__}: {e}"
        return RunResult(label, (0.0, 0.0), (0.0, 0.0), why, math.nan, 0, 0.0, 0, 0)
    heading = math.atan2(route[0][1] - start[1], route[0][0] - start[0])
    robot = SimRobot(world.add_robot("p2dx", (start[0], start[1], heading)))
    with dsh.Runtime(clock="virtual", seed=spec.seed) as rt:
        robot.attach(rt)
        for s in navigate_schemas(robot, planner):
            rt.add(s)
        watch = rt.add(Odometer(robot))  # the demo's watcher: contact episodes, path length
        rt.start(watch.name)
        rt.start("navigate", goal=list(goal))
        navigate = rt["navigate"]
        assert isinstance(navigate, Navigate)
        rt.run(spec.limit, until=lambda: navigate.result != "running")
        arbitrations = sum(1 for e in rt.trace() if e["type"] == "arbitration")
        end = robot.true_pose()
        error = math.hypot(end.x - goal[0], end.y - goal[1])
        said = navigate.result
        if said == "running":
            result = "timeout"
        elif said != "reached":
            result = said
        elif error > REACHED_WITHIN:
            result = "missed"
        elif watch.contacts:
            result = "contact"
        else:
            result = "reached"
        return RunResult(
            label,
            start,
            goal,
            result,
            error,
            watch.contacts,
            rt.now,
            navigate.replans,
            arbitrations,
            tuple((round(x, 3), round(y, 3)) for x, y in boxes),
        )
