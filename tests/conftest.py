"""Shared fixtures: runtimes that are always stopped, and the path of the shared maps."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

import dsh

REPO = Path(__file__).resolve().parent.parent
SHARED_MAPS = REPO.parent / "shared" / "maps"


@pytest.fixture
def vrt() -> Iterator[dsh.Runtime]:
    """A virtual-clock runtime, stopped after the test."""
    with dsh.Runtime(clock="virtual", seed=1) as rt:
        yield rt


@pytest.fixture
def wrt() -> Iterator[dsh.Runtime]:
    """A wall-clock runtime, stopped after the test."""
    with dsh.Runtime(clock="wall") as rt:
        yield rt


@pytest.fixture
def shared_maps() -> Path:
    if not SHARED_MAPS.is_dir():
        pytest.skip("../shared/maps is not present")
    return SHARED_MAPS
