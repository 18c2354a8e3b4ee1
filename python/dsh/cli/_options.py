"""Options more than one subcommand takes: how the simulated robot's odometry drifts, and
whether the hierarchy localizes itself (``dsh demo``, ``dsh sweep``, ``dsh tune``)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path

from dsh import sim

#: The odometry modes and presets a subcommand takes by name ("fixed" needs factors: code only).
ODOMETRY_CHOICES = ("each_update", "random_init", "none", *sim.ODOMETRY_PRESETS)


def add_robot_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--odometry",
        default="each_update",
        metavar="MODE",
        help="the simulator's odometry error: each_update (MobileSim, default), random_init, "
        "none, or the preset worn_pioneer (2%% translation, 5%% rotation: systematic drift)",
    )
    p.add_argument(
        "--localize",
        choices=("laser", "sonar"),
        help="steer by Monte Carlo localization with the laser or the sonar alone",
    )
    p.add_argument(
        "--no-sonar",
        dest="sonar",
        action="store_false",
        help="a robot with its laser and no sonar ring: the behaviours sense by the laser",
    )


def bad_drift(args: argparse.Namespace) -> str | None:
    """What is wrong with ``--odometry``, if anything."""
    if args.odometry not in ODOMETRY_CHOICES:
        return f"--odometry must be one of {', '.join(ODOMETRY_CHOICES)}"
    return None


def whole(minimum: int) -> Callable[[str], int]:
    """An argparse ``type``: a whole number of at least ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, not {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum}, not {value}")
        return value

    parse.__name__ = "whole number"
    return parse


def seconds(text: str) -> float:
    """An argparse ``type``: a positive, finite number of seconds."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, not {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, not {text}")
    return value


def map_file(text: str) -> str:
    """An argparse ``type``: an ARIA map file that exists."""
    if not Path(text).is_file():
        raise argparse.ArgumentTypeError(f"no map file {text!r}")
    return text


#: A seed: what the simulator's and the runtime's generators take (64 bits, unsigned).
seed = whole(0)
