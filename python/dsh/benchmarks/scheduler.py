"""``dsh bench scheduler``: wake latency, per-iteration overhead, the runtime's own cost per
turn, decision cost, idle cost of SLEPT schemas, virtual-clock speed; each beside a baseline
measured in the same run, for both executors (``lanes``, the default, and ``threads``)."""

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
from dsh.benchmarks._stats import Report, quantile, rss_bytes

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


EXECUTORS = ("lanes", "threads")


def dsh_overhead(period: float, seconds: float, executor: str) -> tuple[float, list[float], int]:
    """CPU seconds per iteration, lateness samples (s) and iteration count, under dsh."""
    with dsh.Runtime(clock="wall", executor=executor) as rt:  # type: ignore[arg-type]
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


_spent = [0]  # nanoseconds inside user callbacks, for turn_overhead


def _timed(f: Callable[[], bool]) -> Callable[[], bool]:
    def timed() -> bool:
        t0 = time.perf_counter_ns()
        out = f()
        _spent[0] += time.perf_counter_ns() - t0
        return out

    return timed


def _timed_empty_body(self: dsh.Schema) -> None:
    t0 = time.perf_counter_ns()
    _spent[0] += time.perf_counter_ns() - t0


class _TimedSensor(dsh.PerceptualSchema):
    iteration = _timed_empty_body


class _TimedLeaf(dsh.MotorSchema):
    iteration = _timed_empty_body


class _TimedParent(dsh.MotorSchema):
    """The parent re-modulates its level every iteration, as gotopoint does."""

    def iteration(self) -> None:
        t0 = time.perf_counter_ns()
        self.wake("sensor")
        self.wake("a", region=_timed(lambda: True))
        self.wake("b", region=_timed(lambda: False))
        self.wake("c", region=_timed(lambda: False), default=True)
        _spent[0] += time.perf_counter_ns() - t0


def turn_overhead(executor: str, windows: int = 21, simulated: float = 20.0) -> list[float]:
    """The runtime's own CPU per Python schema turn (process CPU minus the time inside user
    callbacks, the parent's calls into the runtime included in the latter), in seconds, one
    figure per window of a virtual-clock run: no OS timed wake is in it, only the runtime."""
    out = []
    with dsh.Runtime(clock="virtual", executor=executor) as rt:  # type: ignore[arg-type]
        rt.add(_TimedSensor("sensor", period=0.01))
        for name in "abc":
            rt.add(_TimedLeaf(name, period=0.01))
        rt.add(_TimedParent("parent", period=0.01))
        rt.start("parent")
        rt.run(0.1)
        for _ in range(windows):
            since = len(rt.trace())
            _spent[0] = 0
            cpu0 = time.process_time_ns()
            rt.run(simulated / windows)
            cpu = time.process_time_ns() - cpu0
            turns = sum(1 for e in rt.trace(since) if e["type"] == "iteration")
            out.append((cpu - _spent[0]) * 1e-9 / max(1, turns))
    return out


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


def slept_pool(n: int, idle: float, executor: str) -> tuple[float, float]:
    """(CPU seconds while idle, resident bytes per schema) for ``n`` SLEPT Python schemas."""
    gc.collect()
    rss0 = rss_bytes()
    with dsh.Runtime(clock="wall", executor=executor) as rt:  # type: ignore[arg-type]
        for i in range(n):
            rt.add(Sensor(f"s{i}"))
        time.sleep(0.5)  # let every thread reach its park
        gc.collect()
        per_schema = (rss_bytes() - rss0) / n
        cpu0 = time.process_time()
        time.sleep(idle)
        cpu = time.process_time() - cpu0
    return cpu, per_schema


