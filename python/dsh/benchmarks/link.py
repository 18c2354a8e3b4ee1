"""``dsh bench link``: how an otos client rides out a broken link (issue 24).

The simulator's Pioneer port, a robot server on it, and dsh-net's fault-injecting proxy in front
(all on 127.0.0.1, in this process); one ``OtosConnection`` through the proxy, attending to the
encoders (10 Hz). ``--cuts`` times (20) the proxy cuts every connection for ``--cut`` to twice
``--cut`` seconds (0.5: uniform in 0.5..1 s, seeded, so that the return falls anywhere in the
client's backoff) and refuses new ones meanwhile; from the moment it listens again, the figures
are the time to the first fresh reading and to the first motor command the client sends rather
than drops (p50, p99), beside the baseline: a new connection made from scratch to its first
reading. Then one long cut (``--idle``, 3 s): the CPU share of the client's link thread while
the link is down (its reconnection attempts; 100% = one core, read from ``/proc/self/task``),
beside the same thread's while the link is up.

Targets from the issue: recovery under 0.5 s after the server answers again; idle CPU while down
under 1% of a core.
"""

from __future__ import annotations

import argparse
import os
import random
import time

from dsh import _core
from dsh.benchmarks._stats import header, quantile, row

#: The client's name: its link thread is ``dsh-net-`` and the name's start.
NAME = "benchlink"
THREAD = f"dsh-net-{NAME}"[:15]
RECOVERY_TARGET = 0.5
IDLE_TARGET = 0.01


def _spec(address: tuple[str, int]) -> str:
    return f"{address[0]}:{address[1]}"


def _thread_cpu_ns(prefix: str) -> int:
    """CPU time (ns) of this process's threads whose name starts with ``prefix``."""
    total = 0
    for tid in os.listdir("/proc/self/task"):
        try:
            with open(f"/proc/self/task/{tid}/comm") as f:
                if not f.read().startswith(prefix):
                    continue
            with open(f"/proc/self/task/{tid}/schedstat") as f:
                total += int(f.read().split()[0])
        except (OSError, ValueError, IndexError):
            continue  # it ended meanwhile
    return total


def _cpu_share(seconds: float) -> float:
    t0, c0 = time.monotonic(), _thread_cpu_ns(THREAD)
    time.sleep(seconds)
    return (_thread_cpu_ns(THREAD) - c0) / 1e9 / (time.monotonic() - t0)


def _wait(cond: object, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():  # type: ignore[operator]
            return True
        time.sleep(0.001)
    return False


def _recovery(
    proxy: _core.FaultProxy, conn: _core.OtosConnection, cut: float
) -> tuple[float, float]:
    """One cut: seconds from the proxy's return to the first fresh reading and to the first
    command sent."""
    proxy.cut(cut)
    if not _wait(lambda: not conn.connected, 2.0):
        raise RuntimeError("the client did not see the cut")
    if not proxy.wait_listening(cut + 5.0):
        raise RuntimeError("the proxy did not listen again")
    t0 = time.monotonic()
    updates = conn.state()["updates"]
    while True:
        dropped = conn.link_stats()["dropped_commands"]
        conn.drive(0.0, 0.0)
        if conn.link_stats()["dropped_commands"] == dropped:
            command = time.monotonic() - t0
            break
        if time.monotonic() - t0 > 5.0:
            raise RuntimeError("no command went through within 5 s")
        time.sleep(0.001)
    state = conn.state(after=updates, timeout=5.0)
    if state["updates"] <= updates:
        raise RuntimeError("no fresh reading within 5 s")
    return time.monotonic() - t0, command


def _fresh_connection(address: str) -> float:
    """Seconds from nothing to a new connection's first encoder reading."""
    t0 = time.monotonic()
    c = _core.OtosConnection(address, name="benchfresh")
    try:
        c.attend("bench", ["encoders"])
        c.state(after=0, timeout=5.0)
        return time.monotonic() - t0
    finally:
        c.close()


def run(argv: list[str]) -> int:
    """Parses ``argv`` (``[--cuts 20] [--cut 0.5] [--idle 3]``), runs the benchmark and
    prints its figures."""
    p = argparse.ArgumentParser(prog="dsh bench link", description=__doc__)
    p.add_argument("--cuts", type=int, default=20, help="cuts to time (20)")
    p.add_argument("--cut", type=float, default=0.5, help="seconds per cut (0.5)")
    p.add_argument("--idle", type=float, default=3.0, help="seconds of the long cut (3)")
    args = p.parse_args(argv)
    if not (1 <= args.cuts <= 200 and 0.05 <= args.cut <= 10 and 0.5 <= args.idle <= 30):
        print("dsh bench link: --cuts 1..200, --cut 0.05..10 s, --idle 0.5..30 s")
        return 2
    pioneer = _core.PioneerPort(port=0, watchdog=None)
    otos = _core.serve_robot(f"tcp:{_spec(pioneer.addresses[0])}", port=0, watchdog=0.5)
    proxy = _core.FaultProxy(_spec(otos.addresses["robot"]))
    address = _spec(proxy.address)
    conn = _core.OtosConnection(address, name=NAME)
    try:
        conn.attend("bench", ["encoders"])
        conn.state(after=0, timeout=5.0)
        draw = random.Random(0)
        runs = [_recovery(proxy, conn, args.cut * (1 + draw.random())) for _ in range(args.cuts)]
        fresh = [_fresh_connection(address) for _ in range(5)]
        up = _cpu_share(args.idle)
        proxy.cut(args.idle + 0.5)
        _wait(lambda: not conn.connected, 2.0)
        down = _cpu_share(args.idle)
        proxy.wait_listening(args.idle + 5.0)
        stats = conn.link_stats()
    except (OSError, RuntimeError, ValueError) as e:
        print(f"dsh bench link: {e}")
        return 1
    finally:
        conn.close()
        proxy.stop()
        otos.stop()
        pioneer.stop()
    reading = [r for r, _ in runs]
    command = [c for _, c in runs]
    base = quantile(fresh, 0.5)
    header(
        f"otos over a cut link: {args.cuts} cuts of {args.cut:g}-{2 * args.cut:g} s, "
        "encoders at 10 Hz",
        "new connection",
    )
    for q, name in ((0.5, "p50"), (0.99, "p99")):
        r = quantile(reading, q)
        row(
            f"first fresh reading after the return, {name}",
            f"{r * 1e3:.0f} ms",
            f"{base * 1e3:.0f} ms",
            f"{r / base:.2f}",
        )
        c = quantile(command, q)
        row(f"first command sent after the return, {name}", f"{c * 1e3:.0f} ms")
    row("target recovery", f"< {RECOVERY_TARGET * 1e3:.0f} ms")
    header(f"the client's link thread, {args.idle:g} s", "link up")
    row(
        "CPU while the link is down (one core = 100%)",
        f"{down:.2%}",
        f"{up:.2%}",
        f"{down / up:.2f}" if up > 0 else "",
    )
    row("target idle CPU while down", f"< {IDLE_TARGET:.0%}")
    row(
        "connections, failed attempts, dropped commands",
        f"{stats['connections']}, {stats['failed_attempts']}, {stats['dropped_commands']}",
    )
    worst = max(quantile(reading, 0.99), quantile(command, 0.99))
    return 0 if worst < RECOVERY_TARGET and down < IDLE_TARGET else 1
