"""The runtime's Python API: schemas as classes, levels, arbitration, errors, clocks, trace."""

from __future__ import annotations

import ast
import inspect
import json
import logging
import os
import threading
import time
import typing
from pathlib import Path

import pytest

import dsh
from dsh import State, _core


class Dial(dsh.PerceptualSchema):
    """Publishes the value the test sets."""

    period = 0.1

    def __init__(self, name: str = "dial", value: float = 5.0) -> None:
        super().__init__(name)
        self.value = value

    def iteration(self) -> None:
        self.publish(d=self.value)


class Leaf(dsh.MotorSchema):
    period = 0.1

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.bodies = 0
        self.activations = 0
        self.deactivations = 0

    def iteration(self) -> None:
        self.bodies += 1

    def on_activate(self) -> None:
        self.activations += 1

    def on_deactivate(self) -> None:
        self.deactivations += 1


def d_of(schema: dsh.Schema) -> float:
    s = schema.stimulus("dial", "d")
    return float("nan") if s is None else s.value


class Parent(dsh.MotorSchema):
    """The gotopoint shape: stop (default) below 0.2, follow below 1.0, advance otherwise."""

    period = 0.1

    def iteration(self) -> None:
        self.wake("dial")
        self.wake("stop", region=lambda: d_of(self) < 0.2, default=True)
        self.wake("follow", region=lambda: 0.2 <= d_of(self) < 1.0)
        self.wake("advance", region=lambda: d_of(self) >= 1.0)


def build(rt: dsh.Runtime, parent: dsh.MotorSchema | None = None) -> dict[str, dsh.Schema]:
    schemas = {
        "dial": rt.add(Dial()),
        "stop": rt.add(Leaf("stop")),
        "follow": rt.add(Leaf("follow")),
        "advance": rt.add(Leaf("advance")),
        "parent": rt.add(parent or Parent("parent")),
    }
    return schemas


def test_the_situation_activates_one_child_per_level(vrt: dsh.Runtime) -> None:
    s = build(vrt)
    vrt.start("parent")
    vrt.run(1.0)
    assert vrt.state("advance") is State.ACTIVE
    assert vrt.state("follow") is State.CHECKING
    assert s["advance"].bodies >= 8 and s["follow"].bodies == 0
    s["dial"].value = 0.5
    vrt.run(1.0)
    assert vrt.state("follow") is State.ACTIVE
    assert vrt.state("advance") is State.CHECKING
    assert s["advance"].deactivations == 1 and s["follow"].activations == 1
    s["dial"].value = 0.1
    vrt.run(1.0)
    assert vrt.state("stop") is State.ACTIVE
    states = [e for e in vrt.trace() if e["type"] == "state" and e["to"] == "ACTIVE"]
    assert [e["schema"] for e in states if e["schema"] != "dial"] == [
        "parent",
        "advance",
        "follow",
        "stop",
    ]


def test_hierarchy_snapshot_shows_parents_states_periods_params(vrt: dsh.Runtime) -> None:
    class P(Parent):
        def iteration(self) -> None:
            super().iteration()
            self.wake("advance", speed=0.4, target=(1.0, 2.0))

    build(vrt, P("parent"))
    vrt.start("parent", goal="kitchen")
    vrt.run(0.5)
    h = {i.name: i for i in vrt.hierarchy()}
    assert h["parent"].parent is None and h["parent"].depth == 0
    assert h["parent"].params == {"goal": "kitchen"}
    assert h["advance"].parent == "parent" and h["advance"].depth == 1
    assert h["advance"].params == {"speed": 0.4, "target": [1.0, 2.0]}
    assert h["stop"].default is True
    assert h["dial"].holders == ["parent"] and h["dial"].kind == "perceptual"
    assert h["advance"].state is State.ACTIVE and h["advance"].period == pytest.approx(0.1)


def test_absence_calls_the_parents_arbitration_which_picks_the_winner(vrt: dsh.Runtime) -> None:
    seen: list[dsh.Conflict] = []

    class P(Parent):
        def arbitrate(self, conflict: dsh.Conflict) -> str | None:
            seen.append(conflict)
            return "follow"

    s = build(vrt, P("parent"))
    s["dial"].value = float("nan")
    vrt.start("parent")
    vrt.run(1.0)
    assert vrt.state("follow") is State.ACTIVE
    c = seen[0]
    assert c.absence and not c.overlap and c.level == "parent"
    assert c.candidates == () and set(c.regions) == {"stop", "follow", "advance"}
    arb = [e for e in vrt.trace() if e["type"] == "arbitration"][0]
    assert arb["situation"] == "absence" and arb["decider"] == "parent"
    assert arb["decision"] == "follow"
    # [schema, key, value] lists, as in the file; a NaN reads null there (JSON has no NaN).
    assert arb["stimuli"] == [["dial", "d", None]]


