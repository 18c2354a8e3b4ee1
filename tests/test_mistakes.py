"""The API catches a newcomer's mistakes where they are made (issue 26): each mistake a user
made writing programs from the README gets the clear error it now raises, or prints."""

from __future__ import annotations

import ast
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

import pytest
from conftest import REPO, need_shared_maps

import dsh
from dsh import sim
from dsh.behaviors import GridPlanner, navigate_schemas
from dsh.cli import main
from dsh.robot import SimRobot


def navigate_runtime(rt: dsh.Runtime) -> SimRobot:
    robot = SimRobot.create(seed=0)
    robot.attach(rt)
    for schema in navigate_schemas(robot, GridPlanner.from_world(robot.world)):
        rt.add(schema)
    return robot


# -- parameters: declared by the library's schemas, checked where they are given ------------


def test_a_mistyped_parameter_in_start_is_refused_with_the_known_names() -> None:
    with dsh.Runtime(clock="virtual") as rt:
        navigate_runtime(rt)
        with pytest.raises(dsh.UnknownParameterError) as caught:
            rt.start("navigate", gaol=[1.0, 2.0])
        message = str(caught.value)
        assert "no parameter 'gaol'" in message
        assert "did you mean 'goal'?" in message
        assert "tolerance" in message and "waypoint_tolerance" in message  # the known names
        # A DshError, and what Python raises for an unexpected keyword, and a ValueError.
        assert isinstance(caught.value, dsh.DshError)
        assert isinstance(caught.value, TypeError)
        assert isinstance(caught.value, ValueError)
        assert rt.state("navigate") is dsh.State.SLEPT  # nothing was started


def test_a_mistyped_parameter_in_wake_fails_the_waking_schema_at_once() -> None:
    class Parent(dsh.MotorSchema):
        def iteration(self) -> None:
            self.wake("navigate", goal=[1.0, 1.0], tolerence=0.3)

    with dsh.Runtime(clock="virtual", on_error="raise") as rt:
        navigate_runtime(rt)
        rt.add(Parent("parent"))
        rt.start("parent")
        with pytest.raises(dsh.SchemaFailure) as caught:
            rt.run(0.5)
    assert "no parameter 'tolerence'" in str(caught.value)
    assert "did you mean 'tolerance'?" in str(caught.value)
    assert caught.value.errors[0].schema == "parent"


def test_a_parameter_of_the_wrong_type_is_refused() -> None:
    with dsh.Runtime(clock="virtual") as rt:
        navigate_runtime(rt)
        with pytest.raises(dsh.UnknownParameterError, match="'tolerance' must be float"):
            rt.start("gotopoint", target=[1.0, 1.0], tolerance="near")


def test_a_mistyped_schema_name_in_start_and_wake_names_the_pool() -> None:
    class Parent(dsh.MotorSchema):
        def iteration(self) -> None:
            self.wake("gotopont")

    with dsh.Runtime(clock="virtual", on_error="raise") as rt:
        navigate_runtime(rt)
        with pytest.raises(dsh.UnknownSchemaError, match="did you mean 'navigate'"):
            rt.start("navigat", goal="Kitchen")
        rt.add(Parent("parent"))
        rt.start("parent")
        with pytest.raises(dsh.SchemaFailure, match="did you mean 'gotopoint'"):
            rt.run(0.3)


def test_fix_params_refuses_a_parameter_the_schema_does_not_declare() -> None:
    with dsh.Runtime(clock="virtual") as rt:
        navigate_runtime(rt)
        with pytest.raises(dsh.UnknownParameterError, match="did you mean 'follow_distance'"):
            rt.fix_params("gotopoint", folow_distance=0.5)
        rt.fix_params("gotopoint", follow_distance=0.5, period=0.2)  # declared: held
        assert rt.fixed_params("gotopoint") == {"follow_distance": 0.5, "period": 0.2}


def test_the_library_perceptual_schemas_declare_their_parameters_and_stimuli() -> None:
    # The collector, the obstacle distance and bumper contact, Python and Rust alike: a typo
    # in a parameter, and a region over a key they do not publish, are caught.
    for native in (False, True):
        with dsh.Runtime(clock="virtual", on_error="raise") as rt:
            robot = SimRobot.create(seed=0)
            robot.attach(rt)
            for schema in navigate_schemas(
                robot, GridPlanner.from_world(robot.world), native=native
            ):
                rt.add(schema)
            with pytest.raises(dsh.UnknownParameterError, match="did you mean 'memory'"):
                rt.fix_params("sensors", memroy=0.7)
            with pytest.raises(dsh.UnknownParameterError, match="did you mean 'stall_time'"):
                rt.fix_params("bumpers", stall_tme=0.7)
            rt.fix_params("sensors", memory=0.7)
            with pytest.raises(dsh.UnknownParameterError, match="publishes no 'distnce'"):
                rt.stimulus("obstacle", "distnce")


