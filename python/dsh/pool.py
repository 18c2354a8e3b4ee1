"""What the parts around a runtime need of it, as types: ``Pool`` (its schemas, clock and
trace) and ``Observer`` (something that watches its runs: a recorder, a viewer's pacing).

``dsh.Runtime`` is the one ``Pool``. Schemas, robots, the viewer's snapshots and the recorder
are typed against these, not against ``dsh.runtime``: the runtime builds on them (it adds
schemas, records, is observed), so they must not import it back.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any, Protocol

from dsh.state import SchemaInfo, State


class Pool(Protocol):
    """The runtime as its schemas and observers see it."""

    @property
    def now(self) -> float: ...
    @property
    def clock(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def stopped(self) -> bool: ...
    def __contains__(self, name: object) -> bool: ...
    def __getitem__(self, name: str) -> Any: ...  # a dsh.Schema (not imported: it imports this)
    def __iter__(self) -> Iterator[Any]: ...
    def add(self, schema: Any) -> Any: ...
    def start(self, name: Any, **params: Any) -> None: ...
    def state(self, name: Any) -> State: ...
    def hierarchy(self) -> list[SchemaInfo]: ...
    def trace(self, since: int = 0) -> list[dict[str, Any]]: ...


class Observer(Protocol):
    """Watches a runtime's runs (``Runtime.observe``)."""

    polls: bool
    """Whether ``between_steps`` is to be called. One that watches from a thread of its own
    needs no calls, and without them a wall-clock run wakes its caller only for a signal, a
    callback's failure or ``stop()``."""

    def before_run(self) -> None:
        """A run is about to start (every ``run``), on the thread that called it."""
        ...

    def between_steps(self) -> bool:
        """Called between the steps of every ``run``, on the thread that called it (as its
        ``until`` is); True ends the run."""
        ...

    def stopped(self) -> None:
        """The runtime stopped (``Runtime.stop``): finish up."""
        ...
