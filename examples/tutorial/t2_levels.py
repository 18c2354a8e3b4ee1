"""Tutorial, step 2: a level of three children with activation regions, their arbitration,
and an escalation to the level above."""

# --8<-- [start:first]
import collections

import dsh
from dsh.robot import SimRobot


class Front(dsh.PerceptualSchema):
    """The free distance ahead: the nearest echo of the sonar discs that face forward."""

    publishes = ("distance",)

    def __init__(self, robot):
        super().__init__("front")
        self.robot = robot
        self.ahead = abs(robot.sonar_poses()[:, 2]) < 0.3

    def iteration(self):
        self.publish(distance=float(self.robot.sonar()[self.ahead].min()))


# --8<-- [end:first]
# --8<-- [start:drive]
class Drive(dsh.MotorSchema):
    """Drives at a fixed (v, w) while it is ACTIVE: one class, three children."""

    def __init__(self, robot, name, v, w):
        super().__init__(name)
        self.robot, self.v, self.w = robot, v, w

    def iteration(self):
        self.robot.set_velocity(self.v, self.w)


# --8<-- [end:drive]
# --8<-- [start:wander]
class Wander(dsh.MotorSchema):
    """Cruises in the open, turns near a wall, halts very near one (its default)."""

    def iteration(self):
        self.wake("front")
        self.wake("cruise", region=dsh.above("front", "distance", 0.9))
        self.wake("turn", region=dsh.between("front", "distance", 0.4, 1.0))
        self.wake("halt", region=dsh.below("front", "distance", 0.3), default=True)

    def arbitrate(self, conflict):
        if conflict.overlap:  # cruise and turn both hold from 0.9 to 1.0 m
            return "turn"  # the wall is near enough to start turning
        return dsh.ESCALATE  # absence (0.3 to 0.4 m, or no reading yet): ask above


# --8<-- [end:wander]
# --8<-- [start:mission]
class Mission(dsh.MotorSchema):
    """The root: runs wander, and decides what its level could not."""

    period = 0.5

    def iteration(self):
        self.wake("wander")

    def arbitrate(self, conflict):
        assert conflict.escalated_from == "wander"  # its own level has one child: no conflict
        return "turn" if self.stimulus("front", "distance") is not None else "halt"


# --8<-- [end:mission]
# --8<-- [start:run]
robot = SimRobot.create(seed=0)
with dsh.Runtime(clock="virtual", seed=0) as rt:
    robot.attach(rt)
    rt.add(Front(robot))
    rt.add(Drive(robot, "cruise", 0.4, 0.0))
    rt.add(Drive(robot, "turn", 0.05, 0.6))
    rt.add(Drive(robot, "halt", 0.0, 0.0))
    rt.add(Wander("wander"))
    rt.add(Mission("mission"))
    rt.start("mission")
    rt.run(60.0)
    print(rt.hierarchy())
# --8<-- [end:run]

# --8<-- [start:trace]
arbitrations = [e for e in rt.trace() if e["type"] == "arbitration"]
seen = collections.Counter((e["level"], e["situation"], e["decider"]) for e in arbitrations)
for (level, situation, decider), n in sorted(seen.items()):
    print(f"{level:8} {situation:8} decided by {decider:8} {n:3} times")
assert seen["wander", "overlap", "wander"] > 0  # wander's own arbitrate chose
assert seen["wander", "absence", "mission"] > 0  # escalated: the mission chose
print(arbitrations[-1])
# --8<-- [end:trace]
