"""The ``ros2`` profile read back: each message's CDR decoded by dsh's own message types
(``_core.ros2_message_json``: the structs the recorder encoded it with), and the JSON profile's
topics rebuilt from them (``json_view``), so that replay reads one form whatever the profile.

What the file holds stays as it is (``decode``): the ROS 2 topics, their messages as dicts with
the definitions' field names, except that dsh's own JSON in ``std_msgs/String`` (the trace,
the hierarchy, the plan ...) is the JSON's object, as in the JSON profile, so that two
recordings compare with the wall-clock fields left aside either way.
"""

from __future__ import annotations

import base64
import json
import math
from collections.abc import Sequence
from typing import Any

from dsh import _core

#: The MCAP header's profile of a ROS 2 recording, and its channels' message encoding.
PROFILE, ENCODING = "ros2", "cdr"

STRING = "std_msgs/msg/String"

#: dsh's JSON in ``std_msgs/String``: the ROS 2 topic, and the JSON profile's that has the same.
TEXT_TOPICS = {
    "/dsh/trace": "/dsh/trace",
    "/dsh/hierarchy": "/dsh/hierarchy",
    "/dsh/plan": "/navigate/plan",
    "/dsh/contact": "/robot/contact",
    "/dsh/map": "/map",
}

Messages = tuple[list[float], list[dict[str, Any]]]
Planar = tuple[float, float, float]


def decode(topic: str, type_name: str, data: bytes) -> dict[str, Any]:
    """The message ``data`` (CDR) of ``type_name`` on ``topic`` as a dict; dsh's JSON in a
    ``std_msgs/String`` as the JSON's object. Raises ValueError (``InvalidArgumentError``)
    for a type dsh does not know or data that is not such a message."""
    message: dict[str, Any] = json.loads(_core.ros2_message_json(type_name, data))
    if type_name == STRING and topic in TEXT_TOPICS:
        decoded: dict[str, Any] = json.loads(message["data"])
        return decoded
    return message


def _planar(pose: dict[str, Any]) -> Planar:
    p, q = pose["position"], pose["orientation"]
    return (p["x"], p["y"], 2.0 * math.atan2(q["z"], q["w"]))


def _transform(t: dict[str, Any]) -> Planar:
    return _planar({"position": t["translation"], "orientation": t["rotation"]})


def _compose(a: Planar, b: Planar) -> Planar:
    s, c = math.sin(a[2]), math.cos(a[2])
    theta = a[2] + b[2]
    return (
        a[0] + c * b[0] - s * b[1],
        a[1] + s * b[0] + c * b[1],
        math.atan2(math.sin(theta), math.cos(theta)),
    )


def _pose(p: Planar) -> dict[str, Any]:
    s, c = math.sin(p[2] / 2.0), math.cos(p[2] / 2.0)
    return {
        "position": {"x": p[0], "y": p[1], "z": 0.0},
        "orientation": {"x": 0.0, "y": 0.0, "z": s, "w": c},
    }


def _ranges(values: Sequence[float | None], maximum: float) -> list[float]:
    """No return (``inf``, read back as None) at the sensor's maximum, as the JSON profile
    writes it."""
    return [maximum if v is None else v for v in values]


def _true_pose(tf: dict[str, Any]) -> dict[str, Any] | None:
    """The ground truth of a ``/tf`` message: ``map`` -> ``odom`` then ``odom`` -> ``base_link``."""
    by_child = {t["child_frame_id"]: t for t in tf["transforms"]}
    odom, base = by_child.get("odom"), by_child.get("base_link")
    if odom is None or base is None or odom["header"]["frame_id"] != "map":
        return None
    pose = _compose(_transform(odom["transform"]), _transform(base["transform"]))
    return {"frame_id": "map", "pose": _pose(pose)}


def _sonar(times: list[float], messages: list[dict[str, Any]]) -> Messages:
    """One ``dsh.Sonar`` of each sample's ``Range`` messages (one per disc, at one time)."""
    out: Messages = ([], [])
    for t, m in zip(times, messages, strict=True):
        disc = int(m["header"]["frame_id"].rpartition("_")[2])
        if not out[0] or out[0][-1] != t:
            out[0].append(t)
            out[1].append({"ranges": []})
        ranges = out[1][-1]["ranges"]
        ranges.extend([None] * (disc + 1 - len(ranges)))
        ranges[disc] = m["max_range"] if m["range"] is None else m["range"]
    return out


def json_view(topics: dict[str, Messages]) -> dict[str, Messages]:
    """The JSON profile's topics (those replay reads) from a ROS 2 recording's ``topics``,
    each (times, messages) in time order."""
    view: dict[str, Messages] = {}

    def each(name: str, into: str, convert: Any) -> None:
        times, messages = topics.get(name, ([], []))
        for t, m in zip(times, messages, strict=True):
            converted = convert(m)
            if converted is not None:
                kept = view.setdefault(into, ([], []))
                kept[0].append(t)
                kept[1].append(converted)

    for name, into in TEXT_TOPICS.items():
        each(name, into, lambda m: m)
    each("/odom", "/robot/odometry", lambda m: {"frame_id": "odom", "pose": m["pose"]["pose"]})
    each("/tf", "/robot/true_pose", _true_pose)
    each("/scan", "/robot/laser", lambda m: {"ranges": _ranges(m["ranges"], m["range_max"])})
    each("/cmd_vel", "/robot/cmd_vel", lambda m: {"v": m["linear"]["x"], "w": m["angular"]["z"]})
    each("/dsh/robots", "/world/robots", lambda m: {"frame_id": "map", "poses": m["poses"]})
    each(
        "/camera/image_raw/compressed",
        "/robot/camera",
        lambda m: {"format": m["format"], "data": base64.b64encode(bytes(m["data"])).decode()},
    )
    if "/sonar" in topics:
        view["/robot/sonar"] = _sonar(*topics["/sonar"])
    return view
