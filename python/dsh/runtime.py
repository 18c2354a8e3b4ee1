"""The runtime: the pool of schemas, the executor of their turns, the clock and the trace."""

from __future__ import annotations

import atexit
import dataclasses
import json
import logging
import os
import warnings
import weakref
from collections.abc import Callable, Iterator
from typing import Any, Literal, TypeVar

from dsh import _core
from dsh.errors import (
    InvalidArgumentError,
    InvalidTypeError,
    NotAllowedError,
    UnknownParameterError,
    WrongStateError,
    did_you_mean,
)
from dsh.pool import Observer
from dsh.schema import (
    ROBOT,
    MotorSchema,
    PerceptualSchema,
    Schema,
    Stimulus,
    _check_period,
    overrides,
)
from dsh.state import Hierarchy, SchemaInfo, State

log = logging.getLogger("dsh")

S = TypeVar("S", bound=Schema)


def _follows(schema: Schema) -> tuple[str, ...]:
    """What ``schema`` follows (``Schema.follows``), checked: names of schemas, or ``ROBOT``."""
    follows = schema.follows
    if isinstance(follows, str) or not all(isinstance(f, str) for f in follows):
        raise InvalidTypeError(
            f"schema {schema.name!r}: follows must be a tuple of schema names, not {follows!r}"
        )
    return tuple(follows)


@dataclasses.dataclass(frozen=True)
class SchemaError:
    """A callback that raised: the schema left control and the runtime went on."""

    t: float
    schema: str
    callback: str
    """Which callback raised: iteration, precondition, region, arbitrate, on_activate ...;
    ``arbitration`` when arbitrate returned a child that cannot win (a warning)."""
    message: str
    traceback: str

    def __str__(self) -> str:
        what = "arbitration" if self.callback == "arbitration" else f"{self.callback} raised"
        return f"schema {self.schema!r} {what} at t={self.t:.3f}s: {self.message}"


class SchemaFailure(_core.DshError):
    """Raised by ``Runtime.run`` with ``on_error="raise"`` when callbacks failed."""

    def __init__(self, errors: list[SchemaError]) -> None:
        self.errors = errors
        first = errors[0]
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        super().__init__(f"{first}{more}\n{first.traceback}")


_live: weakref.WeakSet[Runtime] = weakref.WeakSet()
#: Called with the runtime at the start of every run of any runtime (``on_run``).
_run_hooks: list[Callable[[Runtime], None]] = []


def on_run(hook: Callable[[Runtime], None]) -> Callable[[], None]:
    """Call ``hook(runtime)`` at the start of every ``Runtime.run`` in this process, until the
    returned function is called: how ``dsh view`` finds the runtime of a script it runs (and
    observes it), where it cannot be handed one."""
    _run_hooks.append(hook)
    return lambda: _run_hooks.remove(hook) if hook in _run_hooks else None


@atexit.register
def _stop_all() -> None:
    for rt in list(_live):
        rt.stop()


