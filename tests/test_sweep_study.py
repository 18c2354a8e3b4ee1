"""Parameter studies and the local backend: parameters held by the runtime reach the schemas
whoever wakes them, a grid crosses them with the scenarios, a run that raises or a worker
that dies is a failed row, Ctrl-C keeps the rows finished so far, and the figure is a PNG of
the size it says."""

from __future__ import annotations

import csv
import functools
import importlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import ModuleType

import pytest

import dsh
from dsh.cli import main
from dsh.experiments import runners, study
from dsh.experiments.reads import ParamReads
from dsh.experiments.sweep import RunResult, RunSpec

REPO = Path(__file__).resolve().parent.parent


def need(module: str) -> ModuleType:
    """The optional module, or a skip; under CI a failure, since .ci/run installs it."""
    try:
        return importlib.import_module(module)
    except ImportError:
        if os.environ.get("CI") == "true":
            pytest.fail(f"{module} is not installed, and CI installs it (make venv)")
        pytest.skip(f"{module} is not installed: pip install 'dsh-robotics[cluster,plot]'")


class Child(dsh.MotorSchema):
    def __init__(self) -> None:
        super().__init__("child")
        self.seen: list[dict] = []

    def iteration(self) -> None:
        p = self.params
        p.get("speed")  # it looks up speed, never distance
        self.seen.append(dict(p))


class Parent(dsh.MotorSchema):
    def iteration(self) -> None:
        self.wake("child", speed=0.5)  # the parent's modulation


def test_held_parameters_reach_a_child_over_its_parents_and_show_in_the_trace() -> None:
    with dsh.Runtime(clock="virtual") as rt:
        child = rt.add(Child())
        rt.add(Parent("parent"))
        rt.fix_params("child", speed=0.2, distance=0.8)  # one its parent sets, one it does not
        rt.fix_params("parent", period=0.05)
        reads = ParamReads(rt, ["child", "parent"])
        rt.start("parent")
        rt.run(1.0)
        assert child.seen and child.seen[-1] == {"speed": 0.2, "distance": 0.8}
        assert rt["parent"].period == 0.05
        assert rt.fixed_params("child") == {"speed": 0.2, "distance": 0.8}
        changes = {e["key"]: e["value"] for e in rt.trace() if e["type"] == "param"}
        assert changes == {"speed": 0.2, "distance": 0.8}, "held values travel as modulation"
        assert reads.unread() == ["child.distance"], "Child never looks distance up"
        assert type(child) is not Child and isinstance(child, Child), "noted by a subclass"
        assert type(child).__name__ == "Child"
        with (
            pytest.warns(DeprecationWarning, match="ParamReads"),
            pytest.raises(dsh.NotAllowedError, match=r"ParamReads\(runtime, names\)"),
        ):
            rt.unread_params()
        with pytest.raises(KeyError, match="no schema 'nosuch'"):
            rt.fix_params("nosuch", x=1)


def test_a_grid_crosses_qualified_parameters_and_names_are_checked() -> None:
    a = study.parse("followwall.distance=0.4,0.6")
    b = study.parse("speed=0.3,0.5")
    assert b.key == "gotopoint.speed", "a bare name is gotopoint's"
    assert study.parse("side=left,right").values == ("left", "right")
    settings = study.grid([a, b])
    assert len(settings) == 4 and settings[1] == (
        ("followwall.distance", 0.4),
        ("gotopoint.speed", 0.5),
    )
    specs = study.specs([None], 3, seed=1, settings=settings)
    assert len(specs) == 12
    # Every setting gets the same scenarios: the same indices under the same seed.
    assert [s.index for s in specs[:3]] == [s.index for s in specs[9:]] == [0, 1, 2]
    for bad in ("distance", "a.b.c=1", "x=1,1", "=1"):
        with pytest.raises(ValueError):
            study.parse(bad)
    with pytest.raises(ValueError, match="given twice"):
        study.grid([b, study.parse("gotopoint.speed=1")])
    with pytest.raises(ValueError, match="no schema 'nosuch'"):
        study.check(["nosuch.x"])


