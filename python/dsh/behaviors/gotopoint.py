"""The paper's ``gotopoint`` (section 4.1): reach a point, making detours around obstacles.

A parent motor schema that activates two perceptual schemas (the sonar and encoder collector,
and obstacle distance in the goal angle) and three motor ones with activation regions:
obstacle closer than 1.0 m in the goal angle -> ``followwall``; closer than 0.2 m ->
``stop``; otherwise ``advance``; ``stop`` is the default on control absence. It computes
distance and angle to the target from odometry, and when the robot is over the target it
releases its children and reports ``done``.

Its arbitration settles the overlap of stop and followwall below 0.2 m: a sudden obstacle
makes stop win; once the robot stands still, followwall gets control back to turn away (it
does not drive forward while its front is blocked). When the robot makes no progress for a
while, gotopoint reports ``stuck`` and escalates its level's conflicts to its parent.

A fourth child is a reflex, as ARIA's bumper action: after a touch (a bumper or a stall) the
``backoff`` schema's region (``bumpers.recent``) holds and it wins the level, backing away and
turning from the contact's side, before the others get control back.
"""

from __future__ import annotations

import math

from dsh import _core
from dsh._core import NotAllowedError, above, below, holds
from dsh.behaviors.guard import Guard
from dsh.behaviors.localize import LOCALIZE, localized, map_pose, odometry_heading
from dsh.behaviors.motion import Advance, BackOff, FollowWall, Stop, native_drive
from dsh.behaviors.perception import (
    BumperContact,
    NativeBumperContact,
    NativeObstacleDistance,
    NativeSonarEncoders,
    ObstacleDistance,
    SonarEncoders,
    in_simulator,
    native_collector,
)
from dsh.conflict import ESCALATE, Conflict
from dsh.conflict import Escalate as _Escalate  # the public type (dsh.Escalate)
from dsh.robot import Robot, wrap
from dsh.schema import MotorSchema, Param, Schema, runs_own_callbacks
from dsh.state import State

#: gotopoint's level: the motor schemas it wakes.
LEVEL = ("stop", "followwall", "advance", "backoff")
#: What gotopoint wakes below it (the collector aside, which it keeps while over the target).
LEVEL_AND_INPUTS = (*LEVEL, "obstacle", "bumpers")
#: How old (s) the robot's last reading (the collector's ``link_age``) may be before the
#: level stops it: the otos server sends encoders at 10 Hz, a ROS 2 robot odometry faster.
STALE_AFTER = 0.5


