"""Which held parameters a run's schemas looked up: a study's check that each parameter it
holds (``Runtime.fix_params``) is one its schema reads, which tells a typo or another
schema's parameter (``gotopoint.max_replans`` is navigate's) from one the schema uses.

The runtime API knows nothing of it: ``watch_reads`` gives each studied Python schema a
subclass of its own class whose ``params`` notes the keys looked up in it. Rust schemas read
their parameters in Rust and are left out.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from dsh.runtime import Runtime
from dsh.schema import Schema


class _Noting(dict[str, Any]):
    """A schema's parameters that note the names looked up in them."""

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


class ParamReads:
    """The keys that the schemas ``names`` of ``runtime`` look up in their ``params`` from
    now on (those written in Python: the others are left out)."""

    def __init__(self, runtime: Runtime, names: Iterable[str]) -> None:
        self._runtime = runtime
        self._seen: dict[str, set[str]] = {}
        for name in dict.fromkeys(names):
            schema = runtime[name]
            if not schema.runs_in_rust:
                self._seen[name] = _note_reads(schema)

    def unread(self) -> list[str]:
        """``schema.name`` of each held parameter (``fix_params``) that its schema never
        looked up so far: one it does not have, or that it did not need yet (backoff's
        before a touch)."""
        return [
            f"{name}.{key}"
            for name, seen in self._seen.items()
            for key in self._runtime.fixed_params(name)
            if key != "period" and key not in seen
        ]


def _note_reads(schema: Schema) -> set[str]:
    """Has ``schema`` note the keys it looks up in ``params``; returns the set they go in.

    The schema's class is swapped for a subclass of it that adds only that, named as it is, so
    ``isinstance``, the trace and the viewer see the same schema."""
    seen: set[str] = set()
    cls = type(schema)
    read: property = Schema.__dict__["params"]

    def params(self: Schema) -> dict[str, Any]:
        return _Noting(read.__get__(self), seen)

    namespace = {
        "__slots__": (),
        "__module__": cls.__module__,
        "__qualname__": cls.__qualname__,
        "params": property(params, doc=read.__doc__),
    }
    schema.__class__ = type(cls.__name__, (cls,), namespace)
    return seen
