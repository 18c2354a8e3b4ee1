"""``dsh sweep``: seeded navigation runs judged by the true pose, a CSV row per run read back
with the csv module, and an exit code that says whether every run reached its goal."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from dsh.cli import main
from dsh.experiments.sweep import RunSpec, run


def test_a_small_sweep_writes_a_row_per_run_and_its_last_line_counts_them(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "sweep.csv"
    code = main(["sweep", "--runs", "3", "--boxes", "1", "--seed", "4", "--csv", str(out)])
    printed = capsys.readouterr()
    with out.open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 3
    reached = sum(r["result"] == "reached" for r in rows)
    contacts = sum(int(r["contacts"]) for r in rows)
    last = printed.out.strip().splitlines()[-1]
    assert last == f"sweep: {reached}/3 reached, {contacts} contacts"
    assert code == (0 if reached == 3 and contacts == 0 else 1)
    for r in rows:
        assert r["map"] == "office (built-in)"
        start = (float(r["start_x"]), float(r["start_y"]))
        goal = (float(r["goal_x"]), float(r["goal_y"]))
        assert math.dist(start, goal) > 0.5
        # One box on the route, unless none fits there leaving a passage round it.
        assert len(r["box_positions"].split()) == int(r["boxes"]) <= 1
        if r["result"] == "reached":
            assert float(r["error_m"]) <= 0.5, "judged by the true pose"
    assert any(int(r["boxes"]) for r in rows), "boxes were dropped"
    assert "runs," in printed.err, "a progress bar on stderr"
    # Not a terminal: whole lines, no redraws, the last one at the end.
    assert "\r" not in printed.err
    assert printed.err.strip().splitlines()[-1].startswith("[" + "#" * 30 + "] 3/3 runs")


def test_the_same_seed_draws_the_same_runs() -> None:
    a, b = run(RunSpec(None, 0, seed=11, boxes=1)), run(RunSpec(None, 0, seed=11, boxes=1))
    assert (a.start, a.goal, a.boxes, a.result) == (b.start, b.goal, b.boxes, b.result)
    assert a.start != run(RunSpec(None, 1, seed=11)).start


def test_bad_options_are_refused(capsys: pytest.CaptureFixture[str]) -> None:
    # Usage errors: one line on stderr, exit code 2 (the parser's, as every usage error's).
    with pytest.raises(SystemExit) as runs:
        main(["sweep", "--runs", "0"])
    assert runs.value.code == 2 and "--runs: must be at least 1" in capsys.readouterr().err
    with pytest.raises(SystemExit) as no_map:
        main(["sweep", "--map", "/nonexistent.map"])
    assert no_map.value.code == 2 and "no map file" in capsys.readouterr().err
