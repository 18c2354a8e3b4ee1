"""Navigation sweeps: many seeded runs of ``navigate`` over ``gotopoint``, headless under the
virtual clock, judged by the simulator's TRUE pose.

Each run draws a start and a goal on a map (free, inside the building, a route of at least
3 m between them), optionally drops boxes of 0.5 m onto the planned route that the planner's
map does not know, runs the hierarchy until navigate ends or a time limit, and records the
result, the error to the goal by the true pose, contacts (bumper or stall episodes), the
simulated time, replans and arbitrations. ``dsh sweep`` is the command line over it; the
runners that do many (``dsh.experiments.runners``) and parameter studies
(``dsh.experiments.study``) build on it.

A run is a pure function of its ``RunSpec``: the same spec gives the same result on any
machine, process or backend (its wall time aside).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import random
import signal
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from types import FrameType
from typing import TypeAlias

import numpy as np

import dsh
from dsh import sim
from dsh.behaviors import GridPlanner, Navigate, navigate_schemas
from dsh.errors import WrongStateError
from dsh.experiments.obstacles import drop_boxes, route_length
from dsh.experiments.odometer import Odometer
from dsh.experiments.reads import ParamReads
from dsh.robot import SimRobot

#: A run reached its goal when the true pose ends this close to it (m), with no contact.
REACHED_WITHIN = 0.5
#: Start and goal keep this far from walls (m): the robot must fit there, turning.
SPOT_CLEARANCE = 0.5
#: The shortest route between a start and its goal (m).
MIN_ROUTE = 3.0

#: A parameter's value as a study gives it (``dsh.experiments.study.parse_value``).
Value: TypeAlias = bool | int | float | str
#: Parameters held for a run: ``(("followwall.distance", 0.8), ...)``, schema-qualified.
Params: TypeAlias = tuple[tuple[str, Value], ...]


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One run: where (``map``, None for the built-in office) and which draw of it, and the
    parameters a study holds for it (``params``: ``schema.name`` and a value)."""

    map: str | None
    index: int
    seed: int
    boxes: int = 0
    limit: float = 600.0
    """Simulated seconds before the run is a ``timeout``."""
    params: Params = ()
    timeout: float | None = None
    """Wall-clock seconds before the run is cut short as an error (None: no limit)."""
    odometry: str = "each_update"
    """The simulator's odometry error (``dsh.sim.World``'s ``odometry_error``: a mode or a
    preset such as ``"worn_pioneer"``)."""
    localize: str | None = None
    """``"laser"`` or ``"sonar"``: the hierarchy steers by a ``Localize`` of that model."""
    sonar: bool = True
    """False: a robot with its laser and no sonar ring (the behaviours sense by the laser)."""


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
    params: Params = ()
    """The parameters the study held (the spec's)."""
    unread: tuple[str, ...] = ()
    """Those of ``params`` that their schema never looked up (``reads.ParamReads``)."""
    wall: float = dataclasses.field(default=math.nan, compare=False)
    """Wall-clock seconds the run took where it ran: not part of what it computed."""

    @property
    def ok(self) -> bool:
        return self.result == "reached"

    @classmethod
    def failed(cls, spec: RunSpec, why: str) -> RunResult:
        """The row of a run that could not be done: ``why`` is its ``result`` (``error: ...``)."""
        label = map_label(spec.map)
        return cls(label, (0.0, 0.0), (0.0, 0.0), why, math.nan, 0, 0.0, 0, 0, (), spec.params)


def error_text(e: BaseException) -> str:
    """An exception as a failed run's ``result``, on one line."""
    text = " ".join(str(e).split())
    return f"error: {type(e).__name__}: {text}" if text else f"error: {type(e).__name__}"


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
    raise WrongStateError(f"no start and goal {MIN_ROUTE} m apart found in {tries} draws")


# Ctrl-C in a run lands in whichever schema callback is running, and the runtime takes it
# for that schema's failure and goes on; ``interruptible`` turns it into a flag that ends the
# run at its next step instead, and ``run`` raises KeyboardInterrupt then.
_interrupted = threading.Event()
_in_run = False


@contextlib.contextmanager
def interruptible() -> Iterator[None]:
    """Within it, Ctrl-C stops the run in progress in this process at its next step and
    ``run`` raises KeyboardInterrupt (outside a run, Ctrl-C raises it as usual). For the
    main thread; where Ctrl-C is ignored (a background job) it stays ignored."""
    if signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        yield
        return

    def on_sigint(signum: int, frame: FrameType | None) -> None:
        if not _in_run:
            raise KeyboardInterrupt
        _interrupted.set()

    signal.signal(signal.SIGINT, on_sigint)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        _interrupted.clear()


def run(spec: RunSpec) -> RunResult:
    """One run of the sweep; never raises for a run that could not be set up (``error``).

    Within ``interruptible``, Ctrl-C ends it and it raises KeyboardInterrupt."""
    global _in_run
    label = map_label(spec.map)
    rng = random.Random(f"{spec.seed}:{label}:{spec.index}")
    try:
        world = sim.World(spec.map, seed=spec.seed + spec.index, odometry_error=spec.odometry)
        planner = GridPlanner.from_world(world)
        start, goal, route = draw_pair(world, planner, rng)
        boxes = drop_boxes(world, planner, start, goal, route, spec.boxes, rng)
    except Exception as e:  # a run that cannot be set up is reported, not the sweep's end
        return RunResult.failed(spec, error_text(e))
    heading = math.atan2(route[0][1] - start[1], route[0][0] - start[0])
    robot = SimRobot(world.add_robot("p2dx", (start[0], start[1], heading), sonar=spec.sonar))
    with dsh.Runtime(clock="virtual", seed=spec.seed) as rt:
        robot.attach(rt)
        for s in navigate_schemas(robot, planner, localize=spec.localize):
            rt.add(s)
        for key, value in spec.params:
            schema, name = key.split(".", 1)
            rt.fix_params(schema, **{name: value})
        reads = ParamReads(rt, (key.split(".", 1)[0] for key, _ in spec.params))
        watch = rt.add(Odometer(robot))  # the demo's watcher: contact episodes, path length
        rt.start(watch.name)
        rt.start("navigate", goal=list(goal))
        navigate = rt["navigate"]
        assert isinstance(navigate, Navigate)
        deadline = math.inf if spec.timeout is None else time.monotonic() + spec.timeout

        def over() -> bool:
            # Checked between steps; the wall clock only decides when a run is cut short.
            return (
                navigate.result != "running"
                or _interrupted.is_set()
                or (deadline < math.inf and time.monotonic() > deadline)
            )

        _in_run = True
        try:
            rt.run(spec.limit, until=over)
        finally:
            _in_run = False
        if _interrupted.is_set():
            raise KeyboardInterrupt
        arbitrations = sum(1 for e in rt.trace() if e["type"] == "arbitration")
        end = robot.true_pose()
        error = math.hypot(end.x - goal[0], end.y - goal[1])
        said = navigate.result
        if said == "running" and time.monotonic() > deadline:
            result = error_text(TimeoutError(f"over {spec.timeout} s of wall clock"))
        elif said == "running":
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
            spec.params,
            tuple(reads.unread()),
        )
