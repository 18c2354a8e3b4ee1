"""The base classes users subclass: ``PerceptualSchema`` and ``MotorSchema``.

A schema is an iterative, suspendable flow of execution with a target (paper, section 3). The
runtime calls ``iteration()`` every ``period`` seconds while it is ACTIVE; a motor schema's
``precondition()`` (or the activation region its parent gave it) is evaluated every iteration
while it is awake. A schema's callbacks never run concurrently with each other; set
``own_thread = True`` on a class whose callbacks block (I/O, long computations that release
the interpreter), so that they do not hold up the other schemas' turns.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any, ClassVar, NamedTuple

from dsh._core import Area
from dsh.conflict import ESCALATE, Conflict, Escalate
from dsh.errors import (
    InvalidArgumentError,
    InvalidTypeError,
    UnknownParameterError,
    UnknownSchemaError,
    WrongStateError,
    did_you_mean,
)
from dsh.state import State, state_named

if TYPE_CHECKING:
    from dsh import _core
    from dsh.pool import Pool


class Stimulus(NamedTuple):
    """A published piece of information, with when it was produced (a named tuple: cheap to
    make on every read)."""

    value: Any
    time: float
    """Runtime time (seconds) when it was published."""
    age: float
    """Seconds since it was published: large when its schema is SLEPT (outdated)."""


_tuple_new = tuple.__new__

#: What a perceptual schema follows to be woken by its robot's new readings (``Schema.follows``).
ROBOT = "robot"


def _check_period(value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise InvalidArgumentError(f"period must be a positive number of seconds, not {value!r}")
    return float(value)


def _default_name(cls: type) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", "_", cls.__name__).lower()


def _period_get(self: Schema) -> float:
    if self._handle is not None:
        return self._handle.period()
    return self._period


def _period_set(self: Schema, value: float) -> None:
    value = _check_period(value)
    if self._handle is not None:
        self._handle.set_period(self.name, value)
    else:
        self._period = value


_NOT_ADDED = "schema {!r} is not in a runtime: call runtime.add() first"

_PERIOD = property(
    _period_get,
    _period_set,
    doc="Seconds between iterations: a modulation parameter the parent may change while it runs.",
)


@dataclasses.dataclass(frozen=True)
class Param:
    """One declared modulation parameter of a schema class (``Schema.parameters``): its
    default (what the schema uses when its parent gives none; None when it has none), the
    types a value may have, its unit and a line of documentation."""

    default: Any = None
    doc: str = ""
    unit: str = ""
    types: tuple[type, ...] = ()
    """The types a value may have; empty: any. ``float`` takes an ``int`` too (never a
    ``bool``)."""

    def accepts(self, value: Any) -> bool:
        if not self.types:
            return True
        if isinstance(value, bool) and bool not in self.types:
            return False
        if float in self.types and isinstance(value, int):
            return True
        return isinstance(value, self.types)

    def describe(self) -> str:
        """``0.5 m: what it is`` (the default, its unit and the doc)."""
        default = "" if self.default is None else f"{self.default!r}"
        unit = f" {self.unit}" if self.unit and default else self.unit
        head = f"{default}{unit}"
        return f"{head}: {self.doc}" if head and self.doc else head or self.doc


def _type_names(types: tuple[type, ...]) -> str:
    return " or ".join(t.__name__ for t in types)


class Schema:
    """Common part of perceptual and motor schemas. Subclass one of those, not this."""

    kind: ClassVar[str] = ""
    own_thread: ClassVar[bool] = False
    """Run this schema's turns on an OS thread of its own (for callbacks that block)."""
    follows: ClassVar[tuple[str, ...]] = ()
    """Schemas whose publishing makes this one's next turn due at once, between its periodic
    turns: it reacts to their stimuli as they come (``Runtime.follow``). ``"robot"``, for a
    perceptual schema reading a robot: each new reading of the streams it attends to does the
    same, on a robot that tells (a ROS 2 robot). Slept, it follows nothing."""
    publishes: ClassVar[tuple[str, ...] | None] = None
    """The keys of the stimuli the class publishes, when it declares them: a region over a
    key not among them is refused at ``wake``, and ``Runtime.stimulus`` refuses it too."""
    parameters: ClassVar[Mapping[str, Param] | None] = None
    """The modulation parameters the class declares, by name (``{"speed": dsh.Param(0.5,
    "top speed", "m/s", (float,))}``). With them, ``start``, ``wake`` and ``fix_params``
    refuse a name not declared (a typo) or a value of the wrong type at once, naming the
    known ones; without (None) a schema takes any parameters, as a free-form dict."""
    _default_period: ClassVar[float] = 0.1
    period = _PERIOD
    _in_rust = False  # True once a runtime added it as a Rust schema (``runs_in_rust``)

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        # `period = 0.05` in a subclass is the default period; keep `self.period` live.
        declared = cls.__dict__.get("period")
        if declared is not None and not isinstance(declared, property):
            cls._default_period = _check_period(declared)
            cls.period = _PERIOD

    def __init__(self, name: str | None = None, *, period: float | None = None) -> None:
        self.name: str = name if name is not None else _default_name(type(self))
        if not self.name or not isinstance(self.name, str):
            raise InvalidArgumentError(
                f"a schema name must be a non-empty string, not {self.name!r}"
            )
        self._period: float = _check_period(period) if period is not None else self._default_period
        self._handle: _core.SchemaHandle | None = None
        self._runtime: Pool | None = None

    def __repr__(self) -> str:
        state = self.state.value if self._handle is not None else "not added"
        return f"<{type(self).__name__} {self.name!r} {state}>"

    # -- what the runtime calls -------------------------------------------------------------

    def iteration(self) -> None:
        """One iteration. Override it."""

    def on_activate(self) -> None:
        """Called in the schema's turn before its first iteration after it becomes ACTIVE."""

    def on_deactivate(self) -> None:
        """Called in the schema's turn after it stops being ACTIVE."""

    def _native(self) -> _core.NativeSchema | None:
        """The Rust schema that runs in this one's place, for the library's native schemas."""
        return None

    def check_params(self, params: dict[str, Any]) -> dict[str, Any]:
        """Called with the parameters given to this schema (``start``, ``wake``,
        ``fix_params``) before they are: returns them, converted if need be, or raises a
        ``dsh.DshError`` naming what is wrong. The base checks the names and types against
        ``parameters`` when the class declares them; override it to check values too (call
        ``super().check_params`` first)."""
        declared = type(self).parameters
        if declared is None:
            return params
        for key, value in params.items():
            spec = declared.get(key)
            if spec is None:
                known = ", ".join(sorted(declared)) or "none"
                raise UnknownParameterError(
                    f"schema {self.name!r} has no parameter {key!r}"
                    f"{did_you_mean(key, declared)}; its parameters: {known}"
                )
            if not spec.accepts(value):
                raise UnknownParameterError(
                    f"schema {self.name!r}: parameter {key!r} must be "
                    f"{_type_names(spec.types)}, not {value!r}"
                )
        return params

    # -- what a schema does -----------------------------------------------------------------

    @property
    def _h(self) -> _core.SchemaHandle:
        if self._handle is None:
            raise WrongStateError(
                f"schema {self.name!r} is not in a runtime: call runtime.add() first"
            )
        return self._handle

    @property
    def runtime(self) -> Pool:
        """The runtime this schema was added to."""
        if self._runtime is None:
            raise WrongStateError(
                f"schema {self.name!r} is not in a runtime: call runtime.add() first"
            )
        return self._runtime

    @property
    def state(self) -> State:
        return state_named(self._h.state())

    @property
    def params(self) -> dict[str, Any]:
        """The modulation parameters its parent set (a fresh copy each time)."""
        return self._h.params()

    @property
    def runs_in_rust(self) -> bool:
        """Whether it runs in Rust (a library schema's native twin, ``Native...``): its
        iterations make no Python call and it reads its parameters there. Known once it is
        added to a runtime; False before."""
        return self._in_rust

    @property
    def now(self) -> float:
        """Runtime time in seconds (virtual or wall, as the runtime's clock)."""
        return self._h.now()

    def wake(
        self,
        name: str | Schema,
        *,
        region: Area | Callable[[], bool] | None = None,
        default: bool | None = None,
        period: float | None = None,
        **params: Any,
    ) -> None:
        """Wake a schema as this one's child (motor) or input (perceptual), or re-modulate it.
        Every option is a keyword: ``wake("advance", region=..., speed=0.3)``.

        ``region`` is the child's activation region, evaluated in the child's turn every child
        iteration: an area of the stimulus space (``dsh.below("obstacle", "distance", 1.0)``,
        ``dsh.above``, ``dsh.between``, ``dsh.holds``, combined with ``&``, ``|``, ``~``),
        evaluated in Rust and shown as text in the trace and the viewer, or any callable with
        no arguments; without one the child's own ``precondition()`` is used.
        ``default=True`` marks the child that wins its level on absence of control (left as
        it was when not given). ``period`` and ``params`` modulate the child, except those
        the runtime holds fixed for it (``Runtime.fix_params``). Calling ``wake`` again on an
        awake child only updates what is given; the same area again changes nothing.
        """
        target = name.name if isinstance(name, Schema) else name
        if region is not None and not (isinstance(region, Area) or callable(region)):
            raise InvalidTypeError(
                f"region must be a dsh.Area or a callable with no arguments, not {region!r}"
            )
        pool = self.runtime
        if isinstance(region, Area):
            _check_area(region, pool, f"{self.name!r} wakes {target!r} with region {region}")
        if target not in pool:
            names = [s.name for s in pool]
            raise UnknownSchemaError(
                f"{self.name!r} wakes {target!r}: no schema of that name in the pool"
                f"{did_you_mean(target, names)} ({', '.join(sorted(names)) or 'none'})"
            )
        if params:
            params = pool[target].check_params(params)
        # Parameters a study holds (Runtime.fix_params) are merged over these by the runtime.
        checked = None if period is None else _check_period(period)
        self._h.wake(target, region, default, checked, params)

    def release(self, name: str | Schema) -> None:
        """Let go of a schema this one woke; it sleeps when nobody else holds it."""
        self._h.release(name.name if isinstance(name, Schema) else name)

    def release_all(self) -> None:
        """Let go of every schema this one woke."""
        self._h.release_all()

    def set_period(self, name: str | Schema, period: float) -> None:
        """Change the period of a child (or of this schema itself)."""
        self._h.set_period(name.name if isinstance(name, Schema) else name, _check_period(period))

    def publish(self, **stimuli: Any) -> None:
        """Publish stimuli, all stamped with the current time."""
        self._h.publish(stimuli)

    def stimulus(self, schema_name: str | Schema, key: str) -> Stimulus | None:
        """The last value of another schema's stimulus, or None if it was never published."""
        name = schema_name.name if isinstance(schema_name, Schema) else schema_name
        got = self._h.stimulus(name, key)
        # tuple.__new__ makes the named tuple without running its Python __new__: regions
        # read stimuli every period.
        return None if got is None else _tuple_new(Stimulus, got)

    def state_of(self, name: str | Schema) -> State:
        """The state of another schema of the pool."""
        return state_named(self._h.state_of(name.name if isinstance(name, Schema) else name))


