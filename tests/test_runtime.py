"""The runtime's Python API: schemas as classes, levels, arbitration, errors, clocks, trace."""

from __future__ import annotations

import json
import logging
import os
import threading

import pytest

import dsh
from dsh import State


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
    assert ["dial", "d", None] not in arb["stimuli"]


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


def _deterministic_trace(seed: int) -> list[str]:
    import random

    with dsh.Runtime(clock="virtual", seed=seed) as rt:
        s = build(rt)
        rng = random.Random(rt.seed)
        rt.start("parent")
        for _ in range(30):
            s["dial"].value = rng.uniform(0.0, 3.0)
            rt.run(0.37)
        return rt.trace_json(wall=False)


def test_same_program_same_seed_identical_trace() -> None:
    a, b = _deterministic_trace(3), _deterministic_trace(3)
    assert len(a) > 100
    assert a == b
    assert a != _deterministic_trace(4)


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


def test_one_os_thread_per_schema_and_no_leak_across_cycles() -> None:
    before = threading.active_count(), len(os.listdir("/proc/self/task"))
    for _ in range(20):
        with dsh.Runtime(clock="wall") as rt:
            for i in range(10):
                rt.add(Leaf(f"leaf{i}"))
            assert len(os.listdir("/proc/self/task")) >= before[1] + 10
            rt.start("leaf0")
            rt.run(0.02)
    assert (threading.active_count(), len(os.listdir("/proc/self/task"))) == before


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


def _thread_name(tid: str) -> str:
    try:
        with open(f"/proc/self/task/{tid}/comm") as f:
            return f.read().strip()
    except OSError:
        return ""


def test_each_schema_runs_on_its_own_thread_attached_once_for_its_life(wrt: dsh.Runtime) -> None:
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
    for p in probes:
        assert len(p.threads) == 1, "one OS thread per schema"
        assert p.fresh_states == 1, "attached once for its life"
    assert len({next(iter(p.threads)) for p in probes}) == 3
    assert threading.get_native_id() not in {next(iter(p.threads)) for p in probes}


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
    assert vrt.errors and "region must be a callable" in vrt.errors[0].message
    assert vrt.state("leaf") is State.SLEPT
