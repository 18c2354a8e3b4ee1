"""``Recording``: an MCAP file of a run read back, for replay, summaries and comparisons.

Messages are read with the ``mcap`` package's reader (a file whose writer never finished, by a
crash, is read as a stream up to where it ends) and kept per topic in time order; a replay
asks for the state at any time (``snapshot_at``) with a binary search per topic. Both profiles
read: a channel's message encoding says how its messages decode (``json``, or ``cdr`` for the
``ros2`` profile, decoded by ``dsh.record.ros2``); ``view`` has the JSON profile's topics
either way, which is what replay reads.
"""

from __future__ import annotations

import bisect
import collections
import dataclasses
import io
import json
import os
from collections.abc import Iterator
from typing import Any

import numpy as np
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader

from dsh.errors import FileFormatError, InvalidArgumentError
from dsh.record import messages as m
from dsh.record import ros2
from dsh.sim import BALL_COLOR
from dsh.snapshot import PANEL_EVENTS, Snapshot
from dsh.state import SchemaInfo, State

#: Fields of a message that hold wall-clock measurements: they differ between two equal runs.
WALL_FIELDS = ("wall", "overruns")


@dataclasses.dataclass
class Topic:
    """One channel's messages: their times (s) and decoded JSON objects, in time order."""

    schema: str
    times: list[float] = dataclasses.field(default_factory=list)
    messages: list[dict[str, Any]] = dataclasses.field(default_factory=list)

    def at(self, t: float) -> dict[str, Any] | None:
        """The latest message at or before ``t``."""
        i = bisect.bisect_right(self.times, t + 1e-9)
        return self.messages[i - 1] if i else None

    def between(self, t0: float, t1: float) -> list[dict[str, Any]]:
        """The messages after ``t0`` up to ``t1``."""
        lo = bisect.bisect_right(self.times, t0 + 1e-9)
        hi = bisect.bisect_right(self.times, t1 + 1e-9)
        return self.messages[lo:hi]


class NotARecordingError(FileFormatError):
    """A file that is MCAP but in neither of dsh's profiles."""


#: The MCAP header's profile of each of dsh's: none for JSON, ``ros2``.
PROFILES = {"": "json", ros2.PROFILE: "ros2"}