def _check_area(area: Area, pool: Pool, where: str) -> None:
    """Refuses an area that reads a schema not in ``pool`` (a typo would never be true), or a
    key its schema does not declare it publishes (``Schema.publishes``)."""
    for schema, key in area.stimuli:
        if schema not in pool:
            names = [s.name for s in pool]
            raise UnknownSchemaError(
                f"{where}: no schema named {schema!r} in the pool{did_you_mean(schema, names)}"
                f" ({', '.join(sorted(names)) or 'none'})"
            )
        keys = type(pool[schema]).publishes
        if keys is not None and key not in keys:
            raise UnknownParameterError(
                f"{where}: schema {schema!r} publishes no {key!r}{did_you_mean(key, keys)}"
                f" (it publishes {', '.join(sorted(keys))})"
            )


Decision = str | Schema | None | Escalate
"""What ``MotorSchema.arbitrate`` returns: the winner (a child's name, or the child itself),
``None`` for no winner, or ``dsh.ESCALATE``."""


class PerceptualSchema(Schema):
    """Produces stimuli (``publish``) that other schemas read (``stimulus``).

    Awake (ACTIVE) while at least one awake schema holds it; SLEPT otherwise, with its
    stimuli kept but outdated.
    """

    kind: ClassVar[str] = "perceptual"


