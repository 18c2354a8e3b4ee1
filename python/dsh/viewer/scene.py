"""The 3D scene in viser: the map, the robot and its ghost, sensors, trail, goal and route,
balls and where the ball tracker keeps one.

The map is sent once; each ``update`` sends only the nodes whose data changed since the last.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt
import viser

from dsh.snapshot import Snapshot
from dsh.viewer import geometry

SONAR_MAX = 5.0
_SOLID: dict[str, Any] = {"flat_shading": True, "cast_shadow": False, "receive_shadow": False}
TRAIL_CHUNK = 200  # trail points per line node: older chunks are never sent again
TRAIL_STEP = 0.05  # m between trail points


class Scene:
    """Scene nodes for one robot (``sonar_poses`` None: no robot) and an optional map."""

    def __init__(
        self,
        server: viser.ViserServer,
        *,
        lines: npt.ArrayLike | None = None,
        boxes: npt.ArrayLike | None = None,
        points: npt.ArrayLike | None = None,
        goals: list[tuple[str, float, float]] | None = None,
        sonar_poses: npt.ArrayLike | None = None,
        has_true_pose: bool = False,
    ) -> None:
        self.server = server
        scene = server.scene
        scene.set_up_direction("+z")
        # Shadows cost extra render passes: too much for a software-rendered browser sharing
        # the robot program's cores, and not worth it for a map.
        scene.configure_default_lights(cast_shadow=False)
        centre, size = _extent(lines)
        scene.add_grid(
            "/grid", width=size, height=size, cell_size=1.0, section_size=5.0, position=centre
        )
        self._add_map(lines, boxes, points, goals)
        self._sent: dict[str, Any] = {}
        self._trail: list[tuple[float, float]] = []
        self._trail_nodes: list[Any] = []
        self._others: list[Any] = []
        self._balls: list[Any] = []
        self.robot: Any = None
        self.ghost: Any = None
        self.sonar: Any = None
        self.laser: Any = None
        if sonar_poses is None:
            return
        self.sonar_poses = np.asarray(sonar_poses, dtype=np.float64).reshape(-1, 3)
        self._parts = geometry.pioneer(self.sonar_poses)
        # The solid robot is the true pose when the backend knows it; the odometry pose is
        # then a ghost. Without a true pose (a real robot) the solid one is at odometry.
        self.robot = self._add_pioneer("/robot", opacity=None)
        if has_true_pose:
            self.ghost = self._add_pioneer("/ghost", opacity=0.3, parts=("body", "deck"))
        self.sonar = scene.add_line_segments(
            "/robot/sonar",
            points=np.zeros((1, 2, 3), dtype=np.float32),
            colors=np.zeros((1, 2, 3), dtype=np.uint8),
            thickness=2.0,
            thickness_units="screen",
        )
        self.laser = scene.add_point_cloud(
            "/robot/laser",
            points=np.zeros((1, 3), dtype=np.float32),
            colors=(30, 90, 230),
            point_size=0.04,
            visible=False,
        )
        self.goal = scene.add_cylinder(
            "/goal",
            radius=0.15,
            height=0.6,
            color=(220, 30, 30),
            position=(0, 0, 0.3),
            visible=False,
        )
        # Localization: the particle cloud, and the estimate with its uncertainty ellipse.
        self.particles = scene.add_point_cloud(
            "/localize/particles",
            points=np.zeros((1, 3), dtype=np.float32),
            colors=(240, 140, 20),
            point_size=0.03,
            visible=False,
        )
        self.estimate = scene.add_line_segments(
            "/localize/estimate",
            points=np.zeros((1, 2, 3), dtype=np.float32),
            colors=(20, 170, 60),
            thickness=3.0,
            thickness_units="screen",
            visible=False,
        )
        # The tracker's estimate of the ball: a flat orange disc on the floor.
        self.tracked = scene.add_cylinder(
            "/vision/tracked",
            radius=0.12,
            height=0.02,
            color=(250, 150, 20),
            position=(0, 0, 0.01),
            visible=False,
        )
        self.route = scene.add_line_segments(
            "/route",
            points=np.zeros((1, 2, 3), dtype=np.float32),
            colors=(220, 30, 30),
            thickness=3.0,
            thickness_units="screen",
            visible=False,
        )

    def _add_map(
        self,
        lines: npt.ArrayLike | None,
        boxes: npt.ArrayLike | None,
        points: npt.ArrayLike | None,
        goals: list[tuple[str, float, float]] | None,
    ) -> None:
        scene = self.server.scene
        if lines is not None and len(np.asarray(lines)):
            v, f = geometry.wall_mesh(lines)
            scene.add_mesh_simple("/map/walls", v, f, color=(170, 170, 185), **_SOLID)
        if boxes is not None and len(np.asarray(boxes)):
            v, f = geometry.box_mesh(boxes)
            scene.add_mesh_simple("/map/boxes", v, f, color=(150, 110, 60), **_SOLID)
        if points is not None and len(np.asarray(points)):
            scene.add_point_cloud(
                "/map/points", geometry.points_3d(points), colors=(60, 60, 60), point_size=0.03
            )
        for k, (name, x, y) in enumerate(goals or []):
            scene.add_label(f"/map/goals/{k}", name, position=(x, y, 0.1))

    def _add_pioneer(
        self, name: str, opacity: float | None, parts: tuple[str, ...] | None = None
    ) -> Any:
        frame = self.server.scene.add_frame(name, show_axes=False)
        for part, ((v, f), color) in self._parts.items():
            if parts is None or part in parts:
                self.server.scene.add_mesh_simple(
                    f"{name}/{part}", v, f, color=color, opacity=opacity, **_SOLID
                )
        return frame

    def _changed(self, key: str, value: Any) -> bool:
        """Whether ``value`` differs from what was last sent under ``key`` (and remember it)."""
        old = self._sent.get(key)
        if isinstance(value, np.ndarray) or isinstance(old, np.ndarray):
            same = (
                isinstance(value, np.ndarray)
                and isinstance(old, np.ndarray)
                and old.shape == value.shape
                and np.array_equal(old, value)
            )
        else:
            same = key in self._sent and old == value
        if not same:
            self._sent[key] = value
        return not same

    def update(self, snap: Snapshot) -> None:
        if self.robot is None:
            return
        solid = snap.true_pose or snap.odometry
        if solid is not None and self._changed("robot", _rounded(solid)):
            _place(self.robot, solid)
            self._extend_trail(solid)
        if self.ghost is not None and snap.odometry is not None:
            if self._changed("ghost", _rounded(snap.odometry)):
                _place(self.ghost, snap.odometry)
        if snap.sonar is not None and self._changed("sonar", snap.sonar):
            points, colors = geometry.sonar_cones(self.sonar_poses, snap.sonar, SONAR_MAX)
            self.sonar.points, self.sonar.colors = points, colors
        if snap.laser is not None and self._changed("laser", snap.laser):
            pts = geometry.laser_points(snap.laser)
            self.laser.points = pts if len(pts) else np.zeros((1, 3), dtype=np.float32)
            self.laser.visible = len(pts) > 0
        if self._changed("others", [_rounded(p) for p in snap.others]):
            self._place_others(snap.others)
        if self._changed("balls", [(round(x, 3), round(y, 3)) for x, y, _, _ in snap.balls]):
            self._place_balls(snap.balls)
        if self._changed("tracked", snap.tracked):
            self.tracked.visible = snap.tracked is not None
            if snap.tracked is not None:
                self.tracked.position = (snap.tracked[0], snap.tracked[1], 0.01)
        if snap.hierarchy is None:  # goal, route and localization are read with the hierarchy
            return
        self._show_localization(snap)
        if self._changed("goal", snap.goal):
            self.goal.visible = snap.goal is not None
            if snap.goal is not None:
                self.goal.position = (snap.goal[0], snap.goal[1], 0.3)
        if self._changed("route", snap.route):
            segments = geometry.polyline(snap.route or [], z=0.03)
            self.route.visible = len(segments) > 0
            if len(segments):
                self.route.points = segments

    def _show_localization(self, snap: Snapshot) -> None:
        shown = snap.estimate is not None and snap.particles is not None
        if self._changed("localized", shown):
            self.particles.visible = self.estimate.visible = shown
        if not shown or snap.estimate is None or snap.particles is None:
            return
        if self._changed("particles", snap.particles):
            self.particles.points = geometry.points_3d(snap.particles[:, :2], z=0.03)
        if snap.covariance is not None and self._changed("estimate", _rounded(snap.estimate)):
            self.estimate.points = geometry.estimate_marks(snap.estimate, snap.covariance)

    def clear_trail(self) -> None:
        """Forget the trail (a replay that jumps in time starts a new one)."""
        for node in self._trail_nodes:
            node.remove()
        self._trail, self._trail_nodes = [], []

    def _extend_trail(self, pose: tuple[float, float, float]) -> None:
        here = (pose[0], pose[1])
        if self._trail and math.dist(self._trail[-1], here) < TRAIL_STEP:
            return
        self._trail.append(here)
        if len(self._trail) < 2:
            return
        segments = geometry.polyline(self._trail, z=0.01)
        name = f"/trajectory/{len(self._trail_nodes)}"
        if not self._trail_nodes or len(self._trail) == 2:
            self._trail_nodes.append(
                self.server.scene.add_line_segments(
                    name,
                    points=segments,
                    colors=(40, 120, 240),
                    thickness=2.0,
                    thickness_units="screen",
                )
            )
        else:
            self._trail_nodes[-1].points = segments
        if len(self._trail) >= TRAIL_CHUNK:
            self._trail = self._trail[-1:]  # the next chunk starts where this one ends

    def _place_others(self, poses: list[tuple[float, float, float]]) -> None:
        while len(self._others) < len(poses):
            k = len(self._others)
            self._others.append(self._add_pioneer(f"/others/{k}", opacity=0.8, parts=("body",)))
        for handle, pose in zip(self._others, poses, strict=False):
            _place(handle, pose)

    def _place_balls(self, balls: list[tuple[float, float, float, tuple[int, int, int]]]) -> None:
        while len(self._balls) < len(balls):
            k = len(self._balls)
            _, _, radius, colour = balls[k]
            sphere = self.server.scene.add_icosphere(f"/balls/{k}", radius=radius, color=colour)
            self._balls.append(sphere)
        for handle, (x, y, radius, _) in zip(self._balls, balls, strict=False):
            handle.position = (x, y, radius)


def _extent(lines: npt.ArrayLike | None) -> tuple[tuple[float, float, float], float]:
    """The floor grid's centre and size: the map's bounds, or 20 m around the origin."""
    seg = np.asarray(lines if lines is not None else [], dtype=np.float64).reshape(-1, 4)
    if not len(seg):
        return (0.0, 0.0, 0.0), 20.0
    xy = seg.reshape(-1, 2)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    size = float(math.ceil(max(hi - lo) + 2.0))
    return (float(lo[0] + hi[0]) / 2, float(lo[1] + hi[1]) / 2, 0.0), size


def _place(handle: Any, pose: tuple[float, float, float]) -> None:
    handle.position = (pose[0], pose[1], 0.0)
    handle.wxyz = geometry.yaw_quaternion(pose[2])


def _rounded(pose: tuple[float, float, float]) -> tuple[float, ...]:
    # Changes below a millimetre or a milliradian are not worth a message.
    return tuple(round(v, 3) for v in pose)
