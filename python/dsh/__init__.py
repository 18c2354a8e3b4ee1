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

from dsh import _core
from dsh._core import (
    Area,
    ClosedError,
    ConnectionFailedError,
    DshError,
    DshOSError,
    DuplicateSchemaError,
    FileFormatError,
    InvalidArgumentError,
    NoSuchRobotError,
    NotAllowedError,
    NotFoundError,
    PortInUseError,
    SchemaBusyError,
    StoppedError,
    TimedOutError,
    UnknownSchemaError,
    above,
    below,
    between,
    holds,
)
from dsh.conflict import ESCALATE, Conflict, Escalate
from dsh.runtime import Runtime, SchemaError, SchemaFailure, SchemaInfo
from dsh.schema import Decision, MotorSchema, PerceptualSchema, Schema, Stimulus
from dsh.state import State

__version__: str = _core.__version__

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
    "InvalidArgumentError",
    "MotorSchema",
    "NoSuchRobotError",
    "NotAllowedError",
    "NotFoundError",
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
    "UnknownSchemaError",
    "__version__",
    "above",
    "below",
    "between",
    "holds",
]
