"""Tutorial, step 3: the hierarchy of step 2 in the browser viewer, and its trace read back."""

# --8<-- [start:schemas]
import json

import dsh
import dsh.viewer
from dsh.robot import SimRobot


class Front(dsh.PerceptualSchema):
    publishes = ("distance",)

    def __init__(self, robot):
        super().__init__("front")
        self.robot = robot
        self.ahead = abs(robot.sonar_poses()[:, 2]) < 0.3

    def iteration(self):
        self.publish(distance=float(self.robot.sonar()[self.ahead].min()))


class Drive(dsh.MotorSchema):
    def __init__(self, robot, name, v, w):
        super().__init__(name)
        self.robot, self.v, self.w = robot, v, w

    def iteration(self):
        self.robot.set_velocity(self.v, self.w)


class Wander(dsh.MotorSchema):
    def iteration(self):
        self.wake("front")
        self.wake("cruise", region=dsh.above("front", "distance", 0.9))
        self.wake("turn", region=dsh.between("front", "distance", 0.3, 1.0))
        self.wake("halt", region=dsh.below("front", "distance", 0.3), default=True)

    def arbitrate(self, conflict):
        return "turn" if conflict.overlap else "halt"


# --8<-- [end:schemas]
# --8<-- [start:view]
robot = SimRobot.create(seed=0)
rt = dsh.Runtime(clock="virtual", seed=0)
robot.attach(rt)
for schema in (
    Front(robot),
    Drive(robot, "cruise", 0.4, 0.0),
    Drive(robot, "turn", 0.05, 0.6),
    Drive(robot, "halt", 0.0, 0.0),
    Wander("wander"),
):
    rt.add(schema)
rt.trace_to("wander.jsonl")  # every decision, as JSON Lines, from now on
rt.start("wander")
view = dsh.viewer.View(rt, robot, port=8080)  # the next free port if 8080 is taken
print("open", view.url)
rt.run(120.0, until=view.until)  # paced at 1x real time while the viewer is open
view.close()
rt.stop()
# --8<-- [end:view]

# --8<-- [start:trace]
with open("wander.jsonl") as f:
    events = [json.loads(line) for line in f]
kinds = sorted({e["type"] for e in events})
print(kinds)
first = next(e for e in events if e["type"] == "state" and e["schema"] == "cruise")
print(first)
# --8<-- [end:trace]

# --8<-- [start:arbitration]
overlap = next(e for e in events if e["type"] == "arbitration" and e["situation"] == "overlap")
for key in ("t", "level", "situation", "candidates", "regions", "stimuli", "decision", "decider"):
    print(f"{key:>10}: {overlap[key]}")
assert overlap["candidates"] == ["cruise", "turn"] and overlap["decision"] == "turn"
# --8<-- [end:arbitration]
