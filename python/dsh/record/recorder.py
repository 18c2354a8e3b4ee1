"""``Recorder``: one run written to an MCAP file, off the schemas' path.

The runtime calls ``sample()`` between steps of ``Runtime.run`` (under the virtual clock, each
time the clock advances; under the wall clock, every 10 ms on the thread that called ``run``,
never on a schema's lane). A sample only copies: the robot's readings, the trace events since
the last one and, less often, the hierarchy and a camera frame. A thread of its own turns the
copies into messages, compresses images and writes the file, so a slow disk never delays a
schema turn: when it falls more than ``backlog`` samples behind, samples are dropped and
counted. ``close()`` (``Runtime.stop()`` calls it, as does leaving the runtime's ``with``
block by an exception or Ctrl-C) writes the file's index, so that even an interrupted run
leaves a complete file.
"""

from __future__ import annotations

import collections
import io
import json
import logging
import os
import queue
import threading
import time
from typing import TYPE_CHECKING, Any

import numpy as np
from mcap.writer import CompressionType, Writer

from dsh.record import messages as m
from dsh.robot import Robot, robot_of, sonar_points
from dsh.viewer.snapshot import Reader, Snapshot

if TYPE_CHECKING:
    from dsh.pool import Pool

log = logging.getLogger("dsh.record")

#: MCAP profile left empty (not ROS): messages are JSON with JSON schemas.
PROFILE = ""
#: Seconds between the writer's batches.
WRITE_EVERY = 0.5
_DONE = object()


