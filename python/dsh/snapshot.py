"""What the viewer shows and a recording replays: the runtime and the robot at one instant.

It lives between ``dsh.record`` and ``dsh.viewer``, so that neither imports the other: the
viewer reads snapshots from a live run (``Reader``) or from a recorded one (``Recorded``,
which ``dsh.record.Recording`` is), and a recording rebuilds them from what it stored.

A snapshot only copies: it never commands the robot or changes the runtime. Readings that a
backend does not have (the true pose over the network, a laser) are None. It holds plain data
only (parameters that are not are shown by their repr), as it is pickled to the viewer's
process.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from dsh.pool import Pool
from dsh.robot import Robot
from dsh.state import SchemaInfo, State


@dataclasses.dataclass
class Snapshot:
    """The runtime and the robot at one instant, as plain data."""

    t: float
    """Runtime time (s)."""
    hierarchy: list[SchemaInfo] | None
    """None when not read this time (nor are events, goal and route)."""
    events: list[dict[str, Any]]
    """Trace events since the previous snapshot that read them."""
    odometry: tuple[float, float, float] | None = None
    true_pose: tuple[float, float, float] | None = None
    sonar: npt.NDArray[np.float64] | None = None
    laser: npt.NDArray[np.float64] | None = None
    camera: npt.NDArray[np.uint8] | None = None
    bumpers: npt.NDArray[np.bool_] | None = None
    stalled: bool | None = None
    command: tuple[float, float] | None = None
    """The last commanded (v, w)."""
    others: list[tuple[float, float, float]] = dataclasses.field(default_factory=list)
    """True poses of the world's other robots."""
    goal: tuple[float, float] | None = None
    route: list[tuple[float, float]] | None = None
    estimate: tuple[float, float, float] | None = None
    """The localize schema's map-frame pose, with its ``covariance`` (3 x 3) and
    ``particles`` (N x 3), when one is awake (read with the hierarchy)."""
    covariance: npt.NDArray[np.float64] | None = None
    particles: npt.NDArray[np.float64] | None = None
    balls: list[tuple[float, float, float, tuple[int, int, int]]] = dataclasses.field(
        default_factory=list
    )
    """The simulated world's balls: true x, y, radius and colour."""
    blob: tuple[tuple[float, float, float, float], float, float] | None = None
    """The colour blob schema's box (left, top, right, bottom: image pixels), bearing (rad)
    and distance (m), while it is awake and sees its colour."""
    tracked: tuple[float, float] | None = None
    """Where the ball tracker keeps the ball (odometry frame), while it is awake."""
    stopped: bool = False


