"""The states of a schema, as in the paper (section 3), and a schema's place in a hierarchy
snapshot (``SchemaInfo``)."""

from __future__ import annotations

import dataclasses
import enum
from typing import Any, Literal


class State(enum.Enum):
    """The state of a schema. Perceptual schemas are only ever SLEPT or ACTIVE."""

    SLEPT = "SLEPT"
    """In the pool: its thread is parked and costs no CPU."""
    CHECKING = "CHECKING"
    """Awake; its activation region does not match the situation."""
    READY = "READY"
    """Awake; its region matches, but it has not won its level."""
    ACTIVE = "ACTIVE"
    """The winner of its level (motor), or updating its stimuli (perceptual)."""

    def __str__(self) -> str:
        return self.value


_BY_NAME = {s.value: s for s in State}


def state_named(name: str) -> State:
    """The state named ``name`` (as the runtime reports it): a dict lookup, cheaper than
    ``State(name)`` on the hot path of every ``state_of``."""
    return _BY_NAME[name]


@dataclasses.dataclass(frozen=True)
class SchemaInfo:
    """One awake schema in a ``Runtime.hierarchy()`` snapshot."""

    name: str
    kind: Literal["perceptual", "motor"]
    state: State
    parent: str | None
    """The motor parent, or a perceptual schema's first holder; None for roots."""
    holders: list[str]
    period: float
    params: dict[str, Any]
    default: bool
    region: str | None
    """Its declarative activation region as text; None for a callable (or none at all)."""
    region_value: bool
    """The last value of its activation region (motor schemas)."""
    faulted: bool
    iterations: int
    overruns: int
    """Wall clock: iterations that took longer than the period (each an ``overrun`` event)."""
    depth: int
    defaults: dict[str, Any] = dataclasses.field(default_factory=dict)
    """The parameters its class declares (``Schema.parameters``) that nobody gave it, at their
    defaults: what it runs with besides ``params`` (the viewer shows them; empty in
    ``Runtime.hierarchy()``, filled by the viewer's snapshots)."""


def _value(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return repr(v) if isinstance(v, str) else str(v)


class Hierarchy(list[SchemaInfo]):
    """``Runtime.hierarchy()``: the awake schemas, each after its parent, as a list of
    ``SchemaInfo``. Printed it is an indented tree, as the viewer's panel shows it: each
    schema under its parent with its kind, state, period, parameters and region (and the
    region's last value), ``*`` marking the branch in control (ACTIVE motor schemas whose
    ancestors are ACTIVE)."""

    def __str__(self) -> str:
        by_name = {i.name: i for i in self}
        lines = []
        for info in self:
            in_control = info.kind == "motor" and info.state is State.ACTIVE
            parent = by_name.get(info.parent) if info.parent else None
            while in_control and parent is not None:
                in_control = parent.state is State.ACTIVE
                parent = by_name.get(parent.parent) if parent.parent else None
            head = f"{'  ' * info.depth}{'*' if in_control else ' '}{info.name}"
            parts = [f"{head:<24}", f"{info.kind:<10}", f"{info.state.value:<8}"]
            parts.append(f"{info.period:g} s")
            if info.params:
                parts.append(" ".join(f"{k}={_value(v)}" for k, v in info.params.items()))
            if info.region is not None:
                parts.append(f"region {info.region}: {str(info.region_value).lower()}")
            if info.default:
                parts.append("(default)")
            if info.faulted:
                parts.append("(faulted)")
            lines.append("  ".join(parts))
        return "\n".join(lines) if lines else "(no schema awake)"

    def __repr__(self) -> str:
        return f"<dsh.Hierarchy of {len(self)} awake schemas>\n{self}"
