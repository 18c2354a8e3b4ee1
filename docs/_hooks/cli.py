"""mkdocs hook: the command-line reference, generated from the ``dsh`` parsers themselves.

A page that holds the line ``<!-- dsh-cli -->`` gets, in its place, a section per command and
subcommand with the help that ``dsh ... --help`` prints, so the reference cannot drift from
the parsers. Only builds parsers: it starts no robot, server or network participant.
"""

from __future__ import annotations

import argparse
import os
from typing import Any

MARKER = "<!-- dsh-cli -->"


def _sections(parser: argparse.ArgumentParser, depth: int) -> list[str]:
    os.environ["COLUMNS"] = "100"  # argparse wraps to the terminal's width: make it fixed
    out = [
        f"{'#' * depth} `{parser.prog}`",
        "",
        "```text",
        parser.format_help().rstrip(),
        "```",
        "",
    ]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                if sub.prog.split()[-1] == name:  # not an alias
                    out += _sections(sub, min(depth + 1, 4))
    return out


def on_page_markdown(markdown: str, page: Any, **_: Any) -> str:
    if MARKER not in markdown:
        return markdown
    from dsh.cli import build_parser

    return markdown.replace(MARKER, "\n".join(_sections(build_parser(), 2)))
