"""The network backend: a robot behind the otos (robot) and oculo (camera) servers.

``NetworkRobot`` speaks the JDE protocols through the Rust clients of ``dsh._core`` (a
background thread per connection keeps the latest readings) and offers the same ``Robot``
interface as the in-process simulator, in SI units. ``dsh.robot.open_robot`` picks the backend
from a string, so a schema program switches between the simulator and the servers by
configuration only::

    robot = open_robot("sim")                                  # in-process simulator
    robot = open_robot("otos://127.0.0.1:3000+oculo://127.0.0.1:3001")  # dsh serve, or a robot

Units on the wire are mm, degrees and microseconds; w is counter-clockwise positive.

The links ride out a cut (issue 24): the connections notice a dead link at once (EOF, a write
error, or silence while encoders are owed), reconnect with bounded backoff, subscribe again to
what attention asks for, and go on. Meanwhile ``connected`` is False, ``since_last_reading``
grows (readings age, nothing is republished as new), ``set_velocity`` drops its command
(counted in ``link_stats()``, never raised into a schema, never queued: the server's watchdog
has stopped the robot, and it stays stopped until the next command), and ``camera()`` gives
None. Odometry stays continuous: a cut leaves the server's odometry running, and a restarted
server's (which starts again from zero) is re-anchored at the last pose.
"""

from __future__ import annotations

import collections
import functools
import math
import threading
import time
from collections.abc import Iterable
from typing import Any

import numpy as np
import numpy.typing as npt

from dsh import _core
from dsh.errors import TimedOutError
from dsh.robot.interface import Pose, Robot, wrap
from dsh.robot.native import OtosSource

#: JDE's motors schema resends its command every 100 ms; otos stops a silent commander.
RESEND_PERIOD = 0.1
#: Sonar range reported for a disc not heard from yet (the Pioneer's 5 m).
SONAR_MAX_RANGE = 5.0
#: A wheel counts as stalled when, commanded at least this fast (m/s) for STALL_TIME, the
#: encoders show under a fifth of the commanded progress.
STALL_MIN_SPEED = 0.05
STALL_TIME = 0.5
#: The otos streams a robot offers to perceptual schemas.
STREAMS = ("sonar", "bumpers", "encoders", "laser")
#: Who attends to every stream until ``attach``: the program reading the robot directly.
_DIRECT = "(read directly)"


@functools.cache
def _sonar_poses(model: str) -> npt.NDArray[np.float64]:
    """The sonar mounts of ``model``, read from the simulator's model table."""
    from dsh import sim

    world = sim.World()
    return np.asarray(world.add_robot(model).sonar_poses(), dtype=np.float64)


