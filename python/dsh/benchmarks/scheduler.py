"""``dsh bench scheduler``: wake latency, per-iteration overhead, decision cost, idle cost of
SLEPT schemas, virtual-clock speed; each beside a baseline measured in the same run."""

from __future__ import annotations

import argparse
import gc
import importlib.util
import threading
import time
from collections.abc import Callable
from pathlib import Path

import dsh
from dsh import _core
from dsh.benchmarks._stats import header, quantile, row, rss_bytes

# -- the hierarchy measured for per-iteration overhead ---------------------------------------


class Sensor(dsh.PerceptualSchema):
    def iteration(self) -> None:
        pass


class Leaf(dsh.MotorSchema):
    def iteration(self) -> None:
        pass


class Parent(dsh.MotorSchema):
    """Wakes its level once, when it becomes ACTIVE; its iterations are empty too."""

    def on_activate(self) -> None:
        self.wake("sensor")
        self.wake("a", region=lambda: True)
        self.wake("b", region=lambda: False)
        self.wake("c", region=lambda: False, default=True)

    def iteration(self) -> None:
        pass


def dsh_overhead(period: float, seconds: float) -> tuple[float, list[float], int]:
    """CPU seconds per iteration, lateness samples (s) and iteration count, under dsh."""
    with dsh.Runtime(clock="wall") as rt:
        rt.add(Sensor("sensor", period=period))
        for name in "abc":
            rt.add(Leaf(name, period=period))
        rt.add(Parent("parent", period=period))
        rt.start("parent")
        rt.run(0.2)  # let every schema wake
        since = len(rt.trace())
        cpu0 = time.process_time()
        rt.run(seconds)
        cpu = time.process_time() - cpu0
        its = [e for e in rt.trace(since) if e["type"] == "iteration"]
    return cpu / max(1, len(its)), [e["wall"]["lateness"] for e in its], len(its)


class _RefSchema:
    """One schema of the pure-Python reference: a thread, a period, a region, a state."""

    def __init__(self, name: str, period: float, region: Callable[[], bool] | None) -> None:
        self.name, self.period, self.region = name, period, region
        self.wants = False
        self.iterations = 0


def reference_overhead(period: float, seconds: float) -> tuple[float, list[float], int]:
    """The same hierarchy written directly with ``threading``: one thread per schema, a
    lock for the level, the same competition and default rule each child iteration."""
    lock = threading.Lock()
    stop = threading.Event()
    level = [
        _RefSchema("a", period, lambda: True),
        _RefSchema("b", period, lambda: False),
        _RefSchema("c", period, lambda: False),
    ]
    others = [_RefSchema("sensor", period, None), _RefSchema("parent", period, None)]
    active: list[_RefSchema | None] = [None]
    lateness: list[float] = []

    def loop(s: _RefSchema) -> None:
        due = time.perf_counter()
        while not stop.is_set():
            delay = due - time.perf_counter()
            if delay > 0:
                stop.wait(delay)
            start = time.perf_counter()
            lateness.append(start - due)
            if s.region is not None:
                wants = s.region()
                with lock:
                    s.wants = wants
                    candidates = [c for c in level if c.wants]
                    if len(candidates) == 1:
                        active[0] = candidates[0]
                    elif not candidates:
                        active[0] = level[-1]  # the default child
                    elif active[0] not in candidates:
                        active[0] = candidates[0]
                    runs = active[0] is s
            else:
                runs = True
            if runs:
                pass  # the empty body
            s.iterations += 1
            due = max(due + s.period, time.perf_counter())

    threads = [threading.Thread(target=loop, args=(s,), daemon=True) for s in level + others]
    for t in threads:
        t.start()
    time.sleep(0.2)
    lateness.clear()
    counts0 = sum(s.iterations for s in level + others)
    cpu0 = time.process_time()
    time.sleep(seconds)
    cpu = time.process_time() - cpu0
    n = sum(s.iterations for s in level + others) - counts0
    samples = list(lateness)
    stop.set()
    for t in threads:
        t.join()
    return cpu / max(1, n), samples, n


def slept_pool(n: int, idle: float) -> tuple[float, float]:
    """(CPU seconds while idle, resident bytes per schema) for ``n`` SLEPT Python schemas."""
    gc.collect()
    rss0 = rss_bytes()
    with dsh.Runtime(clock="wall") as rt:
        for i in range(n):
            rt.add(Sensor(f"s{i}"))
        time.sleep(0.5)  # let every thread reach its park
        gc.collect()
        per_schema = (rss_bytes() - rss0) / n
        cpu0 = time.process_time()
        time.sleep(idle)
        cpu = time.process_time() - cpu0
    return cpu, per_schema


