"""``dsh bench behaviors``: the virtual-clock speed of the gotopoint and navigate hierarchies
on the in-process simulator, and the CPU per 10 Hz control cycle of gotopoint beside the same
callbacks called by a hand-rolled loop (the floor, no framework) and by a py_trees tree
(``pip install py_trees`` for it); for both executors (``lanes``, the default, and
``threads``). ``--tripwire`` is the short check ``.ci/run`` makes."""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import dsh
from dsh.behaviors import GridPlanner, Navigate, gotopoint_schemas, navigate_schemas
from dsh.benchmarks._callbacks import FOLLOW, HYSTERESIS, STOP, GoToPointCallbacks
from dsh.benchmarks._stats import Report
from dsh.robot import SimRobot

TARGET = (18.5, 6.0)  # down the corridor of the built-in office, past the crate and pillar


#: (executor, behaviours in Rust): the library's Rust schemas on both executors, and the
#: Python reference of every schema but the simulator's stepper on the lanes.
CONFIGS = (("lanes", True), ("lanes", False), ("threads", True))


def _label(executor: str, native: bool) -> str:
    return f"{executor}, {'Rust' if native else 'Python'} behaviours"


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


def _paced(seconds: float, cycle: Callable[[], None], cb: GoToPointCallbacks) -> float:
    """CPU seconds per cycle of ``cycle`` called at 10 Hz on this thread, the world stepped
    before each as dsh's stepper does."""
    world = cb.robot.world
    cycles = int(seconds / 0.1)
    due = time.perf_counter()
    cpu0 = time.process_time()
    for _ in range(cycles):
        world.step(10)  # the same simulated time per cycle as dsh's stepper
        cb.now += 0.1
        cycle()
        due += 0.1
        time.sleep(max(0.0, due - time.perf_counter()))
    return (time.process_time() - cpu0) / cycles


def floor_cpu_per_cycle(seconds: float, native: bool = True) -> float:
    """gotopoint's callbacks called by a hand-rolled loop: no framework at all."""
    cb = GoToPointCallbacks(SimRobot.create(seed=0), TARGET, native)

    def cycle() -> None:
        cb.sense()
        getattr(cb, cb.choice())()

    return _paced(seconds, cycle, cb)


def py_trees_cpu_per_cycle(seconds: float, native: bool = True) -> float | None:
    """gotopoint's callbacks as the leaves of a py_trees tree, ticked at 10 Hz."""
    try:
        import py_trees
    except ImportError:
        return None
    Status = py_trees.common.Status
    cb = GoToPointCallbacks(SimRobot.create(seed=0), TARGET, native)

    class Leaf(py_trees.behaviour.Behaviour):
        def __init__(self, name: str, act: Callable[[], object], result: Any) -> None:
            super().__init__(name)
            # Not `status`: py_trees keeps a behaviour's own status there, and resets it when
            # another branch takes over.
            self.act, self.result = act, result

        def update(self) -> py_trees.common.Status:
            self.act()
            return self.result

    class When(py_trees.behaviour.Behaviour):
        def __init__(self, name: str, holds: Callable[[], bool]) -> None:
            super().__init__(name)
            self.holds = holds

        def update(self) -> py_trees.common.Status:
            return Status.SUCCESS if self.holds() else Status.FAILURE

    def branch(name: str, holds: Callable[[], bool]) -> Any:
        act = Leaf(name, getattr(cb, name), Status.RUNNING)
        return py_trees.composites.Sequence(
            f"{name}?", memory=False, children=[When(name, holds), act]
        )

    def seen(key: str) -> Any:
        return cb.seen[key]

    follow = lambda: FOLLOW + (HYSTERESIS if cb.following else 0.0)  # noqa: E731
    choose = py_trees.composites.Selector(
        "level",
        memory=False,
        children=[
            branch("backoff", lambda: seen("recent")),
            branch("stop", lambda: seen("arrived") or seen("distance") < STOP),
            branch("followwall", lambda: seen("distance") < follow()),
            Leaf("advance", cb.advance, Status.RUNNING),
        ],
    )
    sense = Leaf("sense", cb.sense, Status.SUCCESS)
    tree = py_trees.trees.BehaviourTree(
        py_trees.composites.Sequence("gotopoint", memory=False, children=[sense, choose])
    )

    return _paced(seconds, tree.tick, cb)


#: The virtual-clock targets (issue 22) and the tripwire's floor under them: a third, which no
#: machine's noise reaches and only a real regression crosses.
TARGETS = {"gotopoint": 3000.0, "navigate": 1500.0}
TRIPWIRE = 1 / 3


