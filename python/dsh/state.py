"""The states of a schema, as in the paper (section 3)."""

from __future__ import annotations

import enum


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
