"""``dsh bench behaviors``: the virtual-clock speed of the gotopoint and navigate hierarchies
on the in-process simulator, and the CPU per control cycle of gotopoint beside the same
behaviour written with py_trees, ticked at the same rate (``pip install py_trees`` for it);
each for both executors (``lanes``, the default, and ``threads``)."""

from __future__ import annotations

import argparse
import math
import time
from typing import Any

import numpy as np

import dsh
from dsh.behaviors import GridPlanner, Navigate, gotopoint_schemas, navigate_schemas
from dsh.behaviors.motion import advance_command, followwall_command
from dsh.behaviors.perception import distance_in_direction, side_clearances
from dsh.benchmarks._stats import Report
from dsh.robot import sonar_points
from dsh.robots import SimRobot

TARGET = (18.5, 6.0)  # down the corridor of the built-in office, past the crate and pillar


#: (executor, perception in Rust): the library's native perception on both executors, and
#: everything but the simulator's stepper in Python on the lanes.
CONFIGS = (("lanes", True), ("lanes", False), ("threads", True))


def _label(executor: str, native: bool) -> str:
    return f"{executor}, {'Rust' if native else 'Python'} perception"


def _key(executor: str, native: bool) -> str:
    return f"{executor}_{'rust' if native else 'python'}"


def virtual_speed(
    kind: str, simulated: float, executor: str, native: bool = True
) -> tuple[float, float, str]:
    """(simulated seconds per wall second, CPU seconds per 0.1 s cycle, result) for one run
    of a hierarchy under the virtual clock."""
    robot = SimRobot.create(seed=0)
    with dsh.Runtime(clock="virtual", executor=executor) as rt:  # type: ignore[arg-type]
        robot.attach(rt)
        if kind == "gotopoint":
            for s in gotopoint_schemas(robot, native=native):
                rt.add(s)
            rt.start("gotopoint", target=list(TARGET))
            done = lambda: bool(getattr(rt["gotopoint"].stimulus("gotopoint", "done"), "value", 0))  # noqa: E731
        else:
            for s in navigate_schemas(robot, GridPlanner.from_world(robot.world), native=native):
                rt.add(s)
            g = robot.world.goal("Far office").pose
            rt.start("navigate", goal=[g.x, g.y])
            navigate = rt["navigate"]
            assert isinstance(navigate, Navigate)
            done = lambda: navigate.result != "running"  # noqa: E731
        t0, cpu0 = time.perf_counter(), time.process_time()
        rt.run(simulated, until=done)
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        return rt.now / wall, cpu / (rt.now / 0.1), "reached" if done() else "not reached"


def dsh_cpu_per_cycle(seconds: float, executor: str, native: bool = True) -> float:
    """CPU seconds per 0.1 s control cycle of gotopoint under the wall clock."""
    robot = SimRobot.create(seed=0)
    with dsh.Runtime(clock="wall", executor=executor) as rt:  # type: ignore[arg-type]
        robot.attach(rt)
        for s in gotopoint_schemas(robot, native=native):
            rt.add(s)
        rt.start("gotopoint", target=list(TARGET))
        rt.run(0.5)
        cpu0 = time.process_time()
        rt.run(seconds)
        return (time.process_time() - cpu0) / (seconds / 0.1)


