"""Recording runs to MCAP and reading them back: with the mcap package's own reader, after an
interruption, compared with each other, and replayed in a real browser."""

from __future__ import annotations

import json
import math
import shutil
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

import dsh
from dsh.cli import main
from dsh.experiments.demo import run_demo
from dsh.record import messages as m
from dsh.record.recording import Recording, first_difference
from dsh.robot import Pose, Robot, SimRobot, sonar_points


class Logger(dsh.PerceptualSchema):
    """Keeps what the simulator had at each of its turns, to compare with the recording."""

    period = 0.1

    def __init__(self, robot: SimRobot) -> None:
        super().__init__("logger")
        self.robot = robot
        self.poses: dict[float, tuple[float, float, float]] = {}
        self.laser: dict[float, np.ndarray] = {}

    def iteration(self) -> None:
        t = round(self.now, 3)
        self.poses[t] = tuple(self.robot.true_pose())
        self.laser[t] = np.asarray(self.robot.laser())


def record_drive(path: Path, seconds: float = 3.0, seed: int = 2, **rates: float) -> Logger:
    robot = SimRobot.create(seed=seed, pose=(3.0, 6.0, 0.0))
    with dsh.Runtime(clock="virtual", seed=seed) as rt:
        robot.attach(rt)
        logger = rt.add(Logger(robot))
        rt.start(logger.name)
        rt.record(path, robot, **rates)
        robot.set_velocity(0.3, 0.2)
        rt.run(seconds)
    return logger


def test_a_recorded_run_reads_back_with_the_mcap_reader(tmp_path: Path) -> None:
    path = tmp_path / "drive.mcap"
    logger = record_drive(path, seconds=3.0)
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None, "a finished file has its summary"
        schemas = {c.topic: summary.schemas[c.schema_id] for c in summary.channels.values()}
        for topic, schema in m.CHANNELS.items():
            assert topic in schemas, f"channel {topic}"
            assert schemas[topic].name == schema["title"]
            assert schemas[topic].encoding == "jsonschema"
            assert json.loads(schemas[topic].data)["title"] == schema["title"]
        counts = {
            summary.channels[cid].topic: n
            for cid, n in summary.statistics.channel_message_counts.items()
        }
        # 10 Hz over 3 simulated seconds: 30 of each reading; one map.
        for topic in ("/robot/sonar", "/robot/laser", "/robot/true_pose", "/robot/odometry"):
            assert counts[topic] == 30, topic
        assert counts["/map"] == 1
        assert counts["/robot/camera"] == 1  # 0.2 Hz, from t = 0
        checked = 0
        topics = ["/robot/true_pose", "/robot/laser"]
        for _, channel, message in reader.iter_messages(topics=topics):
            t = round(message.log_time * 1e-9, 3)
            body = json.loads(message.data)
            if channel.topic == "/robot/true_pose":
                assert body["frame_id"] == "map"
                x, y, theta = m.planar(body["pose"])
                ex, ey, etheta = logger.poses[t]
                assert (x, y) == pytest.approx((ex, ey), abs=1e-9)
                assert math.isclose(math.cos(theta - etheta), 1.0, abs_tol=1e-12)
            else:
                assert body["start_angle"] == pytest.approx(-math.pi / 2)
                assert np.allclose(body["ranges"], logger.laser[t], atol=5e-4)  # to the mm
            checked += 1
        assert checked == 60
        mounts = json.loads(next(reader.iter_metadata()).metadata["sonar_poses"])
        for _, _, message in reader.iter_messages(topics=["/robot/sonar"]):
            body = json.loads(message.data)
            assert len(body["ranges"]) == 16
            echoes = sonar_points(body["ranges"], mounts)
            # Both the ranges and the points are written to the mm.
            assert np.allclose(body["points"], echoes, atol=1.5e-3), "the echo points of the ranges"


def test_the_laser_and_the_camera_are_recorded_at_their_own_rates(tmp_path: Path) -> None:
    path = tmp_path / "rates.mcap"
    logger = record_drive(path, seconds=2.0, laser_rate=2.5, camera_rate=0)
    recording = Recording(path)
    assert len(recording["/robot/sonar"].messages) == 20
    laser = recording["/robot/laser"]
    assert len(laser.messages) == 5, "every fourth sample"
    for t, message in zip(laser.times, laser.messages, strict=True):
        assert np.allclose(message["ranges"], logger.laser[round(t, 3)], atol=5e-4)
    assert "/robot/camera" not in recording.topics
    with pytest.raises(ValueError, match="laser_rate must be between 0 and rate"):
        record_drive(tmp_path / "bad.mcap", seconds=0.5, laser_rate=20)