class MotorSchema(Schema):
    """Competes for control in its level; only while ACTIVE does its ``iteration`` run.

    States: SLEPT, CHECKING (awake, region false), READY (region true), ACTIVE (won its level).
    """

    kind: ClassVar[str] = "motor"

    def precondition(self) -> bool:
        """The schema's own activation region, used when its parent gives none."""
        return True

    def arbitrate(self, conflict: Conflict) -> Decision:
        """Fine-grained arbitration among this schema's children.

        Return the winner's name, ``None`` for no winner, or ``dsh.ESCALATE``. It may also
        change the children's parameters or regions (``wake`` again). When not overridden,
        the default rules apply: on absence the default child wins; on overlap the ACTIVE
        child keeps control, otherwise the first candidate in wake order.
        """
        return None

    def _dsh_arbitrate(self, conflict: dict) -> tuple[str, str | None]:
        answer = self.arbitrate(Conflict._from_core(conflict))
        if answer is ESCALATE:
            return ("escalate", None)
        if answer is None:
            return ("none", None)
        if isinstance(answer, Schema):
            return ("winner", answer.name)
        if isinstance(answer, str):
            return ("winner", answer)
        raise InvalidTypeError(
            f"{self.name}.arbitrate returned {answer!r}: "
            "return a child's name, None or dsh.ESCALATE"
        )


def overrides(schema: Schema, method: str, base: type | None = None) -> bool:
    """Whether the schema's class overrides a callback of ``base`` (by default its kind's
    base class, ``MotorSchema`` or ``PerceptualSchema``)."""
    if base is None:
        base = MotorSchema if isinstance(schema, MotorSchema) else PerceptualSchema
    return getattr(type(schema), method, None) is not getattr(base, method, None)


#: The callbacks a schema class may override.
CALLBACKS = ("iteration", "on_activate", "on_deactivate", "precondition", "arbitrate")


def runs_own_callbacks(schema: Schema, library: type) -> bool:
    """Whether ``schema``, an instance of the library class ``library``, comes from a
    subclass that overrides one of its callbacks: then its Python is what the user asked for,
    and it does not run as the library's Rust schema."""
    return any(overrides(schema, m, library) for m in CALLBACKS if hasattr(library, m))
