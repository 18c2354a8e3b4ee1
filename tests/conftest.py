"""Shared fixtures: runtimes that are always stopped, and the path of the shared maps."""

from __future__ import annotations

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


@pytest.fixture
def shared_maps() -> Path:
    if not SHARED_MAPS.is_dir():
        pytest.skip("../shared/maps is not present")
    return SHARED_MAPS