def _ok(spec: RunSpec) -> RunResult:
    return RunResult("fake", (0.0, 0.0), (1.0, 1.0), "reached", 0.1, 0, 5.0, 0, 0)


def _fake(spec: RunSpec) -> RunResult:
    if spec.index == 1:
        raise RuntimeError("a bug\nin a run")
    return _ok(spec)


def _dies(marks: Path, always: int, spec: RunSpec) -> RunResult:
    """Run 1's worker dies the first time only, run ``always``'s every time."""
    mark = marks / str(spec.index)
    if spec.index == always or (spec.index == 1 and not mark.exists()):
        mark.touch()
        os._exit(3)
    time.sleep(0.05)
    return _ok(spec)


def test_a_run_that_raises_is_a_failed_row_with_its_error() -> None:
    specs = [RunSpec(None, i, 0) for i in range(3)]
    got = dict(runners.results(specs, jobs=1, fn=_fake))
    assert got[1].result == "error: RuntimeError: a bug in a run"
    assert got[0].ok and got[2].ok and got[0].wall >= 0


def test_a_dead_worker_is_tried_again_once_alone(tmp_path: Path) -> None:
    specs = [RunSpec(None, i, 0) for i in range(4)]
    got = dict(runners.results(specs, jobs=2, fn=functools.partial(_dies, tmp_path, -1)))
    assert sorted(got) == [0, 1, 2, 3] and all(r.ok for r in got.values()), "1 died once"
    # Apart: a neighbour's death ends run 1's worker too, maybe before run 1's own.
    got = dict(runners.results(specs[:3], jobs=2, fn=functools.partial(_dies, tmp_path, 2)))
    assert got[2].result.startswith("error: the worker died, and again on its retry")
    assert got[0].ok and got[1].ok, "its neighbours in flight are not charged"


@pytest.mark.parametrize("jobs", [1, 2])
def test_ctrl_c_stops_the_sweep_and_keeps_the_rows_finished(tmp_path: Path, jobs: int) -> None:
    out = tmp_path / "cut.csv"
    # A child of its own, with Ctrl-C as a terminal gives it (CI may start us ignoring it).
    code = (
        "import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
        "from dsh.cli import main; sys.exit(main(sys.argv[1:]))"
    )
    args = ["sweep", "--runs", "60", "--jobs", str(jobs), "--csv", str(out)]
    child = subprocess.Popen(
        [sys.executable, "-c", code, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(_lines(out)) < 3:  # the header and two rows
        time.sleep(0.05)
    child.send_signal(signal.SIGINT)
    stdout, stderr = child.communicate(timeout=30)
    assert child.returncode == 130, stderr.decode()
    with out.open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert 2 <= len(rows) < 60
    last = stdout.decode().strip().splitlines()[-1]
    assert last.startswith("sweep: ") and last.split()[1].endswith(f"/{len(rows)}")
    assert "interrupted" in stderr.decode()


def _lines(path: Path) -> list[str]:
    return path.read_text().splitlines() if path.exists() else []


def test_the_plot_is_a_png_of_the_size_it_says(tmp_path: Path) -> None:
    need("matplotlib")
    from matplotlib import image

    from dsh.experiments import plot

    keys = ["followwall.distance", "gotopoint.speed"]
    results = [
        RunResult(m, (0, 0), (1, 1), res, 0.1, 0, t, 1, 0, (), ((keys[0], d), (keys[1], s)))
        for m in ("office", "columbia")
        for d in (0.4, 0.8)
        for s in (0.3, 0.5)
        for res, t in (("reached", 20.0 + 10 * d), ("reached", 30.0 / s), ("timeout", 600.0))
    ]
    path = tmp_path / "study.png"
    assert plot.draw(results, path, keys) == plot.size(keys) == (1100, 680)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    pixels = image.imread(path)
    assert pixels.shape[:2] == (680, 1100)
    assert pixels.std() > 0.05, "something is drawn"


def test_bad_study_options_are_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", "--param", "nosuch.speed=1,2"]) == 2
    assert "no schema 'nosuch'" in capsys.readouterr().out
    assert main(["sweep", "--param", "speed"]) == 2
    assert "NAME=v1,v2" in capsys.readouterr().out
