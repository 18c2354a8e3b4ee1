"""``dsh sweep --backend ray`` and ``dsh tune`` on a local Ray of 2 CPUs, started once for the
module (a Ray start costs seconds): the same CSV as local processes, a 2x2 grid in four
groups, a run that raises as a failed row, and a search that names its best setting."""

from __future__ import annotations

import csv
import importlib
import importlib.util
import os
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import pytest

from dsh.cli import main
from dsh.cli.sweep import WALL_FIELDS
from dsh.experiments import runners
from dsh.experiments.sweep import RunSpec


def need(module: str) -> ModuleType:
    """The optional module, or a skip; under CI a failure, since .ci/run installs it."""
    try:
        return importlib.import_module(module)
    except ImportError:
        if os.environ.get("CI") == "true":
            pytest.fail(f"{module} is not installed, and CI installs it (make venv)")
        pytest.skip(f"{module} is not installed: pip install 'dsh-robotics[cluster,plot]'")


@pytest.fixture(scope="module")
def ray() -> Iterator[ModuleType]:
    """One local Ray of 2 CPUs for the module; the CLI uses it as it finds it."""
    if importlib.util.find_spec("ray") is None:
        need("ray")  # fails under CI, skips elsewhere
    from dsh.experiments.runners.ray_tasks import session  # imports Ray for a local instance

    with session(cpus=2) as ray:
        yield ray


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return [{k: v for k, v in r.items() if k not in WALL_FIELDS} for r in csv.DictReader(f)]


def test_a_sweep_on_ray_writes_the_csv_of_local_processes(ray: ModuleType, tmp_path: Path) -> None:
    sweep = ["sweep", "--runs", "3", "--boxes", "1", "--seed", "4"]
    local, remote = tmp_path / "local.csv", tmp_path / "ray.csv"
    assert main([*sweep, "--jobs", "2", "--csv", str(local)]) in (0, 1)
    assert main([*sweep, "--backend", "ray", "--csv", str(remote)]) in (0, 1)
    mine, theirs = _rows(local), _rows(remote)
    assert len(mine) == 3 and mine == theirs, "row for row, wall time aside"
    assert ray.is_initialized(), "a Ray it did not start is left running"


def test_a_two_by_two_grid_on_ray_gives_four_groups_and_their_figure(
    ray: ModuleType, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    need("matplotlib")
    from matplotlib import image

    from dsh.experiments import plot

    out, png = tmp_path / "grid.csv", tmp_path / "grid.png"
    code = main(
        [
            "sweep",
            "--backend",
            "ray",
            "--runs",
            "1",
            "--param",
            "followwall.distance=0.5,0.8",
            "--param",
            "speed=0.3,0.5",
            "--csv",
            str(out),
            "--plot",
            str(png),
        ]
    )
    printed = capsys.readouterr().out
    assert code in (0, 1)
    rows = _rows(out)
    settings = {(r["followwall.distance"], r["gotopoint.speed"]) for r in rows}
    assert settings == {("0.5", "0.3"), ("0.5", "0.5"), ("0.8", "0.3"), ("0.8", "0.5")}
    assert len({(r["start_x"], r["start_y"]) for r in rows}) == 1, "the same scenario each"
    table = [line for line in printed.splitlines() if line.startswith("office (built-in)")]
    assert len(table) == 4, printed
    assert f"plot: wrote {png}" in printed
    keys = ["followwall.distance", "gotopoint.speed"]
    assert image.imread(png).shape[:2] == plot.size(keys)[::-1]


def test_a_run_that_raises_on_ray_is_a_failed_row(ray: ModuleType) -> None:
    # No schema "nosuch" in the pool: the run raises when it holds the parameter.
    specs = [RunSpec(None, 0, 2), RunSpec(None, 0, 2, params=(("nosuch.speed", 1),))]
    got = dict(runners.results(specs, backend="ray"))
    assert got[1].result.startswith("error: UnknownSchemaError:") and "nosuch" in got[1].result
    assert got[1].params == (("nosuch.speed", 1),)
    assert not got[0].result.startswith("error"), "the other run is not lost with it"


def test_tune_searches_a_grid_and_names_the_best_setting(
    ray: ModuleType, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["tune", "--runs", "1", "--param", "speed=0.3,0.5", "--param", "nosuch.x=1"])
    assert code == 2, "a parameter of no schema is refused before Ray is asked"
    capsys.readouterr()
    assert main(["tune", "--runs", "1", "--param", "speed=0.3,0.5"]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert sum(line.startswith("trial ") for line in printed) == 2
    assert printed[-1].startswith("best: gotopoint.speed=")
    table = [line for line in printed if line.strip()[:2] in ("1 ", "2 ")]
    assert len(table) == 2


def test_without_ray_the_backend_says_how_to_install_it(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray fails
    assert main(["sweep", "--backend", "ray", "--runs", "1"]) == 2
    assert "pip install 'dsh-robotics[cluster]'" in capsys.readouterr().out


def test_the_sweep_benchmark_prints_its_figures(
    ray: ModuleType, capsys: pytest.CaptureFixture[str]
) -> None:
    import json

    from dsh.benchmarks import sweep

    assert sweep.run(["--runs", "3", "--boxes", "0", "--rounds", "1", "--json"]) == 0
    figures = json.loads(capsys.readouterr().out)
    for key in ("runs_per_s_jobs1", "scaling_jobs2", "ray_vs_jobs2", "ray_task_round_trip_ms"):
        assert figures[key] > 0, key  # figures, not speeds: no test asserts on wall clock
