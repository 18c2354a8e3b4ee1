"""``dsh bench user``: the floor must run exactly dsh's work, or its ratio means nothing."""

from __future__ import annotations

import collections
from collections.abc import Callable
from typing import Any

import pytest

from dsh.benchmarks import user as bench
from dsh.robot import SimRobot


def counting() -> tuple[collections.Counter[str], bench.Make]:
    """A factory of the benchmark's callbacks that counts each call, by callback."""
    calls: collections.Counter[str] = collections.Counter()

    class Counted(bench.Wander):
        def distance(self) -> float:
            calls["distance"] += 1
            return super().distance()

        def choices(self) -> list[tuple[str, Callable[[float], bool], Callable[[], None]]]:
            def count(name: str, f: Callable[..., Any]) -> Callable[..., Any]:
                def counted(*args: Any) -> Any:
                    calls[name] += 1
                    return f(*args)

                return counted

            return [
                (child, count(f"{child}?", holds), count(child, command))
                for child, holds, command in super().choices()
            ]

    def make() -> tuple[SimRobot, bench.Wander]:
        robot = SimRobot.create(seed=0)
        return robot, Counted(robot)

    return calls, make


def per_cycle(calls: collections.Counter[str]) -> dict[str, float]:
    cycles = calls["distance"]
    commands = calls["turn"] + calls["veer"] + calls["cruise"]
    return {
        "regions": (calls["turn?"] + calls["veer?"] + calls["cruise?"]) / cycles,
        "commands": commands / cycles,
    }


def test_dsh_and_the_floor_call_the_same_callbacks_as_often() -> None:
    ours, make_ours = counting()
    bench.dsh_cpu(0.5, make_ours)
    floor, make_floor = counting()
    bench.floor_cpu(0.5, make_floor)
    assert floor["distance"] == 10 and ours["distance"] >= 8  # warm-up and run: 1 s at 10 Hz
    # Every child evaluates its region each cycle, and the one that holds commands the robot;
    # dsh may ask a region again before an arbitration, which the floor never needs.
    assert per_cycle(floor) == {"regions": 3.0, "commands": 1.0}
    assert per_cycle(ours)["regions"] == pytest.approx(3.0, abs=0.35)
    assert per_cycle(ours)["commands"] == pytest.approx(1.0, abs=0.15)


def test_the_benchmark_prints_each_framework_over_the_floor(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert bench.run(["--seconds", "0.3", "--rounds", "1"]) == 0
    out = capsys.readouterr().out
    assert "floor" in out and "dsh " in out and "x (" in out
