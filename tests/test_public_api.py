"""The public API holds (issue 26): every public name of every public module is listed here,
and the test fails when one disappears or stops resolving. A name that moves keeps working
from its old place for a while, with a DeprecationWarning that names the new one.

Adding a name to a module's ``__all__`` needs no change here (it shows in the API reference);
removing or renaming one does: move it to ``MOVED`` below and keep it working from there."""

from __future__ import annotations

import importlib
import warnings

import pytest

PUBLIC = {
    "dsh": [
        "Area", "ClosedError", "Conflict", "ConnectionFailedError", "Decision", "DshError",
        "DshOSError", "DuplicateSchemaError", "ESCALATE", "Escalate", "FileFormatError",
        "Hierarchy", "InvalidArgumentError", "InvalidTypeError", "MotorSchema",
        "NoSuchRobotError", "NotAllowedError", "NotFoundError", "Param", "PerceptualSchema",
        "PortInUseError", "Runtime", "Schema", "SchemaBusyError", "SchemaError", "SchemaFailure",
        "SchemaInfo", "State", "Stimulus", "StoppedError", "TimedOutError", "UnknownGoalError",
        "UnknownParameterError", "UnknownSchemaError", "WrongStateError", "__version__",
        "above", "below", "between", "holds",
    ],
    "dsh.errors": [
        "ClosedError", "ConnectionFailedError", "DshError", "DshOSError",
        "DuplicateSchemaError", "FileFormatError", "InvalidArgumentError", "InvalidTypeError",
        "NoSuchRobotError", "NotAllowedError", "NotFoundError", "PortInUseError",
        "SchemaBusyError", "StoppedError", "TimedOutError", "UnknownGoalError",
        "UnknownParameterError", "UnknownSchemaError", "WrongStateError", "did_you_mean",
    ],
    "dsh.robot": [
        "Pose", "Robot", "from_robot_frame", "robot_of", "sonar_points", "to_robot_frame", "wrap",
    ],
    "dsh.robots": [
        "NetworkRobot", "Ros2Robot", "SimRobot", "add_robot_arguments", "open_robot",
        "open_robot_on_map", "robot_from_arguments",
    ],
    "dsh.behaviors": [
        "Advance", "BackOff", "BumperContact", "CameraFrames", "FollowWall", "GoToPoint",
        "GridPlanner", "LaserScan", "Localize", "NativeBumperContact", "NativeObstacleDistance",
        "NativeSonarEncoders", "Navigate", "ObstacleDistance", "Patrol", "SonarEncoders", "Stop",
        "gotopoint_schemas", "map_pose", "navigate_schemas", "patrol_schemas", "sonar_points",
    ],
    "dsh.sim": [
        "Bumpers", "Goal", "MODELS", "Pose", "RayHit", "Robot", "SonarReadings", "Stall", "World",
        "bench",
    ],
    "dsh.record": ["PROFILES", "Recorder", "Recording", "add_record_arguments"],
    "dsh.viewer": ["Pacer", "View"],
    "dsh.servers": ["PioneerPort", "Servers", "serve_all", "serve_camera", "serve_robot"],
}  # fmt: skip

#: Names that moved: (old module, name) -> new module. Each still works from the old place.
MOVED = {
    ("dsh.robot", "SimRobot"): "dsh.robots",
    ("dsh.robot", "NetworkRobot"): "dsh.robots",
    ("dsh.robot", "Ros2Robot"): "dsh.robots",
    ("dsh.robot", "open_robot"): "dsh.robots",
}


@pytest.mark.parametrize("module", sorted(PUBLIC))
def test_every_public_name_is_still_there(module: str) -> None:
    mod = importlib.import_module(module)
    missing = [n for n in PUBLIC[module] if n not in mod.__all__]
    assert missing == [], f"{module} lost {missing}: keep them, or list them in MOVED"
    for name in mod.__all__:
        assert getattr(mod, name) is not None, f"{module}.{name} does not resolve"


@pytest.mark.parametrize(("old", "name"), sorted(MOVED))
def test_a_moved_name_works_from_its_old_place_with_a_warning(old: str, name: str) -> None:
    new = MOVED[old, name]
    module = importlib.import_module(old)
    with pytest.warns(DeprecationWarning, match=rf"{old}\.{name} moved to {new}\.{name}"):
        got = getattr(module, name)
    assert got is getattr(importlib.import_module(new), name)


def test_an_unknown_name_is_still_an_attribute_error() -> None:
    import dsh
    import dsh.robot

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(AttributeError):
            _ = dsh.robot.NoSuchThing  # type: ignore[attr-defined]
        with pytest.raises(AttributeError):
            _ = dsh.nosuch  # type: ignore[attr-defined]


def test_the_api_reference_documents_each_public_module() -> None:
    from conftest import REPO

    pages = "".join(p.read_text() for p in (REPO / "docs" / "reference").glob("*.md"))
    for module in PUBLIC:
        assert f"::: {module}\n" in pages, f"{module} has no page in the API reference"
