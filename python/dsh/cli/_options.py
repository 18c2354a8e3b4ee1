"""Options more than one subcommand takes: how the simulated robot's odometry drifts, and
whether the hierarchy localizes itself (``dsh demo``, ``dsh sweep``, ``dsh tune``)."""

from __future__ import annotations

import argparse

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
