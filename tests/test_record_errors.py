"""A recording that cannot be made or written raises the dsh class the one error map gives
I/O errors (``DshOSError`` and its subclasses), not a bindings bug (``DshError`` alone)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from dsh import _core


def _recorder(path: Path | str) -> _core.Recorder:
    world = _core.SimWorld()
    world.add_robot("p2dx")
    return _core.Recorder(path, _core.Runtime("virtual"), 0, world=world)


def test_a_recording_in_a_missing_directory_is_not_found(tmp_path: Path) -> None:
    missing = tmp_path / "no" / "such" / "run.mcap"
    with pytest.raises(_core.NotFoundError) as raised:
        _recorder(missing)
    assert isinstance(raised.value, _core.DshOSError)
    assert raised.value.filename == str(missing)


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_a_failed_write_of_a_recording_is_an_os_error() -> None:
    # /dev/full opens, and every write to it fails (ENOSPC): the writer's own failure.
    with pytest.raises(_core.DshOSError, match=r"cannot write the recording.*/dev/full"):
        _recorder("/dev/full").close()