def test_an_undeclared_schema_keeps_its_free_form_parameters() -> None:
    class Free(dsh.MotorSchema):
        pass

    with dsh.Runtime(clock="virtual") as rt:
        rt.add(Free("free"))
        rt.start("free", anything=1, at_all="x")
        assert rt.hierarchy()[0].params == {"anything": 1, "at_all": "x"}


def test_a_declared_schema_of_ones_own_is_checked_and_documented() -> None:
    class Cruise(dsh.MotorSchema):
        parameters = {"speed": dsh.Param(0.3, "how fast", "m/s", (float,))}

    assert Cruise.parameters is not None
    assert Cruise.parameters["speed"].describe() == "0.3 m/s: how fast"
    with dsh.Runtime(clock="virtual") as rt:
        rt.add(Cruise("cruise"))
        rt.start("cruise", speed=1)  # an int is a float here
        with pytest.raises(dsh.UnknownParameterError, match="did you mean 'speed'"):
            rt.start("cruise", sped=0.2)


# -- regions and stimuli ------------------------------------------------------------------


class Dial(dsh.PerceptualSchema):
    publishes = ("d",)

    def iteration(self) -> None:
        self.publish(d=1.0)


def test_a_region_over_a_schema_not_in_the_pool_is_refused_at_wake() -> None:
    class Parent(dsh.MotorSchema):
        def iteration(self) -> None:
            self.wake("dial")
            self.wake("child", region=dsh.below("dail", "d", 0.5))

    with dsh.Runtime(clock="virtual", on_error="raise") as rt:
        for s in (Dial("dial"), dsh.MotorSchema("child"), Parent("parent")):
            rt.add(s)
        rt.start("parent")
        with pytest.raises(dsh.SchemaFailure) as caught:
            rt.run(0.3)
    message = str(caught.value)
    assert "no schema named 'dail' in the pool (did you mean 'dial'?)" in message
    assert "'parent' wakes 'child' with region dail.d < 0.5" in message
    assert len(caught.value.errors) == 1  # refused once, at the wake, not at each evaluation


def test_a_region_over_a_key_its_schema_does_not_publish_is_refused() -> None:
    class Parent(dsh.MotorSchema):
        def iteration(self) -> None:
            self.wake("child", region=dsh.holds("dial", "dd") | dsh.below("dial", "d", 1.0))

    with dsh.Runtime(clock="virtual", on_error="raise") as rt:
        for s in (Dial("dial"), dsh.MotorSchema("child"), Parent("parent")):
            rt.add(s)
        rt.start("parent")
        with pytest.raises(dsh.SchemaFailure, match="publishes no 'dd' \\(did you mean 'd'\\?\\)"):
            rt.run(0.3)


def test_runtime_stimulus_reads_from_outside_and_names_typos() -> None:
    with dsh.Runtime(clock="virtual") as rt:
        rt.add(Dial("dial"))
        assert rt.stimulus("dial", "d") is None  # never published yet
        rt.start("dial")
        rt.run(0.25)
        got = rt.stimulus("dial", "d")
        assert got is not None and got.value == 1.0 and got.time <= rt.now
        with pytest.raises(dsh.UnknownSchemaError, match="did you mean 'dial'"):
            rt.stimulus("dail", "d")
        with pytest.raises(dsh.UnknownParameterError, match="publishes no 'e'"):
            rt.stimulus("dial", "e")


# -- navigate's goal by name ---------------------------------------------------------------


def test_navigate_takes_a_goal_by_its_name_on_the_map() -> None:
    with dsh.Runtime(clock="virtual") as rt:
        robot = navigate_runtime(rt)
        rt.start("navigate", goal="Kitchen")
        kitchen = robot.world.goal("Kitchen").pose
        (navigate,) = [i for i in rt.hierarchy() if i.name == "navigate"]
        assert navigate.params["goal"] == [kitchen.x, kitchen.y]


