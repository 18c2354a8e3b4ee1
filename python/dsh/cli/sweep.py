"""``dsh sweep``: many seeded navigation runs, headless under the virtual clock, over maps,
random start/goal pairs and boxes the planner does not know; judged by the TRUE pose.

Prints success rate, contacts, time to goal and replans per map (and per setting of the
parameters of a study, ``--param``), and a last line ``sweep: R/N reached, C contacts``;
exits 0 only when every run reached its goal with no contact. Runs are done in local
processes (``--jobs``) or as Ray tasks (``--backend ray``), with the same results.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import IO

from dsh.cli._options import add_robot_options, bad_drift, map_file, seconds, seed, whole
from dsh.experiments import runners, study
from dsh.experiments.sweep import RunResult, RunSpec, map_label

CSV_FIELDS = (
    "map",
    "start_x",
    "start_y",
    "goal_x",
    "goal_y",
    "result",
    "error_m",
    "contacts",
    "sim_time_s",
    "replans",
    "arbitrations",
    "boxes",
    "box_positions",
)
#: Columns that are measurements of the machine, not of the run (they differ run to run).
WALL_FIELDS = ("wall_s",)


def add_scenario_options(p: argparse.ArgumentParser) -> None:
    """The options that say which runs to do (shared with ``dsh tune``)."""
    p.add_argument(
        "--map",
        action="append",
        metavar="FILE",
        type=map_file,
        help="an ARIA .map file; repeat for several (default: the built-in office)",
    )
    p.add_argument("--runs", type=whole(1), default=10, help="start/goal pairs per map (10)")
    p.add_argument(
        "--boxes", type=whole(0), default=0, help="boxes of 0.5 m dropped on each planned route (0)"
    )
    p.add_argument("--seed", type=seed, default=0, help="seed of the draws and the worlds (0)")
    p.add_argument("--limit", type=seconds, default=600.0, help="simulated seconds per run (600)")
    p.add_argument(
        "--timeout",
        type=seconds,
        metavar="S",
        help="wall-clock seconds a run may take before it is a failed row (no limit)",
    )
    p.add_argument(
        "--address",
        metavar="ADDR",
        help="with Ray: join the cluster at ADDR (default: start a local Ray for the sweep)",
    )
    add_robot_options(p)


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "sweep",
        help="many seeded navigation runs, judged by the true pose",
        description=__doc__.replace("``", "").split(": ", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_scenario_options(p)
    p.add_argument(
        "--backend",
        choices=runners.BACKENDS,
        default="local",
        help="local processes, or a Ray task per run (pip install 'dsh-robotics[cluster]')",
    )
    p.add_argument(
        "--jobs",
        type=whole(1),
        help="local processes (1); with Ray, the CPUs of the local Ray (all cores)",
    )
    p.add_argument(
        "--param",
        action="append",
        metavar="NAME=V1,V2,...",
        help="a schema parameter to cross with the scenarios (followwall.distance=0.4,0.6; "
        "a bare NAME is gotopoint's); repeat for a grid",
    )
    p.add_argument("--csv", metavar="FILE", help="write one row per run to FILE")
    p.add_argument(
        "--plot",
        metavar="FILE.png",
        help="draw success rate and time to goal per map and parameter value (matplotlib)",
    )
    p.set_defaults(func=_run)


def maps_of(args: argparse.Namespace, command: str) -> list[str | None]:
    maps: list[str | None] = list(args.map) if args.map else [None]
    for m in maps:
        if m is not None and not Path(m).is_file():
            print(f"dsh {command}: no map file {m!r}", file=sys.stderr)
            raise SystemExit(2)
    return maps


def bad_scenario(args: argparse.Namespace) -> str | None:
    """What is wrong with the scenario options, if anything."""
    if args.runs < 1 or args.boxes < 0 or not args.limit > 0:
        return "--runs must be >= 1, --boxes >= 0, --limit > 0"
    if args.timeout is not None and not args.timeout > 0:
        return "--timeout must be > 0"
    return bad_drift(args)


def _progress(done: int, total: int, reached: int, started: float) -> None:
    width = 30
    filled = width * done // max(1, total)
    rate = done / max(1e-9, time.monotonic() - started)
    left = (total - done) / rate if rate > 0 else math.inf
    eta = f"{left:4.0f} s left" if math.isfinite(left) else ""
    bar = "#" * filled + "." * (width - filled)
    line = f"[{bar}] {done}/{total} runs, {reached} reached {eta}"
    if sys.stderr.isatty():
        print(f"\r{line}", end="\n" if done == total else "", file=sys.stderr, flush=True)
    elif done == total or done * 10 // total != (done - 1) * 10 // total:
        print(line, file=sys.stderr)  # a log file gets a line every tenth, not a redraw


def _row(r: RunResult, keys: Sequence[str]) -> list[object]:
    boxes = " ".join(f"{x:.2f},{y:.2f}" for x, y in r.boxes)
    held = dict(r.params)
    return [
        r.map,
        *r.start,
        *r.goal,
        r.result,
        f"{r.error:.3f}",
        r.contacts,
        f"{r.sim_time:.1f}",
        r.replans,
        r.arbitrations,
        len(r.boxes),
        boxes,
        *(held.get(k, "") for k in keys),
        f"{r.wall:.3f}",
    ]


class _Rows:
    """The CSV, a row per run in the order of the specs whatever order runs finish in (so
    two runners write the same file); each row is written once those before it are."""

    def __init__(self, out: IO[str] | None, keys: Sequence[str]) -> None:
        self.out, self.keys = out, keys
        self.writer = csv.writer(out) if out else None
        self.next = 0
        self.held: dict[int, RunResult] = {}
        if self.writer:
            self.writer.writerow((*CSV_FIELDS, *keys, *WALL_FIELDS))

    def add(self, index: int, result: RunResult) -> None:
        self.held[index] = result
        while self.next in self.held:
            self._write(self.held.pop(self.next))
            self.next += 1

    def rest(self) -> None:
        """A sweep cut short: the rows that finished past a gap, in order."""
        for index in sorted(self.held):
            self._write(self.held.pop(index))

    def _write(self, r: RunResult) -> None:
        if self.writer and self.out:
            self.writer.writerow(_row(r, self.keys))
            self.out.flush()  # a long sweep cut short keeps its rows


def _summary(results: list[RunResult], keys: Sequence[str]) -> None:
    widths = [max(len(k), 6) for k in keys]
    head = " ".join(f"{k:>{w}s}" for k, w in zip(keys, widths, strict=True))
    print(
        f"{'map':28s} {head}{' ' if keys else ''}"
        f"{'reached':>9s} {'contacts':>8s} {'time (s)':>9s} {'replans':>8s}"
    )
    for g in study.groups(results):
        held = dict(g.params)
        values = " ".join(f"{held.get(k, '')!s:>{w}s}" for k, w in zip(keys, widths, strict=True))
        median = f"{g.median_time:9.1f}" if g.times else f"{'-':>9s}"
        print(
            f"{g.map:28s} {values}{' ' if keys else ''}{g.reached:4d}/{g.runs:<4d} "
            f"{g.contacts:8d} {median} {g.replans:8d}"
        )
    failures = [r for r in results if not r.ok]
    for r in failures[:20]:
        setting = f" [{study.label(r.params)}]" if r.params else ""
        print(f"  {r.map}{setting}: {r.start} -> {r.goal}: {r.result}, {r.error:.2f} m off")
    if len(failures) > 20:
        print(f"  ... and {len(failures) - 20} more")


def _plan(args: argparse.Namespace) -> tuple[list[RunSpec], list[str]]:
    params = [study.parse(t) for t in args.param or []]
    settings = study.grid(params)
    keys = [p.key for p in params]
    if keys:
        study.check(keys)
    specs = study.specs(
        maps_of(args, "sweep"),
        args.runs,
        args.seed,
        boxes=args.boxes,
        limit=args.limit,
        settings=settings,
        timeout=args.timeout,
        odometry=args.odometry,
        localize=args.localize,
        sonar=args.sonar,
    )
    return specs, keys


def _run(args: argparse.Namespace) -> int:
    bad = bad_scenario(args)
    if bad or (args.jobs is not None and args.jobs < 1):
        print(f"dsh sweep: {bad or '--jobs must be >= 1'}")
        return 2
    from dsh.experiments import plot

    try:
        specs, keys = _plan(args)
        runners.require(args.backend, args.address)
        if args.plot:
            plot.load()
    except (ValueError, runners.BackendUnavailable, plot.PlotUnavailable) as e:
        print(f"dsh {args.command}: {e}")
        return 2
    labels = ", ".join(dict.fromkeys(map_label(s.map) for s in specs))
    jobs = args.jobs or 1
    where = (
        f"Ray at {args.address}"
        if args.backend == "ray" and args.address
        else "a local Ray"
        if args.backend == "ray"
        else f"{jobs} local process{'es' if jobs > 1 else ''}"
    )
    print(
        f"sweep: {len(specs)} runs over {labels}, {args.boxes} boxes per route, "
        f"seed {args.seed}, on {where}"
    )
    if keys:
        print(f"study: {_grid_text(args)}, {args.runs} scenarios per map each")
    results, interrupted = _sweep(specs, keys, args)
    _summary(results, keys)
    unread = study.unread(results)
    if unread:
        print(study.unread_note(unread))
    if args.plot:
        try:
            w, h = plot.draw(results, args.plot, keys, title=f"dsh sweep, seed {args.seed}")
            print(f"plot: wrote {args.plot} ({w}x{h} px)")
        except Exception as e:  # the sweep's results stand without their picture
            print(f"plot: could not draw {args.plot}: {type(e).__name__}: {e}")
    reached = sum(r.ok for r in results)
    contacts = sum(r.contacts for r in results)
    print(f"sweep: {reached}/{len(results)} reached, {contacts} contacts")
    if interrupted:
        return 130
    return 0 if reached == len(results) and contacts == 0 else 1


def _grid_text(args: argparse.Namespace) -> str:
    params = [study.parse(t) for t in args.param]
    sizes = " x ".join(f"{len(p.values)} {p.key}" for p in params)
    return f"{len(study.grid(params))} settings ({sizes})"


def _sweep(
    specs: list[RunSpec], keys: list[str], args: argparse.Namespace
) -> tuple[list[RunResult], bool]:
    """Every run, as the backend finishes them; Ctrl-C keeps the rows finished so far."""
    done: dict[int, RunResult] = {}
    started = time.monotonic()
    out = open(args.csv, "w", newline="") if args.csv else None  # noqa: SIM115
    rows = _Rows(out, keys)
    stream = runners.results(specs, backend=args.backend, jobs=args.jobs, address=args.address)
    interrupted = False
    try:
        for index, r in stream:
            done[index] = r
            rows.add(index, r)
            _progress(len(done), len(specs), sum(x.ok for x in done.values()), started)
    except KeyboardInterrupt:
        interrupted = True
        if sys.stderr.isatty():
            print(file=sys.stderr)  # off the progress bar's line
    finally:
        stream.close()  # stops what is in flight (and a Ray started for the sweep)
        rows.rest()
        if out:
            out.close()
    if interrupted:
        print(
            f"sweep: interrupted; {len(done)} of {len(specs)} runs finished, their rows kept",
            file=sys.stderr,
        )
    return [done[i] for i in sorted(done)], interrupted
