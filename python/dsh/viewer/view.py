"""``View``: a viser server showing one runtime and its robot, fed by its own thread.

The thread takes a snapshot at ``rate`` Hz while a browser is connected and sends what
changed; with no client connected it only waits, so a closed tab costs nothing. While one is
connected it lowers the interpreter's thread switch interval (process-wide; restored when the
last client leaves), so that the schemas' threads do not wait long for the GIL it holds.
"""

from __future__ import annotations

import contextlib
import io
import logging
import math
import os
import sys
import threading
import time
from typing import Any

import viser

from dsh.robot import Robot
from dsh.runtime import Runtime
from dsh.viewer.mapfile import data_points
from dsh.viewer.pacing import Pacer
from dsh.viewer.panels import Panels
from dsh.viewer.scene import Scene
from dsh.viewer.snapshot import Reader

log = logging.getLogger("dsh.viewer")

# The robot and its sensors go at the full rate; text panels at rate / 4 (faster cannot be
# read), camera frames at rate / 10 (rendering one locks the simulated world).
PANELS_EVERY = 4
CAMERA_EVERY = 10
# While a browser is connected the interpreter switches threads every 0.5 ms instead of 5: a
# schema thread waiting for the GIL held by this one then waits at most that long.
SWITCH_INTERVAL = 0.0005


