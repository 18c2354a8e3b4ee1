"""A three-level schema hierarchy with no robot: overlap, absence and reconfiguration.

A scripted world publishes an obstacle distance and a battery level. ``mission`` (the root)
runs ``errand`` while the battery lasts and ``recharge`` when it runs low; ``errand`` runs
``cruise``, ``avoid`` or ``halt`` by the obstacle distance. Their activation regions overlap
on purpose (avoid and halt below 0.3 m: errand's arbitration picks halt) and leave a gap
(nothing covers a lost sensor: absence, so halt, the default, wins). When the battery drops
while an obstacle blocks the way, errand escalates to mission, which reconfigures from above.

    python examples/levels.py                   # virtual clock: 60 simulated s, instantly
    python examples/levels.py --clock wall --duration 5
"""

from __future__ import annotations

import argparse
import collections
import math
import random

import dsh
from dsh.record import add_record_arguments


class World(dsh.PerceptualSchema):
    """The scripted situation: an obstacle that comes and goes, a draining battery."""

    period = 0.1

    def __init__(self, seed: int) -> None:
        super().__init__("world")
        self.rng = random.Random(seed)
        self.battery = 1.0

    def iteration(self) -> None:
        t = self.now
        distance = 1.6 + 1.5 * math.sin(t / 3.0) + self.rng.gauss(0.0, 0.05)
        if 20.0 < t % 30.0 < 21.0:
            distance = float("nan")  # the sensor drops out: no region covers it
        self.battery = max(0.0, self.battery - 0.0015) if self.battery > 0.0 else 1.0
        self.publish(distance=distance, battery=self.battery)


def reading(schema: dsh.Schema, key: str) -> float:
    s = schema.stimulus("world", key)
    return float("nan") if s is None else s.value


class Leaf(dsh.MotorSchema):
    """A behaviour that would command the robot: here it only counts its iterations."""

    period = 0.1

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.iterations = 0

    def iteration(self) -> None:
        self.iterations += 1


class Errand(dsh.MotorSchema):
    """Middle level: chooses among cruise, avoid and halt by obstacle distance."""

    period = 0.1

    def iteration(self) -> None:
        d = lambda: reading(self, "distance")  # noqa: E731
        self.wake("world")
        self.wake("cruise", region=lambda: d() >= 1.0, speed=self.params.get("speed", 0.5))
        self.wake("avoid", region=lambda: d() < 1.2)
        self.wake("halt", region=lambda: d() < 0.3, default=True)

    def arbitrate(self, conflict: dsh.Conflict) -> str | None | object:
        if conflict.overlap and "halt" in conflict.candidates:
            return "halt"  # safety first where avoid and halt overlap
        if conflict.absence and reading(self, "battery") < 0.3:
            return dsh.ESCALATE  # a blocked robot with a low battery: ask the mission
        return None if conflict.absence else conflict.candidates[-1]


class Mission(dsh.MotorSchema):
    """Root: errand while the battery lasts, recharge when it is low."""

    period = 0.5

    def iteration(self) -> None:
        b = lambda: reading(self, "battery")  # noqa: E731
        self.wake("world")
        self.wake("errand", region=lambda: b() > 0.2, speed=0.5)
        self.wake("recharge", region=lambda: b() <= 0.25)

    def arbitrate(self, conflict: dsh.Conflict) -> str | None:
        if conflict.escalated_from == "errand":
            # Reconfigure from above: slow the errand down and let its default take over.
            self.wake("errand", speed=0.2, period=0.2)
            return "halt"
        return "recharge" if reading(self, "battery") < 0.22 else "errand"


def build(rt: dsh.Runtime) -> None:
    rt.add(World(rt.seed))
    for name in ("cruise", "avoid", "halt", "recharge"):
        rt.add(Leaf(name))
    rt.add(Errand("errand"))
    rt.add(Mission("mission"))


def summary(rt: dsh.Runtime) -> str:
    trace = rt.trace()
    arbitrations = collections.Counter(
        (e["level"], e["situation"], e["decider"]) for e in trace if e["type"] == "arbitration"
    )
    activations = collections.Counter(
        e["schema"] for e in trace if e["type"] == "state" and e["to"] == "ACTIVE"
    )
    lines = [f"simulated {rt.now:.1f} s on the {rt.clock} clock, {len(trace)} trace events"]
    lines.append("times each schema became ACTIVE:")
    lines += [f"  {name:10s} {n}" for name, n in sorted(activations.items())]
    lines.append("arbitrations (level, situation, decided by):")
    for (lv, sit, by), n in sorted(arbitrations.items()):
        lines.append(f"  {lv:8s} {sit:8s} {by:8s} {n}")
    lines.append("hierarchy now:")
    for info in rt.hierarchy():
        lines.append(f"  {'  ' * info.depth}{info.name} [{info.state}] every {info.period:g} s")
    lines.append(f"callback errors: {len(rt.errors)}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clock", choices=["virtual", "wall"], default="virtual")
    parser.add_argument("--duration", type=float, default=60.0, help="seconds to run (60)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--trace", metavar="FILE", help="write the trace as JSON Lines")
    add_record_arguments(parser)
    args = parser.parse_args(argv)
    with dsh.Runtime(clock=args.clock, seed=args.seed) as rt:
        if args.record:
            rt.record(args.record, profile=args.record_profile)
        build(rt)
        if args.trace:
            rt.trace_to(args.trace)
        rt.start("mission")
        rt.run(args.duration)
        print(summary(rt))
        return 1 if rt.errors else 0


if __name__ == "__main__":
    raise SystemExit(main())