def test_overlap_with_default_rules_keeps_the_active_child(vrt: dsh.Runtime) -> None:
    class P(Parent):
        def iteration(self) -> None:
            self.wake("dial")
            self.wake("stop", region=lambda: d_of(self) < 0.2, default=True)
            self.wake("follow", region=lambda: d_of(self) < 1.0)
            self.wake("advance", region=lambda: d_of(self) >= 1.0)

    s = build(vrt, P("parent"))
    s["dial"].value = 0.5
    vrt.start("parent")
    vrt.run(1.0)
    s["dial"].value = 0.1
    vrt.run(1.0)
    assert vrt.state("follow") is State.ACTIVE
    assert vrt.state("stop") is State.READY
    arb = [e for e in vrt.trace() if e["type"] == "arbitration"][-1]
    assert arb["situation"] == "overlap" and arb["decider"] == "default"
    assert arb["candidates"] == ["stop", "follow"] and arb["decision"] == "follow"


def test_escalation_reaches_the_grandparent(vrt: dsh.Runtime) -> None:
    class P(Parent):
        def arbitrate(self, conflict: dsh.Conflict) -> object:
            return dsh.ESCALATE

    class Grand(dsh.MotorSchema):
        period = 0.1

        def __init__(self) -> None:
            super().__init__("grand")
            self.escalations: list[dsh.Conflict] = []

        def iteration(self) -> None:
            self.wake("parent")

        def arbitrate(self, conflict: dsh.Conflict) -> str:
            self.escalations.append(conflict)
            self.set_period("parent", 0.2)  # reconfigure from above
            return "advance"

    s = build(vrt, P("parent"))
    s["dial"].value = float("nan")
    grand = vrt.add(Grand())
    vrt.start("grand")
    vrt.run(1.0)
    assert grand.escalations and grand.escalations[0].escalated_from == "parent"
    assert vrt.state("advance") is State.ACTIVE
    assert s["parent"].period == pytest.approx(0.2)
    arb = [e for e in vrt.trace() if e["type"] == "arbitration"][-1]
    assert arb["decider"] == "grand" and arb["escalated_by"] == ["parent"]


def test_what_arbitrate_returns_is_a_public_type() -> None:
    assert isinstance(dsh.ESCALATE, dsh.Escalate) and list(dsh.Escalate) == [dsh.ESCALATE]
    assert repr(dsh.ESCALATE) == "dsh.ESCALATE"
    assert typing.get_args(dsh.Decision) == (str, dsh.Schema, type(None), dsh.Escalate)
    assert typing.get_type_hints(dsh.MotorSchema.arbitrate)["return"] == dsh.Decision
    assert not hasattr(dsh.conflict, "_Escalate")


def test_wake_options_are_keywords(vrt: dsh.Runtime) -> None:
    kinds = {p.name: p.kind for p in inspect.signature(dsh.Schema.wake).parameters.values()}
    assert all(kinds[o] is inspect.Parameter.KEYWORD_ONLY for o in ("region", "default", "period"))

    class Positional(dsh.MotorSchema):
        def iteration(self) -> None:
            self.wake("stop", dsh.holds("dial", "d"))  # type: ignore[misc]

    build(vrt)
    vrt.add(Positional("positional"))
    vrt.start("positional")
    vrt.run(0.3)
    assert any("TypeError" in e.message and "wake" in e.message for e in vrt.errors)
    assert vrt.state("stop") is State.SLEPT


def test_perceptual_schemas_are_shared_and_their_stimuli_age(vrt: dsh.Runtime) -> None:
    class Holder(dsh.MotorSchema):
        period = 0.1
        hold = True

        def iteration(self) -> None:
            if self.hold:
                self.wake("dial")
            elif self.state_of("dial") is not State.SLEPT and "dial" in {
                i.name for i in self.runtime.hierarchy() if self.name in i.holders
            }:
                self.release("dial")

    vrt.add(Dial())
    a, b = vrt.add(Holder("a")), vrt.add(Holder("b"))
    vrt.start("a")
    vrt.start("b")
    vrt.run(1.0)
    a.hold = False
    vrt.run(0.5)
    assert vrt.state("dial") is State.ACTIVE
    b.hold = False
    vrt.run(0.5)
    assert vrt.state("dial") is State.SLEPT
    vrt.run(2.0)
    s = a.stimulus("dial", "d")
    assert s is not None and s.value == 5.0
    assert s.age >= 2.0, "a SLEPT schema's stimuli are outdated"
    assert a.stimulus("dial", "missing") is None