def py_trees_cpu_per_cycle(seconds: float) -> float | None:
    """The same gotopoint as a py_trees tree, ticked at 10 Hz on one thread."""
    try:
        import py_trees
    except ImportError:
        return None
    Status = py_trees.common.Status
    robot = SimRobot.create(seed=0)
    poses = robot.sonar_poses()
    body = float(np.hypot(poses[:, 0], poses[:, 1]).mean())
    seen: dict[str, Any] = {}

    class Sense(py_trees.behaviour.Behaviour):
        def update(self) -> py_trees.common.Status:
            x, y, theta = robot.odometry()
            points = sonar_points(robot.sonar(), poses)
            goal = math.atan2(TARGET[1] - y, TARGET[0] - x)
            relative = math.atan2(math.sin(goal - theta), math.cos(goal - theta))
            # As gotopoint does: the freer side, for a detour.
            left, right = side_clearances(points, relative)
            seen.update(
                theta=theta,
                goal=goal,
                points=points,
                distance=distance_in_direction(points, relative, 0.3, body),
                left=right >= left,
            )
            return Status.SUCCESS

    class Closer(py_trees.behaviour.Behaviour):
        def __init__(self, name: str, limit: float) -> None:
            super().__init__(name)
            self.limit = limit

        def update(self) -> py_trees.common.Status:
            return Status.SUCCESS if seen["distance"] < self.limit else Status.FAILURE

    class Act(py_trees.behaviour.Behaviour):
        def __init__(self, name: str, command) -> None:  # noqa: ANN001
            super().__init__(name)
            self.command = command

        def update(self) -> py_trees.common.Status:
            robot.set_velocity(*self.command())
            return Status.RUNNING

    stop = Act("stop", lambda: (0.0, 0.0))
    follow = Act("followwall", lambda: followwall_command(seen["points"], seen["left"]))
    advance = Act("advance", lambda: advance_command(seen["theta"], seen["goal"], seen["distance"]))
    choose = py_trees.composites.Selector(
        "level",
        memory=False,
        children=[
            py_trees.composites.Sequence(
                "stop?", memory=False, children=[Closer("near", 0.2), stop]
            ),
            py_trees.composites.Sequence(
                "follow?", memory=False, children=[Closer("close", 1.0), follow]
            ),
            advance,
        ],
    )
    tree = py_trees.trees.BehaviourTree(
        py_trees.composites.Sequence("gotopoint", memory=False, children=[Sense("sense"), choose])
    )
    world = robot.world
    cycles = int(seconds / 0.1)
    due = time.perf_counter()
    cpu0 = time.process_time()
    for _ in range(cycles):
        world.step(10)  # the same simulated time per cycle as dsh's stepper
        tree.tick()
        due += 0.1
        time.sleep(max(0.0, due - time.perf_counter()))
    return (time.process_time() - cpu0) / cycles


def run(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="dsh bench behaviors", description=__doc__)
    p.add_argument("--seconds", type=float, default=10.0, help="wall-clock CPU runs (10 s each)")
    p.add_argument("--json", action="store_true", help="print one JSON object with every figure")
    args = p.parse_args(argv)
    r = Report(f"dsh {dsh.__version__} behaviours benchmark", args.json)
    r.header("virtual clock on the in-process simulator (target: 2000x, 1000x)", "result")
    cycle = {}
    for ex, native in CONFIGS:
        for kind in ("gotopoint", "navigate"):
            # Three runs, the median: these VMs vary run to run.
            runs = sorted(
                (virtual_speed(kind, 300.0, ex, native) for _ in range(3)), key=lambda x: x[0]
            )
            speed, cycle[kind, ex, native], result = runs[1]
            k = f"{kind}_{_key(ex, native)}"
            r.row(
                f"{kind}: {_label(ex, native)}",
                f"{speed:.0f}x",
                result,
                f"{runs[0][0]:.0f}-{runs[2][0]:.0f}x",
                figures={f"virtual_speed_{k}": speed, f"virtual_result_{k}": result},
            )
    r.header("gotopoint at 10 Hz, wall clock: CPU per control cycle (us)", "py_trees")
    theirs = py_trees_cpu_per_cycle(args.seconds)
    if theirs is not None:
        r.figures["cycle_cpu_us_py_trees"] = theirs * 1e6
    for ex, native in CONFIGS:
        ours = dsh_cpu_per_cycle(args.seconds, ex, native)
        key = f"cycle_cpu_us_{_key(ex, native)}"
        base, ratio = (
            ("not installed", "")
            if theirs is None
            else (
                f"{theirs * 1e6:.0f}",
                f"{theirs / ours:.2f}x",
            )
        )
        r.row(_label(ex, native), f"{ours * 1e6:.0f}", base, ratio, figures={key: ours * 1e6})
        # The same work, hot and one turn at a time: what the wall clock adds is OS wake-ups
        # and the caches gone cold while the machine idled between cycles.
        hot = cycle["gotopoint", ex, native] * 1e6
        r.row("  the same cycle, virtual clock", f"{hot:.0f}", figures={f"virtual_{key}": hot})
    if theirs is None:
        r.note("  (pip install py_trees to measure the baseline)")
    r.finish()
    return 0
