"""``View``: shows one runtime and its robot in a browser, served by a process of its own.

A thread of the program takes snapshots at ``rate`` Hz while a browser is connected and sends
them to the viewer's process (``dsh.viewer.server``), which turns them into scene and panel
updates and sends the browser only what changed. With no client connected the thread only
waits, so a closed tab costs nothing; the GIL-heavy work never runs in the program's process.
"""

from __future__ import annotations

import logging
import math
import os
import threading
import time
from typing import Any

import numpy as np

from dsh.errors import InvalidArgumentError
from dsh.robot import Robot
from dsh.runtime import Runtime
from dsh.snapshot import PANEL_EVENTS, Reader
from dsh.viewer.mapfile import data_points
from dsh.viewer.pacing import Pacer
from dsh.viewer.process import Served, ServerProcess

log = logging.getLogger("dsh.viewer")

# The robot and its sensors go at the full rate; the hierarchy panels at rate / 4 (text
# changing faster cannot be read); camera frames at rate / 10 (rendering one locks the
# simulated world).
PANELS_EVERY = 4
CAMERA_EVERY = 10


class View(Served):
    """Serve ``runtime`` and ``robot`` to a browser at ``url``.

    ``world`` gives the map to draw: a ``dsh.sim.World``, or the path of an ARIA map file
    (its walls, boxes, goals and DATA points). By default a simulated robot's own world is
    drawn and a network robot gets no map. Goals set by the user (a click on the floor, or the
    goal box) go to the ``navigate`` schema's ``goal`` parameter when it is awake.

    Under the virtual clock, pass ``view.until`` to ``runtime.run(until=...)`` to pace the run
    at ``speed`` x real time and make it pausable (``view.pacer``). Close with ``close()`` or
    use it as a context manager. Raises OSError when the server cannot start (a port in use).
    """

    def __init__(
        self,
        runtime: Runtime,
        robot: Robot | None = None,
        *,
        world: Any = None,
        port: int = 8080,
        host: str = "127.0.0.1",
        rate: float = 20.0,
        speed: float = 1.0,
        navigate: str = "navigate",
    ) -> None:
        if not 1.0 <= rate <= 120.0:
            raise InvalidArgumentError(f"rate must be between 1 and 120 Hz, not {rate}")
        self.runtime = runtime
        self.robot = robot
        self.navigate = navigate
        self.pacer = Pacer(runtime, speed)
        self.period = 1.0 / rate
        self.errors = 0
        """Updates that failed (logged on the dsh.viewer logger); the view goes on."""
        self.headless = headless()
        """``DSH_HEADLESS`` is set: the view serves nothing, paces nothing and waits for no
        goal, so a program written with a viewer runs unattended (tests, CI, the docs)."""
        if self.headless:
            self.pacer.close()
            self.world, self._clients = None, 0
            self._new_goal, self._stop = threading.Event(), threading.Event()
            self._stop.set()
            return
        self.world, points = _load_map(robot, world)
        self._clients = 0
        self._new_goal = threading.Event()
        self._stop = threading.Event()
        self._reader = Reader(runtime, robot, navigate, events=PANEL_EVENTS)
        config = {
            "host": host,
            "port": port,
            "virtual": self.pacer.enabled,
            "speed": speed,
            "camera": initial_camera(
                None if self.world is None else self.world.lines(),
                None if robot is None else robot.odometry(),
            ),
            "scene": {
                "lines": None if self.world is None else self.world.lines(),
                "boxes": None if self.world is None else self.world.boxes(),
                "points": points,
                "goals": None
                if self.world is None
                else [(g.name, g.pose.x, g.pose.y) for g in self.world.goals()],
                "sonar_poses": None if robot is None else robot.sonar_poses(),
                "has_true_pose": callable(getattr(robot, "true_pose", None)),
            },
        }
        self._server = ServerProcess(config)
        self._thread = threading.Thread(target=self._loop, name="dsh-viewer", daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        """Where a browser sees it (``DSH_HEADLESS``: nowhere, and it says so)."""
        return "(no viewer: DSH_HEADLESS is set)" if self.headless else self._server.url

    def until(self) -> bool:
        """For ``Runtime.run(until=...)``: paces a virtual-clock run (see ``Pacer``)."""
        return False if self.headless else self.pacer.until()

    #: As the runtime's observer (``Runtime.observe(view)``): it paces every run.
    polls = True

    def before_run(self) -> None:
        """As the runtime's observer: nothing to do before a run."""

    def between_steps(self) -> bool:
        """As the runtime's observer: paces every run."""
        return False if self.headless else self.pacer.until()

    def stopped(self) -> None:
        """As the runtime's observer: the view outlives the run (close it yourself)."""

    def set_goal(self, x: float, y: float) -> None:
        """Send ``navigate`` to (x, y) in the map frame. ValueError when the point is not
        finite, is off the map, or navigate is not awake."""
        if not (math.isfinite(x) and math.isfinite(y)):
            raise InvalidArgumentError(f"goal ({x}, {y}) is not a point")
        if self.world is not None:
            xy = self.world.lines().reshape(-1, 2)
            if len(xy):
                lo, hi = xy.min(axis=0), xy.max(axis=0)
                if not (lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1]):
                    raise InvalidArgumentError(f"goal ({x:.2f}, {y:.2f}) is off the map")
        if self.navigate not in self.runtime or self.runtime.state(self.navigate).value == "SLEPT":
            raise InvalidArgumentError(f"no {self.navigate!r} schema is running to take a goal")
        self.runtime.start(self.navigate, goal=[float(x), float(y)])
        self._new_goal.set()

    def wait_for_goal(self) -> bool:
        """Block until the user sets a new goal (True) or the view is closed (False)."""
        self._new_goal.clear()
        while not self._stop.is_set():
            if self._new_goal.wait(0.2):  # short waits so that Ctrl-C gets through
                return True
        return False

    def goal_from_text(self, text: str) -> str:
        """Set the goal from ``X,Y`` as a user typed it; returns what to tell them."""
        try:
            x, y = (float(v) for v in str(text).replace(" ", "").split(","))
        except ValueError:
            return f"not set: {text!r} is not X,Y in metres"
        return self._try_goal(x, y)

    def _try_goal(self, x: float, y: float) -> str:
        try:
            self.set_goal(x, y)
        except (ValueError, KeyError, RuntimeError) as e:
            return f"not set: {e}"
        return f"navigate to {x:.2f}, {y:.2f}"

    def _handle(self, message: tuple[Any, ...]) -> None:
        """One message from the viewer's process: clients, controls, goals, errors."""
        kind = message[0]
        if kind == "clients":
            self._clients = int(message[1])
        elif kind == "pause":
            self.pacer.pause()
        elif kind == "resume":
            self.pacer.resume()
        elif kind == "step":
            self.pacer.step()
        elif kind == "speed":
            try:
                self.pacer.speed = message[1]
            except ValueError as e:
                log.warning("viewer: %s", e)
        elif kind == "goal_text":
            self._server.send(("notify", message[2], self.goal_from_text(message[1])))
        elif kind == "goal_xy":
            self._server.send(("notify", message[3], self._try_goal(message[1], message[2])))
        elif kind == "error":
            self.errors += 1
            log.error("viewer update failed:\n%s", message[1])

    def _loop(self) -> None:
        tick = 0
        try:
            while not self._stop.is_set():
                while self._server.poll():
                    self._handle(self._server.recv())
                if not self._clients:
                    self._stop.wait(0.1)
                    continue
                started = time.monotonic()
                self._tick(tick)
                tick += 1
                self._stop.wait(max(0.0, self.period - (time.monotonic() - started)))
        except (EOFError, OSError):
            if not self._stop.is_set():
                log.error("the viewer's server process ended")

    def _tick(self, tick: int) -> None:
        try:
            snap = self._reader.take(
                camera=tick % CAMERA_EVERY == 0, hierarchy=tick % PANELS_EVERY == 0
            )
        except Exception:  # the view must never take the run down with it
            self.errors += 1
            if self.errors <= 3:
                log.exception("viewer snapshot failed")
            return
        self._server.send(("snap", snap, self.runtime.clock, self.pacer.paused))

    def close(self) -> None:
        """Stop the update thread and the server; a paced run goes on at full speed."""
        self.pacer.close()
        self._stop.set()
        if self.headless:
            return
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=5.0)
        self._shutdown()

    def _shutdown(self) -> None:
        self._server.close()


