"""Getting started: a perceptual schema that reads the sonar, a motor schema that drives on it."""

# --8<-- [start:schemas]
import dsh
from dsh.robot import SimRobot


class Front(dsh.PerceptualSchema):
    """The free distance ahead: the nearest echo of the sonar discs that face forward."""

    publishes = ("distance",)

    def __init__(self, robot):
        super().__init__("front")
        self.robot = robot  # kept as .robot: the viewer and recordings find it there
        self.ahead = abs(robot.sonar_poses()[:, 2]) < 0.3  # discs 3 and 4, at +-10 degrees

    def iteration(self):
        self.publish(distance=float(self.robot.sonar()[self.ahead].min()))


class Approach(dsh.MotorSchema):
    """Drives ahead, slower as the way closes, and stops 0.5 m short of what is there."""

    def __init__(self, robot):
        super().__init__("approach")
        self.robot = robot

    def iteration(self):
        self.wake("front")  # its input: awake while this schema is
        front = self.stimulus("front", "distance")
        speed = 0.0 if front is None else min(0.4, max(0.0, front.value - 0.5))
        self.robot.set_velocity(speed, 0.0)


# --8<-- [end:schemas]
# --8<-- [start:run]
robot = SimRobot.create(seed=0)  # the built-in office; a Pioneer 2-DX at (1.5, 6.0) facing +x
with dsh.Runtime(clock="virtual", seed=0) as rt:
    robot.attach(rt)  # the simulator steps with the runtime's clock
    rt.add(Front(robot))
    rt.add(Approach(robot))
    rt.start("approach")
    rt.run(30.0)  # 30 simulated seconds, as fast as the computer goes
    print(rt.hierarchy())
    front = rt.stimulus("front", "distance")  # read from outside the schemas
    print(f"stopped at x = {robot.true_pose().x:.2f} m, {front.value:.2f} m short of the wall")
# --8<-- [end:run]
