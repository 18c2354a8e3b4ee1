"""ROS 2 recordings (``Runtime.record(path, profile="ros2")``, ``--record-profile ros2``): read
back by rosbags with its own Jazzy type store (every message deserializes; the poses and scans
are what the simulator had), by the mcap reader (the profile, the encodings and the
definitions), and by ``dsh replay``, which shows what it shows of the JSON profile's recording
of the same run. rosbags is a test dependency (the Makefile installs it): without it the
module is skipped, except under ``CI=true``, where it fails."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer
from test_record import Logger, record_drive

from dsh.cli import main
from dsh.record.recording import NotARecordingError, Recording


def _need_rosbags() -> Any:
    try:
        from rosbags import typesys
    except ImportError as e:
        problem = f"rosbags is not installed ({e})"
        if os.environ.get("CI") == "true":
            pytest.fail(f"{problem}: CI must read the ROS 2 recordings with rosbags")
        pytest.skip(problem)
    return typesys


#: The laser's range when nothing is hit (dsh_sim's LaserConfig), which ROS writes as inf.
LASER_MAX = 32.767
SECONDS = 3.0


@pytest.fixture(scope="module")
def drive(tmp_path_factory: pytest.TempPathFactory) -> tuple[Logger, Path, Path]:
    """The same seeded drive recorded in both profiles, and what the simulator had."""
    folder = tmp_path_factory.mktemp("ros2-recording")
    ros2, json_profile = folder / "drive-ros2.mcap", folder / "drive-json.mcap"
    logger = record_drive(ros2, seconds=SECONDS, profile="ros2", camera_rate=1.0)  # type: ignore[arg-type]
    record_drive(json_profile, seconds=SECONDS, camera_rate=1.0)
    return logger, ros2, json_profile


def _planar(translation: Any, rotation: Any) -> tuple[float, float, float]:
    return (translation.x, translation.y, 2.0 * math.atan2(rotation.z, rotation.w))


def _compose(a: tuple[float, float, float], b: tuple[float, float, float]) -> tuple[float, ...]:
    s, c = math.sin(a[2]), math.cos(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2])


def test_rosbags_reads_every_message_with_its_jazzy_types(drive: tuple[Logger, Path, Path]) -> None:
    typesys = _need_rosbags()
    from rosbags.highlevel import AnyReader

    logger, path, json_path = drive
    jazzy = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
    json_recording = Recording(json_path)
    counts: dict[str, int] = {}
    with AnyReader([path], default_typestore=jazzy) as reader:
        for connection, timestamp, raw in reader.messages():
            # Jazzy's own definitions, not the file's: a field out of place fails here.
            msg = jazzy.deserialize_cdr(raw, connection.msgtype)
            topic, t = connection.topic, round(timestamp * 1e-9, 3)
            counts[topic] = counts.get(topic, 0) + 1
            if topic == "/tf":
                odom, base = msg.transforms[1], msg.transforms[0]
                assert (odom.header.frame_id, odom.child_frame_id) == ("map", "odom")
                assert (base.header.frame_id, base.child_frame_id) == ("odom", "base_link")
                x, y, theta = _compose(
                    _planar(odom.transform.translation, odom.transform.rotation),
                    _planar(base.transform.translation, base.transform.rotation),
                )
                ex, ey, etheta = logger.poses[t]
                assert (x, y) == pytest.approx((ex, ey), abs=1e-9), "the simulator's true pose"
                assert math.isclose(math.cos(theta - etheta), 1.0, abs_tol=1e-12)
                assert msg.transforms[0].header.stamp.sec == int(t)
            elif topic == "/scan":
                assert msg.header.frame_id == "laser"
                assert msg.angle_min == pytest.approx(-math.pi / 2, abs=1e-6)
                assert msg.angle_max == pytest.approx(math.pi / 2, abs=1e-6)
                want = logger.laser[t]
                want = np.where(want >= LASER_MAX, np.inf, want).astype(np.float32)
                assert np.array_equal(msg.ranges, want), "the simulator's scan, in float32"
            elif topic == "/odom":
                assert (msg.header.frame_id, msg.child_frame_id) == ("odom", "base_link")
                p = msg.pose.pose.position
                want_odom = json_recording["/robot/odometry"].at(t)
                assert want_odom is not None
                wp = want_odom["pose"]["position"]
                assert (p.x, p.y) == pytest.approx((wp["x"], wp["y"]), abs=1e-9)
                if t >= 2.0:  # up to speed: the twist is the robot's own velocity
                    assert msg.twist.twist.linear.x == pytest.approx(0.3, abs=0.01)
            elif topic == "/sonar":
                disc = int(msg.header.frame_id.removeprefix("sonar_"))
                want_sonar = json_recording["/robot/sonar"].at(t)
                assert want_sonar is not None
                r = want_sonar["ranges"][disc]
                expected = math.inf if r >= msg.max_range else r
                assert msg.range == pytest.approx(expected, abs=6e-4)  # the JSON's mm
            elif topic == "/cmd_vel":
                assert (msg.linear.x, msg.angular.z) == pytest.approx((0.3, 0.2))
            elif topic == "/map":
                assert msg.info.width * msg.info.height == len(msg.data)
                assert 100 in msg.data and 0 in msg.data
            elif topic == "/camera/image_raw/compressed":
                assert msg.format == "jpeg" and bytes(msg.data[:2]) == b"\xff\xd8"
        # The QoS each topic was offered with, for `ros2 bag play`: the map stays latched.
        qos = {c.topic: c.ext.offered_qos_profiles[0] for c in reader.connections}
        assert qos["/map"].durability.name == qos["/tf_static"].durability.name == "TRANSIENT_LOCAL"
        assert qos["/scan"].reliability.name == "BEST_EFFORT"
        assert (qos["/odom"].reliability.name, qos["/odom"].depth) == ("RELIABLE", 10)
    samples = round(SECONDS * 10)
    for topic in ("/tf", "/odom", "/scan", "/cmd_vel", "/dsh/contact"):
        assert counts[topic] == samples, topic
    assert counts["/sonar"] == 16 * samples, "a Range per disc"
    assert counts["/tf_static"] == counts["/map"] == 1
    assert counts["/camera/image_raw/compressed"] == round(SECONDS)


def test_the_file_carries_the_ros2_profile_and_the_real_definitions(
    drive: tuple[Logger, Path, Path],
) -> None:
    typesys = _need_rosbags()
    _, path, _ = drive
    jazzy = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
    with open(path, "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary is not None
        topics = {c.topic: c for c in summary.channels.values()}
        for channel in topics.values():
            assert channel.message_encoding == "cdr", channel.topic
            schema = summary.schemas[channel.schema_id]
            assert schema.encoding == "ros2msg"
            # The file's definitions, parsed by rosbags, are Jazzy's, type by type.
            for name, fields in typesys.get_types_from_msg(
                schema.data.decode(), schema.name
            ).items():
                assert fields == jazzy.fielddefs[name], name
        types = {t: summary.schemas[c.schema_id].name for t, c in topics.items()}
        assert types["/scan"] == "sensor_msgs/msg/LaserScan"
        assert types["/odom"] == "nav_msgs/msg/Odometry"
        assert types["/tf"] == types["/tf_static"] == "tf2_msgs/msg/TFMessage"
        assert types["/map"] == "nav_msgs/msg/OccupancyGrid"
        assert types["/cmd_vel"] == "geometry_msgs/msg/Twist"
        assert types["/dsh/hierarchy"] == types["/dsh/trace"] == "std_msgs/msg/String"
        scan = next(s for s in summary.schemas.values() if s.name == "sensor_msgs/msg/LaserScan")
        parts = scan.data.decode().split("\n" + "=" * 80 + "\n")
        assert "float32[] ranges" in parts[0]
        assert [p.splitlines()[0] for p in parts[1:]] == [
            "MSG: std_msgs/Header",
            "MSG: builtin_interfaces/Time",
        ], "each dependency after a line of 80 '=', as rosbag2 writes them"
        meta = next(reader.iter_metadata())
        assert meta.name == "dsh" and meta.metadata["profile"] == "ros2"


def test_replay_shows_a_ros2_recording_as_it_shows_the_json_one(
    drive: tuple[Logger, Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    _, path, json_path = drive
    ros2, json_profile = Recording(path), Recording(json_path)
    assert (ros2.profile, json_profile.profile) == ("ros2", "json")
    assert ros2.complete and ros2.has_true_pose
    assert ros2.duration == pytest.approx(json_profile.duration)
    for t in (0.0, 1.05, 2.9):
        a, b = ros2.snapshot_at(t, since=-1.0), json_profile.snapshot_at(t, since=-1.0)
        assert a.true_pose == pytest.approx(b.true_pose, abs=1e-9)
        assert a.odometry == pytest.approx(b.odometry, abs=1e-9)
        assert a.laser is not None and b.laser is not None
        assert np.allclose(a.laser, b.laser, atol=6e-4)  # float32 against the mm
        assert a.sonar is not None and b.sonar is not None
        assert np.allclose(a.sonar, b.sonar, atol=6e-4)
        assert a.command == b.command
        assert a.bumpers is not None and b.bumpers is not None
        assert a.bumpers.tolist() == b.bumpers.tolist() and a.stalled == b.stalled
        assert [(i.name, i.state) for i in a.hierarchy or []] == [
            (i.name, i.state) for i in b.hierarchy or []
        ]
        assert a.events == b.events
        assert a.camera is not None and b.camera is not None
        assert a.camera.shape == b.camera.shape == (240, 320, 3)
    geometry_a, geometry_b = ros2.map_geometry(), json_profile.map_geometry()
    assert geometry_a is not None and geometry_b is not None
    assert np.array_equal(geometry_a[0], geometry_b[0])
    assert ros2.arbitrations() == json_profile.arbitrations()
    assert main(["replay", str(path), "--summary"]) == 0
    out = capsys.readouterr().out
    assert "ros2 profile" in out and "sensor_msgs/msg/LaserScan" in out and "/scan" in out
    again = path.with_name("again-ros2.mcap")
    record_drive(again, seconds=SECONDS, profile="ros2", camera_rate=1.0)  # type: ignore[arg-type]
    assert main(["replay", str(path), "--diff", str(again)]) == 0, "the same run, the same file"
    assert "no difference" in capsys.readouterr().out
    other = path.with_name("other-seed-ros2.mcap")
    record_drive(other, seconds=SECONDS, seed=3, profile="ros2")  # type: ignore[arg-type]
    assert main(["replay", str(path), "--diff", str(other)]) == 1


def test_the_demo_records_the_ros2_profile_from_the_command_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "demo.mcap"
    args = ["demo", "--headless", "--limit", "5", "--record", str(path)]
    main([*args, "--record-profile", "ros2"])
    recording = Recording(path)
    assert recording.profile == "ros2"
    assert {"/scan", "/odom", "/tf", "/dsh/hierarchy", "/dsh/plan"} <= set(recording.topics)
    snap = recording.snapshot_at(4.0, since=0.0)
    assert snap.goal is not None and snap.route, "navigate's plan"
    assert {i.name for i in snap.hierarchy or []} >= {"navigate", "gotopoint"}
    capsys.readouterr()
    with pytest.raises(SystemExit):
        main([*args, "--record-profile", "ros1"])
    assert "invalid choice: 'ros1'" in capsys.readouterr().err


def _write(path: Path, profile: str, encoding: str, schema: str = "x", data: bytes = b"{}") -> None:
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start(profile=profile, library="test")
        schema_id = writer.register_schema(schema, "ros2msg" if encoding == "cdr" else "", b"")
        channel = writer.register_channel("/dsh/trace", encoding, schema_id)
        writer.add_message(channel, log_time=0, data=data, publish_time=0)
        writer.finish()


def test_a_file_in_neither_profile_is_a_clear_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    ros1 = tmp_path / "ros1.mcap"
    _write(ros1, "ros1", "ros1")
    with pytest.raises(NotARecordingError, match="profile 'ros1', not a dsh recording"):
        Recording(ros1)
    protobuf = tmp_path / "protobuf.mcap"
    _write(protobuf, "", "protobuf")
    with pytest.raises(NotARecordingError, match="'protobuf': neither of dsh's profiles"):
        Recording(protobuf)
    unknown = tmp_path / "unknown.mcap"
    _write(unknown, "ros2", "cdr", schema="foo_msgs/msg/Bar", data=b"\x00\x01\x00\x00")
    with pytest.raises(NotARecordingError, match="foo_msgs/msg/Bar is not a type dsh knows"):
        Recording(unknown)
    assert main(["replay", str(protobuf), "--summary"]) == 2
    assert "neither of dsh's profiles" in capsys.readouterr().out
    with pytest.raises(ValueError, match="profile must be one of json, ros2"):
        record_drive(tmp_path / "bad.mcap", seconds=0.5, profile="ros1")  # type: ignore[arg-type]
