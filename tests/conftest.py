"""Shared fixtures: runtimes that are always stopped, and the path of the shared maps."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest

import dsh

REPO = Path(__file__).resolve().parent.parent
SHARED_MAPS = REPO.parent / "shared" / "maps"


EXECUTORS = ("lanes", "threads")


@pytest.fixture(params=EXECUTORS)
def executor(request: pytest.FixtureRequest) -> str:
    """Each executor in turn: a test that takes a runtime runs under both."""
    return str(request.param)


@pytest.fixture
def vrt(executor: str) -> Iterator[dsh.Runtime]:
    """A virtual-clock runtime, stopped after the test (once per executor)."""
    with dsh.Runtime(clock="virtual", seed=1, executor=executor) as rt:  # type: ignore[arg-type]
        yield rt


@pytest.fixture
def wrt(executor: str) -> Iterator[dsh.Runtime]:
    """A wall-clock runtime, stopped after the test (once per executor)."""
    with dsh.Runtime(clock="wall", executor=executor) as rt:  # type: ignore[arg-type]
        yield rt


def need_shared_maps(path: Path = SHARED_MAPS) -> Path:
    """``path`` if it is there; else the test is skipped, or under ``CI=true`` fails: CI never
    passes without having read the shared maps."""
    if not path.is_dir():
        message = f"{path} is not present"
        if os.environ.get("CI") == "true":
            pytest.fail(f"{message}: CI must read the shared maps")
        pytest.skip(message)
    return path


@pytest.fixture
def shared_maps() -> Path:
    return need_shared_maps()
