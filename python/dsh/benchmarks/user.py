"""``dsh bench user``: what dsh costs around a user's own all-Python behaviour at 10 Hz under
the wall clock, against the floor: a hand-rolled loop with ``time.sleep`` that calls the same
callbacks and steps the same world, with no framework; and py_trees ticking a tree whose
leaves call them too (``pip install py_trees``).

The behaviour is the kind a new user writes first: a perceptual schema reads the sonar of the
in-process simulator robot, and a parent wakes three motor children with Python-callable
regions (blocked, narrow, clear), each commanding the robot. All three runners call the one
set of callbacks below (``Wander``), so the floor runs exactly dsh's work and stays so as it
changes. The figure is CPU seconds per 0.1 s cycle (``time.process_time``, every thread), from
runs interleaved round by round, since this machine is shared; each framework's ratio over the
floor is per round, against the floor's run of the same round."""

from __future__ import annotations

import argparse
import resource
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

import dsh
from dsh.benchmarks._stats import Report
from dsh.robot import SimRobot

PERIOD = 0.1  # the control cycle, and the world's step period (SimRobot's default)


class Wander:
    """The user's callbacks, shared by the three runners: a distance ahead from the front
    sonar, three regions over it (exactly one holds) and a command for each."""

    def __init__(self, robot: SimRobot) -> None:
        self.robot = robot
        poses = robot.sonar_poses()
        self.front = np.flatnonzero(np.abs(poses[:, 2]) < np.radians(50))

    def distance(self) -> float:
        return float(self.robot.sonar()[self.front].min())

    @staticmethod
    def blocked(d: float) -> bool:
        return d < 0.5

    @staticmethod
    def narrow(d: float) -> bool:
        return 0.5 <= d < 1.0

    @staticmethod
    def clear(d: float) -> bool:
        return d >= 1.0

    def turn(self) -> None:
        self.robot.set_velocity(0.0, 0.6)

    def veer(self) -> None:
        self.robot.set_velocity(0.15, 0.4)

    def cruise(self) -> None:
        self.robot.set_velocity(0.4, 0.0)

    def choices(self) -> list[tuple[str, Callable[[float], bool], Callable[[], None]]]:
        """(child, region, command), in priority order."""
        return [
            ("turn", self.blocked, self.turn),
            ("veer", self.narrow, self.veer),
            ("cruise", self.clear, self.cruise),
        ]


def fresh() -> tuple[SimRobot, Wander]:
    """A new world, its robot, and the callbacks over it: every run starts from the same."""
    robot = SimRobot.create(seed=0)
    return robot, Wander(robot)


Make = Callable[[], tuple[SimRobot, Wander]]


# -- (a) dsh ----------------------------------------------------------------------------------


class _Sonar(dsh.PerceptualSchema):
    period = PERIOD

    def __init__(self, user: Wander) -> None:
        super().__init__("sonar")
        self.user = user

    def iteration(self) -> None:
        self.publish(distance=self.user.distance())


class _Command(dsh.MotorSchema):
    period = PERIOD

    def __init__(self, name: str, command: Callable[[], None]) -> None:
        super().__init__(name)
        self.command = command

    def iteration(self) -> None:
        self.command()


class _Parent(dsh.MotorSchema):
    period = PERIOD

    def __init__(self, user: Wander) -> None:
        super().__init__("wander")
        self.user = user

    def _region(self, holds: Callable[[float], bool]) -> Callable[[], bool]:
        def region() -> bool:
            s = self.stimulus("sonar", "distance")
            return s is not None and holds(s.value)

        return region

    def on_activate(self) -> None:
        self.wake("sonar")
        for name, holds, _ in self.user.choices():
            self.wake(name, region=self._region(holds), default=name == "turn")


def dsh_cpu(seconds: float, make: Make = fresh) -> tuple[float, float]:
    """(CPU seconds, voluntary context switches) per cycle under dsh's wall clock."""
    robot, user = make()
    with dsh.Runtime(clock="wall") as rt:
        robot.attach(rt)
        rt.add(_Sonar(user))
        for name, _, command in user.choices():
            rt.add(_Command(name, command))
        rt.add(_Parent(user))
        rt.start("wander")
        rt.run(0.5)  # every schema awake, the caches warm
        return _measured(seconds, lambda: rt.run(seconds))


# -- (b) the floor ----------------------------------------------------------------------------


def floor_cpu(seconds: float, make: Make = fresh) -> tuple[float, float]:
    """The same callbacks and world steps in a bare loop: every region evaluated, as each of
    dsh's children does in its turn, then the command of the one that holds (or, as dsh's
    default child on absence, turn)."""
    robot, user = make()
    choices = user.choices()
    steps = max(1, round(PERIOD / robot.world.dt))  # as SimRobot's stepper
    world = robot.world

    def loop(cycles: int) -> None:
        due = time.perf_counter()
        for _ in range(cycles):
            world.step(steps)
            d = user.distance()
            holding = [command for _, holds, command in choices if holds(d)]
            (holding[0] if holding else user.turn)()
            due += PERIOD
            time.sleep(max(0.0, due - time.perf_counter()))

    loop(round(0.5 / PERIOD))
    return _measured(seconds, lambda: loop(round(seconds / PERIOD)))


# -- (c) py_trees -----------------------------------------------------------------------------


