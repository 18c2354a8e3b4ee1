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
