"""The channels of a recording, and what one message of each holds.

Each ``*_message`` function turns what the recorder sampled into the JSON object of its
channel's schema (``dsh.record.schemas``). Times are runtime time: simulated seconds under
the virtual clock, so a recording of a 2000x run replays in real time.
"""

from __future__ import annotations

import base64
import math
from typing import Any

import numpy as np

from dsh.record import schemas

#: topic -> the JSON schema of its messages (its ``title`` names it).
CHANNELS: dict[str, dict[str, Any]] = {
    "/map": schemas.SCENE_UPDATE,
    "/robot/true_pose": schemas.POSE_IN_FRAME,
    "/robot/odometry": schemas.POSE_IN_FRAME,
    "/tf": schemas.FRAME_TRANSFORM,
    "/robot/sonar": schemas.SONAR,
    "/robot/laser": schemas.LASER_SCAN,
    "/robot/contact": schemas.CONTACT,
    "/robot/cmd_vel": schemas.VELOCITY,
    "/robot/camera": schemas.COMPRESSED_IMAGE,
    "/world/robots": schemas.POSES_IN_FRAME,
    "/navigate/plan": schemas.PLAN,
    "/dsh/trace": schemas.TRACE_EVENT,
    "/dsh/hierarchy": schemas.HIERARCHY,
}

#: The frames: the world's (true poses, the map), the odometry's, and the robot's body.
MAP, ODOM, ROBOT = "map", "odom", "robot"


def stamp(t: float) -> dict[str, int]:
    ns = max(0, round(t * 1e9))
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def seconds(stamp: dict[str, int]) -> float:
    return stamp["sec"] + stamp["nsec"] * 1e-9


def _pose(x: float, y: float, theta: float) -> dict[str, Any]:
    return {
        "position": {"x": x, "y": y, "z": 0.0},
        "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(theta / 2), "w": math.cos(theta / 2)},
    }


def planar(pose: dict[str, Any]) -> tuple[float, float, float]:
    """(x, y, theta) of a Foxglove pose turned about +z only."""
    p, q = pose["position"], pose["orientation"]
    return (p["x"], p["y"], 2.0 * math.atan2(q["z"], q["w"]))


def pose_message(t: float, frame: str, pose: tuple[float, float, float]) -> dict[str, Any]:
    return {"timestamp": stamp(t), "frame_id": frame, "pose": _pose(*pose)}


def poses_message(t: float, poses: list[tuple[float, float, float]]) -> dict[str, Any]:
    return {"timestamp": stamp(t), "frame_id": MAP, "poses": [_pose(*p) for p in poses]}


def transform_message(t: float, parent: str, pose: tuple[float, float, float]) -> dict[str, Any]:
    x, y, theta = pose
    return {
        "timestamp": stamp(t),
        "parent_frame_id": parent,
        "child_frame_id": ROBOT,
        "translation": {"x": x, "y": y, "z": 0.0},
        "rotation": _pose(x, y, theta)["orientation"],
    }


def sonar_message(t: float, ranges: np.ndarray, points: np.ndarray) -> dict[str, Any]:
    return {"t": t, "ranges": _ranges(ranges), "points": _ranges(points, 2)}


def laser_message(t: float, ranges: np.ndarray, fov: float = math.pi) -> dict[str, Any]:
    return {
        "timestamp": stamp(t),
        "frame_id": ROBOT,
        "pose": _pose(0.0, 0.0, 0.0),
        "start_angle": -fov / 2,
        "end_angle": fov / 2,
        "ranges": _ranges(ranges),
        "intensities": [],
    }


def contact_message(t: float, bumpers: np.ndarray, stalled: bool) -> dict[str, Any]:
    return {"t": t, "bumpers": [bool(b) for b in bumpers], "stalled": bool(stalled)}


def velocity_message(t: float, v: float, w: float) -> dict[str, Any]:
    return {"t": t, "v": float(v), "w": float(w)}


def image_message(t: float, jpeg: bytes) -> dict[str, Any]:
    return {
        "timestamp": stamp(t),
        "frame_id": ROBOT,
        "data": base64.b64encode(jpeg).decode("ascii"),
        "format": "jpeg",
    }


def plan_message(
    t: float, goal: tuple[float, float] | None, route: list[tuple[float, float]] | None
) -> dict[str, Any]:
    return {
        "t": t,
        "goal": None if goal is None else _floats(goal),
        "route": None if route is None else [_floats(p) for p in route],
    }


def map_message(t: float, lines: np.ndarray, boxes: np.ndarray) -> dict[str, Any]:
    """The map as one scene entity: walls as a line list, boxes as cubes."""
    white = {"r": 0.85, "g": 0.85, "b": 0.85, "a": 1.0}
    points = [{"x": float(x), "y": float(y), "z": 0.0} for x, y in np.reshape(lines, (-1, 2))]
    cubes = []
    for corners in np.reshape(boxes, (-1, 4, 2)):
        lo, hi = corners.min(axis=0), corners.max(axis=0)
        (cx, cy), (sx, sy) = (lo + hi) / 2, hi - lo
        cubes.append(
            {
                "pose": _pose(float(cx), float(cy), 0.0),
                "size": {"x": float(sx), "y": float(sy), "z": 0.5},
                "color": {"r": 0.6, "g": 0.45, "b": 0.3, "a": 1.0},
            }
        )
    entity = {
        "timestamp": stamp(t),
        "frame_id": MAP,
        "id": "map",
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": [],
        "arrows": [],
        "cubes": cubes,
        "spheres": [],
        "cylinders": [],
        "lines": [
            {
                "type": 2,
                "pose": _pose(0.0, 0.0, 0.0),
                "thickness": 0.05,
                "scale_invariant": False,
                "points": points,
                "color": white,
                "colors": [],
                "indices": [],
            }
        ],
        "triangles": [],
        "texts": [],
        "models": [],
    }
    return {"deletions": [], "entities": [entity]}


def map_geometry(message: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The walls ((N, 4) segments) and boxes ((K, 4, 2) corners) of a ``map_message``."""
    entity = message["entities"][0]
    pts = [(p["x"], p["y"]) for line in entity["lines"] for p in line["points"]]
    lines = np.asarray(pts, dtype=np.float64).reshape(-1, 4)
    boxes = []
    for cube in entity["cubes"]:
        cx, cy, _ = planar(cube["pose"])
        hx, hy = cube["size"]["x"] / 2, cube["size"]["y"] / 2
        boxes.append(
            [(cx - hx, cy - hy), (cx + hx, cy - hy), (cx + hx, cy + hy), (cx - hx, cy + hy)]
        )
    return lines, np.asarray(boxes, dtype=np.float64).reshape(-1, 4, 2)


def plain(value: Any) -> Any:
    """``value`` as JSON can hold it: numbers that are not finite become None, arrays lists,
    and objects that are not data their repr."""
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, np.generic):
        return plain(value.item())
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    return repr(value)


def _ranges(values: Any, width: int = 0) -> list[Any]:
    """Readings in metres to 0.1 mm (far below any range sensor's noise; writing all 17
    digits of a float costs the writer several times more), None where not finite; rows of
    ``width`` when given."""
    a = np.round(np.asarray(values, dtype=np.float64).ravel(), 4)
    out: list[Any] = np.where(np.isfinite(a), a, np.nan).tolist()
    out = [None if v != v else v for v in out]  # NaN != NaN
    return [out[i : i + width] for i in range(0, len(out), width)] if width else out


def _floats(values: Any) -> list[float | None]:
    return [float(v) if math.isfinite(v) else None for v in np.asarray(values, np.float64).ravel()]
