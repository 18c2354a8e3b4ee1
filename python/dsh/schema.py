"""The base classes users subclass: ``PerceptualSchema`` and ``MotorSchema``.

A schema is an iterative, suspendable flow of execution with a target (paper, section 3). The
runtime calls ``iteration()`` every ``period`` seconds while it is ACTIVE; a motor schema's
``precondition()`` (or the activation region its parent gave it) is evaluated every iteration
while it is awake. A schema's callbacks never run concurrently with each other; set
``own_thread = True`` on a class whose callbacks block (I/O, long computations that release
the interpreter), so that they do not hold up the other schemas' turns.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, ClassVar, NamedTuple

from dsh._core import Area
from dsh.conflict import ESCALATE, Conflict, Escalate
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


#: What a perceptual schema follows to be woken by its robot's new readings (``Schema.follows``).
ROBOT = "robot"


def _check_period(value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise ValueError(f"period must be a positive number of seconds, not {value!r}")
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


class _Lookups(dict):
    """A schema's parameters that note the names it looks up, so that a parameter study can
    tell a parameter the schema does not have (a typo) from one it reads."""

    __slots__ = ("seen",)

    def __init__(self, params: dict[str, Any], seen: set[str]) -> None:
        super().__init__(params)
        self.seen = seen

    def __getitem__(self, key: str) -> Any:
        self.seen.add(key)
        return super().__getitem__(key)

    def get(self, key: str, default: Any = None) -> Any:
        self.seen.add(key)
        return super().get(key, default)

    def __contains__(self, key: object) -> bool:
        self.seen.add(key)  # type: ignore[arg-type]
        return super().__contains__(key)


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
    _default_period: ClassVar[float] = 0.1
    period = _PERIOD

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
            raise ValueError(f"a schema name must be a non-empty string, not {self.name!r}")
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

    # -- what a schema does -----------------------------------------------------------------

    @property
    def _h(self) -> _core.SchemaHandle:
        if self._handle is None:
            raise RuntimeError(
                f"schema {self.name!r} is not in a runtime: call runtime.add() first"
            )
        return self._handle

    @property
    def runtime(self) -> Pool:
        """The runtime this schema was added to."""
        if self._runtime is None:
            raise RuntimeError(
                f"schema {self.name!r} is not in a runtime: call runtime.add() first"
            )
        return self._runtime

    @property
    def state(self) -> State:
        return state_named(self._h.state())

    @property
    def params(self) -> dict[str, Any]:
        """The modulation parameters its parent set (a fresh copy each time)."""
        rt = self._runtime
        if rt is not None and rt._fixed and self.name in rt._fixed:
            # Parameters held for it: note which it looks up (Runtime.unread_params).
            return _Lookups(self._h.params(), rt._looked_up.setdefault(self.name, set()))
        return self._h.params()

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
            raise TypeError(
                f"region must be a dsh.Area or a callable with no arguments, not {region!r}"
            )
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
        return None if got is None else Stimulus(*got)

    def state_of(self, name: str | Schema) -> State:
        """The state of another schema of the pool."""
        return state_named(self._h.state_of(name.name if isinstance(name, Schema) else name))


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
        raise TypeError(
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