def test_period_can_be_changed_by_the_parent_while_running(vrt: dsh.Runtime) -> None:
    class Counter(dsh.PerceptualSchema):
        period = 0.1
        n = 0

        def iteration(self) -> None:
            self.n += 1

    class P(dsh.MotorSchema):
        fast = False

        def iteration(self) -> None:
            self.wake("counter", period=0.01 if self.fast else 0.1)

    c = vrt.add(Counter("counter"))
    p = vrt.add(P("p"))
    vrt.start("p")
    vrt.run(1.0)
    assert 9 <= c.n <= 11
    p.fast, c.n = True, 0
    vrt.run(1.0)
    assert 90 <= c.n <= 101
    assert c.period == pytest.approx(0.01)


def test_an_exception_is_reported_with_its_traceback_and_the_runtime_goes_on(
    caplog: pytest.LogCaptureFixture,
) -> None:
    class Crashy(Leaf):
        def iteration(self) -> None:
            super().iteration()
            if self.bodies == 3:
                raise ValueError("wheel fell off")

    with dsh.Runtime(clock="virtual") as rt:
        build_parts = {
            "dial": rt.add(Dial()),
            "stop": rt.add(Leaf("stop")),
            "follow": rt.add(Leaf("follow")),
            "advance": rt.add(Crashy("advance")),
        }
        rt.add(Parent("parent"))
        rt.start("parent")
        with caplog.at_level(logging.ERROR, logger="dsh"):
            rt.run(2.0)
        assert build_parts["advance"].bodies == 3
        assert rt.state("stop") is State.ACTIVE, "stop wins on absence"
        assert rt.state("parent") is State.ACTIVE
        assert len(rt.errors) == 1
        err = rt.errors[0]
        assert err.schema == "advance" and err.callback == "iteration"
        assert err.message == "ValueError: wheel fell off"
        assert "raise ValueError" in err.traceback and "test_runtime.py" in err.traceback
        assert "wheel fell off" in caplog.text
        assert any(e["type"] == "error" for e in rt.trace())


def test_on_error_raise_makes_run_raise_after_the_run() -> None:
    class Bad(dsh.PerceptualSchema):
        def iteration(self) -> None:
            raise KeyError("nope")

    with dsh.Runtime(clock="virtual", on_error="raise") as rt:
        rt.add(Bad("bad"))
        rt.start("bad")
        with pytest.raises(dsh.SchemaFailure, match="KeyError"):
            rt.run(0.5)


def test_errors_in_regions_and_arbitration_are_reported_too(vrt: dsh.Runtime) -> None:
    class P(Parent):
        def iteration(self) -> None:
            super().iteration()
            self.wake("follow", region=lambda: 1 / 0)

        def arbitrate(self, conflict: dsh.Conflict) -> object:
            return 42  # not a valid answer

    s = build(vrt, P("parent"))
    s["dial"].value = float("nan")
    vrt.start("parent")
    vrt.run(1.0)
    callbacks = {(e.schema, e.callback) for e in vrt.errors}
    assert ("follow", "region") in callbacks
    assert ("parent", "arbitrate") in callbacks
    assert any("TypeError" in e.message for e in vrt.errors)


def test_api_errors_are_clear(vrt: dsh.Runtime) -> None:
    build(vrt)
    with pytest.raises(ValueError, match="already in the pool"):
        vrt.add(Leaf("stop"))
    with pytest.raises(KeyError, match="nope"):
        vrt.start("nope")
    with pytest.raises(ValueError, match="period"):
        Leaf("x").period = 0
    with pytest.raises(ValueError, match="clock"):
        dsh.Runtime(clock="lunar")  # type: ignore[arg-type]
    with pytest.raises(RuntimeError, match="not in a runtime"):
        Leaf("y").wake("stop")

    class Grabby(dsh.MotorSchema):
        def iteration(self) -> None:
            self.wake("advance")

    vrt.add(Grabby("grabby"))
    vrt.start("parent")
    vrt.start("grabby")
    vrt.run(0.5)
    assert any("SchemaBusyError" in e.message for e in vrt.errors)