def test_navigate_refuses_a_goal_the_map_does_not_have_at_once() -> None:
    with dsh.Runtime(clock="virtual") as rt:
        navigate_runtime(rt)
        with pytest.raises(dsh.UnknownGoalError) as caught:
            rt.start("navigate", goal="Far Offce")
        message = str(caught.value)
        assert message.startswith("navigate: no goal named 'Far Offce'")  # no stray quotes
        assert "did you mean 'Far office'?" in message and "'Kitchen'" in message
        assert isinstance(caught.value, KeyError)
        with pytest.raises(dsh.InvalidArgumentError, match="a goal is \\[x, y\\]"):
            rt.start("navigate", goal=[1.0])


def test_a_world_goal_that_is_missing_reads_without_stray_quotes() -> None:
    world = sim.World()
    with pytest.raises(dsh.UnknownGoalError) as caught:
        world.goal("Far Awya")
    assert str(caught.value).startswith("no goal named 'Far Awya'; the map has 'Kitchen'")


# -- every error is a DshError, still the standard exception it was -----------------------


def test_a_bad_period_and_a_bad_on_error_are_dsh_errors_and_value_errors() -> None:
    with pytest.raises(dsh.InvalidArgumentError) as period:
        dsh.MotorSchema("m", period=-1)
    with pytest.raises(dsh.InvalidArgumentError) as on_error:
        dsh.Runtime(on_error="ignore")  # type: ignore[arg-type]
    for e in (period.value, on_error.value):
        assert isinstance(e, ValueError) and isinstance(e, dsh.DshError)


def test_a_schema_not_in_a_runtime_is_a_dsh_error_and_a_runtime_error() -> None:
    with pytest.raises(dsh.WrongStateError) as caught:
        _ = dsh.MotorSchema("m").runtime
    assert isinstance(caught.value, RuntimeError)
    assert "call runtime.add() first" in str(caught.value)


#: The standard exceptions a dsh class stands for (each dsh class is one of them too).
BUILTINS = {
    "ValueError", "TypeError", "RuntimeError", "KeyError", "IndexError", "OSError",
    "FileNotFoundError", "TimeoutError", "ConnectionError",
}  # fmt: skip


def test_the_package_raises_no_bare_standard_exception() -> None:
    """Every ``raise`` of the package (benchmarks aside) raises a dsh class, so ``except
    dsh.DshError`` catches whatever dsh raises."""
    bare = []
    for path in sorted((REPO / "python" / "dsh").rglob("*.py")):
        if "benchmarks" in path.parts:
            continue
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Raise) and isinstance(node.exc, ast.Call):
                name = getattr(node.exc.func, "id", None)
                if name in BUILTINS:
                    bare.append(f"{path.relative_to(REPO)}:{node.lineno}: {name}")
    assert bare == []


# -- the README's old names ----------------------------------------------------------------


def test_dsh_robots_simrobot_works_with_a_warning_naming_its_new_place() -> None:
    # The backends went from dsh.robot to dsh.robots (issue 26) and back into the robot
    # package (issue 27): the README's name is the right one again, and the other warns.
    import dsh.robots

    with pytest.warns(DeprecationWarning, match="moved to dsh.robot.SimRobot"):
        old = dsh.robots.SimRobot
    assert old is SimRobot
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        from dsh.robot import SimRobot as new  # the new place: no warning
    assert new is old


def test_the_subpackages_are_reachable_after_import_dsh() -> None:
    code = "import dsh; print(dsh.robot.SimRobot.__name__, dsh.viewer.View.__name__)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["SimRobot", "View"]


def test_the_map_has_no_robothome_but_a_dock() -> None:
    """The README once said "from RobotHome on AMROffice.map"; it has a Dock."""
    world = sim.World(str(need_shared_maps() / "AMROffice.map"))
    names = [g.name for g in world.goals()]
    assert "Dock" in names and "RobotHome" not in names
    assert "RobotHome on AMROffice.map" not in (REPO / "README.md").read_text()


# -- the recording that cannot find its robot ----------------------------------------------