class Runtime:
    """Holds the pool of schemas, starts roots, runs the clock and records the trace.

    ``clock="wall"`` runs in real time; ``clock="virtual"`` runs due iterations one at a
    time, so a run is deterministic (same program and seed, same trace) and as fast as the
    callbacks allow.

    ``executor`` says who runs the schemas' turns. ``"lanes"`` (the default): turns are
    tasks; the Python schemas' due turns run back to back on one thread that keeps the
    interpreter (under the virtual clock, the thread that called ``run``), and a schema whose
    class sets ``own_thread = True`` (one that blocks on I/O) gets an OS thread of its own.
    ``"threads"``: one OS thread per schema, as the paper ran them. Both give the same
    semantics, and under the virtual clock the same trace.

    ``on_error`` says what happens when a callback raises: ``"log"`` (the default) logs it
    with its traceback on the ``dsh`` logger, ``"raise"`` makes ``run`` raise
    ``SchemaFailure`` when it returns, or pass a callable taking a ``SchemaError``.
    Either way the schema leaves control, the runtime keeps going and ``errors`` lists it.

    Use it as a context manager, or call ``stop()``, to end its threads and let go of its
    schemas.
    """

    def __init__(
        self,
        clock: Literal["wall", "virtual"] = "wall",
        seed: int = 0,
        *,
        executor: Literal["lanes", "threads"] = "lanes",
        on_error: Literal["log", "raise"] | Callable[[SchemaError], Any] = "log",
    ) -> None:
        if not (on_error in ("log", "raise") or callable(on_error)):
            raise InvalidArgumentError(
                f'on_error must be "log", "raise" or a callable, not {on_error!r}'
            )
        self._core = _core.Runtime(clock, seed, executor)
        self._schemas: dict[str, Schema] = {}
        self._on_error = on_error
        # Parameters held fixed per schema (fix_params): (params, period or None). The core
        # holds and applies them; this copy answers fixed_params.
        self._fixed: dict[str, tuple[dict[str, Any], float | None]] = {}
        self.errors: list[SchemaError] = []
        """Every callback failure so far."""
        self._observers: list[Observer] = []
        _live.add(self)

    def __enter__(self) -> Runtime:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def __repr__(self) -> str:
        return f"<dsh.Runtime clock={self.clock} t={self.now:.3f}s schemas={len(self._schemas)}>"

    @property
    def clock(self) -> str:
        return self._core.clock

    @property
    def executor(self) -> str:
        """Who runs the schemas' turns: ``"lanes"`` or ``"threads"``."""
        return self._core.executor

    @property
    def seed(self) -> int:
        """The run's seed: simulators and schemas that draw random numbers start from it."""
        return self._core.seed

    @property
    def now(self) -> float:
        """Runtime time in seconds."""
        return self._core.now()

    def add(self, schema: S) -> S:
        """Add a schema to the pool, SLEPT (no timer entry, no CPU). Returns the schema."""
        if not isinstance(schema, PerceptualSchema | MotorSchema):
            raise InvalidTypeError(f"expected a PerceptualSchema or MotorSchema, not {schema!r}")
        if schema._handle is not None:
            raise InvalidArgumentError(f"schema {schema.name!r} is already in a runtime")
        flags = {m: overrides(schema, m) for m in ("on_activate", "on_deactivate")}
        # The base iteration does nothing: not calling it saves a Python call every period.
        flags["iteration"] = overrides(schema, "iteration") or "iteration" in vars(schema)
        if isinstance(schema, MotorSchema):
            flags["precondition"] = overrides(schema, "precondition")
            flags["arbitrate"] = overrides(schema, "arbitrate")
        own_thread = bool(schema.own_thread)
        native = schema._native()
        if native is not None:
            # A library schema written in Rust: its iterations never call Python.
            schema._handle = self._core.add_native(
                schema.name, schema.kind, schema._period, native, own_thread
            )
            schema._in_rust = True
        else:
            schema._handle = self._core.add(
                schema.name, schema.kind, schema._period, schema, own_thread=own_thread, **flags
            )
        schema._runtime = self
        self._schemas[schema.name] = schema
        self._link_follows(schema)
        return schema

    def _link_follows(self, schema: Schema) -> None:
        """Tells the runtime who follows whom (``Schema.follows``), as soon as both are here."""
        for publisher in _follows(schema):
            if publisher in self._schemas and publisher != ROBOT:
                self._core.follow(schema.name, publisher)
        for other in self._schemas.values():
            if other is not schema and schema.name in _follows(other):
                self._core.follow(other.name, schema.name)

    def __getitem__(self, name: str) -> Schema:
        return self._schemas[name]

    def __contains__(self, name: object) -> bool:
        return name in self._schemas

    def __iter__(self) -> Iterator[Schema]:
        return iter(list(self._schemas.values()))

    def start(self, name: str | Schema, **params: Any) -> None:
        """Wake a schema as a root of the hierarchy, with its modulation parameters (and
        those held fixed for it, ``fix_params``)."""
        target = name.name if isinstance(name, Schema) else name
        for schema in self._schemas.values():
            missing = [p for p in _follows(schema) if p != ROBOT and p not in self._schemas]
            if missing:
                known = ", ".join(sorted(self._schemas))
                raise _core.UnknownSchemaError(
                    f"schema {schema.name!r} follows {missing[0]!r}, which is not in the pool "
                    f"({known}; or {ROBOT!r}: the robot's readings)"
                )
        if target not in self._schemas:
            names = list(self._schemas)
            raise _core.UnknownSchemaError(
                f'no schema named "{target}" in the pool{did_you_mean(target, names)}'
                f" ({', '.join(sorted(names)) or 'none'})"
            )
        if params:
            params = self._schemas[target].check_params(params)
        self._core.start(target, **params)  # the runtime merges the held ones (fix_params)

    def fix_params(self, name: str | Schema, **params: Any) -> None:
        """Hold parameters of a schema of the pool at a value, whoever wakes it: a parameter
        study's way in (``fix_params("followwall", distance=0.8)``), with no change to the
        behaviours. Every wake of that schema (and ``start``) carries these values over the
        ones its parent gives, so the schema reads them as its parameters and the trace and
        the hierarchy show them. A parameter its parent modulates as it goes (followwall's
        ``side``) stays at the held value. ``period`` holds the schema's period the same way.
        Call it again to hold more; values given again replace the held ones.
        """
        target = name.name if isinstance(name, Schema) else name
        if target not in self._schemas:
            known = ", ".join(sorted(self._schemas)) or "none"
            raise _core.UnknownSchemaError(
                f"no schema {target!r} in the pool to fix parameters of ({known})"
            )
        checked = {k: v for k, v in params.items() if k != "period"}
        if checked:  # the names the schema declares, before any is held
            params = {**params, **self._schemas[target].check_params(checked)}
        held, period = self._fixed.get(target, ({}, None))
        held = dict(held)
        if "period" in params:
            period = _check_period(params.pop("period"))
            self._schemas[target].period = period
        held.update(params)
        self._fixed[target] = (held, period)
        # Held in the runtime, so a wake by a schema written in Rust carries them too.
        self._core.fix_params(target, params, period)

    def fixed_params(self, name: str | Schema) -> dict[str, Any]:
        """The parameters held fixed for a schema (``fix_params``), its period among them."""
        held, period = self._fixed.get(name.name if isinstance(name, Schema) else name, ({}, None))
        return {**held, **({} if period is None else {"period": period})}

    def unread_params(self) -> list[str]:
        """Deprecated: the study's bookkeeping left the runtime (issue 27). Use
        ``dsh.experiments.reads.ParamReads(runtime, names)`` before the run, then its
        ``unread()``: the reads cannot be told after the fact, so this raises."""
        warnings.warn(
            "Runtime.unread_params moved to dsh.experiments.reads.ParamReads",
            DeprecationWarning,
            stacklevel=2,
        )
        raise NotAllowedError(
            "Runtime.unread_params() is gone: create "
            "dsh.experiments.reads.ParamReads(runtime, names) before the run, then call its "
            "unread()"
        )

    def stimulus(self, schema: str | Schema, key: str) -> Stimulus | None:
        """The last value of a schema's stimulus, read from outside the schemas (a program
        between runs, a test): ``Stimulus(value, time, age)``, or None if it was never
        published. A schema not in the pool, or a key its class does not declare it publishes
        (``Schema.publishes``), is an error rather than a None that would hide a typo."""
        name = schema.name if isinstance(schema, Schema) else schema
        if name not in self._schemas:
            names = list(self._schemas)
            raise _core.UnknownSchemaError(
                f"no schema named {name!r} in the pool{did_you_mean(name, names)}"
                f" ({', '.join(sorted(names)) or 'none'})"
            )
        keys = type(self._schemas[name]).publishes
        if keys is not None and key not in keys:
            raise UnknownParameterError(
                f"schema {name!r} publishes no {key!r}{did_you_mean(key, keys)}"
                f" (it publishes {', '.join(sorted(keys))})"
            )
        got = self._schemas[name]._h.stimulus(name, key)
        return None if got is None else Stimulus(*got)

    def release(self, name: str | Schema) -> None:
        """Put a root back in the pool, with its whole subtree."""
        self._core.release(name.name if isinstance(name, Schema) else name)

    def state(self, name: str | Schema) -> State:
        return State(self._core.state(name.name if isinstance(name, Schema) else name))

    def run(self, duration: float | None = None, until: Callable[[], bool] | None = None) -> None:
        """Run the clock for ``duration`` seconds, or until ``until()`` is true, or both.

        ``until`` is checked between steps (each time the virtual clock advances; every 10 ms
        under the wall clock). With neither, a wall-clock run goes on until ``stop()`` or
        Ctrl-C, and a virtual one until no schema has anything left to do. Ctrl-C stops the
        runtime and raises KeyboardInterrupt. Under the wall clock without ``until`` the
        calling thread sleeps until a signal (through Python's signal wakeup fd), a callback's
        failure or ``stop()`` wakes it, so it costs the control loop nothing; if the program
        has a wakeup fd of its own (``signal.set_wakeup_fd``: asyncio's), it keeps it and the
        run looks for Ctrl-C every 0.2 s instead.

        Under the virtual clock the calling thread runs the schemas' turns itself.
        """
        start = len(self.errors)
        for hook in list(_run_hooks):
            hook(self)
        for observer in list(self._observers):
            observer.before_run()
        observers = [o for o in self._observers if o.polls]
        if observers:
            # Observers look between steps, on this thread: never inside a schema's turn.
            inner = until

            def until() -> bool:
                done = [o.between_steps() for o in observers]
                return any(done) or (inner is not None and bool(inner()))

        self._core.run(duration, until, self._report)
        if self._on_error == "raise" and len(self.errors) > start:
            raise SchemaFailure(self.errors[start:])

    def _report(self, report: dict[str, Any]) -> None:
        error = SchemaError(**report)
        self.errors.append(error)
        if self._on_error == "log":
            warn = error.callback == "arbitration"
            (log.warning if warn else log.error)("%s\n%s", error, error.traceback.rstrip())
        elif callable(self._on_error):
            self._on_error(error)

    def stop(self) -> None:
        """End every executor, wait for their threads and let go of every schema; tell the
        observers (a recording is finished). Idempotent."""
        self._core.stop()
        for observer in self._observers:
            observer.stopped()
        self._observers.clear()

    def observe(self, observer: Observer) -> Observer:
        """Have ``observer`` look between the steps of every ``run`` and hear of ``stop()``
        (see ``dsh.pool.Observer``): how a recorder, or ``dsh view``'s viewer, watches a
        runtime. Returns it."""
        if observer not in self._observers:
            self._observers.append(observer)
        return observer

    def record(self, path: str | os.PathLike[str], robot: Any = None, **kwargs: Any) -> Any:
        """Record the run into the MCAP file ``path`` from the next ``run`` on, until
        ``stop()``: observes a ``dsh.record.Recorder(self, path, robot, **kwargs)`` and returns
        it (``robot`` by default the one the schemas use; see there for the rates). One
        recording per runtime."""
        from dsh.record import Recorder

        busy = [o for o in self._observers if isinstance(o, Recorder)]
        if busy:
            raise WrongStateError(f"this runtime already records to {busy[0].path}")
        return self.observe(Recorder(self, path, robot, **kwargs))

    @property
    def stopped(self) -> bool:
        return self._core.stopped

    def hierarchy(self) -> Hierarchy:
        """A snapshot of the awake schemas: roots first, each child under its parent. A list
        of ``SchemaInfo``; printed, it is an indented tree, as the viewer shows it."""
        out = Hierarchy()
        for d in self._core.hierarchy():
            d["state"] = State(d["state"])
            out.append(SchemaInfo(**d))
        return out

    def trace(self, since: int = 0) -> list[dict[str, Any]]:
        """Trace events with sequence number >= ``since``: state changes, arbitrations,
        parameter and period changes, iterations (with wall-clock timing under ``wall``) and
        errors. Each is its JSON Lines line (``trace_to``, ``trace_json``) decoded: the same
        fields, every time in seconds."""
        return self._core.trace(since)

    def trace_to(self, path: str | os.PathLike[str]) -> None:
        """Write the trace so far to ``path`` as JSON Lines, and keep appending to it."""
        self._core.trace_to(os.fspath(path))

    def flush_trace(self) -> None:
        self._core.flush_trace()

    def trace_json(self, since: int = 0, *, wall: bool = True) -> list[str]:
        """The trace as JSON lines; ``wall=False`` drops wall-clock timing, which leaves the
        deterministic part (two virtual-clock runs of one program compare equal)."""
        lines = self._core.trace_json(since)
        if wall:
            return lines
        out = []
        for line in lines:
            event = json.loads(line)
            event.pop("wall", None)
            out.append(json.dumps(event, separators=(",", ":")))
        return out
