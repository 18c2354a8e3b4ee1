"""``dsh replay FILE``: a recorded run (``--record``, ``Runtime.record``) in the viewer, with a
time slider, play and pause, and speed; ``--summary`` prints what the file holds; ``--diff B``
reports where two recordings first differ."""

from __future__ import annotations

import argparse

from dsh.cli.view import add_view_options


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "replay",
        help="replay a recorded run (MCAP) in the viewer, summarise it, or compare two",
        description="Open the viewer on a recording made with --record (or Runtime.record), "
        "with a time slider, play/pause and speed.",
    )
    p.add_argument("file", metavar="FILE", help="an MCAP file written by dsh")
    p.add_argument(
        "--summary",
        action="store_true",
        help="print the duration, channels, message counts and arbitrations per level",
    )
    p.add_argument(
        "--diff",
        metavar="OTHER",
        help="report the first message where OTHER differs from FILE (wall-time fields aside); "
        "exit 1 when they differ",
    )
    p.add_argument("--paused", action="store_true", help="start paused")
    add_view_options(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from dsh.record.recording import Recording, first_difference

    try:
        recording = Recording(args.file)
        other = None if args.diff is None else Recording(args.diff)
    except (OSError, ValueError) as e:
        print(f"dsh replay: {e}")
        return 2
    if other is not None:
        found = first_difference(recording, other)
        print("no difference" if found is None else f"first difference: {found}")
        return 0 if found is None else 1
    if args.summary:
        print(recording.summary())
        return 0
    from dsh.viewer.replay import Replay

    try:
        replay = Replay(
            recording,
            port=args.view_port,
            host=args.bind,
            speed=args.speed,
            paused=args.paused,
        )
    except (OSError, ValueError) as e:
        print(f"dsh replay: {e}")
        return 2
    with replay:
        print(f"viewer: {replay.url}  ({recording.duration:.1f} s recorded; Ctrl-C to quit)")
        replay.wait_closed()
    return 0
