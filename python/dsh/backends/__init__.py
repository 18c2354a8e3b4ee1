"""Where a sweep's runs are done: local processes (``processes``) or Ray tasks (``ray_tasks``).

Both take the same list of ``RunSpec`` and yield ``(index, RunResult)`` as runs finish, in
whatever order they finish; a run is a pure function of its spec, so the results are the same
whichever backend computed them (their wall time aside). Neither loses a sweep to one run: a
run that raises is a failed row with its error (``attempt``), a worker process that dies is
retried once, and closing the iterator (Ctrl-C in the loop over it) stops what is in flight
and keeps what was yielded.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Generator, Sequence
from typing import Literal

from dsh.sweep import RunResult, RunSpec, error_text, run

Backend = Literal["local", "ray"]
BACKENDS: tuple[Backend, ...] = ("local", "ray")

#: How many times a run whose worker died is tried again.
RETRIES = 1

RunFn = Callable[[RunSpec], RunResult]


class BackendUnavailable(RuntimeError):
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


def require(backend: Backend, address: str | None = None) -> None:
    """BackendUnavailable (saying how to install what is missing) unless ``backend`` can run
    here (on the cluster at ``address``, for Ray); ValueError for a backend that does not
    exist."""
    if backend == "ray":
        from dsh.backends import ray_tasks

        ray_tasks.load(local=not address)
        if address:
            ray_tasks.answers(address)
    elif backend != "local":
        raise ValueError(f"unknown backend {backend!r}: choose from {', '.join(BACKENDS)}")


def results(
    specs: Sequence[RunSpec],
    *,
    backend: Backend = "local",
    jobs: int | None = None,
    address: str | None = None,
    fn: RunFn = run,
) -> Generator[tuple[int, RunResult], None, None]:
    """Run ``fn`` on every spec; yield ``(index into specs, result)`` as each finishes.

    ``local``: ``jobs`` processes (1, the default: in this process, one after another).
    ``ray``: a Ray task per run, on the cluster at ``address``, or without one on a local Ray
    instance of ``jobs`` CPUs (all cores by default) started and stopped for these runs; a
    Ray already initialised in this process is used as it is. ``fn`` must be importable by
    name where the runs are done (a module's function, not a lambda)."""
    if backend == "local":
        from dsh.backends import processes

        return processes.results(specs, jobs or 1, fn)
    if backend == "ray":
        from dsh.backends import ray_tasks

        return ray_tasks.results(specs, jobs, address, fn)
    raise ValueError(f"unknown backend {backend!r}: choose from {', '.join(BACKENDS)}")