def test_record_without_a_robot_says_how_to_pass_one(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    world = sim.World()
    robot = world.add_robot()

    class Drive(dsh.MotorSchema):  # reaches its robot through a global, not self.robot
        def iteration(self) -> None:
            robot.set_velocity(0.2, 0.0)

    with dsh.Runtime(clock="virtual") as rt:
        rt.add(Drive("drive"))
        rt.record(tmp_path / "run.mcap")
        rt.start("drive")
        rt.run(0.5)
    err = capfd.readouterr().err
    assert "no robot found" in err and "pass robot= to Runtime.record" in err
    assert "NoneType" not in err
    assert (tmp_path / "run.mcap").stat().st_size > 0  # the trace is recorded all the same


# -- the hierarchy, printed ------------------------------------------------------------------


def test_the_hierarchy_prints_as_an_indented_tree() -> None:
    with dsh.Runtime(clock="virtual") as rt:
        navigate_runtime(rt)
        rt.start("navigate", goal="Kitchen")
        rt.run(1.0)
        tree = str(rt.hierarchy())
    lines = tree.splitlines()
    assert len(lines) == len(rt.hierarchy()) > 3
    by_name = {line.split()[0].lstrip("*"): line for line in lines}
    assert by_name["navigate"].startswith("*navigate")  # a root, in control
    assert by_name["gotopoint"].startswith("  *gotopoint")  # one level down, in control
    assert "region obstacle.distance < " in by_name["stop"] and "(default)" in by_name["stop"]
    assert by_name["stop"].startswith("    ")  # under gotopoint
    assert "SchemaInfo(" not in tree


# -- the command line --------------------------------------------------------------------


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    try:
        code: Any = main(args)
    except SystemExit as e:
        code = e.code
    out = capsys.readouterr()
    return int(code or 0), (out.out + out.err).strip()


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["demo", "--headless", "--seed", "-1"], "--seed: must be at least 0, not -1"),
        (["demo", "--headless", "--limit", "-5"], "--limit: must be a positive number"),
        (["demo", "--headless", "--limit", "nan"], "--limit: must be a positive number"),
        (["demo", "--headless", "--unmapped", "x"], "--unmapped: expected a whole number"),
        (["sweep", "--map", "nosuch.map"], "--map: no map file 'nosuch.map'"),
        (["sweep", "--runs", "0"], "--runs: must be at least 1, not 0"),
        (["sweep", "--param", "folow_distance=0.5"], "did you mean 'follow_distance'?"),
        (["sweep", "--param", "stop.speed=0.5"], "schema 'stop' has no parameter 'speed'"),
        (["demo", "--headless", "--goal", "Far Awya"], "no goal named 'Far Awya'; the map has"),
    ],
)
def test_cli_usage_errors_exit_2_with_one_line(
    args: list[str], says: str, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out = run_cli(args, capsys)
    assert code == 2, out
    assert len(out.splitlines()) == 1, out
    assert says in out
    assert "Traceback" not in out and not out.split(": ", 1)[1].startswith(("'", '"'))


def test_dsh_version_and_python_m_dsh() -> None:
    for command in (["dsh"], [sys.executable, "-m", "dsh"]):
        if command == ["dsh"]:
            command = [str(Path(sys.executable).with_name("dsh"))]
        out = subprocess.run([*command, "--version"], capture_output=True, text=True, check=True)
        assert out.stdout.strip() == f"dsh {dsh.__version__}"


# -- the demo's error to the goal -----------------------------------------------------------


def test_the_demo_reports_the_true_error_beside_the_odometry_one() -> None:
    import io

    from dsh.experiments.demo import run_demo

    out = io.StringIO()
    result = run_demo(odometry="worn_pioneer", out=out, limit=120.0)
    printed = out.getvalue()
    assert result.reached
    # The progress lines give both; the summary too, and the true error is the judge's.
    assert "(odometry " in next(line for line in printed.splitlines() if "to goal" in line)
    assert f"error to the goal: {result.error:.2f} m true" in result.summary()
    assert result.error < 0.5 and result.error_odometry >= 0
    # A worn Pioneer's odometry drifts: the two differ.
    assert result.error != pytest.approx(result.error_odometry, abs=1e-3)


def test_patrol_tours_goals_by_name() -> None:
    from dsh.behaviors import Patrol, patrol_schemas

    robot = SimRobot.create(seed=0)
    with dsh.Runtime(clock="virtual") as rt:
        robot.attach(rt)
        for schema in patrol_schemas(robot, GridPlanner.from_world(robot.world)):
            rt.add(schema)
        rt.start("patrol", goals=["Kitchen", "Dock"])
        patrol = rt["patrol"]
        assert isinstance(patrol, Patrol)
        rt.run(300.0, until=lambda: len(patrol.visited) == 2)
    assert patrol.visited == ["reached", "reached"]
    dock = robot.world.goal("Dock").pose
    assert abs(robot.true_pose().x - dock.x) < 0.5 and abs(robot.true_pose().y - dock.y) < 0.5