def py_trees_cpu(seconds: float, make: Make = fresh) -> tuple[float, float] | None:
    """A tree whose leaves call the same callbacks: sense, then a selector of (region ->
    command) sequences in priority order, ticked at 10 Hz on one thread."""
    try:
        import py_trees
    except ImportError:
        return None
    Status = py_trees.common.Status
    robot, user = make()
    seen: dict[str, Any] = {}

    class Sense(py_trees.behaviour.Behaviour):
        def update(self) -> py_trees.common.Status:
            seen["distance"] = user.distance()
            return Status.SUCCESS

    class Holds(py_trees.behaviour.Behaviour):
        def __init__(self, name: str, holds: Callable[[float], bool]) -> None:
            super().__init__(name)
            self.holds = holds

        def update(self) -> py_trees.common.Status:
            return Status.SUCCESS if self.holds(seen["distance"]) else Status.FAILURE

    class Act(py_trees.behaviour.Behaviour):
        def __init__(self, name: str, command: Callable[[], None]) -> None:
            super().__init__(name)
            self.command = command

        def update(self) -> py_trees.common.Status:
            self.command()
            return Status.RUNNING

    branches = [
        py_trees.composites.Sequence(
            f"{name}?", memory=False, children=[Holds(f"{name}?", holds), Act(name, command)]
        )
        for name, holds, command in user.choices()
    ]
    choose = py_trees.composites.Selector("wander", memory=False, children=branches)
    tree = py_trees.trees.BehaviourTree(
        py_trees.composites.Sequence("root", memory=False, children=[Sense("sonar"), choose])
    )
    steps = max(1, round(PERIOD / robot.world.dt))
    world = robot.world

    def loop(cycles: int) -> None:
        due = time.perf_counter()
        for _ in range(cycles):
            world.step(steps)
            tree.tick()
            due += PERIOD
            time.sleep(max(0.0, due - time.perf_counter()))

    loop(round(0.5 / PERIOD))
    return _measured(seconds, lambda: loop(round(seconds / PERIOD)))


def _switches() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_nvcsw


def _measured(seconds: float, body: Callable[[], None]) -> tuple[float, float]:
    cycles = seconds / PERIOD
    cpu0, sw0 = time.process_time(), _switches()
    body()
    return (time.process_time() - cpu0) / cycles, (_switches() - sw0) / cycles


def _spread(xs: list[float], scale: float = 1.0, fmt: str = "{:.0f}") -> str:
    lo, mid, hi = (fmt.format(x * scale) for x in (min(xs), statistics.median(xs), max(xs)))
    return f"{mid} ({lo}-{hi})"


def run(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="dsh bench user", description=__doc__)
    p.add_argument("--seconds", type=float, default=5.0, help="length of each run (5 s)")
    p.add_argument("--rounds", type=int, default=5, help="rounds of interleaved runs (5)")
    p.add_argument("--json", action="store_true", help="print one JSON object with every figure")
    args = p.parse_args(argv)
    r = Report(f"dsh {dsh.__version__} user behaviour benchmark", args.json)
    runners: dict[str, Callable[[float], tuple[float, float] | None]] = {
        "floor": floor_cpu,
        "dsh": dsh_cpu,
        "py_trees": py_trees_cpu,
    }
    cpu: dict[str, list[float]] = {k: [] for k in runners}
    switches: dict[str, list[float]] = {k: [] for k in runners}
    for _ in range(args.rounds):
        for name, runner in runners.items():
            got = runner(args.seconds)
            if got is not None:
                cpu[name].append(got[0])
                switches[name].append(got[1])
    floor = cpu["floor"]
    r.note(
        f"\na sonar schema, a parent, 3 children with callable regions, the stepper; 10 Hz, "
        f"wall clock; {args.rounds} rounds of {args.seconds:g} s: median (min-max)"
    )
    r.header("CPU per cycle (us); ratio per round", "floor", ours="framework")
    r.figures["cycle_cpu_us_floor"] = [x * 1e6 for x in floor]
    for name in ("dsh", "py_trees"):
        if not cpu[name]:
            r.row(name, "not installed", _spread(floor, 1e6))
            r.note("  (pip install py_trees to measure it)")
            continue
        ratios = [ours / base for ours, base in zip(cpu[name], floor, strict=True)]
        r.row(
            name,
            _spread(cpu[name], 1e6),
            _spread(floor, 1e6),
            _spread(ratios, fmt="{:.2f}x"),
            figures={
                f"cycle_cpu_us_{name}": [x * 1e6 for x in cpu[name]],
                f"ratio_over_floor_{name}": ratios,
            },
        )
    if cpu["dsh"] and cpu["py_trees"]:
        vs = [a / b for a, b in zip(cpu["dsh"], cpu["py_trees"], strict=True)]
        r.row(
            "dsh over py_trees",
            ratio=_spread(vs, fmt="{:.2f}x"),
            figures={"ratio_dsh_over_py_trees": vs},
        )
    # Each sleep of a thread is a wake to pay for (15-45 us of CPU on these VMs, caches cold).
    r.header("voluntary context switches per cycle", "floor", ours="framework")
    r.figures["switches_per_cycle_floor"] = switches["floor"]
    for name in ("dsh", "py_trees"):
        if switches[name]:
            r.row(
                name,
                _spread(switches[name], fmt="{:.2f}"),
                _spread(switches["floor"], fmt="{:.2f}"),
                figures={f"switches_per_cycle_{name}": switches[name]},
            )
    r.finish()
    return 0
