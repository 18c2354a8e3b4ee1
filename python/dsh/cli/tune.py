"""``dsh tune``: search schema parameters for the best success rate (then time to goal) with
Ray Tune, every trial over the same seeded scenarios as ``dsh sweep`` would run.

``--param NAME=v1,v2,...`` tries each value (a grid), ``--param NAME=LOW:HIGH`` draws from a
range (``--samples`` draws); a bare NAME is gotopoint's. Prints each trial as it completes,
the table of trials best first, and a last line ``best: SETTING (R/N reached, T s)``.
Needs Ray: pip install 'dsh-robotics[cluster]'.
"""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING

from dsh.cli.sweep import add_scenario_options, bad_scenario, maps_of
from dsh.errors import InvalidArgumentError
from dsh.experiments import runners, study

if TYPE_CHECKING:
    from dsh.experiments import tuning


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "tune",
        help="search schema parameters for the best success rate with Ray Tune",
        description=__doc__.replace("``", "").split(": ", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_scenario_options(p)
    p.add_argument(
        "--param",
        action="append",
        required=True,
        metavar="NAME=V1,V2|LOW:HIGH",
        help="a schema parameter to search: values to try, or a range to draw from; repeat",
    )
    p.add_argument(
        "--samples",
        type=int,
        help="draws of the ranges (each crossed with the grid); 1 without ranges, else 8",
    )
    p.add_argument("--jobs", type=int, help="CPUs of the local Ray (all cores)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from dsh.experiments import tuning

    bad = bad_scenario(args)
    if bad or (args.samples is not None and args.samples < 1):
        print(f"dsh tune: {bad or '--samples must be >= 1'}")
        return 2
    try:
        dims = [tuning.parse(t) for t in args.param]
        keys = [d.key for d in dims]
        if len(set(keys)) != len(keys):
            raise InvalidArgumentError(f"a parameter is given twice: {', '.join(keys)}")
        study.check(keys)
        runners.require("ray", args.address)
    except (ValueError, runners.BackendUnavailable) as e:
        print(f"dsh tune: {e}")
        return 2
    samples = args.samples or (8 if any(d.is_range for d in dims) else 1)
    scenarios = study.specs(
        maps_of(args, "tune"),
        args.runs,
        args.seed,
        boxes=args.boxes,
        limit=args.limit,
        timeout=args.timeout,
        odometry=args.odometry,
        localize=args.localize,
        sonar=args.sonar,
    )
    grid = math.prod(len(d.values) for d in dims if not d.is_range)
    print(
        f"tune: {grid * samples} trials of {' x '.join(keys)}, "
        f"{len(scenarios)} runs each (seed {args.seed}), on Ray"
    )
    done = 0

    def seen(t: tuning.Trial) -> None:
        nonlocal done
        done += 1
        print(f"trial {done}/{grid * samples}: {_line(t)}", flush=True)

    trials = tuning.search(
        scenarios, dims, samples=samples, address=args.address, cpus=args.jobs, on_trial=seen
    )
    _table(trials, keys)
    ok = [t for t in trials if not t.error]
    unread = [k for k in keys if ok and all(k in t.unread for t in ok)]
    if unread:
        print(study.unread_note(unread))
    if not ok:
        print("best: none (every trial failed)")
        return 1
    print(f"best: {_line(ok[0])}")
    return 0


def _line(t: tuning.Trial) -> str:
    if t.error:
        return f"{study.label(t.params)}: failed: {t.error}"
    time = f"{t.median_time:.1f} s" if math.isfinite(t.median_time) else "-"
    return f"{study.label(t.params)} ({t.reached}/{t.runs} reached, {time})"


def _table(trials: list[tuning.Trial], keys: list[str]) -> None:
    widths = [max(len(k), 8) for k in keys]
    head = " ".join(f"{k:>{w}s}" for k, w in zip(keys, widths, strict=True))
    print(f"\n{'#':>3s} {head} {'reached':>9s} {'time (s)':>9s} {'contacts':>8s} {'score':>7s}")
    for n, t in enumerate(trials, 1):
        held = dict(t.params)
        values = " ".join(
            f"{_fmt(held.get(k, '')):>{w}s}" for k, w in zip(keys, widths, strict=True)
        )
        if t.error:
            print(f"{n:3d} {values} failed: {t.error[:60]}")
            continue
        time = f"{t.median_time:9.1f}" if math.isfinite(t.median_time) else f"{'-':>9s}"
        print(f"{n:3d} {values} {t.reached:4d}/{t.runs:<4d} {time} {t.contacts:8d} {t.score:7.4f}")


def _fmt(v: object) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)
