"""Parameter searches with Ray Tune: the settings of schema parameters that navigate best.

A trial is one setting of the parameters (``dsh.experiments.study``'s ``schema.name`` keys)
over the same scenarios for every trial (maps, seeded starts and goals, boxes), done one run
after another in the trial's Ray worker; trials run side by side, one per CPU. A trial
reports its success rate, the median time to goal of the runs that reached it, contacts, and
``score``: the success rate first, then the time (``dsh.experiments.study.score``), which
Tune maximises.

A dimension is a list of values (``followwall.distance=0.4,0.6,0.8``: a grid, every value
tried) or a range (``gotopoint.speed=0.2:0.6``: drawn uniformly, ``--samples`` times; a range
of ints draws ints). Ray Tune is in the ``cluster`` extra: ``pip install 'dsh-robotics[cluster]'``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import shutil
import signal
import statistics
import tempfile
import threading
from collections.abc import Callable, Sequence
from typing import Any

from dsh.errors import InvalidArgumentError
from dsh.experiments import study
from dsh.experiments.runners import attempt
from dsh.experiments.runners.ray_tasks import session
from dsh.experiments.sweep import Params, RunSpec, Value, run


@dataclasses.dataclass(frozen=True)
class Dimension:
    """A parameter to search: a list of values to try each of, or a range to draw from."""

    key: str
    values: tuple[Value, ...] = ()
    low: float = math.nan
    high: float = math.nan
    integer: bool = False

    @property
    def is_range(self) -> bool:
        return not self.values


def parse(text: str) -> Dimension:
    """``NAME=v1,v2,...`` (a grid) or ``NAME=LOW:HIGH`` (a range)."""
    key, spec = study.split(text)
    if ":" not in spec:
        return Dimension(key, study.parse(text).values)
    lo, _, hi = spec.partition(":")
    low, high = study.parse_value(lo), study.parse_value(hi)
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in (low, high)):
        raise InvalidArgumentError(f"{key}: a range is LOW:HIGH with numbers, not {spec!r}")
    assert isinstance(low, int | float) and isinstance(high, int | float)
    if not low < high:
        raise InvalidArgumentError(f"{key}: a range needs LOW < HIGH, not {spec!r}")
    integer = isinstance(low, int) and isinstance(high, int)
    return Dimension(key, (), float(low), float(high), integer)


def space(dims: Sequence[Dimension]) -> dict[str, Any]:
    """Ray Tune's search space of the dimensions."""
    from ray import tune

    out: dict[str, Any] = {}
    for d in dims:
        if not d.is_range:
            out[d.key] = tune.grid_search(list(d.values))
        elif d.integer:
            out[d.key] = tune.randint(int(d.low), int(d.high) + 1)  # HIGH included
        else:
            out[d.key] = tune.uniform(d.low, d.high)
    return out


@dataclasses.dataclass(frozen=True)
class Trial:
    """One setting and how navigate did with it over the scenarios."""

    params: Params
    runs: int
    reached: int
    contacts: int
    median_time: float
    """Of the runs that reached their goal (NaN when none did)."""
    score: float
    error: str = ""
    """Why the trial failed, if it did (its runs' failures are in ``reached``)."""
    unread: tuple[str, ...] = ()
    """Parameters that no run of the trial looked up (``dsh.experiments.study.unread``)."""

    @property
    def success_rate(self) -> float:
        return self.reached / self.runs if self.runs else math.nan

    def key(self) -> tuple[float, float]:
        """Sorts best first: success rate, then time to goal."""
        t = self.median_time if math.isfinite(self.median_time) else math.inf
        return (-self.success_rate if self.runs else math.inf, t)


def measure(setting: Params, scenarios: Sequence[RunSpec]) -> dict[str, float | str]:
    """The metrics of one setting over the scenarios (what a trial reports)."""
    results = [attempt(run, dataclasses.replace(s, params=setting)) for s in scenarios]
    times = [r.sim_time for r in results if r.ok]
    reached = len(times)
    median = statistics.median(times) if times else math.nan
    limit = max(s.limit for s in scenarios)
    return {
        "unread": " ".join(study.unread(results)),
        "runs": len(results),
        "reached": reached,
        "contacts": sum(r.contacts for r in results),
        "success_rate": reached / len(results),
        "median_time": median,
        "score": study.score(reached / len(results), median, limit, len(results)),
    }


def _trainable(config: dict[str, Any], keys: Sequence[str], scenarios: Sequence[RunSpec]) -> None:
    from ray import tune

    # Values as Python scalars in the dimensions' order: Tune hands numpy ones back.
    setting = tuple((k, _plain(config[k])) for k in keys)
    tune.report(measure(setting, scenarios))


def _plain(v: Any) -> Value:
    out: Value = v.item() if hasattr(v, "item") else v
    return out


def search(
    scenarios: Sequence[RunSpec],
    dims: Sequence[Dimension],
    *,
    samples: int = 1,
    address: str | None = None,
    cpus: int | None = None,
    on_trial: Callable[[Trial], None] | None = None,
) -> list[Trial]:
    """Search the dimensions with Ray Tune (a grid times ``samples`` draws of the ranges);
    the trials best first. ``on_trial`` sees each trial as it completes."""
    keys = [d.key for d in dims]
    # Tune's own console output (a banner, TensorBoard hints) goes: the CLI prints trials.
    os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "0")
    storage = tempfile.mkdtemp(prefix="dsh-tune-")  # Tune's records; the trials are returned
    try:
        with session(address, cpus):
            from ray import tune

            class Progress(tune.Callback):
                def on_trial_complete(
                    self, iteration: int, trials: Any, trial: Any, **_: Any
                ) -> None:
                    if on_trial is not None:
                        on_trial(_trial(keys, trial.config, trial.last_result, ""))

            tuner = tune.Tuner(
                tune.with_parameters(_trainable, keys=keys, scenarios=list(scenarios)),
                param_space=space(dims),
                tune_config=tune.TuneConfig(
                    metric="score", mode="max", num_samples=samples, reuse_actors=True
                ),
                run_config=tune.RunConfig(
                    name="dsh-tune", storage_path=storage, verbose=0, callbacks=[Progress()]
                ),
            )
            # Tune catches Ctrl-C to end the experiment gracefully, and leaves its handler
            # installed after fit(): put back the one this process had.
            sigint = signal.getsignal(signal.SIGINT)
            try:
                grid = tuner.fit()
            finally:
                if sigint is not None and threading.current_thread() is threading.main_thread():
                    signal.signal(signal.SIGINT, sigint)
            trials = []
            for i in range(len(grid)):
                r = grid[i]
                trials.append(_trial(keys, r.config or {}, r.metrics or {}, str(r.error or "")))
    finally:
        shutil.rmtree(storage, ignore_errors=True)
    return sorted(trials, key=Trial.key)


def _trial(keys: Sequence[str], config: dict, metrics: dict, error: str) -> Trial:
    setting = tuple((k, _plain(config[k])) for k in keys if k in config)
    if error or "runs" not in metrics:
        why = " ".join((error or "no result").split())[:200]
        return Trial(setting, 0, 0, 0, math.nan, -math.inf, why)
    return Trial(
        setting,
        int(metrics["runs"]),
        int(metrics["reached"]),
        int(metrics["contacts"]),
        float(metrics["median_time"]),
        float(metrics["score"]),
        unread=tuple(str(metrics.get("unread", "")).split()),
    )
