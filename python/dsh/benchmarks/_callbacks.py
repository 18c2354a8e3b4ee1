"""gotopoint's callbacks with no framework around them: the baselines of ``dsh bench
behaviors`` (a hand-rolled 10 Hz loop, and a py_trees tree) call these, and these call the very
functions the library's gotopoint runs each cycle: the echo memory, obstacle distance and side
clearances, the motion guard (the echoes held by the body, faces continued, the guarded
command), advance's and followwall's commands, and the backoff reflex; in Rust through
``dsh._core`` (what the Rust schemas call), or the Python reference with ``native=False``.

What is left to a baseline is what a framework does: choosing, each cycle, which of stop,
followwall, advance and backoff acts (gotopoint's regions, with its hysteresis)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from dsh import _core
from dsh.behaviors import guard as reference_guard
from dsh.behaviors import motion as reference_motion
from dsh.behaviors import perception as reference_perception
from dsh.robot import SimRobot, wrap

#: gotopoint's defaults (dsh.behaviors.gotopoint.GoToPoint).
STOP, FOLLOW, HYSTERESIS, CORRIDOR, TOLERANCE = 0.2, 1.0, 0.3, 0.25, 0.15
BACKOFF_SPEED, BACKOFF_TURN, REVERSE_TIME, CONTACT_MEMORY = 0.15, 0.8, 0.8, 1.5


class Functions:
    """The per-cycle functions: the Rust ones (``native``) or the Python reference."""

    def __init__(self, native: bool) -> None:
        self.native = native
        if native:
            self.memory: Any = _core.EchoMemory()
            self.guard: Any = _core.NativeGuard()
            self.distance: Callable[..., float] = _core.distance_in_direction
            self.sides: Callable[..., tuple[float, float]] = _core.side_clearances
            self.continued: Callable[[np.ndarray], np.ndarray] = _core.continued
            self.advance: Callable[..., tuple[float, float]] = _core.advance_command
            self.followwall: Callable[..., tuple[float, float, bool]] = _core.followwall_command
        else:
            self.memory = reference_perception.EchoMemory()
            self.guard = reference_guard.Guard()
            self.distance = reference_perception.distance_in_direction
            self.sides = reference_perception.side_clearances
            self.continued = reference_guard.continued
            self.advance = reference_motion.advance_command
            self.followwall = reference_motion.followwall_command

    def guarded(self, v: float, w: float, points: np.ndarray, expected: np.ndarray) -> tuple:
        if self.native:
            return self.guard.command(v, w, points, expected)
        return self.guard(v, w, points, expected)


class GoToPointCallbacks:
    """One robot driving to ``target`` through gotopoint's callbacks, a cycle at a time:
    ``sense`` then one of ``stop``, ``followwall``, ``advance``, ``backoff`` (as ``choice``
    picks, or a framework's own selection over ``seen``)."""

    def __init__(self, robot: SimRobot, target: tuple[float, float], native: bool) -> None:
        self.robot, self.target = robot, target
        self.f = Functions(native)
        self.mounts = np.ascontiguousarray(robot.sonar_poses(), dtype=np.float64)
        self.body = float(np.hypot(self.mounts[:, 0], self.mounts[:, 1]).mean())
        self.now = 0.0
        self.seen: dict[str, Any] = {}
        self.following = False
        self.cornering = False  # followwall turning out of an inside corner
        self.touched_at = -math.inf
        self.backoff_since: float | None = None

    def sense(self) -> None:
        """The collector, bumper contact and obstacle distance along the goal's way."""
        x, y, theta = self.robot.odometry()
        pose = (float(x), float(y), float(theta))
        ranges = np.ascontiguousarray(self.robot.sonar(), dtype=np.float64)
        points = np.ascontiguousarray(
            self.f.memory.update(self.now, pose, ranges, self.mounts, 1.0)
        )
        if self.robot.bumpers().any() or self.robot.stalled():
            self.touched_at = self.now
        goal = math.atan2(self.target[1] - y, self.target[0] - x)
        relative = wrap(goal - theta)
        left, right = self.f.sides(points, relative)
        self.seen = {
            "pose": pose,
            "points": points,
            "goal": goal,
            "distance": self.f.distance(points, relative, CORRIDOR, self.body),
            "left": right >= left,  # go round by the freer side
            "arrived": math.hypot(self.target[0] - x, self.target[1] - y) < TOLERANCE,
            "recent": self.now - self.touched_at <= CONTACT_MEMORY,
        }

    def choice(self) -> str:
        """gotopoint's regions: the reflex first, then stop, followwall (with hysteresis),
        advance."""
        s = self.seen
        follow = FOLLOW + (HYSTERESIS if self.following else 0.0)
        if s["recent"]:
            return "backoff"
        if s["arrived"] or s["distance"] < STOP:
            return "stop"
        return "followwall" if s["distance"] < follow else "advance"

    def _drive(self, v: float, w: float) -> None:
        points, pose = self.seen["points"], self.seen["pose"]
        held = np.ascontiguousarray(self.f.guard.hold(points, pose))
        expected = np.ascontiguousarray(self.f.continued(points))
        self.robot.set_velocity(*self.f.guarded(v, w, held, expected))

    def stop(self) -> None:
        self.following, self.backoff_since = False, None
        self.robot.stop()
        self.f.guard.hold(self.seen["points"], self.seen["pose"])

    def followwall(self) -> None:
        if not self.following:
            self.cornering = False  # as followwall's on_activate
        self.following, self.backoff_since = True, None
        v, w, self.cornering = self.f.followwall(
            self.seen["points"], self.seen["left"], 0.5, 0.3, self.cornering
        )
        self._drive(v, w)

    def advance(self) -> None:
        self.following, self.backoff_since = False, None
        s = self.seen
        self._drive(*self.f.advance(s["pose"][2], s["goal"], s["distance"], 0.5, 1.5))

    def backoff(self) -> None:
        if self.backoff_since is None:
            self.backoff_since = self.now
        if self.now - self.backoff_since < REVERSE_TIME:
            self.robot.set_velocity(-BACKOFF_SPEED, 0.0)
        else:
            self.robot.set_velocity(0.0, BACKOFF_TURN)
