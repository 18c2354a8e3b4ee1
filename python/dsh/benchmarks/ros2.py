"""``dsh bench ros2``: a scan in to the ``cmd_vel`` it causes, through a dsh hierarchy on a
ROS 2 robot, beside the same reaction written as a plain Cyclone DDS Python node.

A Cyclone "robot" (this process) publishes ``scan`` at ``--rate`` Hz, each scan carrying its
number in its first range, and ``odom``; it reads ``cmd_vel``, whose speed carries the number
of the scan it answers, and times each answer against its scan (one clock, one process). The
reactor runs in a process of its own, so its CPU time is its alone:

* dsh: ``Ros2Robot`` with a ``react`` motor schema that wakes the ``laser`` perceptual
  schema, on the wall clock. By default (``--wake events``) the laser follows the robot and
  react follows the laser (``Schema.follows``): each scan makes the laser's turn due at once,
  and its stimulus react's, so the latency is the path's (their period, 1 s, only keeps them
  alive between scans). With ``--wake period`` both poll every ``--period`` s instead: a new
  scan is seen at the laser's next turn and answered at react's next, up to two periods;
* plain: a Cyclone reader whose listener answers each scan on Cyclone's own thread, the
  quickest a Python node can be.

CPU per message is the reactor's user and system time over the run, per scan. Everything
runs inside ``loopback-netns`` (the command re-runs itself there): no DDS packet leaves the
machine. Target from the issue: p99 under 2 ms, CPU per message below the plain node's.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

from dsh.benchmarks._stats import header, quantile, row

#: A scan's number rides in its first range (m) and comes back as the answer's speed (m/s).
OFFSET, STEP, SPEED = 0.5, 0.01, 1e-4


def _peer() -> Any:
    """The Cyclone side (``_cyclone``), untyped: its IDL field types are runtime objects."""
    from dsh.benchmarks import _cyclone

    return _cyclone


def _encode(seq: int) -> float:
    return OFFSET + STEP * seq


def _decode_range(r: float) -> int:
    return round((r - OFFSET) / STEP)


def run(argv: list[str]) -> int:
    """Parses ``argv`` (``[--scans 300] [--rate 50] [--period 0.001]``), runs both reactors
    and prints their figures."""
    p = argparse.ArgumentParser(prog="dsh bench ros2", description=__doc__)
    p.add_argument("--scans", type=int, default=300, help="scans per reactor (300)")
    p.add_argument("--rate", type=float, default=50.0, help="scans per second (50)")
    p.add_argument(
        "--wake",
        choices=("events", "period"),
        default="events",
        help="dsh schemas woken by each scan (events, default) or polling every --period",
    )
    p.add_argument(
        "--period", type=float, default=0.001, help="with --wake period: the period (0.001)"
    )
    p.add_argument("--react", choices=("dsh", "plain"), help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    try:
        from dsh.benchmarks import _cyclone
    except ImportError:
        print("dsh bench ros2 needs Cyclone DDS's binding: pip install cyclonedds")
        return 1
    if not _cyclone.in_loopback_namespace():
        return _in_namespace(argv, _cyclone.netns_tool())
    if args.react:
        return _react(args.react, args.period, args.wake == "events")
    if args.scans < 10 or not 0 < args.rate <= 1000 or not 0 < args.period <= 0.1:
        print("dsh bench ros2: --scans at least 10, --rate up to 1000, --period up to 0.1")
        return 2
    results = {kind: _measure(kind, args) for kind in ("dsh", "plain")}
    _report(results, args)
    return 0


def _in_namespace(argv: list[str], tool: Path | None) -> int:
    """Runs this benchmark again inside a loopback-only network namespace."""
    if tool is None:
        print("dsh bench ros2: loopback-netns not found (set DSH_LOOPBACK_NETNS); it starts")
        print("DDS participants, which run here only in a namespace of their own")
        return 1
    command = ["bash", str(tool), "--", sys.executable, "-m", "dsh.cli", "bench", "ros2"]
    return subprocess.run([*command, *argv]).returncode


def _react(kind: str, period: float, events: bool) -> int:
    """The reactor process: answers scans until its stdin closes."""
    if kind == "plain":
        stop = _plain_node()
    else:
        stop = _dsh_hierarchy(period, events)
    print("ready", flush=True)
    sys.stdin.read()
    stop()
    return 0


def _plain_node():
    from cyclonedds.core import Listener

    ros = _peer()
    peer = ros.Peer()
    cmd = peer.writer("/cmd_vel", ros.Twist, ros.DEFAULT)

    def answer(reader) -> None:
        for scan in reader.take(N=16):
            if not isinstance(scan, ros.LaserScan):
                continue
            seq = _decode_range(scan.ranges[0])
            cmd.write(ros.Twist(linear=ros.Vector3(x=SPEED * seq)))

    listener = Listener(on_data_available=answer)
    reader = ros.DataReader(
        peer.participant, peer._topic("/scan", ros.LaserScan), ros.SENSOR_DATA, listener
    )
    alive = [peer, cmd, reader, listener]
    return alive.clear


def _dsh_hierarchy(period: float, events: bool):
    import dsh
    from dsh.behaviors.perception import LaserScan
    from dsh.robot import Ros2Robot

    robot = Ros2Robot()
    if events:
        period = 1.0  # a turn a second between scans; the scans wake them

    class Laser(LaserScan):
        follows = ("robot",) if events else ()

    class React(dsh.MotorSchema):
        """Answers each new scan once, with its number as the speed."""

        follows = ("laser",) if events else ()
        answered: int | None = None

        def on_activate(self) -> None:
            self.wake("laser", period=period)

        def iteration(self) -> None:
            s = self.stimulus("laser", "ranges")
            if s is None or len(s.value) == 0:
                return
            seq = _decode_range(float(s.value[0]))
            if seq != self.answered:
                self.answered = seq
                robot.set_velocity(SPEED * seq, 0.0)

    rt = dsh.Runtime(clock="wall")
    robot.attach(rt)
    laser = Laser(robot)
    laser.period = period
    rt.add(laser)
    react = React("react")
    react.period = period
    rt.add(react)
    rt.start("react")
    worker = threading.Thread(target=rt.run, daemon=True)
    worker.start()

    def stop() -> None:
        rt.stop()
        robot.close()

    return stop


def _cpu_seconds(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _measure(kind: str, args: argparse.Namespace) -> dict[str, float]:
    """Starts the reactor, sends the scans, and times the answers."""
    ros = _peer()
    peer = ros.Peer()
    scans = peer.writer("/scan", ros.LaserScan, ros.SENSOR_DATA)
    odom = peer.writer("/odom", ros.Odometry, ros.DEFAULT)
    sent: dict[int, int] = {}
    answered: dict[int, int] = {}

    def on_answer(reader) -> None:
        now = time.perf_counter_ns()
        for twist in reader.take(N=64):
            if isinstance(twist, ros.Twist):  # not the invalid sample of a writer's exit
                answered.setdefault(round(twist.linear.x / SPEED), now)

    from cyclonedds.core import Listener

    answers = ros.DataReader(
        peer.participant,
        peer._topic("/cmd_vel", ros.Twist),
        ros.DEFAULT,
        Listener(on_data_available=on_answer),
    )
    stop_odom = threading.Event()

    def odometry() -> None:
        while not stop_odom.wait(0.05):
            odom.write(ros.Odometry(header=ros.Header(frame_id="odom"), child_frame_id="base_link"))

    threading.Thread(target=odometry, daemon=True).start()
    command = [sys.executable, "-m", "dsh.cli", "bench", "ros2", "--react", kind]
    reactor = subprocess.Popen(
        [*command, "--period", str(args.period), "--wake", args.wake],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert reactor.stdin is not None and reactor.stdout is not None
    if reactor.stdout.readline().strip() != "ready":
        raise RuntimeError(f"the {kind} reactor did not start")
    ranges = [2.0] * 360
    # Warm up until the reactor answers (discovery, the first subscription), then measure.
    warm = -1
    while warm not in answered:
        ranges[0] = _encode(warm)
        scans.write(ros.LaserScan(range_max=10.0, ranges=ranges))
        time.sleep(0.05)
    cpu0 = _cpu_seconds(reactor.pid)
    gap = 1.0 / args.rate
    start = time.perf_counter()
    for seq in range(args.scans):
        time.sleep(max(0.0, start + seq * gap - time.perf_counter()))
        ranges[0] = _encode(seq)
        message = ros.LaserScan(range_max=10.0, ranges=ranges)
        sent[seq] = time.perf_counter_ns()
        scans.write(message)
    time.sleep(0.2)
    cpu = _cpu_seconds(reactor.pid) - cpu0
    reactor.stdin.close()
    reactor.wait(timeout=10)
    reactor.stdout.close()
    stop_odom.set()
    del answers
    latencies = [(answered[s] - t) / 1e6 for s, t in sent.items() if s in answered]
    return {
        "answered": len(latencies),
        "p50_ms": quantile(latencies, 0.5),
        "p99_ms": quantile(latencies, 0.99),
        "max_ms": max(latencies, default=math.nan),
        "cpu_us_per_scan": cpu / args.scans * 1e6,
    }


def _report(results: dict[str, dict[str, float]], args: argparse.Namespace) -> None:
    ours, base = results["dsh"], results["plain"]
    woken = (
        "woken by each scan"
        if args.wake == "events"
        else f"polling every {args.period * 1000:g} ms"
    )
    header(
        f"scan -> cmd_vel, {args.scans} scans at {args.rate:g} Hz, dsh schemas {woken}",
        "plain Cyclone",
    )
    row("answered", f"{ours['answered']:.0f}", f"{base['answered']:.0f}")
    for q in ("p50_ms", "p99_ms", "max_ms"):
        a, b = ours[q], base[q]
        row(q.replace("_ms", ""), f"{a:.3f} ms", f"{b:.3f} ms", f"{a / b:.2f}")
    a, b = ours["cpu_us_per_scan"], base["cpu_us_per_scan"]
    row("CPU per scan", f"{a:.0f} us", f"{b:.0f} us", f"{a / b:.2f}" if b else "")
    row("target", "p99 < 2 ms", "", "")
