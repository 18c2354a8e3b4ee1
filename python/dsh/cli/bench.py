"""``dsh bench NAME``: run a benchmark from ``dsh.benchmarks``."""

from __future__ import annotations

import argparse
import importlib
import pkgutil

import dsh.benchmarks


def _names() -> list[str]:
    return sorted(m.name for m in pkgutil.iter_modules(dsh.benchmarks.__path__) if m.name[0] != "_")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "bench",
        help="run a benchmark (figures beside a baseline from the same run)",
        description="Run a benchmark. NAME is one of: " + ", ".join(_names() + ["all"]),
    )
    p.add_argument("name", metavar="NAME", help="the benchmark, or 'all'")
    p.add_argument("args", nargs=argparse.REMAINDER, help="options for the benchmark")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    names = _names() if args.name == "all" else [args.name]
    unknown = [n for n in names if n not in _names()]
    if unknown:
        print(f"unknown benchmark {unknown[0]!r}; choose from: {', '.join(_names())}, all")
        return 2
    status = 0
    for name in names:
        module = importlib.import_module(f"dsh.benchmarks.{name}")
        status |= module.run(args.args if args.name != "all" else [])
    return status
