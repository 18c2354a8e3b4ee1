"""Tutorial, step 7: recording a run into an MCAP file, and reading it back."""

# --8<-- [start:record]
import dsh
from dsh.behaviors import GridPlanner, navigate_schemas
from dsh.record import Recording
from dsh.robot import SimRobot

robot = SimRobot.create(seed=0)
with dsh.Runtime(clock="virtual", seed=0) as rt:
    recorder = rt.record("kitchen.mcap")  # finds the robot the schemas hold (.robot)
    robot.attach(rt)
    for schema in navigate_schemas(robot, GridPlanner.from_world(robot.world)):
        rt.add(schema)
    rt.start("navigate", goal="Kitchen")
    rt.run(60.0, until=lambda: rt["navigate"].result != "running")
print(recorder.counts)
# --8<-- [end:record]

# --8<-- [start:read]
recording = Recording("kitchen.mcap")
print(f"{recording.start:.1f} to {recording.end:.1f} s:", ", ".join(sorted(recording.topics)))
trace = recording.topics["/dsh/trace"]
states = [m for m in trace.messages if m["type"] == "state" and m["schema"] == "navigate"]
print(states[0])
# --8<-- [end:read]
assert recording.complete and len(trace.messages) > 100