class GoToPoint(MotorSchema):
    """Parameters: ``target`` ([x, y], odometry frame), ``tolerance`` (0.15 m),
    ``follow_distance`` (1.0 m), ``hysteresis`` (0.3 m more while followwall is ACTIVE),
    ``rejoin_time`` and ``rejoin_distance`` (for 2 s after a detour, only an obstacle within
    0.25 m starts a new one), ``corridor`` (0.25 m: the half width of the goal's way the
    obstacle schema looks along, the body's 0.19 m and a little; the motion guard keeps the
    body off what lies outside it),
    ``stop_distance`` (0.2 m), ``speed`` (0.5 m/s),
    ``settle_time`` (0.5 s stopped before followwall may turn away), ``stuck_time`` (15 s
    without getting 0.3 m closer: stuck), ``stale_after`` (0.5 s: while the collector's
    ``link_age`` is older, only stop's region holds: a robot whose link is down is not
    driven on old readings, and control comes back when they are fresh).

    Publishes ``done``, ``distance`` (to the target, m) and ``stuck``.
    """

    period = 0.1

    publishes = ("done", "distance", "stuck")
    parameters = {
        "target": Param(None, "where to go: [x, y], odometry (or map) frame", "", (list, tuple)),
        "tolerance": Param(0.15, "how near the target counts as reaching it", "m", (float,)),
        "follow_distance": Param(
            1.0, "an obstacle nearer than this starts followwall", "m", (float,)
        ),
        "hysteresis": Param(
            0.3, "more while followwall is ACTIVE, so a detour ends once", "m", (float,)
        ),
        "rejoin_time": Param(
            2.0, "after a detour, only a near obstacle starts another", "s", (float,)
        ),
        "rejoin_distance": Param(0.25, "the near obstacle of rejoin_time", "m", (float,)),
        "corridor": Param(
            0.25, "half width of the way the obstacle schema looks along", "m", (float,)
        ),
        "stop_distance": Param(
            0.2, "an obstacle nearer than this gives control to stop", "m", (float,)
        ),
        "speed": Param(0.5, "advance's top speed", "m/s", (float,)),
        "settle_time": Param(
            0.5, "stopped this long before followwall may turn away", "s", (float,)
        ),
        "stuck_time": Param(15.0, "without getting 0.3 m closer this long: stuck", "s", (float,)),
        "stale_after": Param(0.5, "readings older than this give control to stop", "s", (float,)),
        "plan": Param(
            0, "the parent's plan (a count): a new one restarts the stuck watch", "", (float,)
        ),
    }

    def __init__(
        self, robot: Robot, name: str = "gotopoint", *, native: bool | None = None
    ) -> None:
        super().__init__(name)
        self.robot = robot
        self._drive = native_drive(robot, native)
        self._target: tuple[float, float] | None = None
        self._plan = 0.0
        self._best = math.inf  # closest distance to the target so far ...
        self._best_at = 0.0  # ... and when it was reached
        self._stopped_since: float | None = None
        self._detour_ended = -math.inf
        self._side = "left"
        self._resting = False
        self.stuck = False

    def _native(self) -> _core.NativeSchema | None:
        """In Rust (``dsh-schemas``' ``gotopoint.rs``) on a robot with a native drive: the
        same parameters, stimuli, regions and decisions, with no Python call."""
        if self._drive is None or runs_own_callbacks(self, GoToPoint):
            return None
        return _core.native_gotopoint(self._drive)

    def iteration(self) -> None:
        p = self.params
        if "target" not in p:
            self.robot.stop()
            return
        target = (float(p["target"][0]), float(p["target"][1]))
        plan = float(p.get("plan", 0.0))  # the parent's plan: a new one restarts the watch
        if target != self._target or plan != self._plan:
            self._target, self._best, self._best_at, self.stuck = target, math.inf, self.now, False
            self._plan = plan
        self.wake("sensors")
        if localized(self):
            self.wake(LOCALIZE)
        pose = map_pose(self)  # the target is in the map frame
        if pose is None:
            return
        x, y, theta = pose
        distance = math.hypot(target[0] - x, target[1] - y)
        if distance < float(p.get("tolerance", 0.15)):
            # Over the target: suspend the level and stand still, once; the collector stays
            # held, so the pose stays fresh and nothing wakes and sleeps every iteration.
            if not self._resting:
                self._resting = True
                for child in LEVEL_AND_INPUTS:
                    if child in self.runtime and self.state_of(child) is not State.SLEPT:
                        try:
                            self.release(child)
                        except NotAllowedError:
                            pass  # awake, but woken by another schema
                self.robot.stop()
            self.publish(done=True, distance=distance, stuck=False)
            return
        self._resting = False
        self._track_progress(distance, float(p.get("stuck_time", 15.0)))
        goal_angle = math.atan2(target[1] - y, target[0] - x)
        relative = wrap(goal_angle - theta)
        follow = float(p.get("follow_distance", 1.0))
        stop = float(p.get("stop_distance", 0.2))
        if self.state_of("followwall") is State.ACTIVE:
            # Hysteresis: a detour lasts until the way is clear by a margin, so that an obstacle
            # at about the boundary makes one switch each way, not a chatter.
            follow += float(p.get("hysteresis", 0.3))
            self._detour_ended = self.now
        else:
            self._side = self._detour_side()
            if self.now - self._detour_ended < float(p.get("rejoin_time", 2.0)):
                # Just past a detour, turning back to the goal sweeps the corridor's edge over
                # the corner it went round: only a nearer obstacle starts a new detour (the
                # guard and stop keep the body off this one meanwhile).
                follow = min(follow, float(p.get("rejoin_distance", 0.25)))
        self.wake("obstacle", direction=relative, half_width=float(p.get("corridor", 0.25)))
        # The paper's activation regions, as areas of the stimulus space (evaluated in Rust).
        # While the robot's readings are stale (its link is down) control goes to stop by
        # the regions themselves, and back when they are fresh: nobody drives on old news.
        stale = above("sensors", "link_age", float(p.get("stale_after", STALE_AFTER)))
        self.wake("stop", region=below("obstacle", "distance", stop) | stale, default=True)
        self.wake(
            "followwall", region=below("obstacle", "distance", follow) & ~stale, side=self._side
        )
        self.wake(
            "advance",
            region=above("obstacle", "distance", follow) & ~stale,
            heading=odometry_heading(self, goal_angle, pose),  # advance turns by odometry
            speed=float(p.get("speed", 0.5)),
        )
        if "backoff" in self.runtime and "bumpers" in self.runtime:
            # The reflex: after a touch, back away and turn, whatever the others want.
            self.wake("bumpers")
            self.wake("backoff", region=holds("bumpers", "recent") & ~stale)
        self.publish(done=False, distance=distance, stuck=self.stuck)

    def _track_progress(self, distance: float, stuck_time: float) -> None:
        if distance < self._best - 0.3:
            self._best, self._best_at = distance, self.now
        self.stuck = self.now - self._best_at > stuck_time
        stopped = self.state_of("stop") is State.ACTIVE
        if not stopped:
            self._stopped_since = None
        elif self._stopped_since is None:
            self._stopped_since = self.now

    def _detour_side(self) -> str:
        """Go round by the freer side: keep the obstacle on the other one."""
        left = self.stimulus("obstacle", "left")
        right = self.stimulus("obstacle", "right")
        if left is None or right is None:
            return "left"
        return "left" if right.value >= left.value else "right"

    def arbitrate(self, conflict: Conflict) -> str | None | _Escalate:
        if "backoff" in conflict.candidates:
            return "backoff"  # a touch comes first
        if self.stuck:
            return ESCALATE  # the level cannot solve it: reconfigure from above
        if conflict.absence:
            return "stop"
        if "stop" in conflict.candidates and "followwall" in conflict.candidates:
            settle = float(self.params.get("settle_time", 0.5))
            settled = self._stopped_since is not None and self.now - self._stopped_since > settle
            if conflict.active == "followwall" or settled:
                return "followwall"  # it turns away on the spot
            return "stop"
        return conflict.active if conflict.active in conflict.candidates else conflict.candidates[0]

    def on_deactivate(self) -> None:
        self.robot.stop()


