"""What both backends share: a run tried where it is done (``attempt``), the row of a run
whose worker died (``died``), and the error of a backend that cannot run here."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable

from dsh.errors import DshError
from dsh.experiments.sweep import RunResult, RunSpec, error_text

#: How many times a run whose worker died is tried again.
RETRIES = 1

RunFn = Callable[[RunSpec], RunResult]


class BackendUnavailable(DshError, RuntimeError):
    """The backend cannot be used here; the message says how to get it."""


def attempt(fn: RunFn, spec: RunSpec) -> RunResult:
    """``fn(spec)`` where the run is done, stamped with its wall time; an exception is the
    run's failed row, never the sweep's end (Ctrl-C still ends it)."""
    started = time.monotonic()
    try:
        result = fn(spec)
    except Exception as e:
        result = RunResult.failed(spec, error_text(e))
    return _stamped(result, time.monotonic() - started)


def _stamped(result: RunResult, wall: float) -> RunResult:
    return dataclasses.replace(result, wall=wall)  # frozen: a copy with it set


def died(spec: RunSpec, why: str) -> RunResult:
    """The row of a run whose worker died again on its retry."""
    return RunResult.failed(spec, f"error: the worker died, and again on its retry ({why})")
