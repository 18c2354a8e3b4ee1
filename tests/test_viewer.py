"""The browser viewer: geometry from a map, the hierarchy panel, pacing, and a real browser."""

from __future__ import annotations

import dataclasses
import math
import os
import shutil
import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO

import dsh
from dsh import sim
from dsh.experiments.demo import DemoResult, run_demo
from dsh.robot import Pose, Robot, SimRobot
from dsh.runtime import SchemaInfo
from dsh.state import State
from dsh.viewer import Pacer, View, geometry
from dsh.viewer.hierarchy import Timeline, active_branch, arbitrations_html, hierarchy_html
from dsh.viewer.mapfile import data_points

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
]


def signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Positive for a closed mesh whose faces all point outwards."""
    a, b, c = (vertices[faces[:, k]].astype(np.float64) for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


# --- geometry -------------------------------------------------------------------------------


@pytest.fixture(autouse=True)
def _a_viewer_is_on(monkeypatch: pytest.MonkeyPatch) -> None:
    """These tests open viewers: DSH_HEADLESS (which turns every viewer off) does not apply."""
    monkeypatch.delenv("DSH_HEADLESS", raising=False)


def test_dsh_headless_turns_a_view_off(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("DSH_HEADLESS", "1")
    robot = SimRobot.create(seed=0)
    with dsh.Runtime(clock="virtual") as rt:
        robot.attach(rt)
        with View(rt, robot, port=free_port()) as view:
            assert view.headless and "DSH_HEADLESS" in view.url
            assert view.until() is False and view.wait_for_goal() is False
            assert not hasattr(view, "_server")  # no server process was started
            rt.observe(view)
            rt.run(1.0)  # not paced: a virtual second takes no wall-clock second
    assert rt.now == pytest.approx(1.0)


def test_walls_become_closed_boxes_of_the_right_size() -> None:
    lines = np.array([[0.0, 0.0, 4.0, 0.0], [1.0, 1.0, 1.0, 3.0], [2.0, 2.0, 2.0, 2.0]])
    v, f = geometry.wall_mesh(lines, height=0.8, thickness=0.1)
    assert v.shape == (16, 3) and f.shape == (24, 3), "two walls, the zero-length one dropped"
    assert f.max() < len(v) and f.dtype == np.uint32
    assert np.allclose(np.unique(v[:, 2]), [0.0, 0.8])
    first = v[:8]
    assert np.allclose(first[:, 0].min(), 0.0) and np.allclose(first[:, 0].max(), 4.0)
    assert np.allclose(sorted(set(np.round(first[:, 1], 6))), [-0.05, 0.05])
    expected = (4.0 * 0.1 + 2.0 * 0.1) * 0.8
    assert signed_volume(v, f) == pytest.approx(expected, rel=1e-5), "outward faces, full size"


def test_boxes_face_outwards_whatever_their_winding() -> None:
    square = np.array([[0, 0], [2, 0], [2, 1], [0, 1]], dtype=np.float64)
    for box in (square, square[::-1]):
        v, f = geometry.box_mesh(box[None], height=0.5)
        assert v.shape == (8, 3) and f.shape == (12, 3)
        assert signed_volume(v, f) == pytest.approx(1.0, rel=1e-5)


def test_the_built_in_office_walls_and_boxes() -> None:
    world = sim.World()
    v, f = geometry.wall_mesh(world.lines())
    assert len(v) == 8 * len(world.lines()) and len(f) == 12 * len(world.lines())
    bv, bf = geometry.box_mesh(world.boxes())
    assert len(bv) == 8 * len(world.boxes())
    assert signed_volume(bv, bf) > 0


def test_data_points_read_in_metres_and_garbage_counted(tmp_path: Path) -> None:
    path = tmp_path / "m.map"
    path.write_text(
        "2D-Map\nMinPos: 0 0\nLINES\n0 0 1000 0\nDATA\n1500 -250\nnot a point\n3000 4000\n"
        "nan 1\n1 2 3\n"
    )
    points, skipped = data_points(path)
    assert points.tolist() == [[1.5, -0.25], [3.0, 4.0]]
    assert skipped == 3
    thinned, _ = data_points(path, limit=1)
    assert len(thinned) == 1
    assert geometry.points_3d(points).shape == (2, 3)


def test_data_points_of_a_real_map(shared_maps: Path) -> None:
    points, skipped = data_points(shared_maps / "AMROffice.map")
    assert len(points) == 23181 and skipped == 0, "NumPoints in the header"
    assert points.min(axis=0) == pytest.approx([-11.676, -4.389], abs=1e-3), "MinPos"


def test_sonar_cones_reach_the_range_and_colour_by_it() -> None:
    poses = np.array([[0.1, 0.0, 0.0], [0.0, 0.1, math.pi / 2]])
    points, colors = geometry.sonar_cones(poses, [0.5, 5.0], max_range=5.0)
    assert points.shape == (6, 2, 3) and colors.shape == (6, 2, 3)
    far_edge = points[0, 1, :2] - poses[0, :2]
    assert np.hypot(*far_edge) == pytest.approx(0.5, rel=1e-5)
    near, far = colors[0, 0], colors[3, 0]
    assert near[0] > near[1], "a close echo is red"
    assert far[1] > far[0], "nothing near is green"


def test_laser_points_drop_the_misses() -> None:
    pts = geometry.laser_points([1.0, 40.0, 2.0], fov=math.pi, max_range=32.0)
    assert pts.shape == (2, 3)
    assert pts[0, :2] == pytest.approx([0.0, -1.0], abs=1e-6), "the first reading is to the right"
    assert pts[1, :2] == pytest.approx([0.0, 2.0], abs=1e-6)


def test_floor_hit_of_a_click_ray() -> None:
    assert geometry.floor_hit((0, 0, 10), (1, 0, -1)) == pytest.approx((10.0, 0.0))
    assert geometry.floor_hit((0, 0, 10), (1, 0, 1)) is None, "looking up"
    assert geometry.floor_hit((0, 0, 10), (math.nan, 0, -1)) is None
    assert geometry.floor_hit(("a", 0, 1), (0, 0, -1)) is None
    assert geometry.floor_hit((0, 0), (0, 0, -1)) is None


def test_pioneer_model_has_body_wheels_and_a_disc_per_sonar() -> None:
    poses = sim.World().add_robot().sonar_poses()
    parts = geometry.pioneer(poses)
    assert {"body", "deck", "wheels", "sonar_ring"} <= parts.keys()
    (v, f), _ = parts["sonar_ring"]
    assert len(v) == 8 * len(poses)
    (v, f), _ = parts["body"]
    assert np.hypot(v[:, 0], v[:, 1]).max() < 0.3 and signed_volume(v, f) > 0
    (v, f), _ = parts["wheels"]
    assert v[:, 2].min() == pytest.approx(0.0, abs=1e-6), "wheels stand on the floor"
    assert signed_volume(v, f) > 0


# --- hierarchy panel ------------------------------------------------------------------------


def info(name: str, state: State, parent: str | None, depth: int, kind: str = "motor"):
    return SchemaInfo(
        name, kind, state, parent, [], 0.1, {"k": 1.5}, False, None, False, False, 10, 0, depth
    )  # type: ignore[arg-type]


def test_active_branch_and_states_in_the_panel() -> None:
    infos = [
        info("navigate", State.ACTIVE, None, 0),
        info("gotopoint", State.ACTIVE, "navigate", 1),
        info("stop", State.CHECKING, "gotopoint", 2),
        info("advance", State.ACTIVE, "gotopoint", 2),
        info("sensors", State.ACTIVE, "navigate", 1, kind="perceptual"),
    ]
    assert active_branch(infos) == {"navigate", "gotopoint", "advance"}
    infos[1] = info("gotopoint", State.READY, "navigate", 1)
    assert active_branch(infos) == {"navigate"}, "an ACTIVE leaf under a READY parent is cut"
    html = hierarchy_html(infos, {"stop": 10.0})
    assert 'data-schema="stop" data-state="CHECKING"' in html
    assert "10.0 Hz" in html and "k=1.50" in html
    assert "dsh-region" not in html, "no region line for schemas without a declarative one"
    infos[2] = dataclasses.replace(infos[2], region="obstacle.distance < 0.2", region_value=True)
    assert "region obstacle.distance &lt; 0.2: true" in hierarchy_html(infos, {})


def test_the_panel_shows_the_declared_parameters_nobody_gave_at_their_defaults() -> None:
    from dsh.behaviors import gotopoint_schemas
    from dsh.snapshot import Reader

    robot = SimRobot.create(seed=0)
    with dsh.Runtime(clock="virtual") as rt:
        robot.attach(rt)
        for schema in gotopoint_schemas(robot):
            rt.add(schema)
        rt.start("gotopoint", target=[3.0, 6.0], speed=0.3)
        rt.run(0.5)
        snap = Reader(rt, robot).take(hierarchy=True)
    assert snap.hierarchy is not None
    (gotopoint,) = [i for i in snap.hierarchy if i.name == "gotopoint"]
    assert gotopoint.params["speed"] == 0.3 and "speed" not in gotopoint.defaults
    assert gotopoint.defaults["follow_distance"] == 1.0 and "target" not in gotopoint.defaults
    html = hierarchy_html(snap.hierarchy, {})
    assert "defaults: tolerance=0.15" in html and "follow_distance=1" in html


def test_timeline_spans_per_level() -> None:
    tl = Timeline(window=10.0)
    tl.learn(
        [
            info("stop", State.CHECKING, "gotopoint", 2),
            info("advance", State.ACTIVE, "gotopoint", 2),
        ]
    )
    events = [
        {"type": "state", "t": 1.0, "schema": "advance", "from": "READY", "to": "ACTIVE"},
        {"type": "state", "t": 3.0, "schema": "advance", "from": "ACTIVE", "to": "CHECKING"},
        {"type": "state", "t": 3.0, "schema": "stop", "from": "READY", "to": "ACTIVE"},
    ]
    tl.feed(events, now=4.0)
    assert tl.spans["gotopoint"] == [(1.0, "advance"), (3.0, None), (3.0, "stop")]
    html = tl.html(4.0)
    assert "advance 1.0-3.0 s" in html and "stop 3.0-4.0 s" in html
    tl.feed([], now=20.0)
    assert tl.spans["gotopoint"] == [(3.0, "stop")], "spans older than the window go"


def test_arbitrations_say_why_and_who_won() -> None:
    event = {
        "t": 34.1,
        "type": "arbitration",
        "level": "gotopoint",
        "situation": "overlap",
        "candidates": ["stop", "followwall"],
        "regions": {"stop": True, "followwall": True, "advance": False},
        "decision": "stop",
        "decider": "gotopoint",
        "escalated_by": [],
    }
    html = arbitrations_html([event, {**event, "situation": "absence", "escalated_by": ["x"]}])
    assert "overlap: [stop, followwall] &rarr; <b>stop</b>" in html
    assert "absence escalated by x" in html
    assert "advance=F" in html
    assert "no arbitration yet" in arbitrations_html([])


# --- pacing ---------------------------------------------------------------------------------


class Ticker(dsh.PerceptualSchema):
    period = 0.1

    def iteration(self) -> None:
        pass


def test_pause_step_and_resume_a_virtual_run(vrt: dsh.Runtime) -> None:
    vrt.add(Ticker("ticker"))
    vrt.start("ticker")
    pacer = Pacer(vrt, speed=50.0)
    pacer.pause()
    runner = threading.Thread(target=lambda: vrt.run(2.0, until=pacer.until))
    runner.start()
    time.sleep(0.3)
    assert vrt.now == 0.0, "paused: the virtual clock holds"
    pacer.step(0.5)
    deadline = time.monotonic() + 10
    while vrt.now < 0.5 and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(0.2)
    assert 0.5 <= vrt.now < 0.7, "a step runs 0.5 s, then holds"
    assert runner.is_alive()
    pacer.resume()
    runner.join(timeout=10)
    assert not runner.is_alive() and vrt.now == pytest.approx(2.0)
    with pytest.raises(ValueError, match="speed"):
        pacer.speed = 0.0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_goals_from_the_user_are_checked(vrt: dsh.Runtime) -> None:
    robot = SimRobot.create()
    from dsh.behaviors import GridPlanner, navigate_schemas

    for schema in navigate_schemas(robot, GridPlanner.from_world(robot.world)):
        vrt.add(schema)
    with View(vrt, robot, port=free_port()) as view:
        assert "not set" in view.goal_from_text("3,x")
        assert "no 'navigate' schema is running" in view.goal_from_text("3,4")
        vrt.start("navigate", goal=[9.5, 11.0])
        assert "off the map" in view.goal_from_text("300,4")
        assert "not set" in view.goal_from_text("nan,4")
        assert view.goal_from_text("3, 4") == "navigate to 3.00, 4.00"
        assert vrt["navigate"].params["goal"] == [3.0, 4.0]


def test_dsh_view_runs_a_script_with_the_viewer(capsys: pytest.CaptureFixture[str]) -> None:
    from dsh.cli import main

    script = str(Path(__file__).resolve().parent.parent / "examples" / "levels.py")
    port = free_port()
    args = ["view", "--exit", "--view-port", str(port), "--speed", "50", script]
    assert main([*args, "--duration", "5"]) == 0
    out = capsys.readouterr().out
    assert f"viewer: http://127.0.0.1:{port}" in out
    assert "mission" in out, "the script ran to its summary"
    assert dsh.Runtime.run.__name__ == "run" and dsh.Runtime.run.__qualname__ == "Runtime.run"
    assert main(["view", "--exit", "--view-port", str(port), "/nonexistent.py"]) == 2


def test_snapshots_see_the_other_robots_of_the_world(vrt: dsh.Runtime) -> None:
    from dsh.snapshot import Reader

    robot = SimRobot.create()
    other = robot.world.add_robot(pose=(5.0, 5.0, 1.0))
    snap = Reader(vrt, robot).take(camera=False)
    assert snap.others == [tuple(other.pose)]
    assert snap.true_pose == tuple(robot.true_pose()) and snap.camera is None
    assert snap.hierarchy == [] and snap.goal is None, "nothing awake yet"


class OdometryOnlyRobot(Robot):
    """A robot as the network backend sees it: odometry and sonar, no true pose, no map."""

    def __init__(self) -> None:
        self.pose = Pose(1.0, 2.0, 0.5)

    def sonar(self):
        return np.full(16, 2.0)

    def sonar_poses(self):
        return sim.World().add_robot().sonar_poses()

    def odometry(self) -> Pose:
        return self.pose

    def bumpers(self):
        return np.zeros(10, dtype=bool)

    def stalled(self) -> bool:
        return False

    def laser(self):
        return None

    def camera(self):
        return None

    def set_velocity(self, v: float, w: float) -> None:
        pass


def test_a_robot_without_true_pose_or_map(vrt: dsh.Runtime) -> None:
    import viser

    from dsh.snapshot import Reader
    from dsh.viewer.panels import Panels
    from dsh.viewer.scene import Scene

    robot = OdometryOnlyRobot()
    snap = Reader(vrt, robot).take()
    assert snap.odometry == (1.0, 2.0, 0.5) and snap.true_pose is None and snap.others == []
    assert snap.laser is None and snap.camera is None
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        scene = Scene(server, sonar_poses=robot.sonar_poses(), has_true_pose=False)
        assert scene.ghost is None, "no ghost without a true pose"
        controls = Pacer(vrt)
        panels = Panels(server, controls, set_goal=lambda text, cid: None)
        scene.update(snap)
        panels.update(snap, vrt.clock, paused=False)
        assert tuple(scene.robot.position) == pytest.approx((1.0, 2.0, 0.0)), "at odometry"
        assert len(scene.sonar.points) == 3 * 16
    finally:
        server.stop()


# --- a real browser -------------------------------------------------------------------------


def launch_chromium(p, user_data: Path):
    if not os.path.exists(CHROMIUM) and not shutil.which("chromium"):
        message = "chromium is not installed (.ci/run installs it with apt-get)"
        if os.environ.get("CI") == "true":
            pytest.fail(message)  # CI must run the browser test, not skip it
        pytest.skip(message)
    try:
        return p.chromium.launch_persistent_context(
            str(user_data),
            executable_path=CHROMIUM,
            headless=True,
            args=CHROMIUM_ARGS,
            viewport={"width": 1280, "height": 800},
        )
    except Exception as e:  # noqa: BLE001 - any launch failure means no browser here
        pytest.skip(f"chromium cannot be launched: {e}")


ROBOT_XY = (
    "() => { const o = window.__viserMutable.nodeRefFromName['/robot']; "
    "return o ? [o.position.x, o.position.y] : null; }"
)


def _wait_until(condition, what: str, timeout: float = 15.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, what
        time.sleep(0.05)


def test_demo_in_a_real_browser(tmp_path: Path) -> None:
    sync_api = pytest.importorskip("playwright.sync_api")
    views: list[View] = []
    results: list[DemoResult] = []

    def attach(rt: dsh.Runtime, robot: SimRobot) -> None:
        views.append(View(rt, robot, port=free_port(), speed=2.0))

    def demo() -> None:
        results.append(
            run_demo(out=None, on_start=attach, pace=lambda: views[0].until(), limit=120)
        )

    runner = threading.Thread(target=demo)
    runner.start()
    try:
        deadline = time.monotonic() + 20
        while not views and runner.is_alive() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert views, "the demo attached a viewer"
        view = views[0]
        with sync_api.sync_playwright() as p:
            browser = launch_chromium(p, tmp_path / "chromium-profile")
            try:
                page = browser.new_page()
                page.goto(view.url)
                page.wait_for_selector("canvas", timeout=30_000)
                page.wait_for_function(
                    "() => window.__viserSceneTree && "
                    "'/robot/sonar' in window.__viserSceneTree.getState()",
                    timeout=30_000,
                )
                nodes = page.evaluate("() => Object.keys(window.__viserSceneTree.getState())")
                for name in (
                    "/map/walls",
                    "/map/boxes",
                    "/robot",
                    "/robot/body",
                    "/robot/sonar",
                    "/robot/sonar_ring",
                    "/ghost",
                    "/goal",
                ):
                    assert name in nodes, f"{name} in the page's scene tree"
                page.wait_for_function(f"() => ({ROBOT_XY})() !== null", timeout=15_000)
                first = page.evaluate(ROBOT_XY)
                page.wait_for_function(
                    f"() => {{ const p = ({ROBOT_XY})(); "
                    f"return Math.hypot(p[0] - {first[0]}, p[1] - {first[1]}) > 0.2; }}",
                    timeout=30_000,
                )
                page.wait_for_selector('#dsh-hierarchy [data-schema="followwall"]', timeout=15_000)
                panel = page.inner_text("#dsh-hierarchy")
                states = page.evaluate(
                    "() => Object.fromEntries([...document.querySelectorAll("
                    "'#dsh-hierarchy [data-schema]')]"
                    ".map(e => [e.dataset.schema, e.dataset.state]))"
                )
                for child in ("stop", "followwall", "advance"):
                    assert child in panel, f"gotopoint's child {child} in the hierarchy panel"
                    assert states[child] in {"CHECKING", "READY", "ACTIVE"}
                assert list(states.values()).count("ACTIVE") >= 3
                # Pause holds the virtual clock; Step runs it 0.1 s; unticking Pause resumes.
                page.get_by_role("checkbox").first.click()
                _wait_until(lambda: view.pacer.paused, "the Pause box pauses the run")
                time.sleep(0.3)
                held = view.runtime.now
                time.sleep(0.5)
                assert view.runtime.now == held, "paused: the virtual clock holds"
                page.get_by_role("button", name="Step 0.1 s").click()
                _wait_until(lambda: view.runtime.now >= held + 0.1, "Step advances the clock")
                page.get_by_role("checkbox").first.click()
                _wait_until(lambda: not view.pacer.paused, "unticking Pause resumes")
                out = tmp_path / "viewer.png"
                page.screenshot(path=str(out))
                assert out.stat().st_size > 10_000
                if os.environ.get("DSH_UPDATE_SCREENSHOT") == "1":
                    # The README's picture: `DSH_UPDATE_SCREENSHOT=1 pytest -k real_browser`,
                    # then commit docs/img/viewer.png when the viewer changed.
                    # Without the browser's notice of software WebGL (a headless one's).
                    page.evaluate(
                        "() => document.querySelectorAll('.mantine-Notification-root')"
                        ".forEach(n => { if (n.textContent.includes('WebGL')) "
                        "n.style.display = 'none'; })"
                    )
                    time.sleep(1.0)
                    page.screenshot(path=str(REPO / "docs" / "img" / "viewer.png"))
                # A click on the floor sends navigate there: the view starts centred on the
                # map, so the middle of the canvas is near the map's centre.
                navigate = view.runtime["navigate"]
                first_goal = navigate.params["goal"]
                box = page.locator("canvas").first.bounding_box()
                page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
                deadline = time.monotonic() + 15
                while navigate.params["goal"] == first_goal and time.monotonic() < deadline:
                    time.sleep(0.1)
                clicked = navigate.params["goal"]
                assert clicked != first_goal, "the click set a goal"
                assert clicked == pytest.approx([10.0, 6.0], abs=2.0)
                page.get_by_text("navigate to", exact=False).first.wait_for(timeout=10_000)
                view.set_goal(*first_goal)  # and back, so that the run ends at its goal
            finally:
                browser.close()
        assert view.errors == 0
    finally:
        for view in views:
            view.close()
        runner.join(timeout=60)
    # The run must come back once the viewer is closed. Whether the robot also reached the
    # goal after the detour the click sent it on depends on where the click landed (near the
    # corridor's crate, some routes end in the 120 s limit): reaching is the headless tests' job.
    assert results, "closing the viewer lets the run finish"
    assert results[0].result in {"reached", "timeout", "unreachable"}
    assert results[0].errors == 0


def test_the_viewer_shows_localization_particles_and_estimate() -> None:
    import viser

    from dsh.behaviors import GridPlanner, navigate_schemas
    from dsh.snapshot import Reader
    from dsh.viewer.geometry import estimate_marks
    from dsh.viewer.panels import Panels
    from dsh.viewer.scene import Scene

    # The ellipse is 2 sigma of the position: 0.2 m and 0.1 m for variances 0.01 and 0.0025.
    marks = estimate_marks((1.0, 2.0, 0.0), np.diag([0.01, 0.0025, 0.001]))
    ring = marks[:-1, 0, :2]
    assert np.hypot(*(ring - (1.0, 2.0)).T).max() == pytest.approx(0.2, abs=1e-3)
    assert np.hypot(*(ring - (1.0, 2.0)).T).min() == pytest.approx(0.1, abs=2e-3)
    robot = SimRobot.create(seed=1, odometry_error="worn_pioneer")
    with dsh.Runtime(clock="virtual", seed=1) as rt:
        robot.attach(rt)
        for s in navigate_schemas(robot, GridPlanner.from_world(robot.world), localize="laser"):
            rt.add(s)
        rt.start("navigate", goal=[14.0, 6.0])
        rt.run(3.0)
        snap = Reader(rt, robot).take()
        assert snap.estimate is not None and snap.particles is not None
        assert snap.particles.shape[1] == 3 and len(snap.particles) >= 50
        assert snap.covariance is not None and snap.covariance.shape == (3, 3)
        true = robot.true_pose()
        assert math.hypot(snap.estimate[0] - true.x, snap.estimate[1] - true.y) < 0.2
        server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
        try:
            scene = Scene(server, sonar_poses=robot.sonar_poses(), has_true_pose=True)
            panels = Panels(server, Pacer(rt), set_goal=lambda text, cid: None)
            scene.update(snap)
            panels.update(snap, rt.clock, paused=False)
            assert scene.particles.visible and len(scene.particles.points) == len(snap.particles)
            assert scene.estimate.visible and len(scene.estimate.points) == 33
        finally:
            server.stop()
