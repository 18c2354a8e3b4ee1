"""Tutorial, step 4: the library's gotopoint and navigate, and a schema of your own above them."""

# --8<-- [start:navigate]
import dsh
from dsh.behaviors import GridPlanner, navigate_schemas
from dsh.robot import SimRobot

robot = SimRobot.create(seed=0)
planner = GridPlanner.from_world(robot.world)  # plans on the map's walls; knows its goals
print(sorted(planner.goals))

with dsh.Runtime(clock="virtual", seed=0) as rt:
    robot.attach(rt)
    for schema in navigate_schemas(robot, planner):
        rt.add(schema)
    rt.start("navigate", goal="Kitchen")  # or goal=[2.5, 2.0], in metres
    navigate = rt["navigate"]
    rt.run(120.0, until=lambda: navigate.result != "running")
    print(navigate.result, f"after {rt.now:.1f} s and {navigate.replans} replans")
    print(rt.stimulus("gotopoint", "distance"))
# --8<-- [end:navigate]
assert navigate.result == "reached"


# --8<-- [start:errands]
class Errands(dsh.MotorSchema):
    """Runs errands: navigate to each goal in turn, the next once navigate reached one."""

    parameters = {"goals": dsh.Param((), "the goals' names, in order", "", (list, tuple))}

    def __init__(self):
        super().__init__("errands")
        self.done = 0  # errands done so far
        self.since = 0.0  # when the current one was given

    def iteration(self):
        goals = self.params.get("goals", ())
        result = self.stimulus("navigate", "result")  # None until navigate first publishes
        if result is not None and result.value == "reached" and result.time > self.since:
            self.done, self.since = self.done + 1, self.now  # reached after it was given
        if self.done < len(goals):
            self.wake("navigate", goal=goals[self.done])  # a goal by name, checked here


# --8<-- [end:errands]
# --8<-- [start:run]
robot = SimRobot.create(seed=0)
with dsh.Runtime(clock="virtual", seed=0) as rt:
    robot.attach(rt)
    for schema in navigate_schemas(robot, GridPlanner.from_world(robot.world)):
        rt.add(schema)
    errands = rt.add(Errands())
    rt.start("errands", goals=["Kitchen", "Dock"])
    rt.run(300.0, until=lambda: errands.done == 2)
    print(f"{errands.done} errands done at t={rt.now:.1f} s; the robot is at {robot.true_pose()}")
    print(rt.hierarchy())
# --8<-- [end:run]
dock = robot.world.goal("Dock").pose
assert abs(robot.true_pose().x - dock.x) < 0.5 and abs(robot.true_pose().y - dock.y) < 0.5
