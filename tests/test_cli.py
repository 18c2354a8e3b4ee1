"""The ``dsh`` command line: subcommands, help, and clear errors."""

from __future__ import annotations

import pytest

from dsh.cli import build_parser, main


def test_every_subcommand_is_registered() -> None:
    commands = build_parser()._subparsers._group_actions[0].choices  # type: ignore[union-attr]
    assert {"demo", "bench", "sim"} <= set(commands)


def test_no_command_prints_help(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    assert "COMMAND" in capsys.readouterr().out


def test_unknown_benchmark_is_a_clear_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "nope"]) == 2
    out = capsys.readouterr().out
    assert "unknown benchmark 'nope'" in out and "scheduler" in out