def _virtual(r: Report, configs: tuple[tuple[str, bool], ...]) -> dict[Any, Any]:
    """The virtual-clock rows; returns {(kind, executor, native): (speed, cpu per cycle)}."""
    targets = ", ".join(f"{k} {v:.0f}x" for k, v in TARGETS.items())
    r.header(f"virtual clock on the in-process simulator (targets: {targets})", "result")
    out = {}
    for ex, native in configs:
        for kind in ("gotopoint", "navigate"):
            # Three runs, the median: these VMs vary run to run.
            runs = sorted(
                (virtual_speed(kind, 300.0, ex, native) for _ in range(3)), key=lambda x: x[0]
            )
            speed, per_cycle, result = runs[1]
            out[kind, ex, native] = (speed, per_cycle)
            k = f"{kind}_{_key(ex, native)}"
            r.row(
                f"{kind}: {_label(ex, native)}",
                f"{speed:.0f}x",
                result,
                f"{runs[0][0]:.0f}-{runs[2][0]:.0f}x",
                figures={f"virtual_speed_{k}": speed, f"virtual_result_{k}": result},
            )
    return out


def run(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="dsh bench behaviors", description=__doc__)
    p.add_argument("--seconds", type=float, default=10.0, help="wall-clock CPU runs (10 s each)")
    p.add_argument("--json", action="store_true", help="print one JSON object with every figure")
    p.add_argument(
        "--tripwire",
        action="store_true",
        help="only the virtual clock with the Rust behaviours; exit 1 when gotopoint or "
        "navigate falls below a third of its target (what .ci/run checks)",
    )
    args = p.parse_args(argv)
    r = Report(f"dsh {dsh.__version__} behaviours benchmark", args.json)
    if args.tripwire:
        speeds = _virtual(r, (("lanes", True),))
        low = [
            f"{kind} {speeds[kind, 'lanes', True][0]:.0f}x < {TRIPWIRE * target:.0f}x"
            for kind, target in TARGETS.items()
            if speeds[kind, "lanes", True][0] < TRIPWIRE * target
        ]
        r.note(
            "tripwire: " + ("; ".join(low) if low else "every figure above a third of its target")
        )
        r.finish()
        return 1 if low else 0
    speeds = _virtual(r, CONFIGS)
    r.header(
        "gotopoint at 10 Hz, wall clock: CPU per control cycle (us); every row runs "
        "gotopoint's callbacks (echo memory, obstacle distance, guard, commands, backoff), "
        "in Rust, or the Python reference for the Python rows",
        "the floor",
    )
    for native in (True, False):
        which = "Rust" if native else "Python"
        floor = floor_cpu_per_cycle(args.seconds, native)
        r.row(
            f"hand-rolled loop, {which} callbacks (floor)",
            f"{floor * 1e6:.0f}",
            figures={f"cycle_cpu_us_floor_{which.lower()}": floor * 1e6},
        )
        theirs = py_trees_cpu_per_cycle(args.seconds, native)
        if theirs is None:
            r.note("  (pip install py_trees to measure the py_trees tree)")
        else:
            r.row(
                f"py_trees tree, {which} callbacks",
                f"{theirs * 1e6:.0f}",
                f"{floor * 1e6:.0f}",
                f"{theirs / floor:.2f}x",
                figures={f"cycle_cpu_us_py_trees_{which.lower()}": theirs * 1e6},
            )
        for ex, nat in CONFIGS:
            if nat != native:
                continue
            ours = dsh_cpu_per_cycle(args.seconds, ex, nat)
            key = f"cycle_cpu_us_{_key(ex, nat)}"
            r.row(
                f"dsh: {_label(ex, nat)}",
                f"{ours * 1e6:.0f}",
                f"{floor * 1e6:.0f}",
                f"{ours / floor:.2f}x",
                figures={key: ours * 1e6},
            )
            if theirs is not None:
                r.row(
                    "  against the py_trees tree",
                    "",
                    f"{theirs * 1e6:.0f}",
                    f"{ours / theirs:.2f}x",
                    figures={f"{key}_over_py_trees": ours / theirs},
                )
            # The same work, hot and one turn at a time: what the wall clock adds is OS
            # wake-ups and the caches gone cold while the machine idled between cycles.
            hot = speeds["gotopoint", ex, nat][1] * 1e6
            r.row("  the same cycle, virtual clock", f"{hot:.0f}", figures={f"virtual_{key}": hot})
    r.finish()
    return 0