class NetworkRobot(Robot):
    """A robot served by otos (``robot``) and, optionally, oculo (``camera``).

    ``model`` gives the sonar mounts (the protocol does not carry them). Odometry is in the
    robot's start frame (the protocol's); ``origin``, the start pose in a map frame, puts it
    in that frame instead, as ``SimRobot``'s odometry is. The constructor waits up to
    ``timeout`` seconds for the first odometry reading, so readings are valid at once.

    ``otos`` is the connection, ``model`` and ``origin`` as given. Attention is the
    connection's (``OtosConnection.attend``), shared with the Rust schemas that read it
    (``Localize``): the server sends a stream while anyone attends to it.
    """

    def __init__(
        self,
        robot: str = "otos://127.0.0.1:3000",
        camera: str | None = "oculo://127.0.0.1:3001",
        *,
        model: str = "p2dx",
        name: str = "dsh",
        timeout: float = 5.0,
        origin: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        from dsh._core import OculoConnection, OtosConnection

        self.model = model
        self.origin = Pose(*origin)
        self.otos = OtosConnection(robot, name=name, timeout=timeout)
        self._oculo = None
        #: Frames received from the camera server: one per image request, made only while a
        #: schema that needs images (a colour blob) is awake.
        self.frames_received = 0
        try:
            # Everything until a runtime's schemas say what they read (``attach``, ``attend``).
            self.otos.attend(_DIRECT, list(STREAMS))
            if camera is not None:
                self._oculo = OculoConnection(camera, name=name, timeout=timeout)
            self._poses = _sonar_poses(model)
            state = self.otos.state(after=0, timeout=timeout)
            deadline = time.monotonic() + timeout
            while state["encoders"] is None and time.monotonic() < deadline:
                state = self.otos.state(after=state["updates"], timeout=0.1)
            if state["encoders"] is None:
                raise TimedOutError(f"no odometry from {robot} within {timeout} s")
        except BaseException:
            self.close()
            raise
        self._samples: collections.deque[tuple[float, float, float]] = collections.deque(
            maxlen=round(2 * STALL_TIME / RESEND_PERIOD)
        )
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._resender = threading.Thread(target=self._resend, name="dsh-motors", daemon=True)
        self._resender.start()

    def attach(self, runtime: object) -> None:
        """From now on, receive only what awake perceptual schemas attend to."""
        self.otos.ignore(_DIRECT)

    def attend(self, who: str, streams: Iterable[str]) -> None:
        self.otos.attend(who, [s for s in streams if s in STREAMS])

    def ignore(self, who: str) -> None:
        self.otos.ignore(who)

    @property
    def bytes_received(self) -> int:
        """Bytes received from the robot server so far (the cost of attention on the wire)."""
        return int(self.otos.bytes_received)

    @property
    def subscribed(self) -> frozenset[str]:
        """The otos streams the server sends now."""
        return frozenset(self.otos.subscribed)

    @property
    def connected(self) -> bool:
        """The link to the robot server is up (False during a cut, while it reconnects)."""
        return bool(self.otos.connected)

    @property
    def since_last_reading(self) -> float:
        """Seconds since the robot server's last reading arrived (``math.inf`` before one)."""
        age = self.otos.since_last_reading
        return math.inf if age is None else float(age)

    def link_stats(self) -> dict[str, dict[str, Any] | None]:
        """What the links went through: ``robot`` (``OtosConnection.link_stats``: connections,
        drops, silences, failed_attempts, dropped_messages, dropped_commands, reanchored) and
        ``camera`` (None without one)."""
        camera = self._oculo.link_stats() if self._oculo is not None else None
        return {"robot": self.otos.link_stats(), "camera": camera}

    def _state(self) -> dict:
        return self.otos.state()

    def sonar(self) -> npt.NDArray[np.float64]:
        out = np.full(len(self._poses), SONAR_MAX_RANGE)
        for disc, mm in self._state()["sonar"].items():
            if 0 <= disc < len(out):
                out[disc] = mm / 1000.0
        return out

    def sonar_poses(self) -> npt.NDArray[np.float64]:
        return self._poses

    def odometry(self) -> Pose:
        x, y, theta_deg, _ = self._state()["encoders"]
        x, y, o = x / 1000.0, y / 1000.0, self.origin
        c, s = math.cos(o.theta), math.sin(o.theta)
        return Pose(
            o.x + c * x - s * y, o.y + s * x + c * y, wrap(o.theta + math.radians(theta_deg))
        )

    def bumpers(self) -> npt.NDArray[np.bool_]:
        out = np.zeros(10, dtype=bool)
        for segment, contact in self._state()["bumpers"] or []:
            if 0 <= segment < len(out):
                out[segment] = contact
        return out

    def stalled(self) -> bool:
        """Estimated from the encoders, as otos carries no stall flags: commanded to move for
        at least ``STALL_TIME`` but covering under a fifth of the commanded distance in the
        last ``STALL_TIME``."""
        now = time.monotonic()
        v, _ = self.command()
        unchanged_for = self.otos.command[2]
        with self._lock:
            window = [s for s in self._samples if s[0] >= now - STALL_TIME]
        if abs(v) < STALL_MIN_SPEED or unchanged_for < STALL_TIME or len(window) < 2:
            return False
        (t0, x0, y0), (t1, x1, y1) = window[0], window[-1]
        moved = math.hypot(x1 - x0, y1 - y0) / 1000.0
        return moved < 0.2 * abs(v) * (t1 - t0)

    def laser(self) -> npt.NDArray[np.float64] | None:
        ranges = self._state()["laser"]
        if ranges is None:
            return None
        return np.asarray(ranges, dtype=np.float64) / 1000.0

    def camera(self) -> npt.NDArray[np.uint8] | None:
        """The next frame; None without a camera, and while the camera's link is down."""
        if self._oculo is None or not self._oculo.connected:
            return None
        try:
            _, bgr = self._oculo.image("sif")
        except _core.ConnectionFailedError:
            return None  # the link broke during the request; it is reconnecting
        self.frames_received += 1
        return np.ascontiguousarray(bgr[:, :, ::-1])

    def command(self) -> tuple[float, float]:
        """The last command, whoever gave it: the connection keeps it (a Rust motor schema
        drives through it too, ``_native_drive``)."""
        v_mm, w_deg, _ = self.otos.command
        return v_mm / 1000.0, math.radians(w_deg)

    def set_velocity(self, v: float, w: float) -> None:
        self.otos.drive(v * 1000.0, math.degrees(w))

    def native_source(self) -> OtosSource:
        x, y, theta = self.origin
        return OtosSource(self.otos, self.model, (float(x), float(y), float(theta)), self._oculo)

    def _native_drive(self) -> _core.NativeDrive:
        return _core.otos_drive(self.otos)

    def _resend(self) -> None:
        """The motors cycle: resend the command every 100 ms, and sample the odometry for the
        stall estimate."""
        while not self._stop.wait(RESEND_PERIOD):
            try:
                self.otos.resend()  # nothing while the link is down
                state = self._state()
            except (OSError, ValueError):
                return  # closed
            encoders = state["encoders"]
            if not state["connected"] or encoders is None:
                continue
            with self._lock:
                self._samples.append((time.monotonic(), encoders[0], encoders[1]))

    def close(self) -> None:
        resender = getattr(self, "_resender", None)
        if resender is not None:
            self._stop.set()
            resender.join()
        self.otos.close()
        if self._oculo is not None:
            self._oculo.close()

    def __enter__(self) -> NetworkRobot:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
