"""The main job: ``dsh demo`` drives to its goal and says how it went."""

from __future__ import annotations

from pathlib import Path

import pytest

from dsh.cli import main
from dsh.experiments.demo import DemoResult, run_demo


def test_demo_headless_reaches_the_goal_with_a_summary(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo", "--headless"]) == 0
    out = capsys.readouterr().out
    assert "result: reached" in out and "collisions: 0" in out
    assert "active: navigate > gotopoint >" in out, "progress shows the ACTIVE branch"
    # The crate and the passer-by the planner does not know: the paper's level at work.
    assert "control: followwall" in out and "control: advance" in out
    assert "control: stop" in out, "the passer-by is suddenly close"
    assert "arbitrations per level: gotopoint:" in out
    assert "control switches: advance:" in out and "followwall:" in out
    replans = int(out.split("replans: ")[1].split()[0])
    simulated = float(out.split("simulated time: ")[1].split()[0])
    assert replans >= 1 and simulated < 55.0, (replans, simulated)


def test_demo_result_fields() -> None:
    r = run_demo(goal="Far office", out=None)
    assert r.reached and r.collisions == 0 and r.errors == 0
    assert r.switches.get("followwall", 0) >= 1 and r.arbitrations.get("gotopoint", 0) >= 1
    quiet = run_demo(goal="Far office", out=None, unmapped=0, passerby=False)
    assert quiet.reached and quiet.simulated < r.simulated, "the crate costs a detour"
    assert 10.0 < r.path_length < 40.0
    assert r.simulated < 300.0


def test_demo_exit_codes_for_unreachable_and_bad_goals(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo", "--headless", "--goal", "40,40", "--limit", "30"]) == 1
    assert "result: unreachable" in capsys.readouterr().out
    assert main(["demo", "--headless", "--goal", "Nowhere"]) == 2
    assert "Nowhere" in capsys.readouterr().out
    assert main(["demo", "--headless", "--goal", "1,x"]) == 2


def test_demo_on_a_real_map(shared_maps: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert (
        main(["demo", "--headless", "--map", str(shared_maps / "AMROffice.map"), "--goal", "room1"])
        == 0
    )
    assert "result: reached" in capsys.readouterr().out


def test_demo_drives_to_a_new_goal_when_asked_again() -> None:
    runtimes: list[object] = []
    asked: list[str] = []

    def again(result: DemoResult) -> bool:
        asked.append(result.result)
        if len(asked) == 1:
            runtimes[0].start("navigate", goal=[2.5, 2.0])  # type: ignore[attr-defined]
            return True
        return False

    r = run_demo(out=None, on_start=lambda rt, robot: runtimes.append(rt), again=again)
    assert asked == ["reached", "reached"]
    assert r.reached and r.goal == (2.5, 2.0), "the result is the new goal's"


def test_ctrl_c_quits_the_demo_and_its_viewer_in_one_line(tmp_path: Path) -> None:
    import os
    import signal
    import socket
    import subprocess
    import sys
    import time

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    # As from a terminal: Ctrl-C signals the whole foreground process group.
    child = subprocess.Popen(
        [sys.executable, "-m", "dsh.cli", "demo", "--view-port", str(port), "--clock", "wall"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        assert child.stdout is not None
        deadline = time.monotonic() + 60
        line = ""
        while "viewer:" not in line and time.monotonic() < deadline:
            line = child.stdout.readline()
        assert "viewer:" in line, "the demo opened its viewer"
        time.sleep(1.0)
        os.killpg(child.pid, signal.SIGINT)
        _, err = child.communicate(timeout=30)
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
    assert child.returncode == 130
    assert "Traceback" not in err, err
    assert err.strip() == "interrupted"