def gotopoint_schemas(robot: Robot, *, native: bool | None = None) -> list[Schema]:
    """The pool of the paper's gotopoint hierarchy, in the order to add them.

    ``native``: perception by the library's Rust schemas (``NativeSonarEncoders``,
    ``NativeObstacleDistance``, ``NativeBumperContact``) rather than the Python ones, and the
    motor schemas in Rust (``Stop``, ``FollowWall``, ``Advance``, ``BackOff`` and
    ``GoToPoint`` with ``native=True``); by default when the robot is the in-process
    simulator or a robot behind the otos server, which they read and drive directly (there
    bumper contact stays Python's: it estimates a stall from the encoders).

    With ``BackOff`` and a bumper schema in the pool, gotopoint's level has its reflex.
    followwall and advance drive the one body through one motion guard: which way it creeps
    to turn is the body's, whichever of them has control; and so are the echoes it holds by
    the body, which stop gives it too while the robot stands."""
    if native is None:
        native = native_collector(robot) and robot._native_drive() is not None
    bumpers: Schema = (
        NativeBumperContact(robot)
        if native and in_simulator(robot)
        else BumperContact(robot)  # a network robot's stall is estimated in Python
    )
    perception: list[Schema] = (
        [NativeSonarEncoders(robot), NativeObstacleDistance(robot), bumpers]
        if native
        else [SonarEncoders(robot), ObstacleDistance(robot), bumpers]
    )
    guard = Guard()
    return [
        *perception,
        BackOff(robot, native=native),
        Stop(robot, guard=guard, native=native),
        FollowWall(robot, guard=guard, native=native),
        Advance(robot, guard=guard, native=native),
        GoToPoint(robot, native=native),
    ]
