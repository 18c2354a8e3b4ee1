"""``SimRobot``: a robot of the in-process simulator (``dsh.sim``: a ``Body`` of a ``World``),
stepped with the runtime's clock by a native schema of its own."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from dsh import _core
from dsh._moved import warn
from dsh.robot.interface import Pose, Robot
from dsh.robot.native import SimSource
from dsh.schema import PerceptualSchema

if TYPE_CHECKING:
    from dsh import sim
    from dsh.pool import Pool


class _Stepper(PerceptualSchema):
    """Advances the in-process world with the runtime's clock (one schema per world); a Rust
    schema, so a step costs no Python call."""

    def __init__(self, world: sim.World, period: float, name: str) -> None:
        super().__init__(name, period=period)
        self.world = world
        self.steps = max(1, round(period / world.dt))

    def _native(self) -> _core.NativeSchema:
        return _core.native_stepper(self.world.core, self.steps)


class SimRobot(Robot):
    """A robot of the in-process simulator (``dsh.sim``), stepped with the runtime's clock.

    Its odometry starts at the robot's true start pose, so the odometry frame is the map's
    frame until odometry error accumulates. The world advances every ``step_period`` seconds
    of runtime time (in fixed 10 ms simulator steps): 0.1 s by default, MobileSim's cycle and
    the period of the robot schemas, so each control iteration sees a world that moved on.
    """

    def __init__(self, body: sim.Body, *, step_period: float = 0.1) -> None:
        self.body = body
        """The simulated body this robot is (its true pose, its limits, ``teleport``...)."""
        self.world = body.world
        self.step_period = step_period
        self.body.set_odometry(self.body.pose)
        self._poses = np.asarray(self.body.sonar_poses(), dtype=np.float64)

    @property
    def robot(self) -> sim.Body:
        """Deprecated: ``body``."""
        warn("dsh.robot.SimRobot.robot", "dsh.robot.SimRobot.body")
        return self.body

    @classmethod
    def create(
        cls,
        map: str | None = None,
        *,
        seed: int = 0,
        model: str = "p2dx",
        pose: tuple[float, float, float] | None = None,
        odometry_error: str = "each_update",
        sonar: bool = True,
    ) -> SimRobot:
        """A new world (the built-in office, or an ARIA map file) with one robot in it;
        ``odometry_error`` as ``dsh.sim.World``'s (a mode, or a preset: ``"worn_pioneer"``);
        ``sonar=False``: a robot with its laser and no sonar ring."""
        from dsh import sim

        world = sim.World(map, seed=seed, odometry_error=odometry_error)
        return cls(world.add_robot(model, pose, sonar=sonar))

    def attach(self, runtime: Pool) -> None:
        steppers = [s for s in runtime if isinstance(s, _Stepper)]
        if any(s.world is self.world for s in steppers):
            return
        # Named by order, not identity, so that two runs of one program trace the same.
        stepper = _Stepper(self.world, self.step_period, f"sim{len(steppers)}")
        runtime.add(stepper)
        runtime.start(stepper.name)

    def sonar(self) -> npt.NDArray[np.float64]:
        return self.body.sonar()

    def sonar_poses(self) -> npt.NDArray[np.float64]:
        return self._poses

    def odometry(self) -> Pose:
        return Pose(*self.body.odometry)

    def true_pose(self) -> Pose:
        return Pose(*self.body.pose)

    def bumpers(self) -> npt.NDArray[np.bool_]:
        b = self.body.bumpers
        return np.array(b.front + b.rear, dtype=bool)

    def stalled(self) -> bool:
        return self.body.stall.any

    def laser(self) -> npt.NDArray[np.float64] | None:
        return self.body.laser()

    def laser_geometry(self, readings: int) -> tuple[Pose, float, float]:
        return Pose(*self.body.laser_pose), -math.pi / 2, math.pi / max(1, readings - 1)

    def camera(self) -> npt.NDArray[np.uint8] | None:
        return self.body.camera()

    def set_velocity(self, v: float, w: float) -> None:
        self.body.set_velocity(v, w)

    def command(self) -> tuple[float, float] | None:
        return self.body.command()  # the world's: Rust motor schemas command it too

    def native_source(self) -> SimSource:
        return SimSource(self.world.core, self.body.index)

    def _native_drive(self) -> _core.NativeDrive:
        return _core.sim_drive(self.world.core, self.body.index)