def test_the_demo_records_what_it_did(tmp_path: Path) -> None:
    path = tmp_path / "demo.mcap"
    result = run_demo(out=None, record=str(path), limit=20.0)
    recording = Recording(path)
    assert recording.complete
    assert recording.duration == pytest.approx(min(result.simulated, 20.0), abs=0.15)
    assert recording.arbitrations()["gotopoint"] == result.arbitrations.get("gotopoint", 0)
    snap = recording.snapshot_at(10.0, since=0.0)
    assert snap.goal is not None and snap.route, "the goal and the planned route"
    assert {i.name for i in snap.hierarchy or []} >= {"navigate", "gotopoint", "sensors"}
    assert snap.camera is not None and snap.camera.shape == (240, 320, 3)
    assert any(e["type"] == "state" for e in snap.events)
    lines, boxes = recording.map_geometry() or (None, None)
    assert lines is not None and len(lines) > 10 and boxes is not None and len(boxes) >= 1


def test_an_interrupted_run_leaves_a_readable_file(tmp_path: Path) -> None:
    path = tmp_path / "interrupted.mcap"
    robot = SimRobot.create(seed=1)
    with pytest.raises(RuntimeError, match="mid-run"):
        with dsh.Runtime(clock="virtual", seed=1) as rt:
            robot.attach(rt)
            rt.record(path, robot)
            robot.set_velocity(0.2, 0.0)

            def fail() -> bool:
                if rt.now >= 12.0:
                    raise RuntimeError("mid-run")
                return False

            rt.run(30.0, until=fail)
    recording = Recording(path)
    assert recording.complete and 11.8 <= recording.duration <= 12.0
    # A crash that never wrote the end: the stream up to the cut is still read.
    cut = tmp_path / "cut.mcap"
    data = path.read_bytes()
    cut.write_bytes(data[: len(data) * 2 // 3])
    partial = Recording(cut)
    assert not partial.complete
    assert 0 < len(partial["/robot/sonar"].messages) <= len(recording["/robot/sonar"].messages)
    cut.write_bytes(b"not an mcap file")
    with pytest.raises(ValueError, match="not a dsh recording"):
        Recording(cut)


class Trolley(Robot):
    """A robot written in Python (as a network robot is, to the recorder): it rolls along x at
    0.5 m/s of runtime time, with no laser and no record of its commands."""

    def __init__(self) -> None:
        self.runtime: dsh.Runtime | None = None

    def _x(self) -> float:
        return 0.0 if self.runtime is None else 0.5 * self.runtime.now

    def sonar(self) -> np.ndarray:
        return np.full(16, 2.0)

    def sonar_poses(self) -> np.ndarray:
        return np.array([(0.1, 0.0, math.radians(a)) for a in range(0, 360, 360 // 16)])

    def odometry(self) -> Pose:
        return Pose(self._x(), 1.0, 0.0)

    def bumpers(self) -> np.ndarray:
        return np.zeros(10, dtype=bool)

    def stalled(self) -> bool:
        return False

    def laser(self) -> None:
        return None

    def camera(self) -> np.ndarray:
        return np.full((24, 32, 3), 200, dtype=np.uint8)

    def set_velocity(self, v: float, w: float) -> None:
        pass


def test_a_robot_written_in_python_is_recorded_through_its_methods(tmp_path: Path) -> None:
    path = tmp_path / "trolley.mcap"
    robot = Trolley()
    with dsh.Runtime(clock="virtual", seed=3) as rt:
        robot.runtime = rt
        rt.add(Ticker())  # something for the clock to do
        rt.start("ticker")
        rt.record(path, robot)
        rt.run(2.0)
    recording = Recording(path)
    odometry = recording["/robot/odometry"]
    assert len(odometry.messages) == 20
    for t, message in zip(odometry.times, odometry.messages, strict=True):
        x, y, _ = m.planar(message["pose"])
        assert (x, y) == pytest.approx((0.5 * t, 1.0), abs=1e-9)
    assert len(recording["/robot/camera"].messages) == 1  # 0.2 Hz over 2 s from t = 0
    assert "/robot/laser" not in recording.topics and "/robot/cmd_vel" not in recording.topics
    assert "/robot/true_pose" not in recording.topics and not recording.has_true_pose
    assert len(recording["/robot/sonar"].messages[0]["points"]) == 16


class Ticker(dsh.PerceptualSchema):
    period = 0.05

    def __init__(self) -> None:
        super().__init__("ticker")

    def iteration(self) -> None:
        pass


def test_two_equal_runs_record_equal_messages_and_other_seeds_do_not(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a, b, c = tmp_path / "a.mcap", tmp_path / "b.mcap", tmp_path / "c.mcap"
    record_drive(a, seed=4)
    record_drive(b, seed=4)
    record_drive(c, seed=5)
    assert first_difference(Recording(a), Recording(b)) is None
    assert main(["replay", str(a), "--diff", str(b)]) == 0
    assert "no difference" in capsys.readouterr().out
    found = first_difference(Recording(a), Recording(c))
    assert found is not None and "/robot/" in found
    assert main(["replay", str(a), "--diff", str(c)]) == 1
    assert "first difference: " in capsys.readouterr().out


def test_replay_summary_lists_channels_and_arbitrations(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "demo.mcap"
    assert main(["demo", "--headless", "--record", str(path)]) == 0, "the demo reaches its goal"
    run = capsys.readouterr().out
    counted = [line for line in run.splitlines() if line.startswith("arbitrations per level:")]
    assert counted and counted[0].startswith("arbitrations per level: gotopoint: "), run
    assert main(["replay", str(path), "--summary"]) == 0
    out = capsys.readouterr().out
    assert "/robot/sonar" in out and "dsh.Sonar" in out and "foxglove.LaserScan" in out
    assert counted[0] in out.splitlines(), "the recording has every arbitration of the run"
    assert main(["replay", str(tmp_path / "missing.mcap")]) == 2


# --- the replay viewer in a real browser ---------------------------------------------------


@pytest.mark.parametrize("profile", ["json", "ros2"])
def test_replay_in_a_real_browser(tmp_path: Path, profile: str) -> None:
    sync_api = pytest.importorskip("playwright.sync_api")
    from test_viewer import ROBOT_XY, free_port, launch_chromium

    from dsh.viewer.replay import Replay

    path = tmp_path / "demo.mcap"
    run_demo(out=None, record=str(path), record_profile=profile, limit=20.0)
    recording = Recording(path)
    with Replay(recording, port=free_port(), paused=True) as replay:
        with sync_api.sync_playwright() as p:
            browser = launch_chromium(p, tmp_path / "chromium-profile")
            try:
                page = browser.new_page()
                page.goto(replay.url)
                page.wait_for_selector("canvas", timeout=30_000)
                page.wait_for_function(
                    "() => window.__viserMutable && window.__viserSceneTree && "
                    "'/robot/sonar' in window.__viserSceneTree.getState()",
                    timeout=30_000,
                )
                page.wait_for_function(f"() => ({ROBOT_XY})() !== null", timeout=30_000)
                for t in (15.0, 5.0):  # forwards, then back
                    replay.seek(t)
                    want = recording.snapshot_at(t, camera=False)
                    assert want.true_pose is not None
                    x, y, _ = want.true_pose
                    page.wait_for_function(
                        f"() => {{ const p = ({ROBOT_XY})(); "
                        f"return p && Math.hypot(p[0] - {x}, p[1] - {y}) < 0.01; }}",
                        timeout=15_000,
                    )
                    states = {i.name: i.state.value for i in want.hierarchy or []}
                    page.wait_for_function(
                        "want => Object.entries(want).every(([k, v]) => { const e = "
                        'document.querySelector(`#dsh-hierarchy [data-schema="${k}"]`); '
                        "return e && e.dataset.state === v; })",
                        arg=states,
                        timeout=15_000,
                    )
                # The slider in the page seeks: End takes it to the end of the recording.
                thumb = page.get_by_role("slider").last
                thumb.focus()
                thumb.press("End")
                deadline = time.monotonic() + 15
                while replay.t < recording.end - 0.05 and time.monotonic() < deadline:
                    time.sleep(0.05)
                assert replay.t == pytest.approx(recording.end, abs=0.05), "the slider seeks"
                x, y, _ = recording.snapshot_at(replay.t, camera=False).true_pose or (0, 0, 0)
                page.wait_for_function(
                    f"() => {{ const p = ({ROBOT_XY})(); "
                    f"return p && Math.hypot(p[0] - {x}, p[1] - {y}) < 0.01; }}",
                    timeout=15_000,
                )
            finally:
                browser.close()
        assert replay.errors == 0
    assert shutil.which("chromium") or Path("/usr/bin/chromium").exists()