def virtual_speed(simulated: float) -> float | None:
    """Simulated seconds per wall second for examples/levels.py, when it is at hand."""
    path = Path(__file__).resolve().parents[3] / "examples" / "levels.py"
    if not path.is_file():
        return None
    spec = importlib.util.spec_from_file_location("dsh_example_levels", path)
    assert spec and spec.loader
    levels = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(levels)
    with dsh.Runtime(clock="virtual") as rt:
        levels.build(rt)
        rt.start("mission")
        t0 = time.perf_counter()
        rt.run(simulated)
        return simulated / (time.perf_counter() - t0)


def run(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="dsh bench scheduler", description=__doc__)
    p.add_argument("--rounds", type=int, default=2000, help="wake-latency samples (2000)")
    p.add_argument("--seconds", type=float, default=3.0, help="overhead run length (3 s)")
    p.add_argument("--period", type=float, default=0.002, help="overhead schema period (2 ms)")
    p.add_argument("--slept", type=int, default=10_000, help="SLEPT schemas (10000)")
    p.add_argument("--idle", type=float, default=5.0, help="idle measurement (5 s)")
    args = p.parse_args(argv)

    print(f"dsh {dsh.__version__} scheduler benchmark", flush=True)
    header("wake latency, parent wakes a SLEPT child -> its iteration starts (us)", "raw park")
    ours, raw = _core.bench_wake_latency(args.rounds)
    for label, q in (("p50", 0.5), ("p99", 0.99)):
        a, b = quantile(ours, q), quantile(raw, q)
        row(label, f"{a:.1f}", f"{b:.1f}", f"{a / b:.2f}x")

    header("Python schemas, empty body: CPU per iteration (us)", "py threading")
    cpu_d, late_d, n_d = dsh_overhead(args.period, args.seconds)
    cpu_r, late_r, n_r = reference_overhead(args.period, args.seconds)
    row(
        "CPU per iteration",
        f"{cpu_d * 1e6:.1f}",
        f"{cpu_r * 1e6:.1f}",
        f"{cpu_r / cpu_d:.1f}x less",
    )
    row("iterations measured", str(n_d), str(n_r))
    cpu0 = time.process_time()
    n_f, late_f = _core.bench_timed_wait_floor(5, args.period, args.seconds)
    cpu_f = (time.process_time() - cpu0) / max(1, n_f)
    row("  floor: bare Rust threads that only sleep", f"{cpu_f * 1e6:.1f}", "", "")
    for label, q in (("period jitter (lateness) p50, us", 0.5), ("p99, us", 0.99)):
        a, b = quantile(late_d, q) * 1e6, quantile(late_r, q) * 1e6
        row(label, f"{a:.0f}", f"{b:.0f}", f"{b / a:.1f}x lower" if a > 0 else "")
    row(
        "  floor lateness p50 / p99, us",
        f"{quantile(late_f, 0.5) * 1e6:.0f} / {quantile(late_f, 0.99) * 1e6:.0f}",
    )

    # Published per-node tick costs (behavior-anchors.md): BehaviorTree.CPP ~0.13 us per
    # node, py_trees ~5 us per node; a level of N children compares with N nodes ticked.
    header("one level decision in Rust (ns)", "BT.CPP, N nodes")
    for siblings in (2, 8, 32):
        ns = _core.bench_decision(siblings, 2_000_000)
        bt = 130.0 * siblings
        row(
            f"{siblings} siblings (py_trees: ~{5 * siblings} us)",
            f"{ns:.1f}",
            f"~{bt:.0f}",
            f"{bt / ns:.0f}x less",
        )

    header(f"{args.slept} SLEPT Python schemas")
    cpu, per_schema = slept_pool(args.slept, args.idle)
    row(f"CPU while idle over {args.idle:g} s (target < 10 ms)", f"{cpu * 1e3:.2f} ms")
    row("resident memory per schema (target < 64 KiB)", f"{per_schema / 1024:.1f} KiB")

    header("virtual clock, examples/levels.py")
    speed = virtual_speed(60.0)
    if speed is None:
        row("examples/levels.py not found (run from a checkout)", "-")
    else:
        row("simulated seconds per wall second", f"{speed:.0f}x")
    return 0
