"""What a parent's ``arbitrate`` receives (``Conflict``), and its answer that escalates
(``ESCALATE``; ``dsh.Decision`` is every answer it may give)."""

from __future__ import annotations

import dataclasses
import enum
from typing import Final, Literal


class Escalate(enum.Enum):
    """The type of ``dsh.ESCALATE``, the answer that passes a conflict to the parent's own
    parent. An enum of one member, so that ``ESCALATE`` is its only value and a type checker
    narrows ``answer is ESCALATE`` as it does ``answer is None``."""

    ESCALATE = "escalate"

    def __repr__(self) -> str:
        return "dsh.ESCALATE"


ESCALATE: Final = Escalate.ESCALATE
"""Return this from ``arbitrate`` to escalate the conflict upwards (reconfiguration)."""


@dataclasses.dataclass(frozen=True)
class Conflict:
    """A control conflict in a level: several children want control (overlap) or none does
    (absence)."""

    level: str
    """The parent whose children conflict."""
    situation: Literal["overlap", "absence"]
    candidates: tuple[str, ...]
    """Children whose activation region matches, in wake order (empty on absence)."""
    regions: dict[str, bool]
    """Every child of the level with its last activation-region value."""
    active: str | None
    """The child that holds control now, if any."""
    reporter: str
    """The child whose iteration detected the conflict."""
    escalated_from: str | None = None
    """Set when a child of this schema escalated its own level's conflict: its name."""

    @property
    def overlap(self) -> bool:
        return self.situation == "overlap"

    @property
    def absence(self) -> bool:
        return self.situation == "absence"

    @classmethod
    def _from_core(cls, d: dict) -> Conflict:
        return cls(
            level=d["level"],
            situation=d["situation"],
            candidates=tuple(d["candidates"]),
            regions=dict(d["regions"]),
            active=d["active"],
            reporter=d["reporter"],
            escalated_from=d["escalated_from"],
        )
