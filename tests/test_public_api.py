"""The public API holds (issue 26): every public name of every public module is listed here,
and the test fails when one disappears or stops resolving. A name that moves keeps working
from its old place for a while, with a DeprecationWarning that names the new one.

Adding a name to a module's ``__all__`` needs no change here (it shows in the API reference);
removing or renaming one does: move it to ``MOVED`` below and keep it working from there."""

from __future__ import annotations

import importlib
import re
import warnings

import pytest

# Modules that moved (issue 27's layers): old path -> new. Each of the new module's public
# names works from the old path, with a DeprecationWarning that names the new one.
from dsh._moved import MODULES as MOVED_MODULES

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
        "CameraOptics", "NetworkRobot", "Pose", "Robot", "Ros2Robot", "SimRobot",
        "add_robot_arguments", "from_robot_frame", "open_robot", "open_robot_on_map",
        "robot_from_arguments", "robot_of", "sonar_points", "to_robot_frame", "wrap",
    ],
    "dsh.robot.native": ["NativeSource", "OtosSource", "Ros2Source", "SimSource", "source_of"],
    "dsh.behaviors": [
        "Advance", "BackOff", "BumperContact", "CameraFrames", "FollowWall", "GoToPoint",
        "GridPlanner", "LaserScan", "Localize", "NativeBumperContact", "NativeObstacleDistance",
        "NativeSonarEncoders", "Navigate", "ObstacleDistance", "Patrol", "SonarEncoders", "Stop",
        "gotopoint_schemas", "map_pose", "navigate_schemas", "patrol_schemas", "sonar_points",
    ],
    "dsh.sim": [
        "Body", "Bumpers", "Goal", "MODELS", "Pose", "RayHit", "SonarReadings", "Stall", "World",
    ],
    "dsh.record": ["PROFILES", "Recorder", "Recording", "add_record_arguments"],
    "dsh.viewer": ["Pacer", "View"],
    "dsh.servers": ["PioneerPort", "Servers", "serve_all", "serve_camera", "serve_robot"],
}  # fmt: skip

#: Names that moved: (old module, name) -> the name's new place. Each still works from the
#: old place, with a DeprecationWarning that names the new one.
MOVED = {
    **{
        ("dsh.robots", name): f"dsh.robot.{name}"
        for name in (
            "NetworkRobot",
            "Ros2Robot",
            "SimRobot",
            "add_robot_arguments",
            "open_robot",
            "open_robot_on_map",
            "robot_from_arguments",
        )
    },
    ("dsh.sim", "Robot"): "dsh.sim.Body",  # the simulated body, not a second Robot class
}

#: Names that left the API: (module, name) -> where what they did is now. They still work,
#: with a DeprecationWarning that says where.
RETIRED = {("dsh.sim", "bench"): "dsh bench sim"}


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
    with pytest.warns(DeprecationWarning, match=rf"{old}\.{name} moved to {re.escape(new)}"):
        got = getattr(module, name)
    place, _, new_name = new.rpartition(".")
    assert got is getattr(importlib.import_module(place), new_name)


@pytest.mark.parametrize(("module", "name"), sorted(RETIRED))
def test_a_retired_name_still_works_with_a_warning_that_says_where(module: str, name: str) -> None:
    with pytest.warns(DeprecationWarning, match=re.escape(RETIRED[module, name])):
        got = getattr(importlib.import_module(module), name)
    assert callable(got)


def _public_names(module: object) -> list[str]:
    """A module's ``__all__``, or else the public names it defines itself."""
    names = getattr(module, "__all__", None)
    if names is not None:
        return list(names)
    mine = getattr(module, "__name__", "")
    return [
        n
        for n, v in vars(module).items()
        if not n.startswith("_") and getattr(v, "__module__", None) == mine
    ]


@pytest.mark.parametrize("old", sorted(MOVED_MODULES))
def test_a_moved_module_works_from_its_old_path_with_a_warning(old: str) -> None:
    new = MOVED_MODULES[old]
    target = importlib.import_module(new)
    names = _public_names(target)
    assert names, f"{new} has no public name to check"
    module = importlib.import_module(old)
    for name in names:
        with pytest.warns(DeprecationWarning, match=rf"{old}\.{name} moved to {new}\.{name}"):
            got = getattr(module, name)
        assert got is getattr(target, name)


def test_the_old_paths_import_as_they_did() -> None:
    # The statements of programs written before the move, each warning once a name is used.
    with pytest.warns(DeprecationWarning, match="dsh.robots.SimRobot moved to dsh.robot"):
        from dsh.robots import SimRobot  # noqa: F401
    # The old submodule, or the name in it once the new one is loaded: either warns.
    moved = r"dsh\.backends\.processes(\.results)? moved to dsh\.experiments\.runners\.processes"
    with pytest.warns(DeprecationWarning, match=moved):
        from dsh.backends import processes

        _ = processes.results
    with pytest.warns(DeprecationWarning, match="dsh.study.parse moved to dsh.experiments"):
        from dsh import study

        _ = study.parse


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


def test_the_sim_robot_s_body_is_body_and_its_old_name_warns() -> None:
    from dsh.robot import SimRobot

    robot = SimRobot.create(seed=0)
    with pytest.warns(DeprecationWarning, match=r"SimRobot\.robot moved to .*SimRobot\.body"):
        old = robot.robot
    assert old is robot.body and type(old).__name__ == "Body"
