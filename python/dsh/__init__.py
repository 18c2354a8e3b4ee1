"""dsh: Dynamic Schema Hierarchies for robots.

Write perceptual and motor schemas as Python classes; the Rust core schedules their turns
(each with its own period), parks SLEPT ones at zero CPU, and runs per-level action selection
and arbitration, with activation regions as areas of the stimulus space or as callables.

    import dsh

    class Sensor(dsh.PerceptualSchema):
        period = 0.1
        def iteration(self):
            self.publish(distance=read_sonar())

    with dsh.Runtime(clock="virtual") as rt:
        rt.add(Sensor("sensor"))
        ...
"""

from dsh import _core, _moved
from dsh._core import Area, above, below, between, holds
from dsh.conflict import ESCALATE, Conflict, Escalate
from dsh.errors import (
    ClosedError,
    ConnectionFailedError,
    DshError,
    DshOSError,
    DuplicateSchemaError,
    FileFormatError,
    InvalidArgumentError,
    InvalidTypeError,
    NoSuchRobotError,
    NotAllowedError,
    NotFoundError,
    PortInUseError,
    SchemaBusyError,
    StoppedError,
    TimedOutError,
    UnknownGoalError,
    UnknownParameterError,
    UnknownSchemaError,
    WrongStateError,
)
from dsh.runtime import Runtime, SchemaError, SchemaFailure, SchemaInfo
from dsh.schema import Decision, MotorSchema, Param, PerceptualSchema, Schema, Stimulus
from dsh.state import Hierarchy, State

__version__: str = _core.__version__

# The runtime API is this module's; the layers above it are subpackages, imported when first
# named (``dsh.robot.SimRobot`` after ``import dsh``): the robot side (``robot``, ``sim``,
# ``behaviors``, ``servers``), what watches a run (``record``, ``viewer``, ``snapshot``) and
# the experiment tools (``experiments``).
_SUBMODULES = (
    "behaviors",
    "errors",
    "experiments",
    "record",
    "robot",
    "robots",
    "servers",
    "sim",
    "snapshot",
    "viewer",
)
_moved.install()  # the old import paths (dsh.robots, dsh.sweep...), with a warning


def __getattr__(name: str) -> object:
    if name in _SUBMODULES:
        import importlib

        return importlib.import_module(f"dsh.{name}")
    raise AttributeError(f"module 'dsh' has no attribute {name!r}")


__all__ = [
    "ESCALATE",
    "Area",
    "ClosedError",
    "Conflict",
    "ConnectionFailedError",
    "Decision",
    "DshError",
    "DshOSError",
    "DuplicateSchemaError",
    "Escalate",
    "FileFormatError",
    "Hierarchy",
    "InvalidArgumentError",
    "InvalidTypeError",
    "MotorSchema",
    "NoSuchRobotError",
    "NotAllowedError",
    "NotFoundError",
    "Param",
    "PerceptualSchema",
    "PortInUseError",
    "Runtime",
    "Schema",
    "SchemaBusyError",
    "SchemaError",
    "SchemaFailure",
    "SchemaInfo",
    "State",
    "Stimulus",
    "StoppedError",
    "TimedOutError",
    "UnknownGoalError",
    "UnknownParameterError",
    "UnknownSchemaError",
    "WrongStateError",
    "__version__",
    "above",
    "below",
    "between",
    "holds",
]
