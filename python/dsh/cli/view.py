"""``dsh view``: run the demo or a Python program with the browser viewer attached.

A viewer reads the runtime's memory, so it attaches in the program's own process: ``dsh view
SCRIPT`` runs the script there and opens a viewer on the first runtime that starts running
(with the robot its schemas use, if any), pacing a virtual-clock run for a human. ``dsh view
demo`` is ``dsh demo`` (which opens the viewer by default).
"""

from __future__ import annotations

import argparse
import contextlib
import runpy
import sys
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Any

import dsh
from dsh.record import add_record_arguments
from dsh.robot import Robot, robot_of

if TYPE_CHECKING:
    from dsh.viewer import View


def add_view_options(p: argparse.ArgumentParser) -> None:
    """The viewer's options, shared by ``dsh view`` and ``dsh demo``."""
    p.add_argument("--view-port", type=int, default=8080, metavar="PORT", help="(default 8080)")
    p.add_argument("--bind", default="127.0.0.1", metavar="HOST", help="(default 127.0.0.1)")
    p.add_argument(
        "--speed",
        type=float,
        default=1.0,
        help="virtual clock: simulated seconds per real second in the viewer (default 1)",
    )


def open_view(
    runtime: dsh.Runtime, robot: Robot | None, args: argparse.Namespace, **kw: Any
) -> View:
    """A ``dsh.viewer.View`` from the options, its URL printed."""
    from dsh.viewer import View

    view = View(runtime, robot, port=args.view_port, host=args.bind, speed=args.speed, **kw)
    print(f"viewer: {view.url}", flush=True)
    return view


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "view",
        help="run the demo or a Python program with the browser viewer",
        description="Run TARGET with the viewer attached: 'demo' (the same options as dsh "
        "demo), or a Python script, whose first runtime to run gets the viewer.",
    )
    add_view_options(p)
    p.add_argument(
        "--exit", action="store_true", help="a script: close the viewer when the script ends"
    )
    add_record_arguments(
        p, help="record the first runtime to run into an MCAP file (see dsh replay)"
    )
    p.add_argument("target", metavar="TARGET", help="'demo' or a .py file")
    p.add_argument("args", nargs=argparse.REMAINDER, help="the target's own arguments")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    if args.target == "demo":
        from dsh.cli import main

        viewer = ["--view-port", str(args.view_port), "--bind", args.bind]
        record = (
            []
            if args.record is None
            else ["--record", args.record, "--record-profile", args.record_profile]
        )
        return main(["demo", *viewer, *record, "--speed", str(args.speed), *args.args])
    views: list[Any] = []

    def open_for(rt: dsh.Runtime) -> View:
        robot = robot_of(rt)
        if args.record:
            rt.record(args.record, robot, profile=args.record_profile)
        return open_view(rt, robot, args)

    try:
        argv = sys.argv
        with _attach_on_run(open_for, views):
            sys.argv = [args.target, *args.args]
            try:
                runpy.run_path(args.target, run_name="__main__")
            except SystemExit as e:
                if e.code not in (None, 0):
                    return e.code if isinstance(e.code, int) else 1
            except OSError as e:
                print(f"dsh view: {e}")
                return 2
            finally:
                sys.argv = argv
        if views and not args.exit:
            print("the program ended; the viewer stays up: Ctrl-C to quit", flush=True)
            views[0].wait_closed()
        return 0
    finally:
        for view in views:
            view.close()


@contextlib.contextmanager
def _attach_on_run(open_for: Callable[[dsh.Runtime], Any], views: list[Any]) -> Iterator[None]:
    """While inside, the first runtime of the process to run gets a viewer (appended to
    ``views``) that observes it, so each of its runs is paced by it."""

    def first(rt: dsh.Runtime) -> None:
        if not views:
            views.append(rt.observe(open_for(rt)))

    remove = dsh.runtime.on_run(first)
    try:
        yield
    finally:
        remove()
