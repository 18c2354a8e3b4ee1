"""``KnownWalls``: the walls of navigate's map around the robot, as echo points.

A Pioneer's sixteen single-ray sonars miss what lies between their rays: the end of a thin
partition pointing at the robot, a corner met at an angle. navigate has the map, so it wakes
this schema, and the motion guard of advance and followwall (``dsh.behaviors.guard``)
counts the map's walls near the robot as echoes too. The map frame is the odometry frame
here, as ``SimRobot``'s and an origin-placed ``NetworkRobot``'s odometry are.
"""

from __future__ import annotations

from dsh import _core
from dsh.behaviors.localize import LOCALIZE, localized, map_pose
from dsh.behaviors.planner import GridPlanner
from dsh.robot import to_robot_frame
from dsh.schema import PerceptualSchema, runs_own_callbacks


class KnownWalls(PerceptualSchema):
    """Publishes ``points``: the planner's wall points within ``radius`` (1.2 m) of the robot,
    in the robot frame (an (M, 2) array). Reads the collector's ``pose``, and holds it."""

    period = 0.1

    def __init__(
        self,
        planner: GridPlanner,
        name: str = "walls",
        sensors: str = "sensors",
        *,
        native: bool = True,
    ) -> None:
        super().__init__(name)
        self.planner, self.sensors, self.native = planner, sensors, native

    def _native(self) -> _core.NativeSchema | None:
        """In Rust (``dsh-schemas``' ``walls.rs``) unless ``native=False`` or a subclass
        overrides a callback: the same stimulus, from the planner's points."""
        if not self.native or runs_own_callbacks(self, KnownWalls):
            return None
        return _core.native_known_walls(self.planner.wall_points, self.sensors)

    def iteration(self) -> None:
        self.wake(self.sensors)
        if localized(self):
            self.wake(LOCALIZE)
        pose = map_pose(self, self.sensors)
        if pose is None:
            return
        x, y, theta = pose
        near = self.planner.walls_near(x, y, float(self.params.get("radius", 1.2)))
        self.publish(points=to_robot_frame(near, (x, y, theta)))
