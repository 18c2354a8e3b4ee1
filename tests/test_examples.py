"""The examples run to completion and show what they claim to show."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

import dsh

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def load(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_levels_shows_overlap_absence_and_reconfiguration() -> None:
    levels = load("levels")
    with dsh.Runtime(clock="virtual", seed=0) as rt:
        levels.build(rt)
        rt.start("mission")
        rt.run(60.0)
        arbs = [e for e in rt.trace() if e["type"] == "arbitration"]
        kinds = {(e["level"], e["situation"], e["decider"]) for e in arbs}
        assert ("errand", "overlap", "errand") in kinds
        assert ("errand", "absence", "errand") in kinds
        escalated = [e for e in arbs if e["escalated_by"] == ["errand"]]
        assert escalated and all(e["decider"] == "mission" for e in escalated)
        assert any(
            e["type"] == "param" and e["key"] == "speed" and e["value"] == 0.2 for e in rt.trace()
        ), "mission slowed the errand down"
        assert not rt.errors


@pytest.mark.parametrize("clock", ["virtual", "wall"])
def test_levels_main_runs_under_both_clocks(clock: str, capsys: pytest.CaptureFixture[str]) -> None:
    levels = load("levels")
    duration = "30" if clock == "virtual" else "1"
    assert levels.main(["--clock", clock, "--duration", duration]) == 0
    out = capsys.readouterr().out
    assert f"on the {clock} clock" in out
    assert "mission [ACTIVE]" in out


@pytest.mark.parametrize(
    ("name", "argv", "expect"),
    [
        ("gotopoint", [], "reached after"),
        ("followwall", ["--duration", "20"], "followed walls"),
        ("navigate", ["--goal", "Printer"], "reached after"),
        ("followball", ["--duration", "30"], "touches 0"),
    ],
)
def test_robot_examples_run_on_the_simulator(
    name: str, argv: list[str], expect: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert load(name).main(argv) == 0
    assert expect in capsys.readouterr().out


def test_gotopoint_makes_one_detour_per_obstacle(capsys: pytest.CaptureFixture[str]) -> None:
    # Down the corridor, a crate and a pillar: advance, followwall round each, advance again;
    # not a chatter at the 1.0 m boundary (hysteresis, and a rejoin after each detour).
    assert load("gotopoint").main([]) == 0
    out = capsys.readouterr().out
    went = out.split("control went to: ")[1].split()
    went = [s for s in went if s != "->"]
    assert went.count("followwall") == 2, went
    assert went[0] == "advance" and went[-1] == "advance", went


def test_patrol_tours_its_goals_as_a_finite_state_machine(
    capsys: pytest.CaptureFixture[str],
) -> None:
    patrol = load("patrol")
    assert patrol.main(["--goals", "Kitchen,Printer"]) == 0
    assert "patrol: reached, reached after" in capsys.readouterr().out
