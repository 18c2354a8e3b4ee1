"""Motor schemas that command the robot: stop, advance, followwall, and the backoff reflex.

Advance and followwall drive through one guard (``guarded``): whatever they want, the forward
speed is capped so the robot can stop before its body meets an echo on the arc it is about
to drive (the regions of gotopoint look along the goal's corridor only, and a robot turning
towards the goal sweeps its front corners outside it). The echoes are the collector's and,
while navigate keeps it awake, the known walls of its map (``dsh.behaviors.walls``)."""

from __future__ import annotations

import math

import numpy as np

from dsh.robot import Robot, wrap
from dsh.schema import MotorSchema, Schema
from dsh.state import State


def clamp(x: float, limit: float) -> float:
    return max(-limit, min(limit, x))


class Stop(MotorSchema):
    """Stops the robot: the default of gotopoint's level on control absence."""

    period = 0.1

    def __init__(self, robot: Robot, name: str = "stop") -> None:
        super().__init__(name)
        self.robot = robot

    def on_activate(self) -> None:
        self.robot.stop()

    def iteration(self) -> None:
        self.robot.stop()


#: Half length and half width (m) of the rectangle the guard keeps echoes out of: a Pioneer
#: 2-DX's body (0.44 x 0.38 m, symmetric about the centre of rotation) and 3 cm.
BODY = (0.25, 0.22)
#: The deceleration (m/s^2) the guard counts on: under the Pioneer's 0.6 m/s^2, for the control
#: period's delay.
DECEL = 0.4
#: Creeping speed (m/s) that takes a body corner away from an echo before turning on the spot.
CREEP = 0.05


def _met(
    points: np.ndarray, x: np.ndarray, y: np.ndarray, phi: np.ndarray, body: tuple
) -> np.ndarray:
    """For each future pose (x, y, phi) of the robot (current frame), whether an echo comes
    inside the body there, or deeper inside than it is now (a wall point or a remembered echo
    may already lie within the body's margin: moving away from it stays allowed)."""
    half_length, half_width = body

    def depth(px: np.ndarray, py: np.ndarray) -> np.ndarray:
        return np.minimum(half_length - np.abs(px), half_width - np.abs(py))  # > 0: inside

    c, s = np.cos(phi)[:, None], np.sin(phi)[:, None]
    dx, dy = points[None, :, 0] - x[:, None], points[None, :, 1] - y[:, None]
    there = depth(c * dx + s * dy, -s * dx + c * dy)
    now = depth(points[:, 0], points[:, 1])[None, :]
    return np.asarray(((there > 0) & (there > now + 0.005)).any(axis=1))


def free_arc(
    points: np.ndarray, v: float, w: float, body: tuple = BODY, horizon: float = 2.0
) -> float:
    """How far (m) the robot's centre can drive along the arc of (``v``, ``w``) before an echo
    among ``points`` (robot frame) comes inside the ``body`` rectangle (half length, half
    width); ``inf`` when nothing is met within ``horizon`` m or when not driving forward."""
    if len(points) == 0 or v <= 0.0:
        return math.inf
    step = 0.05
    s = np.arange(step, horizon + step / 2, step)
    k = w / v  # curvature of the arc
    if abs(k) < 1e-6:
        x, y = s, np.zeros_like(s)
    else:
        x, y = np.sin(k * s) / k, (1.0 - np.cos(k * s)) / k
    met = _met(points, x, y, k * s, body)
    return float(s[int(np.argmax(met))] - step) if met.any() else math.inf