class View:
    """Serve ``runtime`` and ``robot`` to a browser at ``url``.

    ``world`` gives the map to draw: a ``dsh.sim.World``, or the path of an ARIA map file
    (its walls, boxes, goals and DATA points). By default a simulated robot's own world is
    drawn and a network robot gets no map. Goals set by the user (a click on the floor, or the
    goal box) go to the ``navigate`` schema's ``goal`` parameter when it is awake.

    Under the virtual clock, pass ``view.until`` to ``runtime.run(until=...)`` to pace the run
    at ``speed`` x real time and make it pausable (``view.pacer``). Close with ``close()`` or
    use it as a context manager.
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
            raise ValueError(f"rate must be between 1 and 120 Hz, not {rate}")
        self.runtime = runtime
        self.robot = robot
        self.navigate = navigate
        self.pacer = Pacer(runtime, speed)
        self.period = 1.0 / rate
        self.errors = 0
        """Update ticks that failed (logged on the dsh.viewer logger); the view goes on."""
        world, points = _load_map(robot, world)
        self.world = world
        with contextlib.redirect_stdout(io.StringIO()):  # viser prints a banner: we print url
            self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self._host = host
        try:
            self.scene = Scene(
                self.server,
                lines=None if world is None else world.lines(),
                boxes=None if world is None else world.boxes(),
                points=points,
                goals=None
                if world is None
                else [(g.name, g.pose.x, g.pose.y) for g in world.goals()],
                sonar_poses=None if robot is None else robot.sonar_poses(),
                has_true_pose=callable(getattr(robot, "true_pose", None)),
            )
            self.panels = Panels(
                self.server,
                self.pacer,
                set_goal=self._goal_from_text,
            )
            self.server.scene.on_click()(self._on_click)
            self._frame_camera()
        except BaseException:
            self.server.stop()
            raise
        self._reader = Reader(runtime, robot, navigate)
        self._new_goal = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="dsh-viewer", daemon=True)
        self._thread.start()

    def _frame_camera(self) -> None:
        """Start the browser's camera above the map (or the robot), looking down at it."""
        cam = self.server.initial_camera
        if self.world is not None and len(self.world.lines()):
            xy = self.world.lines().reshape(-1, 2)
            lo, hi = xy.min(axis=0), xy.max(axis=0)
            cx, cy = float(lo[0] + hi[0]) / 2, float(lo[1] + hi[1]) / 2
            span = float(max(hi - lo))
        else:
            cx, cy, _ = self.robot.odometry() if self.robot is not None else (0.0, 0.0, 0.0)
            span = 6.0
        cam.look_at = (cx, cy, 0.0)
        cam.position = (cx, cy - 0.6 * span, 0.9 * span)
        cam.up = (0.0, 0.0, 1.0)

    @property
    def url(self) -> str:
        host = "127.0.0.1" if self._host in ("0.0.0.0", "") else self._host
        return f"http://{host}:{self.server.get_port()}"

    def until(self) -> bool:
        """For ``Runtime.run(until=...)``: paces a virtual-clock run (see ``Pacer``)."""
        return self.pacer.until()

    def set_goal(self, x: float, y: float) -> None:
        """Send ``navigate`` to (x, y) in the map frame. ValueError when the point is not
        finite, is off the map, or navigate is not awake."""
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError(f"goal ({x}, {y}) is not a point")
        if self.world is not None:
            xy = self.world.lines().reshape(-1, 2)
            if len(xy):
                lo, hi = xy.min(axis=0), xy.max(axis=0)
                if not (lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1]):
                    raise ValueError(f"goal ({x:.2f}, {y:.2f}) is off the map")
        if self.navigate not in self.runtime or self.runtime.state(self.navigate).value == "SLEPT":
            raise ValueError(f"no {self.navigate!r} schema is running to take a goal")
        self.runtime.start(self.navigate, goal=[float(x), float(y)])
        self._new_goal.set()

    def wait_for_goal(self) -> bool:
        """Block until the user sets a new goal (True) or the view is closed (False)."""
        self._new_goal.clear()
        while not self._stop.is_set():
            if self._new_goal.wait(0.2):  # short waits so that Ctrl-C gets through
                return True
        return False

    def _try_goal(self, x: float, y: float) -> str:
        try:
            self.set_goal(x, y)
        except (ValueError, KeyError, RuntimeError) as e:
            return f"not set: {e}"
        return f"navigate to {x:.2f}, {y:.2f}"

    def wait_closed(self) -> None:
        """Block until ``close()`` (or Ctrl-C, in the main thread)."""
        while not self._stop.wait(0.2):
            pass

    def _goal_from_text(self, text: str) -> str:
        try:
            x, y = (float(v) for v in text.replace(" ", "").split(","))
        except ValueError:
            return f"not set: {text!r} is not X,Y in metres"
        return self._try_goal(x, y)

    def _on_click(self, event: Any) -> None:
        from dsh.viewer.geometry import floor_hit

        hit = floor_hit(event.ray_origin, event.ray_direction)
        message = "not set: the click missed the floor" if hit is None else self._try_goal(*hit)
        event.client.add_notification("Goal", message, auto_close_seconds=4.0)

    def _loop(self) -> None:
        tick = 0
        switch: float | None = None  # the interpreter's switch interval before a client came
        try:
            while not self._stop.is_set():
                if not self.server.get_clients():
                    if switch is not None:
                        sys.setswitchinterval(switch)
                        switch = None
                    self._stop.wait(0.1)
                    continue
                if switch is None:
                    switch = sys.getswitchinterval()
                    sys.setswitchinterval(min(switch, SWITCH_INTERVAL))
                started = time.monotonic()
                self._tick(tick)
                tick += 1
                self._stop.wait(max(0.0, self.period - (time.monotonic() - started)))
        finally:
            if switch is not None:
                sys.setswitchinterval(switch)

    def _tick(self, tick: int) -> None:
        try:
            snap = self._reader.take(
                camera=tick % CAMERA_EVERY == 0, hierarchy=tick % PANELS_EVERY == 0
            )
            # sleep(0) hands the GIL to a schema thread waiting for it, between the steps.
            time.sleep(0)
            with self.server.atomic():
                self.scene.update(snap)
                if snap.hierarchy is not None:
                    time.sleep(0)
                    self.panels.update(snap, self.runtime.clock, self.pacer.paused)
        except Exception:  # the view must never take the run down with it
            self.errors += 1
            if self.errors <= 3:
                log.exception("viewer update failed")

    def close(self) -> None:
        """Stop the update thread and the server; a paced run goes on at full speed."""
        self.pacer.close()
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=5.0)
        with contextlib.redirect_stdout(io.StringIO()):
            self.server.stop()

    def __enter__(self) -> View:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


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