def _deterministic_trace(seed: int, executor: str = "lanes") -> list[str]:
    import random

    with dsh.Runtime(clock="virtual", seed=seed, executor=executor) as rt:  # type: ignore[arg-type]
        s = build(rt)
        rng = random.Random(rt.seed)
        rt.start("parent")
        for _ in range(30):
            s["dial"].value = rng.uniform(0.0, 3.0)
            rt.run(0.37)
        return rt.trace_json(wall=False)


def test_same_program_same_seed_identical_trace(executor: str) -> None:
    a, b = _deterministic_trace(3, executor), _deterministic_trace(3, executor)
    assert len(a) > 100
    assert a == b
    assert a != _deterministic_trace(4, executor)


def test_both_executors_give_the_identical_trace() -> None:
    lanes = _deterministic_trace(5, "lanes")
    assert len(lanes) > 100
    assert lanes == _deterministic_trace(5, "threads")


def test_trace_to_writes_json_lines(vrt: dsh.Runtime, tmp_path: os.PathLike[str]) -> None:
    build(vrt)
    vrt.start("parent", goal=[1.0, 2.0])
    vrt.run(0.3)
    path = os.path.join(tmp_path, "trace.jsonl")
    vrt.trace_to(path)
    vrt.run(0.3)
    vrt.flush_trace()
    with open(path) as f:
        events = [json.loads(line) for line in f]
    assert len(events) == len(vrt.trace())
    assert {"state", "param", "iteration"} <= {e["type"] for e in events}
    assert [e["seq"] for e in events] == list(range(len(events)))


def test_wall_clock_iterations_carry_timing(wrt: dsh.Runtime) -> None:
    wrt.add(Dial())
    wrt.start("dial")
    wrt.run(0.3)
    its = [e for e in wrt.trace() if e["type"] == "iteration"]
    assert len(its) >= 2
    assert {"lateness", "duration", "gil_wait"} <= set(its[0]["wall"])
    assert all(e["wall"]["duration"] >= 0 for e in its)


EVENT_TYPES = {
    "state",
    "arbitration",
    "param",
    "period",
    "region",
    "iteration",
    "overrun",
    "error",
}


def test_the_trace_and_its_file_have_the_same_fields_and_units(
    wrt: dsh.Runtime, tmp_path: os.PathLike[str]
) -> None:
    """One serializer: Runtime.trace(), trace_json() and the JSON Lines file agree field by
    field, for a run with every event type; every time is in seconds."""

    class Slow(dsh.PerceptualSchema):
        period = 0.01

        def __init__(self) -> None:
            super().__init__("slow")
            self.n = 0

        def iteration(self) -> None:
            self.n += 1
            time.sleep(0.03)  # past its period: an overrun
            if self.n == 3:
                raise ValueError("once")  # an error

    class Everything(dsh.MotorSchema):
        period = 0.02

        def iteration(self) -> None:
            self.wake("dial")
            self.wake("slow")
            # Both regions hold: an overlap, arbitrated by the default rules.
            self.wake("follow", region=dsh.below("dial", "d", 10.0), speed=0.3)
            self.wake("advance", region=lambda: True)
            self.set_period("advance", 0.04)

    wrt.add(Dial())
    wrt.add(Slow())
    wrt.add(Leaf("follow"))
    wrt.add(Leaf("advance"))
    wrt.add(Everything("everything"))
    path = os.path.join(tmp_path, "trace.jsonl")
    wrt.trace_to(path)
    wrt.start("everything", goal=[1.0, 2.0])
    wrt.run(0.5)
    wrt.stop()
    events = wrt.trace()
    lines = [json.loads(line) for line in wrt.trace_json()]
    with open(path) as f:
        written = [json.loads(line) for line in f]
    assert {e["type"] for e in events} == EVENT_TYPES
    assert len(events) == len(lines) == len(written)
    for event, line, file_line in zip(events, lines, written, strict=True):
        assert list(event) == list(line) == list(file_line), event["type"]
        for field, value in event.items():
            assert value == line[field] == file_line[field], (event["type"], field)
    arbitration = next(e for e in events if e["type"] == "arbitration")
    assert all(isinstance(s, list) and len(s) == 3 for s in arbitration["stimuli"])
    assert ["dial", "d", 5.0] in arbitration["stimuli"]
    overrun = next(e for e in events if e["type"] == "overrun")
    assert overrun["period"] == 0.01
    walls = [e["wall"] for e in events if "wall" in e]
    assert walls and all(set(w) == {"lateness", "duration", "gil_wait"} for w in walls)
    # Seconds: the slow schema's 30 ms sleeps read 0.03, not 30 000 (microseconds).
    slow = [e["wall"]["duration"] for e in events if e.get("schema") == "slow" and "wall" in e]
    assert slow and all(0.03 <= d < 1.0 for d in slow)
    assert all(0.0 <= w["lateness"] < 1.0 and 0.0 <= w["gil_wait"] < 1.0 for w in walls)