def guarded(
    v: float,
    w: float,
    points: np.ndarray,
    body: tuple = BODY,
    decel: float = DECEL,
    prefer: float = -1.0,
) -> tuple[float, float]:
    """(v, w) made safe: ``v`` capped so that the robot can stop within the free part of its
    arc; where turning on the spot would swing a corner into an echo, it first creeps, without
    turning, to the nearest place from where the turn is clear (trying the ``prefer`` way
    first: -1 back, 1 forward)."""
    if len(points) == 0:
        return v, w
    if abs(v) < CREEP and w != 0.0:
        turn = np.linspace(0.0, 0.5 * w, 6)[1:]  # the next half second of turning
        zeros = np.zeros_like(turn)
        if not _met(points, zeros, zeros, turn, body).any():
            return v, w
        # Creep to the nearest place, back or forward, from where the turn is clear (and that
        # the body reaches without meeting anything); none within 30 cm: turn as asked.
        for shift in (0.01, 0.02, 0.03, 0.05, 0.1, 0.15, 0.2, 0.3):
            for way in (prefer, -prefer):
                path = np.linspace(0.0, way * shift, 4)[1:]
                if _met(points, path, np.zeros(3), np.zeros(3), body).any():
                    continue
                moved = points - np.array([way * shift, 0.0])
                if not _met(moved, zeros, zeros, turn, body).any():
                    return way * CREEP, 0.0
        return v, w
    free = free_arc(points, v, w, body)
    if math.isinf(free):
        return v, w
    return min(v, math.sqrt(2.0 * decel * max(0.0, free - 0.05))), w


class Guard:
    """``guarded`` for one schema: it keeps creeping the way it crept last, so that two places
    from where the turn is clear, one each way, do not make it rock back and forth."""

    def __init__(self) -> None:
        self.prefer = -1.0

    def __call__(self, v: float, w: float, points: np.ndarray) -> tuple[float, float]:
        v_out, w_out = guarded(v, w, points, prefer=self.prefer)
        if w_out == 0.0 and w != 0.0 and v_out != 0.0:
            self.prefer = math.copysign(1.0, v_out)  # creeping
        return v_out, w_out


def seen(schema: Schema, source: str) -> np.ndarray:
    """The ``points`` stimulus of ``source`` (an (M, 2) array), empty when it has none."""
    got = schema.stimulus(source, "points")
    return np.zeros((0, 2)) if got is None else np.asarray(got.value, np.float64).reshape(-1, 2)


def guard_points(schema: Schema, sensed: np.ndarray, known: str = "walls") -> np.ndarray:
    """The echoes the guard counts: ``sensed`` (the collector's points) and the ``known``
    schema's while someone keeps it awake."""
    if known not in schema.runtime or schema.state_of(known) is State.SLEPT:
        return sensed
    return np.vstack((sensed, seen(schema, known)))


def advance_command(
    theta: float, heading: float, free: float, speed: float = 0.5, clear: float = 1.5
) -> tuple[float, float]:
    """(v, w) towards ``heading`` from ``theta``: faster when the way is clear (``free`` m
    ahead; top ``speed`` at ``clear`` m or more), turning on the spot when facing away."""
    error = wrap(heading - theta)
    v = speed * min(1.0, max(0.0, free / clear)) * max(0.0, math.cos(error)) ** 2
    return v, clamp(1.5 * error, 1.2)


def followwall_command(
    points: np.ndarray, left: bool = True, keep: float = 0.5, speed: float = 0.3
) -> tuple[float, float]:
    """(v, w) along the closest obstacle among the echo ``points`` (robot frame) on the left
    (or right) side, keeping it ``keep`` m away there: less in a gap narrower than twice
    ``keep``, whose middle it takes (following the other side there would turn the robot back
    along it). The guard keeps the body off everything."""
    sign = 1.0 if left else -1.0
    front = 9.0  # the nearest echo within 0.5 rad of the heading, on either side
    ranges = np.hypot(points[:, 0], points[:, 1])
    if len(points):
        ahead = np.abs(np.arctan2(points[:, 1], points[:, 0])) < 0.5
        front = float(ranges[ahead].min(initial=9.0))
        # Follow the chosen side, unless the other side comes too close; in a gap narrower
        # than twice ``keep`` (beside or ahead), keep to its middle.
        own = points[:, 1] * sign > -0.05
        if own.any() and ranges[~own].min(initial=9.0) > 0.4:
            other = ~own & (points[:, 0] > -0.1)
            keep = min(keep, (ranges[own].min() + ranges[other].min(initial=9.0)) / 2)
            points, ranges = points[own], ranges[own]
    if len(points) == 0:
        # Nothing around: curve gently towards the side the wall was on to find it.
        return speed, 0.3 if left else -0.3
    i = int(np.argmin(ranges))
    bearing = math.atan2(points[i, 1], points[i, 0])
    gap = float(ranges[i]) - keep
    # The wall runs perpendicular to the bearing of its closest point; steer along it, and
    # towards or away from it to hold the distance.
    along = wrap(bearing - math.pi / 2) if left else wrap(bearing + math.pi / 2)
    correction = clamp(0.8 * gap, 0.6) * sign
    w = clamp(1.5 * wrap(along + correction), 1.0)
    v = speed * min(1.0, max(0.0, (front - 0.3) / 0.5)) * max(0.0, math.cos(along))
    return v, w