class Recording:
    """The messages of the MCAP file ``path``, in either profile (``profile``: "json" or
    "ros2"). Raises OSError when it cannot be read, ValueError when it is not a dsh recording
    (``NotARecordingError`` when it is MCAP of some other kind)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = os.fspath(path)
        self.topics: dict[str, Topic] = {}
        """The file's own topics, each message decoded."""
        self.metadata: dict[str, str] = {}
        self.profile = "json"
        self.complete = True
        """False when the file ends early (its writer did not finish)."""
        with open(self.path, "rb") as f:
            data = f.read()
        try:
            self._read_indexed(data)
        except NotARecordingError:
            raise
        except Exception:  # no summary at the end: read it as a stream, as far as it goes
            self.complete = False
            self.topics, self.metadata = {}, {}
            self._read_stream(data)
        if "/dsh/trace" not in self.topics and not self.metadata:
            raise InvalidArgumentError(f"{self.path}: not a dsh recording (no dsh channels)")
        self.view = self.topics
        """The JSON profile's topics (the file's own, in that profile), as replay reads them."""
        if self.profile == "ros2":
            pairs = {name: (t.times, t.messages) for name, t in self.topics.items()}
            self.view = {
                name: Topic("", times, messages)
                for name, (times, messages) in ros2.json_view(pairs).items()
            }
        self.start = min((t.times[0] for t in self.topics.values() if t.times), default=0.0)
        self.end = max((t.times[-1] for t in self.topics.values() if t.times), default=0.0)
        poses = self.metadata.get("sonar_poses", "null")
        self.sonar_poses = None if poses == "null" else np.asarray(json.loads(poses))
        self.has_true_pose = self.metadata.get("true_pose") == "true"

    def _profile(self, profile: str) -> None:
        if profile not in PROFILES:
            raise NotARecordingError(
                f"{self.path}: an MCAP file of profile {profile!r}, not a dsh recording "
                "(dsh writes the json profile, whose header names none, and ros2)"
            )
        self.profile = PROFILES[profile]

    def _add(self, topic: str, schema: str, encoding: str, log_time: int, data: bytes) -> None:
        if encoding == "json":
            message = json.loads(data)
        elif encoding == ros2.ENCODING:
            try:
                message = ros2.decode(topic, schema, data)
            except ValueError as e:
                raise NotARecordingError(f"{self.path}: {topic} is not dsh's: {e}") from e
        else:
            raise NotARecordingError(
                f"{self.path}: {topic} has messages in {encoding!r}: neither of dsh's "
                "profiles (json, or ros2's cdr)"
            )
        into = self.topics.setdefault(topic, Topic(schema))
        into.times.append(log_time * 1e-9)
        into.messages.append(message)

    def _read_indexed(self, data: bytes) -> None:
        reader = make_reader(io.BytesIO(data))
        if reader.get_summary() is None:
            raise InvalidArgumentError("no summary")
        self._profile(reader.get_header().profile)
        for meta in reader.iter_metadata():
            if meta.name == "dsh":
                self.metadata.update(meta.metadata)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            name = schema.name if schema else ""
            self._add(channel.topic, name, channel.message_encoding, message.log_time, message.data)

    def _read_stream(self, data: bytes) -> None:
        from mcap.records import Channel, Header, Message, Metadata, Schema

        schemas: dict[int, str] = {}
        channels: dict[int, tuple[str, str, str]] = {}
        try:
            for record in StreamReader(io.BytesIO(data), skip_magic=False).records:
                if isinstance(record, Header):
                    self._profile(record.profile)
                elif isinstance(record, Schema):
                    schemas[record.id] = record.name
                elif isinstance(record, Channel):
                    schema = schemas.get(record.schema_id, "")
                    channels[record.id] = (record.topic, schema, record.message_encoding)
                elif isinstance(record, Metadata) and record.name == "dsh":
                    self.metadata.update(record.metadata)
                elif isinstance(record, Message) and record.channel_id in channels:
                    self._add(*channels[record.channel_id], record.log_time, record.data)
        except NotARecordingError:
            raise
        except Exception:  # the cut: what came before it is kept
            pass
        for kept in self.topics.values():  # in time order, as the indexed reader gives them
            order = np.argsort(kept.times, kind="stable")
            kept.times = [kept.times[i] for i in order]
            kept.messages = [kept.messages[i] for i in order]

    @property
    def duration(self) -> float:
        return self.end - self.start

    def __getitem__(self, topic: str) -> Topic:
        return self.topics[topic]

    def messages(self) -> Iterator[tuple[str, float, dict[str, Any]]]:
        """Every message as (topic, time, content), topics in name order, each in time order."""
        for name in sorted(self.topics):
            topic = self.topics[name]
            yield from ((name, t, msg) for t, msg in zip(topic.times, topic.messages, strict=True))

    def arbitrations(self) -> collections.Counter[str]:
        """Arbitrations per level (the parent whose level was arbitrated)."""
        trace = self.view.get("/dsh/trace")
        events = [] if trace is None else trace.messages
        return collections.Counter(
            str(e.get("level")) for e in events if e.get("type") == "arbitration"
        )

    def map_geometry(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The recorded map's walls and boxes, or None without a map."""
        topic = self.view.get("/map")
        return None if topic is None or not topic.messages else m.map_geometry(topic.messages[0])

    def snapshot_at(self, t: float, since: float | None = None, camera: bool = True) -> Snapshot:
        """What the viewer would have shown at ``t``: the latest sample of each kind, and the
        panels' trace events after ``since`` (by default, none) up to ``t``."""
        get = self._latest(t)
        snap = Snapshot(t=t, hierarchy=None, events=[])
        pose = get("/robot/true_pose")
        snap.true_pose = None if pose is None else m.planar(pose["pose"])
        odom = get("/robot/odometry")
        snap.odometry = None if odom is None else m.planar(odom["pose"])
        sonar = get("/robot/sonar")
        snap.sonar = None if sonar is None else _array(sonar["ranges"])
        laser = get("/robot/laser")
        snap.laser = None if laser is None else _array(laser["ranges"])
        contact = get("/robot/contact")
        if contact is not None:
            snap.bumpers = np.asarray(contact["bumpers"], dtype=bool)
            snap.stalled = bool(contact["stalled"])
        cmd = get("/robot/cmd_vel")
        snap.command = None if cmd is None else (cmd["v"], cmd["w"])
        others = get("/world/robots")
        snap.others = [] if others is None else [m.planar(p) for p in others["poses"]]
        balls = get("/world/balls")  # positions only: shown at the library's ball size
        snap.balls = (
            [] if balls is None else [(*m.planar(p)[:2], 0.1, BALL_COLOR) for p in balls["poses"]]
        )
        if camera:
            image = get("/robot/camera")
            snap.camera = None if image is None else _decode_jpeg(image["data"])
        hierarchy = get("/dsh/hierarchy")
        if hierarchy is not None:
            snap.hierarchy = [_schema_info(d) for d in hierarchy["schemas"]]
        plan = get("/navigate/plan")
        if plan is not None:
            snap.goal = None if plan["goal"] is None else tuple(plan["goal"])
            snap.route = None if plan["route"] is None else [tuple(p) for p in plan["route"]]
        if since is not None and "/dsh/trace" in self.view:
            events = self.view["/dsh/trace"].between(since, t)
            snap.events = [e for e in events if e.get("type") in PANEL_EVENTS]
        return snap

    def _latest(self, t: float) -> Any:
        def get(topic: str) -> dict[str, Any] | None:
            found = self.view.get(topic)
            return None if found is None else found.at(t)

        return get

    def summary(self) -> str:
        """What is in the file, as ``dsh replay --summary`` prints it."""
        wide = max([20, *map(len, self.topics)])
        schema_wide = max([26, *(len(t.schema) for t in self.topics.values())])
        lines = [
            f"{self.path}: {self.duration:.1f} s recorded ({self.metadata.get('clock', '?')} "
            f"clock, seed {self.metadata.get('seed', '?')}, {self.profile} profile)"
            + ("" if self.complete else "; the file ends early (its run did not finish)"),
            f"{'channel':<{wide}} {'schema':<{schema_wide}} {'messages':>8}",
        ]
        for name in sorted(self.topics):
            topic = self.topics[name]
            lines.append(f"{name:<{wide}} {topic.schema:<{schema_wide}} {len(topic.messages):>8}")
        arb = self.arbitrations()
        per_level = ", ".join(f"{k}: {v}" for k, v in sorted(arb.items())) or "none"
        lines.append(f"arbitrations per level: {per_level}")
        return "\n".join(lines)


def first_difference(a: Recording, b: Recording) -> str | None:
    """Where two recordings first differ in message content (wall-clock fields aside): the
    earliest differing message over all topics, or None when they are equal."""
    found: list[tuple[float, str]] = []
    for name in sorted(set(a.topics) | set(b.topics)):
        ta, tb = a.topics.get(name), b.topics.get(name)
        if ta is None or tb is None:
            found.append((0.0, f"{name}: only in {a.path if tb is None else b.path}"))
            continue
        for i, (ma, mb) in enumerate(zip(ta.messages, tb.messages, strict=False)):
            if ta.times[i] != tb.times[i] or _content(ma) != _content(mb):
                t = min(ta.times[i], tb.times[i])
                found.append((t, f"{name} at t={t:.3f} s (message {i}): {_diff(ma, mb)}"))
                break
        else:
            if len(ta.messages) != len(tb.messages):
                n = min(len(ta.messages), len(tb.messages))
                t = (ta.times if len(ta.times) > n else tb.times)[n]
                found.append((t, f"{name}: {len(ta.messages)} messages against {len(tb.messages)}"))
    return min(found)[1] if found else None


def _content(message: Any) -> Any:
    if isinstance(message, dict):
        return {k: _content(v) for k, v in message.items() if k not in WALL_FIELDS}
    if isinstance(message, list):
        return [_content(v) for v in message]
    return message


def _diff(a: Any, b: Any, path: str = "") -> str:
    """The first place where ``a`` and ``b`` (wall-clock fields aside) differ, as a path."""
    if isinstance(a, dict) and isinstance(b, dict):
        ca, cb = _content(a), _content(b)
        for key in sorted(set(ca) | set(cb)):
            if ca.get(key) != cb.get(key):
                return _diff(ca.get(key), cb.get(key), f"{path}.{key}" if path else key)
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            if _content(x) != _content(y):
                return _diff(x, y, f"{path}[{i}]")
    return f"{path or 'message'}: {_short(a)} against {_short(b)}"


def _short(value: Any, limit: int = 80) -> str:
    text = json.dumps(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _array(values: list[float | None]) -> np.ndarray:
    return np.array([np.nan if v is None else v for v in values], dtype=np.float64)


def _schema_info(d: dict[str, Any]) -> SchemaInfo:
    fields = {f.name for f in dataclasses.fields(SchemaInfo)}
    values = {k: v for k, v in d.items() if k in fields}
    values["state"] = State(values["state"])
    return SchemaInfo(**values)


def _decode_jpeg(data: str) -> np.ndarray:
    import base64

    from PIL import Image

    with Image.open(io.BytesIO(base64.b64decode(data))) as image:
        return np.asarray(image.convert("RGB"), dtype=np.uint8)
