"""The Ray backend: every run is a Ray task (one CPU), on a cluster or on a local instance.

Ray does the scheduling; this module only feeds it and reads results back as they finish.
A task whose worker process dies is tried again once by Ray itself (``max_retries``; a run
that raises is not a system failure, and ``attempt`` has made it a failed row already).
Tasks are submitted a few per CPU ahead, not all at once, so that stopping a sweep of many
thousand runs cancels a handful of tasks.

Ray is an optional dependency: ``pip install 'dsh-robotics[cluster]'``.
"""

from __future__ import annotations

import contextlib
import logging
import os
import socket
import sys
from collections.abc import Generator, Iterator, Sequence
from typing import Any

from dsh.experiments.runners.common import RETRIES, BackendUnavailable, RunFn, attempt, died
from dsh.experiments.sweep import RunResult, RunSpec, error_text

INSTALL = "pip install 'dsh-robotics[cluster]'"


def load(local: bool = True) -> Any:
    """The ``ray`` module, or BackendUnavailable saying how to install it. ``local``: for a
    Ray instance of this machine alone (no ``--address``)."""
    # Ray reports usage statistics to its makers unless told not to; a sweep has no business
    # talking to the internet.
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if local and "ray" not in sys.modules:
        # A local instance on loopback, not on the machine's network address (Ray's default,
        # so that other nodes could join): nothing of a laptop's sweep is reachable from
        # outside. Ray reads this when imported; it is the switch Ray has for machines where
        # it runs single-node only.
        os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    try:
        import ray
    except ImportError as e:
        raise BackendUnavailable(f"Ray is not installed; install it with: {INSTALL}") from e
    return ray


def answers(address: str) -> None:
    """BackendUnavailable unless something listens at ``HOST:PORT`` (Ray would retry for
    minutes before it gave up)."""
    host, _, port = address.rpartition(":")
    if "://" in address or not host or not port.isdigit():
        return  # ray://, auto and the like: Ray's to judge
    try:
        socket.create_connection((host, int(port)), timeout=5).close()
    except OSError as e:
        raise BackendUnavailable(f"no Ray cluster answers at {address} ({e})") from e


@contextlib.contextmanager
def session(address: str | None = None, cpus: int | None = None) -> Iterator[Any]:
    """Ray, connected for the duration: to the cluster at ``address``, or to a local instance
    of ``cpus`` CPUs (all cores by default) started here and stopped at the end. A Ray that
    this process initialised already is used as it is, and left running."""
    ray = load(local=not address)
    if ray.is_initialized():
        yield ray
        return
    quiet = {"logging_level": logging.WARNING, "include_dashboard": False}
    if address:
        answers(address)
        ray.init(address=address, **quiet)
    else:
        ray.init(num_cpus=cpus, **quiet)
    try:
        yield ray
    finally:
        ray.shutdown()


def results(
    specs: Sequence[RunSpec], cpus: int | None, address: str | None, fn: RunFn
) -> Generator[tuple[int, RunResult], None, None]:
    with session(address, cpus) as ray:
        task = ray.remote(num_cpus=1, max_retries=RETRIES)(attempt)
        ahead = max(16, 4 * int(ray.cluster_resources().get("CPU", 1)))
        todo = iter(range(len(specs)))
        flying: dict[Any, int] = {}
        try:
            while True:
                for i in todo:
                    flying[task.remote(fn, specs[i])] = i
                    if len(flying) >= ahead:
                        break
                if not flying:
                    return
                ready, _ = ray.wait(list(flying), num_returns=1)
                for ref in ready:
                    i = flying.pop(ref)
                    yield i, _result(ray, ref, specs[i])
        finally:
            for ref in flying:  # stopped early: what is queued or running goes
                ray.cancel(ref, force=True)


def _result(ray: Any, ref: Any, spec: RunSpec) -> RunResult:
    try:
        result: RunResult = ray.get(ref)
        return result
    except (ray.exceptions.WorkerCrashedError, ray.exceptions.NodeDiedError) as e:
        return died(spec, type(e).__name__)
    except ray.exceptions.RayTaskError as e:  # past attempt(): SystemExit and the like
        return RunResult.failed(spec, error_text(e.cause or e))
    except ray.exceptions.RayError as e:
        return RunResult.failed(spec, error_text(e))
