"""Where a sweep's runs are done: local processes (``processes``) or Ray tasks (``ray_tasks``).

Both take the same list of ``RunSpec`` and yield ``(index, RunResult)`` as runs finish, in
whatever order they finish; a run is a pure function of its spec, so the results are the same
whichever backend computed them (their wall time aside). Neither loses a sweep to one run: a
run that raises is a failed row with its error (``attempt``), a worker process that dies is
retried once, and closing the iterator (Ctrl-C in the loop over it) stops what is in flight
and keeps what was yielded.
"""

from __future__ import annotations

from collections.abc import Generator, Sequence
from typing import Literal

from dsh.errors import InvalidArgumentError
from dsh.experiments.runners.common import RETRIES, BackendUnavailable, RunFn, attempt, died
from dsh.experiments.sweep import RunResult, RunSpec, run

__all__ = ["BACKENDS", "RETRIES", "Backend", "BackendUnavailable", "RunFn", "attempt", "died"]

Backend = Literal["local", "ray"]
BACKENDS: tuple[Backend, ...] = ("local", "ray")


def require(backend: Backend, address: str | None = None) -> None:
    """BackendUnavailable (saying how to install what is missing) unless ``backend`` can run
    here (on the cluster at ``address``, for Ray); ValueError for a backend that does not
    exist."""
    if backend == "ray":
        from dsh.experiments.runners import ray_tasks

        ray_tasks.load(local=not address)
        if address:
            ray_tasks.answers(address)
    elif backend != "local":
        raise InvalidArgumentError(
            f"unknown backend {backend!r}: choose from {', '.join(BACKENDS)}"
        )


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
        from dsh.experiments.runners import processes

        return processes.results(specs, jobs or 1, fn)
    if backend == "ray":
        from dsh.experiments.runners import ray_tasks

        return ray_tasks.results(specs, jobs, address, fn)
    raise InvalidArgumentError(f"unknown backend {backend!r}: choose from {', '.join(BACKENDS)}")
