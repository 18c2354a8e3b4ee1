"""The package as a user installs it: one abi3 wheel, into a fresh virtual environment, and
the main job run from there (not from this checkout)."""

from __future__ import annotations

import shutil
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def test_one_abi3_wheel_installs_and_runs_the_demo(tmp_path: Path) -> None:
    maturin = shutil.which("maturin", path=str(Path(sys.executable).parent))
    if maturin is None:
        pytest.fail("maturin is not installed next to this Python (make venv installs it)")
    out = tmp_path / "dist"
    subprocess.run(
        [maturin, "build", "--release", "--quiet", "--out", str(out)],
        cwd=REPO,
        check=True,
        timeout=900,
    )
    wheels = list(out.glob("*.whl"))
    assert len(wheels) == 1, wheels
    assert "-cp310-abi3-" in wheels[0].name, "one wheel for Python 3.10 and later"
    env = tmp_path / "venv"
    venv.create(env, with_pip=True)
    python = env / "bin" / "python"
    subprocess.run(
        [python, "-m", "pip", "install", "--quiet", "--no-deps", "--no-index", str(wheels[0])],
        check=True,
        timeout=300,
    )
    # The dependencies (numpy, viser, mcap ...) from this environment, without the editable
    # install of the checkout: a plain path is added, its .pth files are not read.
    site = subprocess.run(
        [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    (Path(site) / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    where = subprocess.run(
        [python, "-c", "import dsh, dsh._core; print(dsh.__file__, dsh._core.__file__)"],
        check=True,
        capture_output=True,
        text=True,
        cwd=tmp_path,
    ).stdout
    assert str(env) in where and str(REPO) not in where, where
    demo = subprocess.run(
        [env / "bin" / "dsh", "demo", "--headless"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert demo.returncode == 0, demo.stdout + demo.stderr
    assert "result: reached" in demo.stdout
