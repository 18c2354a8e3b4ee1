"""Run under ``loopback-netns --probe`` by test_ros2.py: dsh's ROS 2 participants with their
default settings (the simulator's bridge and a robot client talking to it) must send not one
packet to the probe interface, which a multicast announcement on every interface would reach.
Prints ``odometry received`` when the two really talked, so a silent pass is not possible.
With the argument ``subnet`` they go onto every interface instead: the control, which shows
that the probe does see DDS traffic (the probe interface leads nowhere)."""

from __future__ import annotations

import os
import sys
import time

from dsh.benchmarks._cyclone import interfaces  # noqa: E402

if interfaces() != {"lo", "probe0", "probe1"}:
    sys.exit("ros2_probe.py runs only under loopback-netns --probe")
for name in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_LOCALHOST_ONLY", "ROS_DOMAIN_ID"):
    os.environ.pop(name, None)

from dsh import _core  # noqa: E402

reach = sys.argv[1] if len(sys.argv) > 1 else None
with _core.serve_ros2(sim_port=0, range=reach) as servers:
    client = _core.Ros2Connection(range=reach)
    client.attend("probe", True, True)
    client.wait_odometry(timeout=5.0)
    client.drive(0.2, 0.0)
    time.sleep(1.5)
    print("odometry received", client.stats())
    client.close()
