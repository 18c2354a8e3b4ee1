"""Tutorial, step 6: the same schemas on a robot behind the paper's socket servers."""

# --8<-- [start:serve]
import dsh
from dsh import servers
from dsh.behaviors import gotopoint_schemas
from dsh.robot import open_robot

served = servers.serve_all(sim_port=0, robot_port=0, camera_port=0)  # free ports, 127.0.0.1
print(served.addresses)
(host, otos), (_, oculo) = served.addresses["robot"], served.addresses["camera"]
robot = open_robot(f"otos://{host}:{otos}+oculo://{host}:{oculo}")
# --8<-- [end:serve]

# --8<-- [start:drive]
with dsh.Runtime(clock="wall") as rt:  # a robot over the network runs in real time
    robot.attach(rt)
    for schema in gotopoint_schemas(robot):
        rt.add(schema)
    rt.start("gotopoint", target=[2.5, 0.0])  # 2.5 m ahead, in its odometry frame

    def arrived():
        done = rt.stimulus("gotopoint", "done")
        return done is not None and done.value

    rt.run(8.0, until=arrived)
    print(f"after {rt.now:.1f} s the robot is at {robot.odometry()}")
    image = robot.camera()  # a 320x240 frame from oculo
    print(image.shape, robot.connected)
robot.close()
served.stop()
# --8<-- [end:drive]
assert image is not None and image.shape == (240, 320, 3)
