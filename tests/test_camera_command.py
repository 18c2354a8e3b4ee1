"""A real camera behind oculo, with no device: ``cmd:`` runs Debian's ffmpeg and serves its
``testsrc`` pattern, at the camera's pace; a command that dies is told, and the robot server
beside it keeps serving; a missing webcam is an error at start. Wall clock, over loopback."""

from __future__ import annotations

import shutil
import time

import numpy as np
import pytest
from test_servers import serve_process

from dsh import _core

FFMPEG = shutil.which("ffmpeg")
TESTSRC = (
    "cmd:ffmpeg -loglevel error -re -f lavfi -i testsrc=size=320x240:rate=30 "
    "-f rawvideo -pix_fmt rgb24 -"
)
FREE = ["--port", "0"]


def _require_ffmpeg() -> None:
    # Not a skip: without ffmpeg the source under test cannot run, which is a failure here.
    if FFMPEG is None:
        pytest.fail("ffmpeg is not installed (apt-get install ffmpeg): the cmd: source needs it")


def test_ffmpegs_testsrc_is_served_frame_after_frame() -> None:
    _require_ffmpeg()
    for served in serve_process(["camera", *FREE, "--source", TESTSRC], 1):
        oculo = _core.OculoConnection(
            f"oculo://{served.addresses['camera'][0]}:{served.addresses['camera'][1]}"
        )
        try:
            frames = []
            t0 = time.monotonic()
            while len(frames) < 10 and time.monotonic() - t0 < 10:
                try:
                    frames.append(oculo.image("sif", timeout=2.0))
                except _core.DshError:
                    time.sleep(0.05)  # ffmpeg's first frame is not in yet
            assert len(frames) == 10, "ten frames within 10 s"
            (tag0, first), (tag9, last) = frames[0], frames[-1]
            assert first.shape == (240, 320, 3)
            # testsrc: colour bars, a gradient and a moving counter; many colours, changing.
            assert len(np.unique(first.reshape(-1, 3), axis=0)) > 50
            assert tag9 > tag0 and not np.array_equal(first, last)
        finally:
            oculo.close()


def test_a_command_that_dies_is_told_and_the_robot_server_keeps_serving() -> None:
    args = ["--sim-port", "0", "--robot-port", "0", "--camera-port", "0"]
    for served in serve_process([*args, "--camera", "cmd:exit 3"], 3):
        (rh, rp), (ch, cp) = served.addresses["robot"], served.addresses["camera"]
        oculo = _core.OculoConnection(f"oculo://{ch}:{cp}")
        otos = _core.OtosConnection(f"otos://{rh}:{rp}")
        try:
            with pytest.raises(_core.DshError):
                oculo.image("sif", timeout=2.0)
            otos.subscribe(["encoders"])
            time.sleep(0.5)
            age = otos.since_last_reading
            assert age is not None and age < 0.5, "otos still sends the robot's encoders"
        finally:
            oculo.close()
            otos.close()
        served.proc.kill()
        served.proc.wait(timeout=10)
        err = served.proc.stderr.read() if served.proc.stderr else ""
        assert "the camera command" in err and "stopped" in err, err


def test_a_missing_webcam_is_an_error_at_start() -> None:
    with pytest.raises(_core.NotFoundError):
        _core.serve_camera("/dev/video-not-there", port=0)
    with pytest.raises(_core.NotFoundError):
        _core.serve_all(camera="/dev/video-not-there", sim_port=0, robot_port=0, camera_port=0)
