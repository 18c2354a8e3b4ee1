"""The local backend: runs in this process (one job) or in a pool of spawned processes.

A few runs per worker are in flight (each worker has the next one waiting), so that when a
worker dies (a crash in native code, the OOM killer) the runs lost with the pool are only
those: each is tried again alone, with nothing else in flight, so the one that kills its
worker is told apart from its neighbours, and only it becomes a failed row if it dies again.
"""

from __future__ import annotations

import signal
from collections import deque
from collections.abc import Callable, Generator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from typing import Any

from dsh.experiments.runners.common import RunFn, attempt, died
from dsh.experiments.sweep import RunResult, RunSpec, error_text, interruptible

Results = Generator[tuple[int, RunResult], None, None]


def results(specs: Sequence[RunSpec], jobs: int, fn: RunFn) -> Results:
    if jobs <= 1:
        with interruptible():  # Ctrl-C ends the run in progress, not a schema's turn
            for i, spec in enumerate(specs):
                yield i, attempt(fn, spec)
        return
    yield from _pooled(specs, jobs, fn)


def _ignore_sigint() -> None:
    # Ctrl-C reaches the whole process group: the parent stops the sweep and ends the
    # workers, which must not stop on their own halfway through a result.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _pool(jobs: int) -> ProcessPoolExecutor:
    # Fresh interpreters: a runtime's threads do not survive a fork.
    return ProcessPoolExecutor(jobs, mp_context=get_context("spawn"), initializer=_ignore_sigint)


def _pooled(specs: Sequence[RunSpec], jobs: int, fn: RunFn) -> Results:
    todo = deque(range(len(specs)))
    suspects: deque[int] = deque()  # in flight when a worker died: tried again one by one
    flying: dict[Future[RunResult], int] = {}  # to the spec's index; -1 - index for a retry
    pool = _pool(jobs)
    finished = False
    try:
        while todo or suspects or flying:
            try:
                _fill(pool, flying, todo, suspects, jobs, lambda i: (attempt, fn, specs[i]))
            except BrokenProcessPool:
                if not flying:  # a worker died idle (the OOM killer): nothing of ours lost
                    pool = _replace(pool, jobs)
                    continue
            done, _ = wait(flying, return_when=FIRST_COMPLETED)
            if any(isinstance(f.exception(), BrokenProcessPool) for f in done):
                wait(flying)  # the others in flight end with it, at once
                done = set(flying)
                pool = _replace(pool, jobs)
            for f in done:
                tag = flying.pop(f)
                i = tag if tag >= 0 else -1 - tag
                error = f.exception()
                if isinstance(error, BrokenProcessPool):
                    if tag >= 0:
                        suspects.append(i)
                    else:
                        yield i, died(specs[i], "its process ended")
                elif error is not None:  # past attempt(): SystemExit and the like
                    yield i, RunResult.failed(specs[i], error_text(error))
                else:
                    yield i, f.result()
        finished = True
    finally:
        if finished:
            pool.shutdown(wait=True)
        else:  # stopped early (Ctrl-C, the caller stopped reading): nothing is waited for
            _kill(pool)


def _fill(
    pool: ProcessPoolExecutor,
    flying: dict[Future[RunResult], int],
    todo: deque[int],
    suspects: deque[int],
    jobs: int,
    call: Callable[[int], tuple[Any, ...]],
) -> None:
    """Submit up to two runs per worker, or one retry alone; a run leaves its queue once
    submitted (a pool found broken raises BrokenProcessPool here)."""
    if suspects:
        if not flying:
            flying[pool.submit(*call(suspects[0]))] = -1 - suspects[0]
            suspects.popleft()
        return
    while todo and len(flying) < 2 * jobs:
        flying[pool.submit(*call(todo[0]))] = todo[0]
        todo.popleft()


def _replace(pool: ProcessPoolExecutor, jobs: int) -> ProcessPoolExecutor:
    _kill(pool)
    return _pool(jobs)


def _kill(pool: ProcessPoolExecutor) -> None:
    """Shut a pool down without waiting for what runs in it. Its processes are ended here:
    Python 3.11's pool, once broken, ends only the workers it knew of when it broke, and a
    worker spawned for a submit racing with that would keep the interpreter from exiting."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in processes:
        p.terminate()
    for p in processes:
        p.join(1.0)
        if p.is_alive():
            p.kill()
