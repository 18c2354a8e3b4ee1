"""The JSON schemas of a recording's channels.

Where the field has a well-known schema, the channel uses Foxglove's (by name, with its
fields: Foxglove, and tools that read its schemas, show these channels without being told
how): poses, the laser scan, camera images, frame transforms and scene entities for the map.
The DSH-specific ones (sonar with its echo points, contacts, the commanded velocity, the
plan, trace events and the hierarchy) are named ``dsh.*``. Every message is JSON; bytes are
base64, as Foxglove's JSON encoding has them.
"""

from __future__ import annotations

from typing import Any

NUMBER = {"type": "number"}
INTEGER = {"type": "integer"}
STRING = {"type": "string"}
BOOLEAN = {"type": "boolean"}


def _object(title: str | None = None, **properties: Any) -> dict[str, Any]:
    out: dict[str, Any] = {"type": "object", "properties": properties}
    out["required"] = list(properties)
    if title is not None:
        out["title"] = title
    return out


def _array(items: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "items": items}


TIME = _object(
    "time", sec={"type": "integer", "minimum": 0}, nsec={"type": "integer", "minimum": 0}
)
VECTOR3 = _object("foxglove.Vector3", x=NUMBER, y=NUMBER, z=NUMBER)
QUATERNION = _object("foxglove.Quaternion", x=NUMBER, y=NUMBER, z=NUMBER, w=NUMBER)
POSE = _object("foxglove.Pose", position=VECTOR3, orientation=QUATERNION)
COLOR = _object("foxglove.Color", r=NUMBER, g=NUMBER, b=NUMBER, a=NUMBER)
POINT3 = _object("foxglove.Point3", x=NUMBER, y=NUMBER, z=NUMBER)
PLANAR_POINTS = _array({"type": "array", "items": NUMBER, "minItems": 2, "maxItems": 2})

POSE_IN_FRAME = _object("foxglove.PoseInFrame", timestamp=TIME, frame_id=STRING, pose=POSE)
POSES_IN_FRAME = _object(
    "foxglove.PosesInFrame", timestamp=TIME, frame_id=STRING, poses=_array(POSE)
)
FRAME_TRANSFORM = _object(
    "foxglove.FrameTransform",
    timestamp=TIME,
    parent_frame_id=STRING,
    child_frame_id=STRING,
    translation=VECTOR3,
    rotation=QUATERNION,
)
LASER_SCAN = _object(
    "foxglove.LaserScan",
    timestamp=TIME,
    frame_id=STRING,
    pose=POSE,
    start_angle=NUMBER,
    end_angle=NUMBER,
    ranges=_array(NUMBER),
    intensities=_array(NUMBER),
)
COMPRESSED_IMAGE = _object(
    "foxglove.CompressedImage",
    timestamp=TIME,
    frame_id=STRING,
    data={"type": "string", "contentEncoding": "base64"},
    format=STRING,
)
_LINE = _object(
    "foxglove.LinePrimitive",
    type={"type": "integer", "enum": [0, 1, 2]},  # LINE_STRIP, LINE_LOOP, LINE_LIST
    pose=POSE,
    thickness=NUMBER,
    scale_invariant=BOOLEAN,
    points=_array(POINT3),
    color=COLOR,
    colors=_array(COLOR),
    indices=_array(INTEGER),
)
_CUBE = _object("foxglove.CubePrimitive", pose=POSE, size=VECTOR3, color=COLOR)
_ENTITY = _object(
    "foxglove.SceneEntity",
    timestamp=TIME,
    frame_id=STRING,
    id=STRING,
    lifetime=_object("duration", sec=INTEGER, nsec=INTEGER),
    frame_locked=BOOLEAN,
    metadata=_array(_object("foxglove.KeyValuePair", key=STRING, value=STRING)),
    arrows=_array({"type": "object"}),
    cubes=_array(_CUBE),
    spheres=_array({"type": "object"}),
    cylinders=_array({"type": "object"}),
    lines=_array(_LINE),
    triangles=_array({"type": "object"}),
    texts=_array({"type": "object"}),
    models=_array({"type": "object"}),
)
SCENE_UPDATE = _object(
    "foxglove.SceneUpdate",
    deletions=_array({"type": "object"}),
    entities=_array(_ENTITY),
)

SONAR = _object(
    "dsh.Sonar",
    t=NUMBER,
    ranges=_array(NUMBER),
    points=PLANAR_POINTS,
)
SONAR["description"] = "Ranges (m) of the discs, and their echo points (m, robot frame)"
CONTACT = _object("dsh.Contact", t=NUMBER, bumpers=_array(BOOLEAN), stalled=BOOLEAN)
VELOCITY = _object("dsh.Velocity", t=NUMBER, v=NUMBER, w=NUMBER)
VELOCITY["description"] = "The last commanded velocity: v (m/s), w (rad/s)"
PLAN = _object(
    "dsh.Plan",
    t=NUMBER,
    goal={"type": ["array", "null"], "items": NUMBER},
    route={"type": ["array", "null"], "items": _array(NUMBER)},
)
TRACE_EVENT = {
    "title": "dsh.TraceEvent",
    "description": "One event of the runtime's trace (as Runtime.trace() gives it)",
    "type": "object",
    "properties": {"seq": INTEGER, "t": NUMBER, "type": STRING, "schema": STRING},
    "required": ["seq", "t", "type"],
}
HIERARCHY = _object(
    "dsh.Hierarchy",
    t=NUMBER,
    schemas=_array({"type": "object", "description": "a dsh.SchemaInfo as a dictionary"}),
)
RUN_INFO = _object("dsh.RunInfo", clock=STRING, seed=INTEGER, started=STRING, dsh_version=STRING)
