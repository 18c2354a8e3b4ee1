"""``Replay``: a recorded run (``dsh.record.Recording``, or any ``dsh.snapshot.Recorded``) in
the browser viewer.

The same server process as a live ``View`` shows it; this side keeps the playback clock
(play, pause, speed, step) and, at ``rate`` Hz while a browser is connected, sends the
recorded state at the clock's time. The time slider seeks: the scene's trail and the panels'
history start again from what was recorded up to there.
"""

from __future__ import annotations

import logging
import threading
import time
from typing import Any

from dsh.errors import InvalidArgumentError
from dsh.snapshot import Recorded
from dsh.viewer.pacing import MAX_SPEED, MIN_SPEED
from dsh.viewer.process import Served, ServerProcess
from dsh.viewer.view import CAMERA_EVERY, PANELS_EVERY, initial_camera

log = logging.getLogger("dsh.viewer")

STEP = 0.1


class Replay(Served):
    """Serve ``recording`` at ``url``, playing at ``speed`` x the recorded time (paused when
    ``paused``). OSError when the server cannot start (a port in use)."""

    def __init__(
        self,
        recording: Recorded,
        *,
        port: int = 8080,
        host: str = "127.0.0.1",
        rate: float = 20.0,
        speed: float = 1.0,
        paused: bool = False,
    ) -> None:
        if not MIN_SPEED <= speed <= MAX_SPEED:
            raise InvalidArgumentError(
                f"speed must be between {MIN_SPEED} and {MAX_SPEED}, not {speed}"
            )
        self.recording = recording
        self.period = 1.0 / rate
        self.speed = speed
        self.paused = paused
        self.errors = 0
        self._t = recording.start
        self._sent_t: float | None = None  # the time the panels have events up to
        self._clients = 0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        geometry = recording.map_geometry()
        lines, boxes = (None, None) if geometry is None else geometry
        first = recording.snapshot_at(recording.start, camera=False)
        config = {
            "host": host,
            "port": port,
            "virtual": True,
            "speed": speed,
            "camera": initial_camera(lines, first.true_pose or first.odometry),
            "scene": {
                "lines": lines,
                "boxes": boxes,
                "points": None,
                "goals": None,
                "sonar_poses": recording.sonar_poses,
                "has_true_pose": recording.has_true_pose,
            },
            "replay": (recording.start, recording.end),
        }
        self._server = ServerProcess(config)
        self._thread = threading.Thread(target=self._loop, name="dsh-replay", daemon=True)
        self._thread.start()

    @property
    def t(self) -> float:
        """The playback clock: the recorded time shown."""
        return self._t

    def seek(self, t: float) -> None:
        """Show the recorded state at ``t`` (clamped to the recording)."""
        with self._lock:
            self._t = min(max(float(t), self.recording.start), self.recording.end)
            self._sent_t = None  # the panels start again from the beginning

    def _handle(self, message: tuple[Any, ...]) -> None:
        kind = message[0]
        if kind == "clients":
            self._clients = int(message[1])
        elif kind == "pause":
            self.paused = True
        elif kind == "resume":
            self.paused = False
        elif kind == "step":
            self.paused = True
            with self._lock:
                self._t = min(self._t + STEP, self.recording.end)
        elif kind == "speed":
            self.speed = min(max(float(message[1]), MIN_SPEED), MAX_SPEED)
        elif kind == "seek":
            self.seek(message[1])
        elif kind in ("goal_text", "goal_xy"):
            self._server.send(("notify", message[-1], "not set: a recording takes no goals"))
        elif kind == "error":
            self.errors += 1
            log.error("viewer update failed:\n%s", message[1])

    def _loop(self) -> None:
        tick = 0
        last = time.monotonic()
        try:
            while not self._stop.is_set():
                while self._server.poll():
                    self._handle(self._server.recv())
                now = time.monotonic()
                if not self.paused:
                    with self._lock:
                        self._t = min(self._t + (now - last) * self.speed, self.recording.end)
                last = now
                if self._clients:
                    self._tick(tick)
                    tick += 1
                self._stop.wait(max(0.0, self.period - (time.monotonic() - now)))
        except (EOFError, OSError):
            if not self._stop.is_set():
                log.error("the viewer's server process ended")

    def _tick(self, tick: int) -> None:
        with self._lock:
            t, since = self._t, self._sent_t
        jumped = since is None or t < since
        panels = jumped or tick % PANELS_EVERY == 0
        try:
            if jumped:
                self._server.send(("reset",))
            snap = self.recording.snapshot_at(
                t,
                since=(self.recording.start - 1.0 if jumped else since) if panels else None,
                camera=jumped or tick % CAMERA_EVERY == 0,
            )
            if not panels:
                snap.hierarchy = None  # the panels go at their own, slower rate
            self._server.send(("snap", snap, "recorded", self.paused))
        except (EOFError, OSError):
            raise
        except Exception:  # the replay must never end by one bad message
            self.errors += 1
            if self.errors <= 3:
                log.exception("replay snapshot failed")
            return
        if panels:
            with self._lock:
                if self._sent_t is not None or jumped:
                    self._sent_t = t

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=5.0)
        self._server.close()
