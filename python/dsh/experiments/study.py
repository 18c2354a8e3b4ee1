"""Parameter studies: a grid of schema parameters crossed with a sweep's scenarios.

A parameter is named ``schema.name`` (``followwall.distance``, ``advance.speed``,
``gotopoint.follow_distance``); a bare ``name`` is gotopoint's (``follow_distance``,
``speed``), the behaviour a study is usually about. Any schema of the navigate pool can be
named, its period too (``followwall.period``). A run holds its parameters with
``Runtime.fix_params``: every wake of that schema carries the value over what its parent
gives, so the behaviours need no change to be studied, and a parameter its parent never
sets (followwall's ``distance``) is reached as well as one it does (advance's ``speed``).

Every setting of the grid gets the same scenarios (the draws depend on the seed, the map and
the run's index only), so settings are compared on the same starts, goals and boxes.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
import re
import statistics
from collections.abc import Iterable, Sequence

from dsh.errors import InvalidArgumentError, UnknownParameterError, did_you_mean
from dsh.experiments.sweep import Params, RunResult, RunSpec, Value

#: Whose parameter a bare name is.
DEFAULT_SCHEMA = "gotopoint"

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclasses.dataclass(frozen=True)
class Param:
    """A parameter of the study and the values it takes."""

    key: str
    """``schema.name``."""
    values: tuple[Value, ...]

    @property
    def schema(self) -> str:
        return self.key.split(".", 1)[0]

    @property
    def name(self) -> str:
        return self.key.split(".", 1)[1]


def parse_value(text: str) -> Value:
    """``3`` an int, ``0.5`` a float, ``true``/``false`` a bool, anything else a string."""
    t = text.strip()
    if t.lower() in ("true", "false"):
        return t.lower() == "true"
    for kind in (int, float):
        try:
            return kind(t)
        except ValueError:
            pass
    return t


def qualify(name: str) -> str:
    """``schema.name`` for a parameter's name as given (a bare name is gotopoint's)."""
    parts = name.strip().split(".")
    if len(parts) == 1:
        parts = [DEFAULT_SCHEMA, *parts]
    if len(parts) != 2 or not all(_NAME.match(p) for p in parts):
        raise InvalidArgumentError(f"a parameter is NAME or SCHEMA.NAME, not {name!r}")
    return ".".join(parts)


def split(text: str) -> tuple[str, str]:
    """``NAME=VALUES`` as ``(schema.name, VALUES)``."""
    name, eq, values = text.partition("=")
    if not eq or not values.strip():
        raise InvalidArgumentError(f"give a parameter as NAME=v1,v2,..., not {text!r}")
    return qualify(name), values


def parse(text: str) -> Param:
    """``NAME=v1,v2,...`` (``followwall.distance=0.4,0.6``) as a Param."""
    key, values = split(text)
    parsed = tuple(parse_value(v) for v in values.split(",") if v.strip())
    if len(set(map(repr, parsed))) != len(parsed):
        raise InvalidArgumentError(f"{key}: a value is given twice in {values!r}")
    return Param(key, parsed)


def grid(params: Sequence[Param]) -> list[Params]:
    """Every combination of the values, the first parameter varying slowest; ``[()]`` for no
    parameters (one setting: the behaviours' own)."""
    keys = [p.key for p in params]
    if len(set(keys)) != len(keys):
        raise InvalidArgumentError(f"a parameter is given twice: {', '.join(keys)}")
    combos = itertools.product(*(p.values for p in params))
    return [tuple(zip(keys, combo, strict=True)) for combo in combos]


@functools.cache
def pool() -> dict[str, tuple[str, ...] | None]:
    """The schemas of a sweep's pool (navigate's hierarchy), built once on the built-in office
    to read them: each name with the parameters its class declares (None: undeclared)."""
    from dsh import sim
    from dsh.behaviors import GridPlanner, navigate_schemas
    from dsh.robot import SimRobot

    world = sim.World(None, seed=0)
    robot = SimRobot(world.add_robot("p2dx", (1.0, 1.0, 0.0)))
    schemas = navigate_schemas(robot, GridPlanner.from_world(world))
    out: dict[str, tuple[str, ...] | None] = {}
    for schema in schemas:
        declared = type(schema).parameters
        out[schema.name] = None if declared is None else tuple(declared)
    return out


def check(keys: Iterable[str]) -> None:
    """A ``dsh.DshError`` (a ValueError) unless each ``schema.name`` names a schema of the
    sweep's pool and a parameter it declares (any, for a schema that declares none)."""
    schemas = pool()
    for key in keys:
        schema, _, name = key.partition(".")
        if schema not in schemas:
            raise InvalidArgumentError(
                f"{key}: no schema {schema!r} in the pool{did_you_mean(schema, schemas)}"
                f" ({', '.join(schemas)})"
            )
        declared = schemas[schema]
        if declared is not None and name not in declared:
            raise UnknownParameterError(
                f"{key}: schema {schema!r} has no parameter {name!r}"
                f"{did_you_mean(name, declared)}; its parameters: {', '.join(sorted(declared))}"
            )


def specs(
    maps: Sequence[str | None],
    runs: int,
    seed: int,
    *,
    boxes: int = 0,
    limit: float = 600.0,
    settings: Sequence[Params] = ((),),
    timeout: float | None = None,
    odometry: str = "each_update",
    localize: str | None = None,
    sonar: bool = True,
) -> list[RunSpec]:
    """The runs of a study: each map, each setting, ``runs`` scenarios each."""
    return [
        RunSpec(m, i, seed, boxes, limit, setting, timeout, odometry, localize, sonar)
        for m in maps
        for setting in settings
        for i in range(runs)
    ]


def label(setting: Params) -> str:
    """``followwall.distance=0.4 gotopoint.speed=0.3``, or ``defaults`` for none."""
    return " ".join(f"{k}={v}" for k, v in setting) or "defaults"


@dataclasses.dataclass(frozen=True)
class Group:
    """The runs of one map under one setting, summed up."""

    map: str
    params: Params
    runs: int
    reached: int
    contacts: int
    replans: int
    times: tuple[float, ...]
    """Simulated time to goal of each run that reached it (s)."""

    @property
    def success_rate(self) -> float:
        return self.reached / self.runs if self.runs else math.nan

    @property
    def median_time(self) -> float:
        """Median time to goal of the runs that reached it (NaN when none did)."""
        return statistics.median(self.times) if self.times else math.nan


def groups(results: Iterable[RunResult]) -> list[Group]:
    """Results grouped by map and setting, in the order each group first appears."""
    by: dict[tuple[str, Params], list[RunResult]] = {}
    for r in results:
        by.setdefault((r.map, r.params), []).append(r)
    return [
        Group(
            m,
            setting,
            len(rs),
            sum(r.ok for r in rs),
            sum(r.contacts for r in rs),
            sum(r.replans for r in rs),
            tuple(r.sim_time for r in rs if r.ok),
        )
        for (m, setting), rs in by.items()
    ]


def unread(results: Iterable[RunResult]) -> list[str]:
    """The held parameters that no run looked up: not parameters of their schema, most
    likely (or of a part of it that never ran, such as backoff's before a touch)."""
    ran = [r for r in results if r.params and not r.result.startswith("error")]
    keys = dict.fromkeys(k for r in ran for k, _ in r.params)
    return [k for k in keys if all(k in r.unread for r in ran)]


def unread_note(keys: Iterable[str]) -> str:
    """The line that says so, for the command line."""
    return (
        f"note: no run looked up {', '.join(keys)}: not a parameter of that schema, or of a "
        "part of it that never ran (see the schema's docstring for its parameters)"
    )


def score(success_rate: float, median_time: float, limit: float, runs: int) -> float:
    """Success rate first, then time to goal, as one number to maximise: the time term is
    worth less than one run's success (``runs`` runs of at most ``limit`` simulated seconds)."""
    t = median_time if math.isfinite(median_time) else limit
    return success_rate - min(t, limit) / limit / (runs + 1)