def headless() -> bool:
    """Whether ``DSH_HEADLESS`` turns every viewer off (set, and not "0" or empty)."""
    return os.environ.get("DSH_HEADLESS", "") not in ("", "0")


def _load_map(robot: Robot | None, world: Any) -> tuple[Any, Any]:
    """The world to draw and its DATA points (None when there are none)."""
    if world is None:
        return getattr(robot, "world", None), None
    if isinstance(world, str | os.PathLike):
        from dsh import sim

        path = os.fspath(world)
        points, skipped = data_points(path)
        if skipped:
            log.warning("%s: %d DATA lines skipped", path, skipped)
        return sim.World(path), points if len(points) else None
    return world, None


def initial_camera(
    lines: Any, robot: tuple[float, float, float] | None
) -> tuple[tuple[float, float, float], ...]:
    """The browser's first camera (look-at, position, up): above the map's walls (``lines``,
    (N, 4) segments), or else the robot's pose, looking down at it."""
    if lines is not None and len(lines):
        xy = np.asarray(lines, dtype=np.float64).reshape(-1, 2)
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        cx, cy = float(lo[0] + hi[0]) / 2, float(lo[1] + hi[1]) / 2
        span = float(max(hi - lo))
    else:
        cx, cy, _ = robot if robot is not None else (0.0, 0.0, 0.0)
        span = 6.0
    return (cx, cy, 0.0), (cx, cy - 0.6 * span, 0.9 * span), (0.0, 0.0, 1.0)
