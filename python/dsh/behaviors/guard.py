"""The motion guard: whatever advance and followwall want, the robot's body stays off the
echoes around it.

Forward speed is capped so the robot can stop before its body meets an echo on the arc it is
about to drive (the regions of gotopoint look along the goal's corridor only, and a robot
turning towards the goal sweeps its front corners outside it). Before a turn on the spot that
would swing a corner into an echo, it creeps to where the turn is clear; blocked at once, it
swerves; with an echo deeper in than it may be, it eases off. The echoes are the collector's,
those it heard by the body and holds there (``Guard.hold``) and, while navigate keeps it
awake, the known walls of its map (``dsh.behaviors.walls``).
"""

from __future__ import annotations

import math

import numpy as np

from dsh import _core
from dsh.robot import from_robot_frame, to_robot_frame
from dsh.schema import Schema
from dsh.state import State

#: Half length and half width (m) of the rectangle the guard keeps echoes out of: a Pioneer
#: 2-DX's body (0.44 x 0.38 m, symmetric about the centre of rotation) and 3 cm.
BODY = (0.25, 0.22)
#: How far (m) the rectangle reaches beyond the body itself.
MARGIN = 0.03
#: The deceleration (m/s^2) the guard counts on: under the Pioneer's 0.6 m/s^2, for the control
#: period's delay.
DECEL = 0.4
#: Turn rates (rad/s, added to the one asked) and the speed (m/s) of the arcs the guard tries
#: when the way ahead is blocked at once.
SWERVE = (0.3, -0.3, 0.6, -0.6, 1.0, -1.0)
SWERVE_SPEED = 0.15

#: How deep (m) an echo may come inside the rectangle: 1 cm short of the body itself. Below
#: it, an echo may come 5 mm deeper a turn (odometry and the arc's steps jitter by about as
#: much); beyond it, no deeper at all (else the robot would slide in 5 mm a turn).
TOUCH = 0.02
#: Creeping speed (m/s) that takes a body corner away from an echo before turning on the spot.
CREEP = 0.05
#: How far (m) the guard looks, back and forward, for a place from where a turn is clear.
SHIFTS = tuple(k / 100 for k in range(1, 31))


def _depth(px: np.ndarray, py: np.ndarray, body: tuple) -> np.ndarray:
    """How deep (m) each point lies inside the body rectangle (> 0: inside)."""
    return np.minimum(body[0] - np.abs(px), body[1] - np.abs(py))


def _met(
    points: np.ndarray, x: np.ndarray, y: np.ndarray, phi: np.ndarray, body: tuple
) -> np.ndarray:
    """For each future pose (x, y, phi) of the robot (current frame), whether an echo comes
    inside the body there, deeper than it is now (a wall point or a remembered echo may
    already lie within the body's margin: moving along or away from it stays allowed; see
    ``TOUCH``)."""
    c, s = np.cos(phi)[:, None], np.sin(phi)[:, None]
    dx, dy = points[None, :, 0] - x[:, None], points[None, :, 1] - y[:, None]
    there = _depth(c * dx + s * dy, -s * dx + c * dy, body)
    now = _depth(points[:, 0], points[:, 1], body)[None, :]
    limit = np.maximum(np.minimum(now + 0.005, TOUCH), now + 1e-9)
    return np.asarray(((there > 0) & (there > limit)).any(axis=1))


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
    expected: np.ndarray | None = None,
    keep: bool = False,
) -> tuple[float, float]:
    """(v, w) made safe: ``v`` capped so that the robot can stop within the free part of its
    arc; where turning on the spot would swing a corner into an echo, it first creeps, without
    turning, to the nearest place from where the turn is clear (trying the ``prefer`` way
    first: -1 back, 1 forward; with ``keep``, already creeping that way, any place that way
    comes before a nearer one the other way). Points ``expected`` but not heard
    (``continued``) ahead of the body only slow the robot, down to ``WARY``: a guess there
    never stops it, and gotopoint's stop comes in time if the surface is there. Beside the
    body, nothing will hear it in time, and they count as echoes on the arc the robot drives
    (not for a turn on the spot: see below); but not one within the body itself (deeper than
    ``MARGIN``): the face ends before it, or the bumpers would feel it."""
    if len(points) == 0 and (expected is None or len(expected) == 0):
        return v, w
    away = _unpinned(points, body)
    if away is not None:
        return away
    if expected is not None and len(expected):
        expected = expected[_depth(expected[:, 0], expected[:, 1], body) <= MARGIN]
        beside = np.abs(expected[:, 0]) <= body[0]
        heard, points, expected = points, np.vstack((points, expected[beside])), expected[~beside]
    else:
        heard = points
    # A turn on the spot counts only what was heard: among the echoes of a box's two faces
    # round its corner, the line through one of each is continued off the box, into the
    # free floor beside the body, and such guesses kept a robot from turning out of a pocket.
    if abs(v) < CREEP and w != 0.0:
        return _turn(v, w, heard, body, prefer, keep)

    def stoppable(free: float) -> float:
        return math.sqrt(2.0 * decel * max(0.0, free - 0.05))

    wanted = v
    v = min(v, stoppable(free_arc(points, v, w, body)))
    if v < CREEP <= wanted:
        # Blocked at once (a corner just ahead of the body's own): swerve slowly along the
        # arc nearest to the one asked that is free, rather than stand there.
        for dw in SWERVE:
            slow = stoppable(free_arc(points, SWERVE_SPEED, w + dw, body))
            if slow >= CREEP:
                return min(SWERVE_SPEED, slow), w + dw
        if w != 0.0:
            # No arc is free: what is left of the command is a turn on the spot, which the
            # guard checks as one (unchecked, it swung a corner into what blocked the way).
            return _turn(v, w, heard, body, prefer, keep)
    if expected is not None and len(expected) and v > WARY:
        v = min(v, max(WARY, stoppable(free_arc(expected, v, w, body))))
    return v, w