class Reader:
    """Takes snapshots, remembering where it is in the trace so each event is read once.

    ``events`` are the trace event types a snapshot keeps (the panels', without stimuli), or
    None for every type but ``iteration`` (one per schema turn), stimuli and all."""

    def __init__(
        self,
        runtime: Pool,
        robot: Robot | None,
        navigate: str = "navigate",
        events: tuple[str, ...] | None = None,
    ) -> None:
        self.runtime = runtime
        self.robot = robot
        self.navigate = navigate
        self.events = events
        self._seq = 0

    def take(
        self, *, camera: bool = True, hierarchy: bool = True, trace: bool | None = None
    ) -> Snapshot:
        """A snapshot; the camera image, the hierarchy (with the goal and route) and the trace
        (by default with the hierarchy) only if asked."""
        rt = self.runtime
        snap = Snapshot(t=rt.now, hierarchy=None, events=[])
        snap.stopped = rt.stopped
        if hierarchy if trace is None else trace:
            events = rt.trace(self._seq)
            if events:
                self._seq = events[-1]["seq"] + 1
            if self.events is None:
                snap.events = [e for e in events if e["type"] != "iteration"]
            else:
                snap.events = [_event(e) for e in events if e["type"] in self.events]
        if hierarchy:
            snap.hierarchy = [
                dataclasses.replace(
                    i,
                    params={k: _plain(v) for k, v in i.params.items()},
                    defaults=_defaults(rt, i.name, i.params),
                )
                for i in rt.hierarchy()
            ]
            self._localization(snap)
            nav = next((i for i in snap.hierarchy if i.name == self.navigate), None)
            if nav is not None:
                snap.goal = _point(nav.params.get("goal"))
                route = getattr(rt[self.navigate], "route", None)
                snap.route = None if route is None else [(float(x), float(y)) for x, y in route]
        self._vision(snap)
        robot = self.robot
        if robot is not None and not snap.stopped:
            snap.odometry = tuple(robot.odometry())  # type: ignore[assignment]
            snap.sonar = np.asarray(robot.sonar(), dtype=np.float64)
            laser = robot.laser()
            snap.laser = None if laser is None else np.asarray(laser, dtype=np.float64)
            snap.bumpers = np.asarray(robot.bumpers(), dtype=bool)
            snap.stalled = bool(robot.stalled())
            snap.command = robot.command()
            if camera:
                snap.camera = robot.camera()
            true_pose = getattr(robot, "true_pose", None)
            if callable(true_pose):
                snap.true_pose = tuple(true_pose())
            inner = getattr(robot, "body", None)  # a SimRobot's, in its world
            world = getattr(robot, "world", None)
            if world is not None and inner is not None:
                snap.others = [tuple(r.pose) for r in world.robots if r.index != inner.index]
            if world is not None:
                snap.balls = [(b.pose() + (b.radius, b.color)) for b in world.balls()]
        return snap

    def _vision(self, snap: Snapshot, blob: str = "blob", tracker: str = "tracker") -> None:
        """The blob and the tracker's estimate, from their stimuli while they are awake."""
        rt = self.runtime

        def awake(name: str) -> bool:
            return name in rt and rt.state(name) is not State.SLEPT

        if awake(blob):
            schema = rt[blob]
            seen = schema.stimulus(blob, "seen")
            box = schema.stimulus(blob, "box")
            bearing = schema.stimulus(blob, "bearing")
            distance = schema.stimulus(blob, "distance")
            if seen is not None and seen.value and box and bearing and distance:
                if box.time == seen.time:
                    left, top, right, bottom = (float(v) for v in box.value)
                    snap.blob = ((left, top, right, bottom), bearing.value, distance.value)
        if awake(tracker):
            at = rt[tracker].stimulus(tracker, "position")
            if at is not None:
                snap.tracked = (float(at.value[0]), float(at.value[1]))

    def _localization(self, snap: Snapshot, name: str = "localize") -> None:
        rt = self.runtime
        if name not in rt or rt.state(name) is State.SLEPT:
            return
        schema = rt[name]
        pose = schema.stimulus(name, "pose")
        cov = schema.stimulus(name, "covariance")
        particles = schema.stimulus(name, "particles")
        if pose is None or cov is None or particles is None:
            return
        snap.estimate = (float(pose.value[0]), float(pose.value[1]), float(pose.value[2]))
        snap.covariance = np.asarray(cov.value, dtype=np.float64).reshape(3, 3)
        snap.particles = np.asarray(particles.value, dtype=np.float64).reshape(-1, 3)


PANEL_EVENTS = ("state", "arbitration")


def _event(e: dict[str, Any]) -> dict[str, Any]:
    """A trace event for the panels: stimuli values may be any object, so they stay here."""
    return {k: v for k, v in e.items() if k != "stimuli"}


def _plain(value: Any) -> Any:
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    return repr(value)


def _point(value: object) -> tuple[float, float] | None:
    if not isinstance(value, list | tuple) or len(value) != 2:
        return None
    try:
        return (float(value[0]), float(value[1]))
    except (TypeError, ValueError):
        return None


def _defaults(rt: Pool, name: str, given: dict[str, Any]) -> dict[str, Any]:
    """The declared parameters of schema ``name`` (``Schema.parameters``) not in ``given``,
    at their defaults (those with one)."""
    declared = type(rt[name]).parameters if name in rt else None
    if not declared:
        return {}
    return {
        k: _plain(p.default)
        for k, p in declared.items()
        if k not in given and p.default is not None
    }


class Recorded(Protocol):
    """A recorded run as the viewer replays it (``dsh.record.Recording`` is one)."""

    start: float
    """The first recorded time (s)."""
    end: float
    """The last recorded time (s)."""
    sonar_poses: npt.NDArray[np.float64] | None
    has_true_pose: bool

    def map_geometry(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The recorded map's walls and boxes, or None without a map."""
        ...

    def snapshot_at(self, t: float, since: float | None = None, camera: bool = True) -> Snapshot:
        """The snapshot at ``t``, with the panels' trace events after ``since``."""
        ...
