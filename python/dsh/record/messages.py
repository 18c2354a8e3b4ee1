"""The channels of a recording, and reading their messages back.

The messages are written in Rust (``rust/dsh-record``: ``messages.rs`` says what each holds,
``schemas/`` their JSON schemas, Foxglove's where the field has one); this module is the
reading side: the channel table as the writer has it, and the decoding that replay needs.
Times are runtime time: simulated seconds under the virtual clock.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from dsh import _core

#: topic -> the JSON schema of its messages (its ``title`` names it), as the writer has them.
CHANNELS: dict[str, dict[str, Any]] = {
    topic: json.loads(schema) for topic, _, schema in _core.record_channels()
}

#: The frames: the world's (true poses, the map), the odometry's, and the robot's body.
MAP, ODOM, ROBOT = "map", "odom", "robot"


def planar(pose: dict[str, Any]) -> tuple[float, float, float]:
    """(x, y, theta) of a Foxglove pose turned about +z only."""
    p, q = pose["position"], pose["orientation"]
    return (p["x"], p["y"], 2.0 * math.atan2(q["z"], q["w"]))


def map_geometry(message: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The walls ((N, 4) segments) and boxes ((K, 4, 2) corners) of a ``/map`` message."""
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