def _turn(
    v: float, w: float, points: np.ndarray, body: tuple, prefer: float, keep: bool
) -> tuple[float, float]:
    """A turn on the spot (``v`` under ``CREEP``) made safe: as asked where it swings no
    corner into an echo, else a creep to a place from where it does not (``guarded``)."""
    turn = np.linspace(0.0, 0.5 * w, 6)[1:]  # the next half second of turning
    zeros = np.zeros_like(turn)
    if not _met(points, zeros, zeros, turn, body).any():
        return v, w
    # Creep to the nearest place, back or forward, from where the turn is clear (and that
    # the body reaches without meeting anything); none within 30 cm: turn as asked. Every
    # centimetre: such a place can be a centimetre long, and one that coarser steps miss
    # once the robot crept a few millimetres towards it sends it the other way, rocking.
    # Already creeping towards one (``keep``), it goes on to it while one lies that way:
    # echoes come and go as it creeps (a sonar's next reading, a face that a ray meets
    # now), and a nearer place the other way, or a path that way blocked a moment,
    # turned it round, again and again.
    ways = ((prefer,), (-prefer,)) if keep else ((prefer, -prefer),)
    for group in ways:
        for shift in SHIFTS:
            for way in group:
                path = np.linspace(0.0, way * shift, 4)[1:]
                if _met(points, path, np.zeros(3), np.zeros(3), body).any():
                    continue
                moved = points - np.array([way * shift, 0.0])
                if not _met(moved, zeros, zeros, turn, body).any():
                    return way * CREEP, 0.0
    return v, w


#: Small moves (v, w) that may take the body off an echo deeper than ``TOUCH``, and how far
#: each goes in one look (m, rad).
_EASE = (
    (-CREEP, 0.0, -0.02, 0.0),
    (CREEP, 0.0, 0.02, 0.0),
    (0.0, 0.3, 0.0, 0.05),
    (0.0, -0.3, 0.0, -0.05),
)


def _unpinned(points: np.ndarray, body: tuple) -> tuple[float, float] | None:
    """The small move that eases the body off echoes deeper than ``TOUCH`` (the robot's lag
    behind its commands can take it there), or None when none is that deep. Moving along
    such an echo is no cure: the real body, rounder than the rectangle, is wider further in."""
    pinned = _depth(points[:, 0], points[:, 1], body) > TOUCH
    if not pinned.any():
        return None
    best, deepest = None, float(_depth(points[pinned, 0], points[pinned, 1], body).max())
    for v, w, dx, dphi in _EASE:
        x, phi = np.array([dx]), np.array([dphi])
        c, s = math.cos(dphi), math.sin(dphi)
        px, py = points[pinned, 0] - dx, points[pinned, 1]
        there = float(_depth(c * px + s * py, -s * px + c * py, body).max())
        if there < deepest and not _met(points[~pinned], x, np.zeros(1), phi, body).any():
            best, deepest = (v, w), there
    return best


#: How far (m) beyond the rectangle the guard holds an echo (``Guard.hold``): as far as the
#: rectangle's corners swing out beyond its sides in a turn on the spot.
HOLD = math.hypot(*BODY) - BODY[1]


def _by_body(points: np.ndarray) -> np.ndarray:
    """Which of ``points`` (robot frame) the guard holds: within ``HOLD`` of the rectangle,
    and not deeper than ``MARGIN`` in it."""
    depth = _depth(points[:, 0], points[:, 1], BODY)
    return np.asarray((depth > -HOLD) & (depth <= MARGIN))


