"""The JDE-era C client of ``examples/legacy`` compiled with the system C compiler and run
against ``dsh serve`` on free ports: it must drive its square and write a 320x240 PPM."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from test_servers import serve_process

from dsh import _core

SOURCE = Path(__file__).resolve().parent.parent / "examples" / "legacy" / "jdeclient.c"


@pytest.fixture(scope="module")
def jdeclient(tmp_path_factory) -> Path:
    cc = shutil.which("cc")
    if cc is None:
        pytest.skip("no system C compiler")
    exe = tmp_path_factory.mktemp("legacy") / "jdeclient"
    subprocess.run([cc, "-O2", "-o", str(exe), str(SOURCE), "-lm"], check=True, timeout=60)
    return exe


def read_ppm(path: Path) -> np.ndarray:
    data = path.read_bytes()
    magic, size, maxval, raster = data.split(b"\n", 3)
    assert magic == b"P6" and maxval == b"255"
    w, h = map(int, size.split())
    return np.frombuffer(raster, dtype=np.uint8).reshape(h, w, 3)


def test_legacy_client_drives_a_square_and_saves_an_image(jdeclient: Path, tmp_path) -> None:
    args = ["--sim-port", "0", "--robot-port", "0", "--camera-port", "0"]
    for served in serve_process(args, 3):
        (host, otos), (_, oculo) = served.addresses["robot"], served.addresses["camera"]
        image = tmp_path / "image.ppm"
        result = subprocess.run(
            [str(jdeclient), host, str(otos), str(oculo), str(image)],
            capture_output=True,
            text=True,
            timeout=90,
        )
        assert result.returncode == 0, result.stdout + result.stderr
        assert "square: 4 sides" in result.stdout
        # The robot moved: a second client reads odometry away from the start.
        watcher = _core.OtosConnection(f"{host}:{otos}")
        try:
            watcher.subscribe(["encoders"])
            state = watcher.state(after=0, timeout=5.0)
            x, y, theta, _ = state["encoders"]
            assert abs(theta) > 1.0 or abs(x) > 1.0 or abs(y) > 1.0
        finally:
            watcher.close()
        line = next(ln for ln in result.stdout.splitlines() if ln.startswith("encoders:"))
        _, ex, ey, _ = line.split()
        # Four 400 mm sides end near the start, far from any side's length.
        assert (float(ex) ** 2 + float(ey) ** 2) ** 0.5 < 400.0
        pixels = read_ppm(image)
        assert pixels.shape == (240, 320, 3)
        # PPM is R, G, B: the brown floor has R > B; the picture is not blank.
        assert pixels[-1, 160, 0] > pixels[-1, 160, 2]
        assert pixels.std() > 5.0
        assert served.proc.poll() is None
