"""The ``dsh`` command line: one subcommand per module of this package.

Each module ``dsh.cli.<name>`` defines ``register(subparsers)``, which adds its subcommand and sets
``func`` on the parser to the function that runs it (taking the parsed arguments, returning the
exit code).
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from typing import NoReturn


class Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line, ``dsh demo: --seed: ...``, and exit
    code 2 (every subcommand's parser is one: ``add_subparsers`` makes them of its class)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    from dsh import __version__

    parser = Parser(prog="dsh", description="Dynamic Schema Hierarchies for robots.")
    parser.add_argument("--version", action="version", version=f"dsh {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
