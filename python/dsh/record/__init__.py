"""Recording runs to MCAP files and reading them back (``Runtime.record``, ``dsh replay``)."""

from __future__ import annotations

import argparse

from dsh.record.recorder import PROFILES, Recorder

__all__ = ["PROFILES", "Recorder", "add_record_arguments"]


def add_record_arguments(
    parser: argparse.ArgumentParser, help: str = "record the run (MCAP; dsh replay)"
) -> None:
    """``--record FILE`` and ``--record-profile {json,ros2}``, as every command that records
    takes them: pass ``args.record`` and ``profile=args.record_profile`` to
    ``Runtime.record``."""
    parser.add_argument("--record", metavar="FILE", help=help)
    parser.add_argument(
        "--record-profile",
        choices=PROFILES,
        default="json",
        help="the recording's encoding: json (Foxglove's JSON schemas, the default) or ros2 "
        "(CDR messages with ros2msg schemas, for ros2 bag, rosbags and Foxglove)",
    )