class Guard:
    """``guarded`` for one body: it keeps creeping the way it crept last, so that two places
    from where the turn is clear, one each way, do not make it rock back and forth; while it
    creeps, it keeps to that way as long as such a place lies that way. It holds the echoes
    by the body (``hold``)."""

    def __init__(self) -> None:
        self.prefer = -1.0
        self.creeping = False
        self._held = np.zeros((0, 2))  # the echoes held by the body (odometry frame)
        self._core: _core.NativeGuard | None = None

    def _native(self) -> _core.NativeGuard:
        """This body's guard in Rust (``dsh-schemas``' ``guard.rs``), for the native motor
        schemas that drive it: one per body, as this object is."""
        if self._core is None:
            self._core = _core.NativeGuard()
        return self._core

    def hold(self, points: np.ndarray, pose: tuple[float, float, float]) -> np.ndarray:
        """``points`` (the collector's, robot frame at the odometry ``pose``) and the echoes
        held by the body: one that came within ``HOLD`` of the rectangle is held, however
        long ago it was heard, until the body has left it (farther than ``HOLD``) or come
        over it (deeper than ``MARGIN``: it is gone, or never was). Why: by the body no ray
        may hear an echo again (the side rays are sparse), and the collector lets it go
        after its memory's motion, or when a ray sees through it, or, standing, after its
        patience: a box's corner heard once, by a ray that then read the face beside it, was
        forgotten by a robot that stood there (then after a second, by a memory of time); it
        drove off turning onto it (columbia.map, seed 147, one box, run 35)."""
        held = to_robot_frame(self._held, pose)
        both = np.vstack((points, held))
        by_body = _by_body(both)
        near = both[by_body]
        # One echo a centimetre: the collector gives its remembered echoes every iteration.
        _, first = np.unique(np.round(from_robot_frame(near, pose), 2), axis=0, return_index=True)
        self._held = from_robot_frame(near[np.sort(first)], pose)
        return np.vstack((points, held[by_body[len(points) :]]))

    def __call__(
        self, v: float, w: float, points: np.ndarray, expected: np.ndarray | None = None
    ) -> tuple[float, float]:
        v_out, w_out = guarded(
            v, w, points, prefer=self.prefer, expected=expected, keep=self.creeping
        )
        self.creeping = w != 0.0 and w_out == 0.0 and abs(v_out) == CREEP
        if self.creeping:
            self.prefer = math.copysign(1.0, v_out)
        return v_out, w_out


def seen(schema: Schema, source: str, key: str = "points") -> np.ndarray:
    """The ``points`` stimulus (or ``key``) of ``source`` (an (M, 2) array), empty when it
    has none."""
    got = schema.stimulus(source, key)
    return np.zeros((0, 2)) if got is None else np.asarray(got.value, np.float64).reshape(-1, 2)


#: How far (m) the guard expects a surface to go on beyond the echoes heard from it.
REACH = 0.1
#: The speed (m/s) the guard slows to, at most, for a surface it expects but has not heard:
#: slow enough for gotopoint's stop (0.2 m) to come in time if it is there.
WARY = 0.1


def continued(points: np.ndarray, reach: float = REACH, near: float = 0.3) -> np.ndarray:
    """For every two of ``points`` (robot frame) in front of the body's rear and less than
    ``near`` m apart (but not the same spot), a point ``reach`` m beyond them along the line
    through them, ahead of the robot's centre, where that line comes in towards the robot's
    way. Why: a single-ray sonar hears a face that crosses the robot's way only where a ray
    meets it; the face of a box whose corner pokes into the blind wedge between the front
    rays is heard sliding in towards the path, and its end is heard too late to stop from
    full speed. So too a face beside the robot that ends in a corner by its front: the side
    rays meet the face, never the corner (and a face's echoes beside the body, not only
    ahead, show where it goes). A wall the robot drives along does not come in, and is not
    continued."""
    ahead = points[points[:, 0] > -BODY[0]] if len(points) else points
    if len(ahead) < 2:
        return np.zeros((0, 2))
    d = ahead[None, :, :] - ahead[:, None, :]  # d[i, j] = p_j - p_i
    r = np.hypot(d[..., 0], d[..., 1])
    i, j = np.nonzero((r > 0.04) & (r < near))
    out = ahead[j] + d[i, j] / r[i, j, None] * reach
    inwards = np.abs(out[:, 1]) < np.abs(ahead[j, 1]) - 0.5 * reach
    return out[inwards & (out[:, 0] > 0.0)]


def guard_points(schema: Schema, sensed: np.ndarray, known: str = "walls") -> np.ndarray:
    """The echoes the guard counts: ``sensed`` (the collector's points) and the ``known``
    schema's while someone keeps it awake (the map's walls, exact)."""
    if known not in schema.runtime or schema.state_of(known) is State.SLEPT:
        return sensed
    return np.vstack((sensed, seen(schema, known)))