def _tasks() -> int:
    return len(os.listdir("/proc/self/task"))


def test_threads_executor_runs_one_os_thread_per_schema_and_leaks_none() -> None:
    before = threading.active_count(), _tasks()
    for _ in range(20):
        with dsh.Runtime(clock="wall", executor="threads") as rt:
            for i in range(10):
                rt.add(Leaf(f"leaf{i}"))
            assert _tasks() >= before[1] + 10
            rt.start("leaf0")
            rt.run(0.02)
    assert (threading.active_count(), _tasks()) == before


def test_lanes_run_every_python_schema_on_one_thread_and_leak_none() -> None:
    before = threading.active_count(), _tasks()
    for _ in range(20):
        with dsh.Runtime(clock="wall") as rt:
            for i in range(50):
                rt.add(Leaf(f"leaf{i}"))
            for i in range(5):
                rt.start(f"leaf{i}")
            rt.run(0.02)
            assert _tasks() == before[1] + 1, "one lane thread for all Python schemas"
    assert (threading.active_count(), _tasks()) == before


def test_a_schema_that_blocks_gets_its_own_thread_and_does_not_hold_up_the_others() -> None:
    class Blocking(dsh.PerceptualSchema):
        own_thread = True
        period = 0.05

        def __init__(self) -> None:
            super().__init__("blocking")
            self.threads: set[int] = set()

        def iteration(self) -> None:
            self.threads.add(threading.get_native_id())
            time.sleep(0.2)  # a slow device read, with the interpreter released

    class Fast(dsh.PerceptualSchema):
        period = 0.01

        def __init__(self) -> None:
            super().__init__("fast")
            self.threads: set[int] = set()
            self.n = 0

        def iteration(self) -> None:
            self.threads.add(threading.get_native_id())
            self.n += 1

    with dsh.Runtime(clock="wall") as rt:
        slow, fast = rt.add(Blocking()), rt.add(Fast())
        rt.start("blocking")
        rt.start("fast")
        rt.run(0.5)
    assert len(slow.threads) == 1 and len(fast.threads) == 1
    assert slow.threads != fast.threads
    # Not a speed claim: with the lane held up by each 0.2 s sleep, fast would manage ~3.
    assert fast.n >= 10


def test_run_until_predicate(vrt: dsh.Runtime) -> None:
    s = build(vrt)
    vrt.start("parent")
    vrt.run(until=lambda: s["advance"].bodies >= 5)
    assert s["advance"].bodies == 5
    assert vrt.now < 1.0


