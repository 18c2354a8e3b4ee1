"""ROS 2: the simulator as ROS 2 robots (``dsh serve --ros2``) and a ROS 2 robot behind
``open_robot("ros2")``, each against Eclipse Cyclone DDS (``dsh.benchmarks._cyclone``), the
benchmark, and the loopback default.

No DDS participant may start outside a network namespace of its own. Run normally, this
module has two tests: one re-runs the module inside ``loopback-netns`` (where the others
run) and one runs ``ros2_probe.py`` under ``loopback-netns --probe`` and asserts that not one
packet reached the probe interface. Inside the namespace (only ``lo``, and
``DSH_ROS2_NETNS=1``) the real tests run. A missing tool or a machine where it cannot make a
namespace skips the module, except under ``CI=true``, where it fails.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from dsh.benchmarks._cyclone import REPO, in_loopback_namespace, netns_tool

INSIDE = in_loopback_namespace() and os.environ.get("DSH_ROS2_NETNS") == "1"
HERE = Path(__file__).resolve()


def _namespace_runner() -> list[str]:
    """The command prefix that runs a command in a fresh loopback namespace."""
    if os.environ.get("DSH_ROS2_NETNS") == "1":
        pytest.fail("DSH_ROS2_NETNS=1 but this is no loopback-only namespace: not nesting")
    tool = netns_tool()
    problem = None
    if tool is None:
        problem = "loopback-netns is not found (../shared/tools or /work/shared/tools)"
    elif os.geteuid() != 0:
        problem = "loopback-netns needs root"
    if problem is not None:
        if os.environ.get("CI") == "true":
            pytest.fail(f"{problem}: CI must run the ROS 2 tests")
        pytest.skip(problem)
    return ["bash", str(tool)]


if not INSIDE:

    @pytest.mark.timeout(600)
    def test_the_ros2_suite_inside_a_loopback_namespace() -> None:
        env = dict(os.environ, DSH_ROS2_NETNS="1")
        command = [*_namespace_runner(), "--", sys.executable, "-m", "pytest", "-q"]
        command += ["-p", "no:cacheprovider", str(HERE)]
        r = subprocess.run(command, cwd=REPO, env=env, capture_output=True, text=True)
        print(r.stdout[-20000:], r.stderr[-5000:])
        assert r.returncode == 0, f"the ROS 2 tests failed inside the namespace:\n{r.stdout}"
        assert re.search(r"\b(\d+) passed\b", r.stdout), r.stdout
        assert " skipped" not in r.stdout, "no ROS 2 test may skip inside the namespace"

    def _probe(*args: str) -> int:
        """Packets ``ros2_probe.py`` sent to the probe interface."""
        command = [*_namespace_runner(), "--probe", "--", sys.executable]
        command += [str(HERE.parent / "ros2_probe.py"), *args]
        r = subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=100)
        assert r.returncode == 0, r.stdout + r.stderr
        assert "odometry received" in r.stdout, r.stdout
        sent = re.search(r"probe0 tx (\d+)", r.stderr)
        assert sent, r.stderr
        return int(sent.group(1))

    @pytest.mark.timeout(200)
    def test_the_loopback_default_sends_nothing_off_loopback() -> None:
        assert _probe() == 0, "packets off loopback with the default settings"
        # The control: on every interface, discovery does reach the probe.
        assert _probe("subnet") > 0

else:
    import numpy as np

    import dsh
    import dsh.benchmarks._cyclone as ros
    from dsh.robot import Ros2Robot, open_robot

    @pytest.fixture
    def peer() -> ros.Peer:
        return ros.Peer()

    def _serve(*extra: str, domain: int = 0) -> Iterator[subprocess.Popen[str]]:
        """``dsh serve --ros2`` as a user runs it (``ROS_DOMAIN_ID=domain``), until the test
        is over."""
        command = [sys.executable, "-m", "dsh.cli", "serve", "--ros2", "--sim-port", "0"]
        with subprocess.Popen(
            [*command, "--watchdog", "0.5", *extra],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=dict(os.environ, ROS_DOMAIN_ID=str(domain)),
        ) as p:
            assert p.stdout is not None
            lines = []
            for line in p.stdout:
                lines.append(line)
                if line.startswith("serving"):
                    break
            assert any(line.startswith(f"ros2 (domain {domain})") for line in lines), lines
            yield p
            p.terminate()
            rest, _ = p.communicate(timeout=10)
            assert p.returncode in (0, -15), "".join(lines) + rest

    @pytest.fixture
    def served() -> Iterator[subprocess.Popen[str]]:
        yield from _serve()

    @pytest.fixture
    def served_two() -> Iterator[subprocess.Popen[str]]:
        yield from _serve("--robots", "2")

    @pytest.fixture
    def served_in_domain_7() -> Iterator[subprocess.Popen[str]]:
        yield from _serve(domain=7)

    def _drive(writer: object, v: float, seconds: float, kind: type = ros.Twist) -> None:
        """Sends ``v`` every 100 ms for ``seconds``, as a teleop node does."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            twist = ros.Twist(linear=ros.Vector3(x=v))
            writer.write(twist if kind is ros.Twist else ros.TwistStamped(twist=twist))  # type: ignore[attr-defined]
            time.sleep(0.1)

    def _latest(reader: object, wait: float = 0.3) -> object:
        """The newest sample within ``wait`` s."""
        time.sleep(wait)
        samples = reader.take(N=256)  # type: ignore[attr-defined]
        assert samples, "nothing arrived"
        return samples[-1]

    def test_serve_publishes_scan_odom_tf_sonar_and_the_latched_map(served, peer) -> None:
        scan = ros.wait_for(peer.reader("/scan", ros.LaserScan, ros.SENSOR_DATA))
        assert len(scan.ranges) == 181 and scan.header.frame_id == "laser"
        assert math.isclose(scan.angle_min, -math.pi / 2, abs_tol=1e-6)
        assert math.isclose(scan.angle_max, math.pi / 2, abs_tol=1e-5)
        walls = [r for r in scan.ranges if math.isfinite(r)]
        assert walls and all(scan.range_min < r < scan.range_max for r in walls)
        odom = ros.wait_for(peer.reader("/odom", ros.Odometry, ros.DEFAULT))
        assert (odom.header.frame_id, odom.child_frame_id) == ("odom", "base_link")
        assert len(odom.pose.covariance) == 36
        tf = ros.wait_for(peer.reader("/tf", ros.TFMessage, ros.DEFAULT))
        pairs = {(t.header.frame_id, t.child_frame_id) for t in tf.transforms}
        assert pairs == {("odom", "base_link"), ("map", "odom")}
        # Latched: readers that join now still get what was published at the start.
        static = ros.wait_for(peer.reader("/tf_static", ros.TFMessage, ros.LATCHED))
        children = {t.child_frame_id for t in static.transforms}
        assert {"laser", "camera", "camera_optical", "sonar_0", "sonar_7"} <= children
        grid = ros.wait_for(peer.reader("/map", ros.OccupancyGrid, ros.LATCHED))
        assert grid.header.frame_id == "map"
        assert len(grid.data) == grid.info.width * grid.info.height > 10_000
        assert 100 in grid.data and 0 in grid.data
        assert math.isclose(grid.info.resolution, 0.05, rel_tol=1e-6)
        sonar = ros.wait_for(peer.reader("/sonar", ros.Range, ros.SENSOR_DATA))
        assert re.fullmatch(r"sonar_\d+", sonar.header.frame_id)
        assert sonar.radiation_type == 0 and sonar.max_range > sonar.min_range > 0
        image = ros.wait_for(peer.reader("/camera/image_raw", ros.Image, ros.SENSOR_DATA))
        assert (image.height, image.width, image.encoding) == (240, 320, "rgb8")
        assert image.step == 960 and len(image.data) == 240 * 960
        assert image.header.frame_id == "camera_optical" and len(set(image.data)) > 4

    def test_cmd_vel_drives_and_the_watchdog_stops_a_silent_commander(served, peer) -> None:
        odom = peer.reader("/odom", ros.Odometry, ros.DEFAULT)
        start = ros.wait_for(odom).pose.pose.position
        cmd = peer.writer("/cmd_vel", ros.Twist, ros.DEFAULT)
        _drive(cmd, 0.3, 1.5)
        moving = _latest(odom, 0.15)
        at = moving.pose.pose.position
        moved = math.hypot(at.x - start.x, at.y - start.y)
        assert moved > 0.2, moved
        assert moving.twist.twist.linear.x > 0.1
        # Silence: the watchdog (0.5 s) stops the robot, and it stays stopped.
        time.sleep(1.5)
        stopped = _latest(odom, 0.1)
        assert abs(stopped.twist.twist.linear.x) < 1e-6
        later = _latest(odom, 0.4)
        assert later.pose.pose.position.x == pytest.approx(stopped.pose.pose.position.x, abs=1e-6)

    def test_two_robots_have_two_namespaces(served_two, peer) -> None:
        odom0 = peer.reader("/robot0/odom", ros.Odometry, ros.DEFAULT)
        odom1 = peer.reader("/robot1/odom", ros.Odometry, ros.DEFAULT)
        root = peer.reader("/odom", ros.Odometry, ros.DEFAULT)
        a0 = ros.wait_for(odom0).pose.pose.position
        a1 = ros.wait_for(odom1).pose.pose.position
        ros.wait_for(peer.reader("/robot1/scan", ros.LaserScan, ros.SENSOR_DATA))
        ros.wait_for(peer.reader("/robot0/tf", ros.TFMessage, ros.DEFAULT))
        _drive(peer.writer("/robot1/cmd_vel", ros.Twist, ros.DEFAULT), 0.3, 1.2)
        b0 = _latest(odom0, 0.1).pose.pose.position
        b1 = _latest(odom1, 0.1).pose.pose.position
        assert math.hypot(b1.x - a1.x, b1.y - a1.y) > 0.15, "robot1 obeys /robot1/cmd_vel"
        assert math.hypot(b0.x - a0.x, b0.y - a0.y) < 1e-3, "robot0 does not"
        assert not root.take(N=16), "nothing at the root with two robots"

    def test_ros_domain_id_is_honoured(served_in_domain_7) -> None:
        ros.wait_for(ros.Peer(domain=7).reader("/odom", ros.Odometry, ros.DEFAULT))
        elsewhere = ros.Peer(domain=0).reader("/odom", ros.Odometry, ros.DEFAULT)
        with pytest.raises(TimeoutError):
            ros.wait_for(elsewhere, timeout=1.0)

    class CycloneRobot:
        """A ROS 2 robot written with Cyclone: a disc with a 360-beam laser and no sonar,
        publishing ``scan`` and ``odom`` at 20 Hz, reading ``cmd_vel``."""

        BEAMS = 360

        def __init__(self, peer: ros.Peer, namespace: str = "", stamped: bool = False) -> None:
            self.scan = peer.writer(f"{namespace}/scan", ros.LaserScan, ros.SENSOR_DATA)
            self.odom = peer.writer(f"{namespace}/odom", ros.Odometry, ros.DEFAULT)
            self.camera = peer.writer(f"{namespace}/camera/image_raw", ros.Image, ros.SENSOR_DATA)
            kind = ros.TwistStamped if stamped else ros.Twist
            self.cmd_vel = peer.reader(f"{namespace}/cmd_vel", kind, ros.DEFAULT)
            ranges = [1.0 + 0.01 * k for k in range(self.BEAMS)]
            ranges[10], ranges[11] = math.inf, math.nan
            self.ranges = ranges
            self.pose = (1.5, -0.5, 0.3)
            self.stop = threading.Event()
            self.thread = threading.Thread(target=self._run, daemon=True)
            self.thread.start()

        def _run(self) -> None:
            x, y, theta = self.pose
            q = ros.Quaternion(z=math.sin(theta / 2), w=math.cos(theta / 2))
            pose = ros.Pose(position=ros.Point(x=x, y=y), orientation=q)
            while not self.stop.wait(0.05):
                self.scan.write(ros.full_turn_scan(self.ranges, 0.1, 12.0))
                # Two rows of four BGR pixels, each row padded to 16 bytes.
                self.camera.write(
                    ros.Image(
                        height=2,
                        width=4,
                        encoding="bgr8",
                        step=16,
                        data=[*range(12), 0, 0, 0, 0, *range(100, 112), 0, 0, 0, 0],
                    )
                )
                self.odom.write(
                    ros.Odometry(
                        header=ros.Header(frame_id="odom"),
                        child_frame_id="base_link",
                        pose=ros.PoseWithCovariance(pose=pose),
                    )
                )

        def close(self) -> None:
            self.stop.set()
            self.thread.join()

    def test_a_cyclone_robot_is_read_and_driven_through_open_robot(peer) -> None:
        bot = CycloneRobot(peer)
        robot = open_robot("ros2")
        try:
            assert isinstance(robot, Ros2Robot)
            assert robot.odometry() == pytest.approx(bot.pose, abs=1e-9)
            deadline = time.monotonic() + 3
            while robot.laser() is None and time.monotonic() < deadline:
                time.sleep(0.02)
            ranges = robot.laser()
            assert ranges is not None and len(ranges) == 360
            mount, first, step = robot.laser_geometry(len(ranges))
            assert mount == (0.0, 0.0, 0.0) and robot.body_radius() == 0.25
            angles = first + step * np.arange(len(ranges))
            assert ranges[10] == ranges[11] == 12.0, "inf and NaN read as no return"
            assert ranges[0] == pytest.approx(1.0) and ranges[359] == pytest.approx(4.59)
            # float32 on the wire: angles to a few microradians.
            assert angles[0] == pytest.approx(-math.pi, abs=1e-5)
            assert angles[180] == pytest.approx(0.0, abs=1e-5)
            assert len(robot.sonar()) == 0 and robot.sonar_poses().shape == (0, 3)
            assert not robot.bumpers().any()
            while robot.camera() is None and time.monotonic() < deadline:
                time.sleep(0.02)
            image = robot.camera()
            assert image is not None and image.shape == (2, 4, 3)
            assert image[0, 0].tolist() == [2, 1, 0], "BGR turned into RGB"
            assert image[1, 3].tolist() == [111, 110, 109], "the row padding skipped"
            robot.set_velocity(0.2, -0.1)
            twist = ros.wait_for(bot.cmd_vel, accept=lambda t: t.linear.x > 0)
            assert (twist.linear.x, twist.angular.z) == (0.2, -0.1)
            robot.stop()
            ros.wait_for(bot.cmd_vel, accept=lambda t: t.linear.x == 0)
        finally:
            robot.close()
            bot.close()

    def test_a_schema_that_follows_the_robot_takes_a_turn_per_scan(peer) -> None:
        from dsh.behaviors.perception import LaserScan

        class Counting(LaserScan):
            period = 5.0  # alone: one turn in the second the test runs

            def __init__(self, robot: Ros2Robot, name: str) -> None:
                super().__init__(robot, name)
                self.turns = 0

            def iteration(self) -> None:
                self.turns += 1
                super().iteration()

        class Following(Counting):
            follows = ("robot",)

        bot = CycloneRobot(peer)  # 20 scans a second
        robot = Ros2Robot()
        try:
            with dsh.Runtime(clock="wall") as rt:
                robot.attach(rt)
                following = rt.add(Following(robot, "following"))
                alone = rt.add(Counting(robot, "alone"))
                rt.start("following")
                rt.start("alone")
                rt.run(1.0)
                assert alone.turns == 1, alone.turns
                assert following.turns >= 10, following.turns
                rt.release("following")
                rt.run(0.3)
                slept = following.turns
                rt.run(0.5)
                assert following.turns == slept, "a slept schema is not woken by scans"
        finally:
            robot.close()
            bot.close()

    def test_a_sonar_ring_is_read_in_its_frames_order_placed_by_tf_static(peer) -> None:
        # Three discs, as a robot publishes them: each reading in its disc's frame on one
        # topic, the mounts latched on tf_static under base_link; no echo is inf.
        mounts = {"sonar_10": (0.1, -0.2, -1.0), "sonar_2": (0.2, 0.0, 0.0)}
        mounts["sonar_9"] = (0.15, 0.1, 0.5)
        static = peer.writer("/tf_static", ros.TFMessage, ros.LATCHED)
        static.write(
            ros.TFMessage(
                transforms=[
                    ros.TransformStamped(
                        header=ros.Header(frame_id="base_link"),
                        child_frame_id=frame,
                        transform=ros.Transform(
                            translation=ros.Vector3(x=x, y=y),
                            rotation=ros.Quaternion(z=math.sin(t / 2), w=math.cos(t / 2)),
                        ),
                    )
                    for frame, (x, y, t) in mounts.items()
                ]
            )
        )
        sonar = peer.writer("/sonar", ros.Range, ros.SENSOR_DATA)
        readings = {"sonar_10": 1.25, "sonar_2": math.inf, "sonar_9": 0.5, "sonar_4": 2.0}
        bot = CycloneRobot(peer)
        robot = Ros2Robot()
        try:
            deadline = time.monotonic() + 3
            while len(robot.sonar()) < 3 and time.monotonic() < deadline:
                for frame, r in readings.items():
                    sonar.write(
                        ros.Range(header=ros.Header(frame_id=frame), max_range=5.0, range=r)
                    )
                time.sleep(0.05)
            # sonar_4 has no mount: left out; the others in natural order, inf read as 5 m.
            assert robot.sonar().tolist() == [5.0, 0.5, 1.25]
            poses = robot.sonar_poses()
            want = [mounts[f] for f in ("sonar_2", "sonar_9", "sonar_10")]
            assert poses.shape == (3, 3) and np.allclose(poses, want, atol=1e-6)
        finally:
            robot.close()
            bot.close()

    def test_a_compressed_camera_is_decoded_and_a_bad_file_counted(peer) -> None:
        import io

        from PIL import Image

        # A PNG (lossless: every pixel must come back) of a 3 x 5 gradient, as
        # image_transport's compressed publisher sends it; then a file that is not an image.
        pixels = np.arange(45, dtype=np.uint8).reshape(3, 5, 3) * 5
        png = io.BytesIO()
        Image.fromarray(pixels).save(png, format="PNG")
        topic = "/camera/image_raw/compressed"
        writer = peer.writer(topic, ros.CompressedImage, ros.SENSOR_DATA)
        bot = CycloneRobot(peer)
        robot = Ros2Robot(camera="compressed")
        try:
            assert robot.subscribed == {"scan", "odom", topic[1:], "sonar", "tf_static"}
            file = list(png.getvalue())
            deadline = time.monotonic() + 3
            while robot.camera() is None and time.monotonic() < deadline:
                writer.write(ros.CompressedImage(format="png", data=file))
                time.sleep(0.05)
            image = robot.camera()
            assert image is not None and np.array_equal(image, pixels)
            assert robot.camera() is image, "the same file is not decoded again"
            while robot.images_dropped == 0 and time.monotonic() < deadline + 3:
                writer.write(ros.CompressedImage(format="jpeg", data=list(b"not a jpeg")))
                time.sleep(0.05)
                robot.camera()
            assert robot.images_dropped >= 1 and robot.camera() is None
            with pytest.raises(ValueError, match="camera must be"):
                Ros2Robot(camera="mjpeg")  # type: ignore[arg-type]
        finally:
            robot.close()
            bot.close()

    def test_attention_subscribes_a_topic_only_while_someone_reads_it(peer) -> None:
        bot = CycloneRobot(peer)
        robot = Ros2Robot()
        try:
            everything = {"scan", "odom", "camera/image_raw", "sonar", "tf_static"}
            assert robot.subscribed == everything, "everything until a runtime attaches"
            robot.attach(None)
            assert robot.subscribed == frozenset()
            robot.attend("obstacle", ["laser", "sonar"])
            robot.attend("sensors", ["encoders"])
            assert robot.subscribed == {"scan", "odom", "sonar", "tf_static"}
            robot.ignore("obstacle")
            assert robot.subscribed == {"odom"}
            time.sleep(0.2)
            scans = robot.connection.stats()["scans"]
            odometry = robot.connection.stats()["odometry"]
            time.sleep(0.4)
            assert robot.connection.stats()["scans"] == scans, "no scans while ignored"
            assert robot.connection.stats()["odometry"] > odometry + 3
        finally:
            robot.close()
            bot.close()

    def test_the_rust_behaviours_read_and_drive_a_ros2_robot(peer) -> None:
        # gotopoint's Rust schemas (all but bumper contact, whose stall estimate is Python's)
        # read the connection in place and command it; their attention is the connection's.
        from dsh.behaviors import gotopoint_schemas

        bot = CycloneRobot(peer)
        robot = Ros2Robot()
        try:
            pool = gotopoint_schemas(robot)
            assert [s.name for s in pool if s._native() is None] == ["bumpers"]
            with dsh.Runtime(clock="wall") as rt:
                robot.attach(rt)
                for s in pool:
                    rt.add(s)
                start = robot.odometry()
                rt.start("gotopoint", target=[start.x + 1.0, start.y])
                rt.run(2.0)
                assert not rt.errors, rt.errors
                assert robot.subscribed >= {"scan", "odom"}, "the Rust collector attends"
                assert robot.command() != (0.0, 0.0), "the Rust motor schemas drive"
                rt.release("gotopoint")
                rt.run(0.5)
                assert robot.subscribed == frozenset()
        finally:
            robot.close()
            bot.close()

    def test_an_attached_runtime_publishes_its_hierarchy_and_trace(peer) -> None:
        import json

        from dsh.behaviors.perception import LaserScan

        bot = CycloneRobot(peer, "/bot2")
        robot = Ros2Robot("/bot2")
        hierarchy = peer.reader("/bot2/dsh/hierarchy", ros.String, ros.LATCHED)
        trace = peer.reader("/bot2/dsh/trace", ros.String, ros.DEFAULT)
        try:
            with dsh.Runtime(clock="wall") as rt:
                rt.add(LaserScan(robot))
                robot.attach(rt)
                rt.start("laser")
                rt.run(0.8)
                h = ros.wait_for(hierarchy, accept=lambda m: "laser" in m.data)
                names = [s["name"] for s in json.loads(h.data)["schemas"]]
                assert names == ["laser"]
                assert robot.subscribed == {"scan"}, "the laser schema attends to the scan"
                # The trace is volatile, as ROS topics are: what was published before the
                # reader matched is gone, so the event to see comes after.
                rt.release("laser")
                rt.run(0.4)

                def slept(m: ros.String) -> bool:
                    e = json.loads(m.data)
                    return e.get("type") == "state" and e.get("to") == "SLEPT"

                event = json.loads(ros.wait_for(trace, accept=slept).data)
                assert event["schema"] == "laser" and event["t"] > 0.5
                assert robot.subscribed == frozenset(), "asleep, it reads nothing"
        finally:
            robot.close()
            bot.close()

    def test_a_namespaced_robot_with_stamped_commands(peer) -> None:
        bot = CycloneRobot(peer, "/bot1", stamped=True)
        robot = Ros2Robot("/bot1", stamped=True)
        try:
            robot.set_velocity(0.1, 0.0)
            cmd = ros.wait_for(bot.cmd_vel, accept=lambda t: t.twist.linear.x > 0)
            assert cmd.header.frame_id == "base_link" and cmd.header.stamp.sec > 0
        finally:
            robot.close()
            bot.close()

    def test_no_robot_is_a_timeout_and_bad_names_are_refused() -> None:
        with pytest.raises(dsh.TimedOutError):
            Ros2Robot("/nobody", timeout=0.3)
        with pytest.raises(dsh.InvalidArgumentError):
            dsh._core.Ros2Connection("robot0")
        with pytest.raises(dsh.InvalidArgumentError):
            dsh._core.Ros2Connection(range="lan")

    def test_the_benchmark_answers_every_scan_both_ways() -> None:
        command = [sys.executable, "-m", "dsh.cli", "bench", "ros2", "--scans", "20"]
        r = subprocess.run([*command, "--rate", "100"], capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stdout + r.stderr
        answered = re.search(r"answered\s+(\d+)\s+(\d+)", r.stdout)
        assert answered and answered.groups() == ("20", "20"), r.stdout
        assert re.search(r"p99\s+[\d.]+ ms\s+[\d.]+ ms", r.stdout), r.stdout

    def _example_on_ros2(name: str, *args: str, timeout: float) -> subprocess.CompletedProcess[str]:
        """``examples/NAME.py --robot ros2 ARGS``, as a user runs it."""
        example = [sys.executable, str(REPO / "examples" / f"{name}.py"), "--robot", "ros2"]
        return subprocess.run([*example, *args], capture_output=True, text=True, timeout=timeout)

    def _reached_without_contact(
        r: subprocess.CompletedProcess[str], bot: object, goal: tuple[float, float]
    ) -> None:
        """An example's run on the disc robot: it said reached, is there, touched nothing."""
        assert r.returncode == 0, r.stdout + r.stderr
        assert r.stdout.startswith("reached"), r.stdout
        _reached_without_contact_at(bot, goal)

    def _reached_without_contact_at(bot: object, goal: tuple[float, float]) -> None:
        """The disc robot is at ``goal`` and touched nothing on the way."""
        from ros2_disc_robot import RADIUS

        x, y, _ = bot.pose  # type: ignore[attr-defined]
        assert math.hypot(x - goal[0], y - goal[1]) < 0.5, (x, y)
        contacts, closest = bot.contacts, bot.closest  # type: ignore[attr-defined]
        assert contacts == 0 and closest > RADIUS, (contacts, closest)

    @pytest.mark.timeout(150)
    def test_gotopoint_drives_a_laser_only_ros2_robot_round_a_box(peer) -> None:
        from ros2_disc_robot import DiscRobot

        bot = DiscRobot(peer, (1.0, 2.0, 0.0))
        try:
            r = _example_on_ros2("gotopoint", "--target", "5,2", "--duration", "90", timeout=120)
        finally:
            bot.close()
        _reached_without_contact(r, bot, (5.0, 2.0))
        assert "followwall" in r.stdout, "the box in the way made it follow a wall"

    @pytest.mark.timeout(200)
    def test_navigate_plans_a_ros2_robot_through_a_door_on_its_map(peer, tmp_path) -> None:
        from ros2_disc_robot import TWO_ROOMS, DiscRobot, write_map

        # The goal straight across the wall is reached only through the door; the map is the
        # robot's own world.
        path = write_map(tmp_path / "rooms.map", TWO_ROOMS)
        bot = DiscRobot(peer, (1.0, 1.0, 0.0), TWO_ROOMS)
        highest = 0.0
        done = threading.Event()

        def watch() -> None:
            nonlocal highest
            while not done.wait(0.05):
                highest = max(highest, bot.pose[1] if bot.pose[0] < 4.5 else 0.0)

        watcher = threading.Thread(target=watch, daemon=True)
        watcher.start()
        try:
            where = ("--map", str(path), "--start", "1,1,0")
            r = _example_on_ros2(
                "navigate", *where, "--goal", "7,1", "--duration", "120", timeout=170
            )
        finally:
            done.set()
            watcher.join()
            bot.close()
        _reached_without_contact(r, bot, (7.0, 1.0))
        assert highest > 2.8, f"it went through the door (highest y by the wall: {highest})"

    @pytest.mark.timeout(250)
    def test_patrol_tours_two_goals_of_a_ros2_robot_on_its_map(peer, tmp_path) -> None:
        from ros2_disc_robot import TWO_ROOMS, DiscRobot, write_map

        path = write_map(tmp_path / "rooms.map", TWO_ROOMS)
        bot = DiscRobot(peer, (1.0, 1.0, 0.0), TWO_ROOMS)
        where = ("--map", str(path), "--start", "1,1,0")
        try:
            r = _example_on_ros2(
                "patrol", *where, "--goals", "7,1,2,1", "--duration", "180", timeout=220
            )
        finally:
            bot.close()
        assert r.returncode == 0, r.stdout + r.stderr
        assert r.stdout.startswith("patrol: reached, reached"), r.stdout
        _reached_without_contact_at(bot, (2.0, 1.0))

    def test_the_navigate_example_needs_the_start_of_a_robot_on_a_map() -> None:
        r = _example_on_ros2("navigate", timeout=60)
        assert r.returncode == 2 and "--start X,Y,THETA" in r.stderr, r.stderr

    def test_commands_that_are_not_finite_are_dropped_and_counted(peer) -> None:
        with dsh._core.serve_ros2(sim_port=0, watchdog=0.5) as servers:
            odom = peer.reader("/odom", ros.Odometry, ros.DEFAULT)
            ros.wait_for(odom)
            start = servers.pose()
            cmd = peer.writer("/cmd_vel", ros.Twist, ros.DEFAULT)
            for _ in range(5):
                cmd.write(ros.Twist(linear=ros.Vector3(x=math.nan)))
                time.sleep(0.05)
            time.sleep(0.3)
            stats = servers.stats()["ros2"]
            assert stats["rejected_commands"] >= 1 and stats["commands"] == 0
            assert servers.pose() == start
            assert np.isfinite(servers.pose()).all()

    @pytest.mark.timeout(120)
    def test_followball_sees_a_ball_through_a_ros2_camera_only_while_awake() -> None:
        # dsh serve --ros2 with a ball rolling down the corridor ahead of the robot: the Rust
        # colour blob reads camera/image_raw, subscribed only while it is awake.
        from dsh.behaviors import NativeColourBlob, followball_schemas

        ball = ("--ball", "3.3,6.0>5.0,6.0>3.3,6.0@0.2")
        distances: list[float] = []  # the tracker's, while fresh
        for _ in _serve(*ball):
            robot = Ros2Robot()
            try:
                with dsh.Runtime(clock="wall") as rt:
                    robot.attach(rt)
                    schemas = followball_schemas(robot)
                    blob = next(s for s in schemas if s.name == "blob")
                    assert isinstance(blob, NativeColourBlob)
                    for schema in schemas:
                        rt.add(schema)
                    rt.start("sensors")
                    rt.run(1.0)
                    assert blob.camera.frames == 0, "nothing needs images: none is taken"
                    rt.start("followball")

                    def sample() -> bool:
                        d = rt["tracker"].stimulus("tracker", "distance")
                        if d is not None and d.age < 0.3:
                            distances.append(float(d.value))
                        return False

                    rt.run(6.0, until=sample)
                    awake = blob.camera.frames
                    assert 8 <= awake <= 16, awake  # each image once, at the bridge's 2 Hz
                    assert distances and 0.4 < min(distances) and max(distances) < 2.5
                    rt.release("followball")
                    rt.run(1.0)  # the blob sleeps and the camera topic is left
                    images = robot.connection.stats()["images"]
                    rt.run(1.0)
                    assert robot.connection.stats()["images"] == images, "asleep: no image"
                    assert blob.camera.frames <= awake + 1
                    assert not rt.errors, rt.errors
            finally:
                robot.close()
