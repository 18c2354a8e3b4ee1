"""A ROS 2 robot written with Cyclone DDS for the tests: a disc with a 360-beam laser and no
sonar, in a room with a box (or among any segments), its motion integrated from ``cmd_vel``.
It publishes ``scan`` and ``odom`` (its true pose: no odometry error) and counts contacts: a
command that would take the disc into a wall or the box is not carried out and is counted.
``write_map`` writes segments as an ARIA map, for the planner of a test that navigates."""

from __future__ import annotations

import math
import threading
from pathlib import Path

import numpy as np

import dsh.benchmarks._cyclone as ros

RADIUS = 0.2
BEAMS = 360
RANGE_MAX = 8.0
#: The room (6 x 4 m) and the box (0.8 m square) in its middle, as segments (x1, y1, x2, y2).
ROOM = [(0, 0, 6, 0), (6, 0, 6, 4), (6, 4, 0, 4), (0, 4, 0, 0)]
BOX = [(2.6, 1.6, 3.4, 1.6), (3.4, 1.6, 3.4, 2.4), (3.4, 2.4, 2.6, 2.4), (2.6, 2.4, 2.6, 1.6)]
SEGMENTS = np.array(ROOM + BOX, dtype=np.float64)
#: Two rooms (4 x 4 m each) and the wall between them, with a 1.2 m door at its top: a goal
#: straight across is reached only through it (a world for navigate, with ``write_map``).
TWO_ROOMS = np.array(
    [(0, 0, 8, 0), (8, 0, 8, 4), (8, 4, 0, 4), (0, 4, 0, 0), (4, 0, 4, 2.8)], dtype=np.float64
)


def write_map(path: Path, segments: np.ndarray) -> Path:
    """``segments`` (x1, y1, x2, y2 in m) as an ARIA ``.map`` file's lines (mm)."""
    mm = np.round(np.asarray(segments, dtype=np.float64) * 1000).astype(int)
    lines = "\n".join(" ".join(str(v) for v in row) for row in mm)
    low, high = mm.reshape(-1, 2).min(0), mm.reshape(-1, 2).max(0)
    path.write_text(
        f"2D-Map\nLineMinPos: {low[0]} {low[1]}\nLineMaxPos: {high[0]} {high[1]}\n"
        f"NumLines: {len(mm)}\nLINES\n{lines}\nDATA\n"
    )
    return path


def clearance(x: float, y: float, segments: np.ndarray = SEGMENTS) -> float:
    """The distance from (x, y) to the nearest of ``segments`` (the room's walls and box)."""
    a, b = segments[:, :2], segments[:, 2:]
    d = b - a
    t = np.clip(((np.array([x, y]) - a) * d).sum(1) / (d * d).sum(1), 0.0, 1.0)
    nearest = a + t[:, None] * d
    return float(np.hypot(nearest[:, 0] - x, nearest[:, 1] - y).min())


def cast(x: float, y: float, theta: float, segments: np.ndarray = SEGMENTS) -> list[float]:
    """The ranges of the laser at (x, y, theta), from -pi counter-clockwise; inf: nothing."""
    angles = theta - math.pi + 2 * math.pi / BEAMS * np.arange(BEAMS)
    dx, dy = np.cos(angles)[:, None], np.sin(angles)[:, None]
    ax, ay = segments[:, 0][None], segments[:, 1][None]
    ex, ey = (segments[:, 2] - segments[:, 0])[None], (segments[:, 3] - segments[:, 1])[None]
    denom = dx * ey - dy * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((ax - x) * ey - (ay - y) * ex) / denom
        u = ((ax - x) * dy - (ay - y) * dx) / denom
    hit = (np.abs(denom) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1)
    r = np.where(hit, t, np.inf).min(axis=1)
    return [float(v) if v <= RANGE_MAX else math.inf for v in r]


class DiscRobot:
    def __init__(
        self, peer: ros.Peer, pose: tuple[float, float, float], segments: np.ndarray = SEGMENTS
    ) -> None:
        self.segments = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
        self.scan = peer.writer("/scan", ros.LaserScan, ros.SENSOR_DATA)
        self.odom = peer.writer("/odom", ros.Odometry, ros.DEFAULT)
        self.cmd_vel = peer.reader("/cmd_vel", ros.Twist, ros.DEFAULT)
        self.pose = pose
        self.contacts = 0
        self.closest = math.inf
        self.command = (0.0, 0.0)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        dt, tick = 0.02, 0
        while not self.stop.wait(dt):
            for twist in self.cmd_vel.take(N=32):
                if isinstance(twist, ros.Twist):
                    self.command = (twist.linear.x, twist.angular.z)
            v = max(-0.6, min(0.6, self.command[0]))
            w = max(-2.0, min(2.0, self.command[1]))
            x, y, theta = self.pose
            nx, ny = x + v * math.cos(theta) * dt, y + v * math.sin(theta) * dt
            if clearance(nx, ny, self.segments) < RADIUS:
                self.contacts += 1
                nx, ny = x, y
            self.pose = (nx, ny, theta + w * dt)
            self.closest = min(self.closest, clearance(nx, ny, self.segments))
            tick += 1
            if tick % 5 == 0:  # 10 Hz
                self._publish()

    def _publish(self) -> None:
        x, y, theta = self.pose
        self.scan.write(ros.full_turn_scan(cast(x, y, theta, self.segments), 0.05, RANGE_MAX))
        q = ros.Quaternion(z=math.sin(theta / 2), w=math.cos(theta / 2))
        v, w = self.command
        self.odom.write(
            ros.Odometry(
                header=ros.Header(frame_id="odom"),
                child_frame_id="base_link",
                pose=ros.PoseWithCovariance(
                    pose=ros.Pose(position=ros.Point(x=x, y=y), orientation=q)
                ),
                twist=ros.TwistWithCovariance(
                    twist=ros.Twist(linear=ros.Vector3(x=v), angular=ros.Vector3(z=w))
                ),
            )
        )

    def close(self) -> None:
        self.stop.set()
        self.thread.join()