def test_ctrl_c_stops_every_schema_thread() -> None:
    import signal

    rt = dsh.Runtime(clock="wall")
    for i in range(5):
        rt.add(Leaf(f"leaf{i}"))
        rt.start(f"leaf{i}")
    timer = threading.Timer(0.2, lambda: signal.raise_signal(signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        rt.run()
    assert rt.stopped
    assert not [t for t in os.listdir("/proc/self/task") if _thread_name(t).startswith("dsh:")]


def test_a_wall_clock_run_sleeps_until_a_signal_a_failure_or_stop() -> None:
    """Without ``until`` the calling thread does not wake on a timer (Ctrl-C wakes it through
    Python's signal wakeup fd): a second's run costs it a couple of context switches, not one
    every 200 ms; a failure in a callback is reported during the run, as it happens."""
    import signal

    def switches() -> int:
        with open("/proc/thread-self/status") as f:
            return next(int(line.split()[1]) for line in f if line.startswith("voluntary_ctxt"))

    class Fails(dsh.PerceptualSchema):
        def iteration(self) -> None:
            raise ValueError("boom")

    seen: list[float] = []
    with dsh.Runtime(clock="wall", on_error=lambda e: seen.append(time.monotonic())) as rt:
        rt.add(Leaf("leaf"))
        rt.start("leaf")
        rt.run(0.05)
        before = switches()
        rt.run(1.0)
        assert switches() - before <= 3
        assert signal.set_wakeup_fd(-1) == -1, "the run put the wakeup fd back"
        # On another thread (which Python never runs signal handlers on) it sleeps too.
        elsewhere = threading.Thread(target=rt.run, args=(0.2,))
        elsewhere.start()
        elsewhere.join(timeout=5.0)
        assert not elsewhere.is_alive()
        rt.add(Fails("fails"))
        t0 = time.monotonic()
        threading.Timer(0.05, lambda: rt.start("fails")).start()
        rt.run(1.0)
        assert len(seen) == 1 and seen[0] - t0 < 0.5


def test_a_wakeup_fd_of_the_program_stays_and_ctrl_c_still_stops_the_run() -> None:
    import signal
    import socket

    mine, other = socket.socketpair()
    mine.setblocking(False)
    previous = signal.set_wakeup_fd(mine.fileno())
    try:
        rt = dsh.Runtime(clock="wall")
        rt.add(Leaf("leaf"))
        rt.start("leaf")
        threading.Timer(0.2, lambda: signal.raise_signal(signal.SIGINT)).start()
        with pytest.raises(KeyboardInterrupt):
            rt.run()
        assert rt.stopped
        assert other.recv(1) == bytes([signal.SIGINT]), "the program's fd heard of it"
    finally:
        assert signal.set_wakeup_fd(previous) == mine.fileno()
        mine.close()
        other.close()


def _thread_name(tid: str) -> str:
    try:
        with open(f"/proc/self/task/{tid}/comm") as f:
            return f.read().strip()
    except OSError:
        return ""


def test_schema_threads_attach_to_python_once_for_their_life(wrt: dsh.Runtime) -> None:
    local = threading.local()

    class Probe(dsh.PerceptualSchema):
        period = 0.01

        def __init__(self, name: str) -> None:
            super().__init__(name)
            self.threads: set[int] = set()
            self.fresh_states = 0

        def iteration(self) -> None:
            self.threads.add(threading.get_native_id())
            # A thread that re-attached for each call would get a new thread state, and with
            # it an empty threading.local, every time.
            if not hasattr(local, "seen"):
                local.seen = True
                self.fresh_states += 1

    probes = [wrt.add(Probe(f"p{i}")) for i in range(3)]
    for p in probes:
        wrt.start(p.name)
    wrt.run(0.3)
    threads = {next(iter(p.threads)) for p in probes}
    for p in probes:
        assert len(p.threads) == 1, "each schema's turns stay on one OS thread"
    assert threading.get_native_id() not in threads
    if wrt.executor == "threads":
        assert len(threads) == 3
        assert all(p.fresh_states == 1 for p in probes), "attached once for its life"
    else:
        assert len(threads) == 1, "one lane for every Python schema"
        assert sum(p.fresh_states for p in probes) == 1, "the lane attached once"


def test_virtual_clock_lanes_run_python_turns_on_the_calling_thread() -> None:
    seen: set[int] = set()

    class Probe(dsh.PerceptualSchema):
        def iteration(self) -> None:
            seen.add(threading.get_native_id())

    with dsh.Runtime(clock="virtual") as rt:
        rt.add(Probe("probe"))
        rt.start("probe")
        rt.run(1.0)
        assert seen == {threading.get_native_id()}
        assert not [t for t in os.listdir("/proc/self/task") if _thread_name(t).startswith("dsh:")]


def test_a_schema_may_stop_the_runtime_from_its_own_callback() -> None:
    class Quitter(dsh.PerceptualSchema):
        n = 0

        def iteration(self) -> None:
            self.n += 1
            if self.n == 3:
                self.runtime.stop()

    with dsh.Runtime(clock="wall") as rt:
        q = rt.add(Quitter("quitter"))
        rt.start("quitter")
        rt.run(5.0)
        assert rt.stopped and q.n == 3
        assert rt.now < 5.0, "run returned when the runtime stopped"


def test_a_region_that_is_not_callable_is_refused_at_once(vrt: dsh.Runtime) -> None:
    class P(dsh.MotorSchema):
        def iteration(self) -> None:
            self.wake("leaf", region=0.5)  # type: ignore[arg-type]

    vrt.add(Leaf("leaf"))
    vrt.add(P("p"))
    vrt.start("p")
    vrt.run(0.2)
    assert vrt.errors and "region must be a dsh.Area or a callable" in vrt.errors[0].message
    assert vrt.state("leaf") is State.SLEPT


def test_areas_of_the_stimulus_space_select_without_python_and_read_as_text(
    vrt: dsh.Runtime,
) -> None:
    class AreaParent(dsh.MotorSchema):
        period = 0.1

        def iteration(self) -> None:
            self.wake("dial")
            self.wake("stop", region=dsh.below("dial", "d", 0.2), default=True)
            self.wake("follow", region=dsh.between("dial", "d", 0.2, 1.0))
            self.wake("advance", region=dsh.above("dial", "d", 1.0))

    s = build(vrt, AreaParent("parent"))
    vrt.start("parent")
    for d, winner in ((5.0, "advance"), (0.5, "follow"), (0.1, "stop")):
        s["dial"].value = d  # type: ignore[attr-defined]
        vrt.run(1.0)
        assert {n for n in ("stop", "follow", "advance") if vrt.state(n) is State.ACTIVE} == {
            winner
        }
    regions = [(e["schema"], e["region"]) for e in vrt.trace() if e["type"] == "region"]
    assert regions == [
        ("stop", "dial.d < 0.2"),
        ("follow", "0.2 <= dial.d < 1.0"),
        ("advance", "dial.d >= 1.0"),
    ], "one event per new area, none for the same area given again"
    info = {i.name: i for i in vrt.hierarchy()}
    assert info["stop"].region == "dial.d < 0.2" and info["stop"].region_value
    assert info["advance"].region == "dial.d >= 1.0" and not info["advance"].region_value


def test_areas_combine_and_refuse_bad_limits() -> None:
    near = dsh.below("obstacle", "distance", 1.0)
    touching = dsh.holds("bumpers", "contact")
    assert str(near & ~touching) == "obstacle.distance < 1.0 & ~bumpers.contact"
    assert str(~(near | touching)) == "~(obstacle.distance < 1.0 | bumpers.contact)"
    assert near == dsh.below("obstacle", "distance", 1.0) != dsh.below("obstacle", "distance", 2)
    with pytest.raises(ValueError, match="NaN"):
        dsh.below("obstacle", "distance", float("nan"))
    with pytest.raises(ValueError, match="low"):
        dsh.between("obstacle", "distance", 2.0, 1.0)


def test_a_body_that_runs_past_its_period_is_an_overrun_in_the_trace(wrt: dsh.Runtime) -> None:
    class Slow(dsh.PerceptualSchema):
        period = 0.02

        def iteration(self) -> None:
            time.sleep(0.05)

    wrt.add(Slow("slow"))
    wrt.start("slow")
    wrt.run(0.4)
    overruns = [e for e in wrt.trace() if e["type"] == "overrun"]
    assert overruns and all(e["schema"] == "slow" for e in overruns)
    assert all(e["wall"]["duration"] > e["period"] == 0.02 for e in overruns)
    (info,) = [i for i in wrt.hierarchy() if i.name == "slow"]
    assert info.overruns == len(overruns)
    # It starts late rather than piling turns up: about one iteration per 50 ms, not 20 ms.
    assert info.iterations <= 10


# -- lifetimes -------------------------------------------------------------------------------


def test_runtimes_and_schemas_are_freed_after_the_with_block(executor: str) -> None:
    import gc
    import weakref

    refs = []
    for _ in range(3):
        with dsh.Runtime(clock="virtual", executor=executor) as rt:  # type: ignore[arg-type]
            s = build(rt)
            rt.start("parent")
            rt.run(0.5)
            refs += [weakref.ref(rt), *(weakref.ref(x) for x in s.values())]
        del rt, s
    gc.collect()
    assert [r for r in refs if r() is not None] == []


def test_a_runtime_nobody_stopped_is_collected_with_its_schemas() -> None:
    import gc
    import weakref

    def orphan() -> list[weakref.ref]:
        rt = dsh.Runtime(clock="virtual")
        s = build(rt)
        rt.start("parent")
        rt.run(0.5)  # regions (lambdas over their parent) now live in the pool
        return [weakref.ref(rt), *(weakref.ref(x) for x in s.values())]

    refs = orphan()
    gc.collect()
    assert [r for r in refs if r() is not None] == []


def test_a_finalizer_that_calls_the_runtime_from_a_region_does_not_hang(executor: str) -> None:
    states: list[str] = []

    class CallsBack:
        def __init__(self, rt: dsh.Runtime) -> None:
            self.rt = rt

        def __del__(self) -> None:
            states.append(self.rt.state("leaf").value)

    class Wakes(dsh.MotorSchema):
        def iteration(self) -> None:
            token = CallsBack(self.runtime)
            # A new region each iteration: the old one (and its token) is dropped by the
            # runtime, in the middle of the leaf's level decision.
            self.wake("leaf", region=lambda: token is not None)

    with dsh.Runtime(clock="virtual", executor=executor) as rt:  # type: ignore[arg-type]
        rt.add(Leaf("leaf"))
        rt.add(Wakes("parent"))
        rt.start("parent")
        rt.run(1.0)
    assert len(states) >= 5
    assert set(states) <= {"SLEPT", "CHECKING", "READY", "ACTIVE"}


def test_start_stop_cycles_leave_threads_and_memory_flat() -> None:
    from dsh.benchmarks._stats import rss_bytes

    def cycle() -> None:
        with dsh.Runtime(clock="wall") as rt:
            build(rt)
            rt.start("parent")
            rt.run(0.005)

    for _ in range(10):
        cycle()  # warm up allocators and caches
    tasks, rss = _tasks(), rss_bytes()
    for _ in range(100):
        cycle()
    assert _tasks() == tasks
    # 100 leaked runtimes of five schemas would be far more than this; allocator noise is not.
    assert rss_bytes() - rss < 8 << 20


# -- the bindings' stub ----------------------------------------------------------------------


def test_the_stub_names_every_binding_and_falls_back_to_nothing() -> None:
    """``_core.pyi`` declares every class and function of ``dsh._core`` (``make lint`` checks
    their signatures with mypy's stubtest); no ``__getattr__`` turns a missing one into Any."""
    stub = ast.parse((Path(dsh.__file__).parent / "_core.pyi").read_text())
    classes = {n.name: n for n in stub.body if isinstance(n, ast.ClassDef)}
    functions = {n.name for n in stub.body if isinstance(n, ast.FunctionDef)}
    assert "__getattr__" not in functions
    for name in (n for n in dir(_core) if not n.startswith("_")):
        obj = getattr(_core, name)
        if not inspect.isclass(obj):
            assert name in functions, name
            continue
        assert name in classes, name
        declared = {n.name for n in classes[name].body if isinstance(n, ast.FunctionDef)}
        declared |= {
            n.target.id
            for n in classes[name].body
            if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)
        }
        if not issubclass(obj, BaseException):
            public = {m for m in vars(obj) if not m.startswith("_")}
            assert public <= declared, (name, public - declared)


def test_ctrl_c_in_a_schema_callback_stops_the_run() -> None:
    """Under the virtual clock the calling thread runs the schemas: Ctrl-C lands in one of
    their callbacks. It is the user's, not the schema's error: the run stops and raises it."""

    class Slow(dsh.PerceptualSchema):
        def iteration(self) -> None:
            if self.now >= 1.0:
                raise KeyboardInterrupt

    with dsh.Runtime(clock="virtual") as rt:
        rt.add(Slow("slow"))
        rt.start("slow")
        with pytest.raises(KeyboardInterrupt):
            rt.run(100.0)
        assert rt.now < 1.5
        assert rt.stopped


def test_a_follower_reacts_to_each_publication_and_a_bad_follow_is_refused() -> None:
    class Sensor(dsh.PerceptualSchema):
        period = 0.1

        def iteration(self) -> None:
            self.publish(n=1)

    class React(dsh.MotorSchema):
        period = 10.0
        follows = ("sensor",)

        def __init__(self) -> None:
            super().__init__("react")
            self.turns = 0

        def iteration(self) -> None:
            self.turns += 1

    with dsh.Runtime(clock="virtual") as rt:
        react = rt.add(React())  # before its publisher: linked when that is added
        rt.add(Sensor("sensor"))
        rt.start("sensor")
        rt.start("react")
        rt.run(5.0)
        # A turn after each of the 50 publications (a 10 s period alone: one in 5 s).
        assert 49 <= react.turns <= 52, react.turns

    class Lost(dsh.MotorSchema):
        follows = ("nosuch",)

    with dsh.Runtime(clock="virtual") as rt:
        rt.add(Lost("lost"))
        with pytest.raises(dsh.UnknownSchemaError, match="follows 'nosuch'"):
            rt.start("lost")

    class Typo(dsh.MotorSchema):
        follows = "sensor"  # type: ignore[assignment]  # a string, not a tuple

    with dsh.Runtime(clock="virtual") as rt, pytest.raises(TypeError, match="tuple of schema"):
        rt.add(Typo("typo"))
