"""``Localize``: where the robot is on the map, from its sensors, not its odometry alone.

navigate plans in the map frame; odometry drifts, systematically on a real robot (a worn
wheel, a wheelbase a little off). With ``Localize`` in the pool (a Rust schema: Monte Carlo
localization against the map, ``rust/dsh-localize``), navigate, gotopoint and the
known walls read the robot's pose through ``map_pose``: the filter's estimate, carried forward
by odometry since it was made. Without it, ``map_pose`` is the odometry pose, as before.
Motor commands stay in the odometry frame (``odometry_heading``), which is what the robot
turns by.
"""

from __future__ import annotations

import math
import os
from typing import Any

from dsh import _core, sim
from dsh.errors import InvalidArgumentError, InvalidTypeError
from dsh.robot import Robot, wrap
from dsh.robot.native import OtosSource, SimSource, source_of
from dsh.schema import PerceptualSchema, Schema
from dsh.state import State

#: The name navigate and gotopoint look for.
LOCALIZE = "localize"


class Localize(PerceptualSchema):
    """Monte Carlo localization of a robot against a map, with its laser (``model="laser"``)
    or its sonar alone (``"sonar"``); a Rust schema, no Python call per update.

    - A ``SimRobot`` is read in the simulator, against its world's map (or ``map``).
    - A ``NetworkRobot`` is read through its otos connection, against ``map``, which it needs
      (an ARIA map file or a ``dsh.sim.World``: the map does not come over the network), its
      odometry put in the map frame by the robot's ``origin``. Awake, it has the server send
      the encoders and the laser or the sonar (attention); asleep, it lets them go.

    Publishes ``pose`` ([x, y, theta], map frame), ``covariance`` (3 x 3), ``confidence``
    (0..1), ``particles`` (N x 3) and ``odometry`` (the odometry pose ``pose`` goes with).
    Starts around ``pose`` (default: where the robot is now, as its odometry says; its
    odometry starts at the true start pose) within ``spread``, or over the whole map with
    ``pose="global"``. The parameter ``reset`` (a pose or ``"global"``) starts it again."""

    period = 0.1

    def __init__(
        self,
        robot: Robot,
        name: str = LOCALIZE,
        *,
        map: str | os.PathLike[str] | sim.World | None = None,
        model: str = "laser",
        particles: tuple[int, int] = (100, 5000),
        pose: tuple[float, float, float] | str | None = None,
        spread: tuple[float, float, float] = (0.3, 0.3, 0.2),
        seed: int = 0,
    ) -> None:
        source = source_of(robot)
        if not isinstance(source, SimSource | OtosSource):
            raise InvalidTypeError(
                "Localize reads the in-process simulator or the otos robot server; "
                f"a {type(robot).__name__} is not supported"
            )
        if isinstance(source, OtosSource) and map is None:
            raise InvalidArgumentError(
                "a network robot does not carry the map: give Localize the map to localize "
                "against (map=an ARIA map file or a dsh.sim.World)"
            )
        if model not in ("laser", "sonar"):
            raise InvalidArgumentError(f'model must be "laser" or "sonar", not {model!r}')
        super().__init__(name)
        self.robot = robot
        self.model = model
        start = tuple(robot.odometry()) if pose is None else pose
        self._map: Any = None
        if isinstance(map, sim.World):
            self._map = map.core
        elif map is not None:
            self._map = os.fspath(map)
        self._options = dict(
            model=model,
            particles=particles,
            pose=None if start == "global" else start,
            spread=spread,
            seed=seed,
        )

    def _native(self) -> _core.NativeSchema:
        settings: dict[str, Any] = self._options
        options = _core.LocalizeOptions(**settings)
        # The robot's native source: its world and index, or its otos, model and origin.
        source = source_of(self.robot)
        if isinstance(source, SimSource):
            return _core.native_localize(source.world, source.index, map=self._map, options=options)
        assert isinstance(source, OtosSource)
        return _core.native_localize_otos(
            source.otos, self._map, robot_model=source.model, origin=source.origin, options=options
        )


def localized(schema: Schema, localize: str = LOCALIZE) -> bool:
    """Whether ``schema``'s pool has a localize schema (then its readers wake it)."""
    return localize in schema.runtime


def map_pose(
    schema: Schema, sensors: str = "sensors", localize: str = LOCALIZE
) -> tuple[float, float, float] | None:
    """The robot's pose in the map frame as ``schema`` sees it now: the localize schema's
    estimate carried forward by the odometry since (the collector's ``pose``), or the odometry
    pose when there is no localize schema awake with an estimate. None before any pose."""
    odo = schema.stimulus(sensors, "pose")
    if odo is None:
        return None
    now = (float(odo.value[0]), float(odo.value[1]), float(odo.value[2]))
    if localize not in schema.runtime or schema.state_of(localize) is State.SLEPT:
        return now
    est, at = schema.stimulus(localize, "pose"), schema.stimulus(localize, "odometry")
    if est is None or at is None:
        return now
    return _compose(tuple(est.value), _relative(tuple(at.value), now))


def odometry_heading(
    schema: Schema, heading: float, pose: tuple[float, float, float], sensors: str = "sensors"
) -> float:
    """A map-frame ``heading`` in the odometry frame, where the robot's turns are measured;
    ``pose`` is the map pose ``map_pose`` gave this iteration."""
    odo = schema.stimulus(sensors, "pose")
    if odo is None:
        return heading
    return wrap(heading + float(odo.value[2]) - pose[2])


def _relative(a: tuple, b: tuple) -> tuple[float, float, float]:
    """``b`` in the frame of ``a``."""
    c, s = math.cos(a[2]), math.sin(a[2])
    dx, dy = b[0] - a[0], b[1] - a[1]
    return (c * dx + s * dy, -s * dx + c * dy, wrap(b[2] - a[2]))


def _compose(a: tuple, d: tuple) -> tuple[float, float, float]:
    """The pose ``d`` (in the frame of ``a``) in ``a``'s frame's parent."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * d[0] - s * d[1], a[1] + s * d[0] + c * d[1], wrap(a[2] + d[2]))
