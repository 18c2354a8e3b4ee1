"""Vision under the virtual clock: the colour blob's bearing and distance of balls at known
places (Python's and Rust's), the two segmentations against each other, followball keeping a
rolling ball in range without touching anything, and attention (no frame rendered while no
schema that needs images is awake)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import dsh
from dsh import _core, sim
from dsh.behaviors import (
    BallTracker,
    ColourBlob,
    NativeBallTracker,
    NativeColourBlob,
    followball_schemas,
)
from dsh.behaviors.vision import RED, ColourRange, blob_of, colour_mask
from dsh.experiments.ballroom import Watch, ball_room
from dsh.robot import SimRobot, wrap

BLUE = (30, 60, 220)
#: An 8 m square room with a short wall at x = 2.5 from y = 1 to 3.
ROOM = """2D-Map
LINES
-4000 -4000 4000 -4000
4000 -4000 4000 4000
4000 4000 -4000 4000
-4000 4000 -4000 -4000
2500 1000 2500 3000
"""
POSE = (-1.0, -0.5, 0.3)
#: (colour, radius, distance, bearing) of the balls in view.
BALLS = ((RED, 0.1, 1.2, math.radians(15)), (BLUE, 0.15, 3.0, -0.26))


def _room(tmp_path: Path, hidden: bool = True) -> SimRobot:
    """The room with the robot at ``POSE``, the ``BALLS`` and (``hidden``) a red ball behind
    the short wall, in view but for it."""
    path = tmp_path / "room.map"
    path.write_text(ROOM)
    robot = SimRobot.create(str(path), pose=POSE, odometry_error="none")
    x, y, theta = POSE
    for colour, radius, d, b in BALLS:
        robot.world.add_ball(
            x + d * math.cos(theta + b), y + d * math.sin(theta + b), radius=radius, color=colour
        )
    if hidden:
        robot.world.add_ball(3.2, 1.6, color=RED)
    return robot


@pytest.mark.parametrize("native", [True, False])
def test_the_blob_gives_bearing_within_2_degrees_and_distance_within_15_percent(
    tmp_path: Path, native: bool
) -> None:
    for colour, radius, d, b in BALLS:
        robot = _room(tmp_path)
        blob = NativeColourBlob(robot) if native else ColourBlob(robot)
        with dsh.Runtime(clock="virtual") as rt:
            robot.attach(rt)
            rt.add(blob)
            rt.start("blob", color=list(colour), radius=radius)
            rt.run(0.35)
            got = {k: rt["blob"].stimulus("blob", k) for k in ("seen", "bearing", "distance")}
        assert got["seen"] is not None and got["seen"].value is True
        assert abs(math.degrees(wrap(got["bearing"].value - b))) < 2.0, (colour, got)
        assert abs(got["distance"].value - d) < 0.15 * d, (colour, got)
    # The ball behind the wall adds not a pixel.
    np.testing.assert_array_equal(_room(tmp_path).camera(), _room(tmp_path, False).camera())


def test_pythons_segmentation_and_rusts_find_the_same_blob(tmp_path: Path) -> None:
    image = _room(tmp_path).camera()
    assert image is not None
    for colour, _, _, _ in BALLS:
        want = ColourRange.around(colour)
        theirs = blob_of(colour_mask(image, want))
        ours = _core.ColourClassifier(want.hue).blob(image)
        assert theirs is not None and ours is not None
        pixels, x, y, left, top, right, bottom = ours
        # The Rust table quantizes colours to 5 bits a channel: a few rim pixels may differ.
        assert abs(pixels - theirs.pixels) <= 0.03 * theirs.pixels, (ours, theirs)
        assert abs(x - theirs.x) < 0.5 and abs(y - theirs.y) < 0.5
        assert abs(left - theirs.left) <= 1 and abs(right - theirs.right) <= 1
    with pytest.raises(ValueError, match="C-contiguous"):
        _core.ColourClassifier(0.0).blob(image[:, ::2])


def _follow(seconds: float, *, native: bool = True) -> tuple[Watch, list[tuple[float, bool, bool]]]:
    """followball in the ball room for ``seconds``: the score, and every 0.1 s the tracker's
    ``seen`` and whether a box (the desk) stands between the camera and the ball."""
    robot, ball = ball_room()
    watch = Watch(robot, ball)
    walls = len(robot.world.lines())  # ray hits past these segments are box sides
    seen: list[tuple[float, bool, bool]] = []
    with dsh.Runtime(clock="virtual") as rt:
        robot.attach(rt)
        for schema in followball_schemas(robot, native=native):
            rt.add(schema)
        rt.start("followball")

        def hidden() -> bool:
            x, y, theta = robot.body.pose
            lens = (x + 0.19 * math.cos(theta), y + 0.19 * math.sin(theta))
            bx, by = ball.pose()
            to = math.atan2(by - lens[1], bx - lens[0])
            hit = robot.world.cast_ray(lens, to, math.dist(lens, (bx, by)), exclude=robot.body)
            return hit is not None and hit.kind == "wall" and hit.index >= walls

        def sample() -> bool:
            if watch.next_at <= rt.now:
                s = rt["tracker"].stimulus("tracker", "seen")
                seen.append((rt.now, bool(s is not None and s.value), hidden()))
            watch.sample(rt.now)
            return False

        rt.run(seconds, until=sample)
        assert not rt.errors
    return watch, seen


def test_followball_keeps_a_rolling_ball_in_range_and_touches_nothing() -> None:
    watch, seen = _follow(60.0)
    assert watch.samples > 400
    assert watch.share > 0.85, watch.share
    assert watch.touches == 0
    assert watch.nearest > 0.4
    # The ball went behind the desk and was lost, for a while, then found again: a stretch of
    # samples not seen, the desk in the line of sight in it or in the second before it, and
    # seen again after it.
    gaps: list[tuple[float, bool]] = []
    start = None
    for t, s, _ in seen:
        if not s and start is None:
            start = t
        elif s and start is not None:
            behind = any(h for u, _, h in seen if start - 1.0 <= u < t)
            gaps.append((t - start, behind))
            start = None
    assert any(g >= 1.0 and behind for g, behind in gaps), gaps


def test_the_camera_renders_only_while_a_schema_that_needs_images_is_awake() -> None:
    robot, _ = ball_room()
    schemas = followball_schemas(robot)
    blob = next(s for s in schemas if isinstance(s, NativeColourBlob))
    with dsh.Runtime(clock="virtual") as rt:
        robot.attach(rt)
        for schema in schemas:
            rt.add(schema)
        rt.start("sensors")
        rt.run(2.0)
        assert blob.camera.frames == 0, "the collector alone renders nothing"
        rt.start("followball")
        rt.run(2.0)
        awake = blob.camera.frames
        assert 15 <= awake <= 25, awake  # 10 Hz
        rt.release("followball")
        rt.run(2.0)
        assert blob.camera.frames == awake, "asleep again: no frame"


def test_a_ball_rolls_rays_meet_it_and_bad_balls_are_refused() -> None:
    assert NativeBallTracker.follows == BallTracker.follows == ("blob",)
    with pytest.raises(TypeError):
        NativeColourBlob(object())  # type: ignore[arg-type]
    world = sim.World()
    with pytest.raises(ValueError, match="radius"):
        world.add_ball(1.0, 1.0, radius=0.0)
    with pytest.raises(ValueError, match="speed"):
        world.add_ball(1.0, 1.0, speed=-1.0)
    ball = world.add_ball(2.0, 6.0, path=[(3.0, 6.0)], speed=0.5)
    world.run(1.0)
    assert ball.pose() == pytest.approx((2.5, 6.0))
    assert world.cast_ray((1.0, 6.0), 0.0).kind == "ball"  # type: ignore[union-attr]


def _frames(blob: object, robot: object) -> int:
    """The frames oculo sent for the blob: its Rust camera counts them, else the robot."""
    if isinstance(blob, NativeColourBlob):
        return blob.camera.frames
    return robot.frames_received  # type: ignore[attr-defined]


@pytest.mark.parametrize("native", [True, False])
def test_followball_over_dsh_serve_keeps_the_ball_and_asks_for_frames_only_awake(
    native: bool,
) -> None:
    # Under the wall clock, over otos and oculo: a ball rolls down the office's corridor ahead
    # of the robot's home; the Rust blob, or the Python one, asks oculo for its frames, and
    # followball keeps the ball 0.4-2.0 m away (by the tracker) touching nothing.
    from test_servers import serve_process

    from dsh.robot import NetworkRobot, open_robot

    ball = ["--ball", "2.8,6.0>5.0,6.0>2.8,6.0@0.2"]  # 1.3 m ahead of home, rolling away
    distances: list[float] = []  # the tracker's, while fresh
    touched: list[bool] = []
    for served in serve_process(
        ["--sim-port", "0", "--robot-port", "0", "--camera-port", "0", *ball], 3
    ):
        (rh, rp), (ch, cp) = served.addresses["robot"], served.addresses["camera"]
        robot = open_robot(f"otos://{rh}:{rp}+oculo://{ch}:{cp}")
        assert isinstance(robot, NetworkRobot)
        try:
            with dsh.Runtime(clock="wall") as rt:
                robot.attach(rt)
                schemas = followball_schemas(robot, native=native)
                for schema in schemas:
                    rt.add(schema)
                blob = next(s for s in schemas if s.name == "blob")
                assert isinstance(blob, NativeColourBlob if native else ColourBlob)

                rt.start("sensors")
                rt.run(1.0)
                assert _frames(blob, robot) == 0, "nothing needs images: none is asked for"
                rt.start("followball")

                def sample(robot: NetworkRobot = robot) -> bool:
                    d = rt["tracker"].stimulus("tracker", "distance")
                    if d is not None and d.age < 0.3:
                        distances.append(float(d.value))
                    touched.append(bool(robot.bumpers().any()))
                    return False

                rt.run(10.0, until=sample)
                awake = _frames(blob, robot)
                assert 60 <= awake <= 120, awake  # 10 Hz for 10 s
                kept = sum(0.4 <= d <= 2.0 for d in distances) / max(1, len(distances))
                assert len(distances) > 100 and kept > 0.9, (kept, distances[::50])
                assert not any(touched), "a bumper touched something"
                rt.release("followball")
                rt.run(1.0)
                assert _frames(blob, robot) <= awake + 1, "asleep: no more requests"
                assert not rt.errors, rt.errors
        finally:
            robot.close()


def test_the_viewer_shows_the_balls_the_blob_and_the_tracked_ball() -> None:
    from dsh.snapshot import Reader
    from dsh.viewer.panels import with_blob

    robot, ball = ball_room()
    with dsh.Runtime(clock="virtual") as rt:
        robot.attach(rt)
        for schema in followball_schemas(robot):
            rt.add(schema)
        rt.start("followball")
        rt.run(1.0)
        snap = Reader(rt, robot).take()
    assert snap.balls == [(*ball.pose(), 0.1, RED)]
    assert snap.blob is not None and snap.tracked is not None and snap.camera is not None
    (left, top, right, bottom), bearing, distance = snap.blob
    assert abs(distance - 1.2) < 0.2 and abs(bearing) < 0.2
    assert math.dist(snap.tracked, ball.pose()) < 0.2
    drawn = with_blob(snap.camera, snap.blob)
    assert (drawn[int(top), int(left)] == (255, 230, 0)).all()
    assert (drawn != snap.camera).any(axis=2).sum() < 2 * (right - left + bottom - top) + 4


@pytest.mark.parametrize("profile", ["json", "ros2"])
def test_a_recording_carries_the_balls_true_positions(tmp_path: Path, profile: str) -> None:
    from dsh.record.recording import Recording

    path = tmp_path / f"ball-{profile}.mcap"
    robot, ball = ball_room()
    truth: dict[float, tuple[float, float]] = {}
    with dsh.Runtime(clock="virtual") as rt:
        rt.record(str(path), profile=profile)
        robot.attach(rt)
        for schema in followball_schemas(robot):
            rt.add(schema)
        rt.start("followball")
        for _ in range(20):
            rt.run(0.1)
            truth[round(rt.now, 3)] = ball.pose()
    recording = Recording(path)
    balls = recording["/world/balls" if profile == "json" else "/dsh/balls"]
    assert len(balls.messages) >= 15
    matched = 0
    for t, message in zip(balls.times, balls.messages, strict=True):
        p = message["poses"][0]["position"]
        # A sample stamped t may be taken after the world's step at t, or before it.
        near = [truth[k] for k in (round(t, 3), round(t + 0.1, 3)) if k in truth]
        assert any(math.dist((p["x"], p["y"]), q) < 1e-3 for q in near), (t, p, near)
        matched += bool(near)
    assert matched >= 15
    assert recording.snapshot_at(1.0).balls[0][2:] == (0.1, RED)


def test_dsh_serve_reads_a_ball_and_refuses_a_malformed_one() -> None:
    import argparse

    from dsh.cli.serve import parse_ball

    assert parse_ball("3.3,6") == (3.3, 6.0, 0.1, RED, [], 0.2)
    x, y, _, _, path, speed = parse_ball("1,2>3,2>3,4@0.5")
    assert (x, y, path, speed) == (1.0, 2.0, [(3.0, 2.0), (3.0, 4.0)], 0.5)
    for bad in ("3.3", "a,b", "1,2>3@1", "1,2@fast"):
        with pytest.raises(argparse.ArgumentTypeError, match="X,Y"):
            parse_ball(bad)


def test_followball_under_the_virtual_clock_traces_the_same_twice() -> None:
    # The blob has a thread of its own; the virtual clock grants it its turns one at a time,
    # so the run, balls and all, is the same run.
    def run() -> tuple[list[str], tuple[float, float]]:
        robot, ball = ball_room()
        with dsh.Runtime(clock="virtual", seed=3) as rt:
            robot.attach(rt)
            for schema in followball_schemas(robot):
                rt.add(schema)
            rt.start("followball")
            rt.run(20.0)
            return rt.trace_json(wall=False), ball.pose()

    first, again = run(), run()
    assert len(first[0]) > 1000
    assert first == again