class Advance(MotorSchema):
    """Moves towards a heading: faster when the way is clear, turning to get it if needed.

    Parameters: ``heading`` (rad, odometry frame), ``speed`` (0.5 m/s, the top speed),
    ``clear`` (1.5 m: at this free distance or more it goes at top speed). Reads ``pose`` from
    the collector and ``distance`` from the obstacle schema.
    """

    period = 0.1

    def __init__(
        self,
        robot: Robot,
        name: str = "advance",
        sensors: str = "sensors",
        obstacle: str = "obstacle",
    ) -> None:
        super().__init__(name)
        self.robot, self.sensors, self.obstacle = robot, sensors, obstacle
        self.guard = Guard()

    def iteration(self) -> None:
        pose = self.stimulus(self.sensors, "pose")
        if pose is None:
            return
        p = self.params
        theta = pose.value[2]
        free = self.stimulus(self.obstacle, "distance")
        v, w = advance_command(
            theta,
            float(p.get("heading", theta)),
            math.inf if free is None else free.value,
            float(p.get("speed", 0.5)),
            float(p.get("clear", 1.5)),
        )
        echoes = guard_points(self, seen(self, self.sensors))
        self.robot.set_velocity(*self.guard(v, w, echoes))


class FollowWall(MotorSchema):
    """Moves the robot parallel to the closest obstacle, keeping it on one side.

    Parameters: ``side`` ("left" keeps the obstacle on the left, "right" on the right),
    ``distance`` (0.5 m to keep from it), ``speed`` (0.3 m/s). Reads the collector's echo
    points. Used alone it follows walls; under gotopoint it makes detours.
    """

    period = 0.1

    def __init__(self, robot: Robot, name: str = "followwall", sensors: str = "sensors") -> None:
        super().__init__(name)
        self.robot, self.sensors = robot, sensors
        self.guard = Guard()

    def iteration(self) -> None:
        p = self.params
        points = seen(self, self.sensors)
        v, w = followwall_command(
            points,
            left=p.get("side", "left") == "left",
            keep=float(p.get("distance", 0.5)),
            speed=float(p.get("speed", 0.3)),
        )
        self.robot.set_velocity(*self.guard(v, w, guard_points(self, points)))


class BackOff(MotorSchema):
    """The reflex after a touch (as ARIA's bumper action): back away from the contact, then
    turn away from its side, for as long as the contact is recent.

    Parameters: ``speed`` (0.15 m/s), ``turn`` (0.8 rad/s), ``reverse_time`` (0.8 s of backing
    before turning). Reads the bumper schema's ``front`` and ``left``.
    """

    period = 0.1

    def __init__(self, robot: Robot, name: str = "backoff", bumpers: str = "bumpers") -> None:
        super().__init__(name)
        self.robot, self.bumpers = robot, bumpers
        self._since = 0.0
        self._front, self._left = True, False

    def on_activate(self) -> None:
        self._since = self.now
        front = self.stimulus(self.bumpers, "front")
        left = self.stimulus(self.bumpers, "left")
        self._front = True if front is None else bool(front.value)
        self._left = False if left is None else bool(left.value)

    def iteration(self) -> None:
        p = self.params
        speed, turn = float(p.get("speed", 0.15)), float(p.get("turn", 0.8))
        if self.now - self._since < float(p.get("reverse_time", 0.8)):
            self.robot.set_velocity(-speed if self._front else speed, 0.0)
        else:
            # Turn the contact's side away: a touch on the left turns right (clockwise).
            self.robot.set_velocity(0.0, -turn if self._left else turn)

    def on_deactivate(self) -> None:
        self.robot.stop()