def virtual_speed(simulated: float, executor: str) -> float | None:
    """Simulated seconds per wall second for examples/levels.py, when it is at hand."""
    path = Path(__file__).resolve().parents[3] / "examples" / "levels.py"
    if not path.is_file():
        return None
    spec = importlib.util.spec_from_file_location("dsh_example_levels", path)
    assert spec and spec.loader
    levels = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(levels)
    with dsh.Runtime(clock="virtual", executor=executor) as rt:  # type: ignore[arg-type]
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
    p.add_argument("--slept", type=int, default=100_000, help="SLEPT schemas, lanes (100000)")
    p.add_argument(
        "--slept-threads", type=int, default=10_000, help="SLEPT schemas, threads (10000)"
    )
    p.add_argument("--idle", type=float, default=5.0, help="idle measurement (5 s)")
    p.add_argument("--json", action="store_true", help="print one JSON object with every figure")
    args = p.parse_args(argv)

    r = Report(f"dsh {dsh.__version__} scheduler benchmark", args.json)
    # First, while the heap is fresh: memory freed by later runs would hide the pool's own.
    for ex, n in (("lanes", args.slept), ("threads", args.slept_threads)):
        r.header(f"{n} SLEPT Python schemas, {ex}")
        cpu, per_schema = slept_pool(n, args.idle, ex)
        r.row(
            f"CPU while idle over {args.idle:g} s (target < 10 ms)",
            f"{cpu * 1e3:.2f} ms",
            figures={f"slept_idle_cpu_ms_{ex}": cpu * 1e3, f"slept_schemas_{ex}": n},
        )
        r.row(
            "resident memory per schema (target <= 4 KiB)",
            f"{per_schema / 1024:.1f} KiB",
            figures={f"slept_rss_kib_per_schema_{ex}": per_schema / 1024},
        )

    r.header("wake latency, parent wakes a SLEPT child -> its iteration starts (us)", "raw park")
    for ex in EXECUTORS:
        ours, raw = _core.bench_wake_latency(args.rounds, ex)
        for label, q in (("p50", 0.5), ("p99", 0.99)):
            a, b = quantile(ours, q), quantile(raw, q)
            r.row(
                f"{ex}: {label}",
                f"{a:.1f}",
                f"{b:.1f}",
                f"{a / b:.2f}x",
                figures={f"wake_{label}_us_{ex}": a, f"wake_{label}_us_raw_park_{ex}": b},
            )

    r.header("the runtime's own CPU per Python schema turn, virtual clock (us)", "target")
    for ex in EXECUTORS:
        per_window = sorted(turn_overhead(ex))
        p50 = per_window[len(per_window) // 2] * 1e6
        r.row(
            f"{ex}: p50 over 21 windows",
            f"{p50:.2f}",
            "< 3",
            figures={f"turn_overhead_p50_us_{ex}": p50},
        )

    r.header("Python schemas, empty body, wall clock: CPU per iteration (us)", "py threading")
    cpu_r, late_r, n_r = reference_overhead(args.period, args.seconds)
    lateness = {}
    for ex in EXECUTORS:
        cpu_d, late_d, n_d = dsh_overhead(args.period, args.seconds, ex)
        lateness[ex] = late_d
        r.row(
            f"{ex}: CPU per iteration",
            f"{cpu_d * 1e6:.1f}",
            f"{cpu_r * 1e6:.1f}",
            f"{cpu_r / cpu_d:.1f}x less",
            figures={f"iteration_cpu_us_{ex}": cpu_d * 1e6, f"iterations_{ex}": n_d},
        )
    r.row(
        "iterations measured, py threading",
        "",
        str(n_r),
        figures={"iteration_cpu_us_py_threading": cpu_r * 1e6},
    )
    cpu0 = time.process_time()
    n_f, late_f = _core.bench_timed_wait_floor(5, args.period, args.seconds)
    cpu_f = (time.process_time() - cpu0) / max(1, n_f)
    r.row(
        "  floor: bare Rust threads that only sleep",
        f"{cpu_f * 1e6:.1f}",
        figures={"timed_wake_floor_us": cpu_f * 1e6},
    )
    for ex in EXECUTORS:
        for label, q in (("p50", 0.5), ("p99", 0.99)):
            a, b = quantile(lateness[ex], q) * 1e6, quantile(late_r, q) * 1e6
            r.row(
                f"{ex}: period jitter (lateness) {label}, us",
                f"{a:.0f}",
                f"{b:.0f}",
                f"{b / a:.1f}x lower" if a > 0 else "",
                figures={f"jitter_{label}_us_{ex}": a, f"jitter_{label}_us_py_threading": b},
            )
    r.row(
        "  floor lateness p50 / p99, us",
        f"{quantile(late_f, 0.5) * 1e6:.0f} / {quantile(late_f, 0.99) * 1e6:.0f}",
    )

    # Published per-node tick costs (behavior-anchors.md): BehaviorTree.CPP ~0.13 us per
    # node, py_trees ~5 us per node; a level of N children compares with N nodes ticked.
    r.header("one level decision in Rust (ns)", "BT.CPP, N nodes")
    for siblings in (2, 8, 32):
        ns = _core.bench_decision(siblings, 2_000_000)
        bt = 130.0 * siblings
        r.row(
            f"{siblings} siblings (py_trees: ~{5 * siblings} us)",
            f"{ns:.1f}",
            f"~{bt:.0f}",
            f"{bt / ns:.0f}x less",
            figures={f"decision_ns_{siblings}": ns},
        )

    r.header("virtual clock, examples/levels.py")
    for ex in EXECUTORS:
        speed = virtual_speed(60.0, ex)
        if speed is None:
            r.row("examples/levels.py not found (run from a checkout)", "-")
            break
        r.row(
            f"{ex}: simulated seconds per wall second",
            f"{speed:.0f}x",
            figures={f"levels_virtual_speed_{ex}": speed},
        )
    r.finish()
    return 0