class Recorder:
    """Records ``runtime`` and ``robot`` (by default the robot its schemas use) into ``path``.

    ``rate`` (Hz) is how often the robot's readings are sampled (10: the Pioneer's cycle);
    the hierarchy goes at ``hierarchy_rate`` and camera frames (JPEG) at ``camera_rate``
    (0: none). ``world`` (a ``dsh.sim.World``; by default the robot's) gives the map, written
    once. Raises OSError when the file cannot be created."""

    def __init__(
        self,
        runtime: Pool,
        path: str | os.PathLike[str],
        robot: Robot | None = None,
        *,
        world: Any = None,
        rate: float = 10.0,
        hierarchy_rate: float = 2.5,
        camera_rate: float = 2.0,
        navigate: str = "navigate",
        backlog: int = 1000,
    ) -> None:
        if not 0.5 <= rate <= 100.0:
            raise ValueError(f"rate must be between 0.5 and 100 Hz, not {rate}")
        if not 0.0 < hierarchy_rate <= rate or not 0.0 <= camera_rate <= rate:
            raise ValueError("hierarchy_rate and camera_rate must not exceed rate")
        self.path = os.fspath(path)
        self.runtime = runtime
        self.period = 1.0 / rate
        self._hierarchy_every = max(1, round(rate / hierarchy_rate))
        self._camera_every = 0 if camera_rate == 0 else max(1, round(rate / camera_rate))
        self._robot, self._world, self._navigate = robot, world, navigate
        self._reader: Reader | None = None
        self._start = runtime.now
        self._ticks = 0
        self._last_plan: Any = None
        self.dropped = 0
        """Samples dropped because the writer fell behind (a slow disk)."""
        self.errors = 0
        """Samples that could not be written (logged on the dsh.record logger)."""
        self.counts: collections.Counter[str] = collections.Counter()
        """Messages written per topic so far."""
        self._file = open(self.path, "wb")  # noqa: SIM115 - closed by close()
        self._writer = Writer(self._file, chunk_size=128 * 1024, compression=CompressionType.ZSTD)
        self._writer.start(profile=PROFILE, library="dsh")
        self._channels: dict[str, int] = {}
        for topic, schema in m.CHANNELS.items():
            sid = self._writer.register_schema(
                name=schema["title"], encoding="jsonschema", data=json.dumps(schema).encode()
            )
            self._channels[topic] = self._writer.register_channel(
                topic=topic, message_encoding="json", schema_id=sid
            )
        self._queue: queue.Queue[Any] = queue.Queue(maxsize=backlog)
        self._closed = False
        self._thread = threading.Thread(target=self._write_loop, name="dsh-record", daemon=True)
        self._thread.start()

    # -- the run's side: copy, never encode or write

    def sample(self) -> None:
        """Take a sample if one is due (called between the runtime's steps)."""
        if self._closed:
            return
        rt = self.runtime
        if rt.now < self._start + self._ticks * self.period - 1e-9:
            return
        if self._reader is None:
            self._begin()
        assert self._reader is not None
        tick = self._ticks
        self._ticks = int((rt.now - self._start) / self.period + 1e-6) + 1
        camera = self._camera_every > 0 and tick % self._camera_every == 0
        snap = self._reader.take(
            camera=camera, hierarchy=tick % self._hierarchy_every == 0, trace=True
        )
        self._put(("snap", snap))

    def _begin(self) -> None:
        """At the first sample (the pool is complete by then): the robot, the map, the run."""
        robot = self._robot if self._robot is not None else robot_of(self.runtime)
        self._robot = robot
        world = self._world if self._world is not None else getattr(robot, "world", None)
        self._reader = Reader(self.runtime, robot, self._navigate, events=None)
        info = {
            "clock": self.runtime.clock,
            "seed": str(self.runtime.seed),
            "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "sonar_poses": "null" if robot is None else json.dumps(robot.sonar_poses().tolist()),
            "true_pose": json.dumps(callable(getattr(robot, "true_pose", None))),
        }
        self._put(("meta", info))
        if world is not None:
            t = self.runtime.now
            self._put(("map", (t, m.map_message(t, world.lines(), world.boxes()))))

    def _put(self, item: Any) -> None:
        try:
            self._queue.put_nowait(item)
        except queue.Full:
            self.dropped += 1

    def between_steps(self) -> bool:
        """As the runtime's observer (``Runtime.observe``): sample, never end the run."""
        self.sample()
        return False

    def stopped(self) -> None:
        """As the runtime's observer: the run is over, finish the file."""
        self.close()

    def close(self) -> None:
        """Write what is queued and the file's index; idempotent."""
        if self._closed:
            return
        self._closed = True
        self._queue.put(_DONE)  # blocks only while the backlog is full
        self._thread.join()
        try:
            self._writer.finish()
        finally:
            self._file.close()

    # -- the writer's thread

    def _write_loop(self) -> None:
        # In batches, every WRITE_EVERY s: one wake-up (and one take of the GIL from the
        # schemas' lane) per batch rather than per sample.
        while True:
            time.sleep(WRITE_EVERY)
            while True:
                try:
                    item = self._queue.get_nowait()
                except queue.Empty:
                    break
                if item is _DONE:
                    return
                try:
                    self._write(*item)
                except Exception:  # one bad sample must not lose the rest of the run
                    self.errors += 1
                    if self.errors <= 3:
                        log.exception("recording a sample failed")

    def _write(self, kind: str, value: Any) -> None:
        if kind == "meta":
            self._writer.add_metadata("dsh", value)
        elif kind == "map":
            self._emit("/map", *value)
        else:
            for topic, message in self._messages(value):
                self._emit(topic, value.t, message)

    def _emit(self, topic: str, t: float, message: dict[str, Any]) -> None:
        ns = max(0, round(t * 1e9))
        data = json.dumps(message, allow_nan=False, separators=(",", ":")).encode()
        self._writer.add_message(self._channels[topic], log_time=ns, data=data, publish_time=ns)
        self.counts[topic] += 1

    def _messages(self, snap: Snapshot) -> list[tuple[str, dict[str, Any]]]:
        t = snap.t
        out: list[tuple[str, dict[str, Any]]] = []
        if snap.true_pose is not None:
            out.append(("/robot/true_pose", m.pose_message(t, m.MAP, snap.true_pose)))
            out.append(("/tf", m.transform_message(t, m.MAP, snap.true_pose)))
        if snap.odometry is not None:
            out.append(("/robot/odometry", m.pose_message(t, m.ODOM, snap.odometry)))
            if snap.true_pose is None:
                out.append(("/tf", m.transform_message(t, m.ODOM, snap.odometry)))
        if snap.sonar is not None and self._robot is not None:
            points = sonar_points(snap.sonar, self._robot.sonar_poses())
            out.append(("/robot/sonar", m.sonar_message(t, snap.sonar, points)))
        if snap.laser is not None:
            out.append(("/robot/laser", m.laser_message(t, snap.laser)))
        if snap.bumpers is not None:
            out.append(("/robot/contact", m.contact_message(t, snap.bumpers, bool(snap.stalled))))
        if snap.command is not None:
            out.append(("/robot/cmd_vel", m.velocity_message(t, *snap.command)))
        if snap.camera is not None:
            out.append(("/robot/camera", m.image_message(t, _jpeg(snap.camera))))
        if snap.others:
            out.append(("/world/robots", m.poses_message(t, snap.others)))
        out.extend(("/dsh/trace", m.plain(e)) for e in snap.events)
        if snap.hierarchy is not None:
            schemas = [m.plain(_info(i)) for i in snap.hierarchy]
            out.append(("/dsh/hierarchy", {"t": t, "schemas": schemas}))
            plan = (snap.goal, snap.route)
            if plan != self._last_plan:
                self._last_plan = plan
                out.append(("/navigate/plan", m.plan_message(t, snap.goal, snap.route)))
        return out


def _info(info: Any) -> dict[str, Any]:
    d = dict(vars(info))
    d["state"] = info.state.value
    return d


def _jpeg(image: np.ndarray, quality: int = 85) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image, dtype=np.uint8)).save(buf, "JPEG", quality=quality)
    return buf.getvalue()
