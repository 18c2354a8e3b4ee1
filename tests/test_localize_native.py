"""The Rust Monte Carlo localization as Python reaches it: ``dsh._core.native_localize`` (its
errors, its stimuli under the virtual clock) and ``dsh bench localize`` (its numpy baseline
computes the same log-likelihoods as the Rust filter)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from dsh import _core
from dsh.benchmarks import localize as bench


def test_bad_arguments_are_clear_errors() -> None:
    world = _core.SimWorld()
    world.add_robot("p2dx")
    with pytest.raises(_core.InvalidArgumentError, match="laser"):
        _core.LocalizeOptions(model="radar")
    with pytest.raises(_core.InvalidArgumentError, match="particles"):
        _core.LocalizeOptions(particles=(500, 10))
    with pytest.raises(_core.NoSuchRobotError):
        _core.native_localize(world, 3)
    with pytest.raises(_core.NotFoundError):
        _core.native_localize(world, 0, map="/nonexistent/office.map")
    with pytest.raises(_core.InvalidArgumentError, match="map"):
        _core.native_localize(world, 0, map=42)
    assert _core.native_localize(world, 0, map=_core.SimWorld()) is not None  # another's map


def test_the_native_schema_tracks_a_drifting_robot_and_publishes_its_belief() -> None:
    world = _core.SimWorld(odometry_error="random_init", trans_error=0.02, rot_error=0.05)
    home = world.home()
    world.add_robot("p2dx", home)
    rt = _core.Runtime("virtual", seed=1)
    rt.add_native("stepper", "perceptual", 0.01, _core.native_stepper(world, 1))
    options = _core.LocalizeOptions(model="sonar", pose=home, spread=(0.1, 0.1, 0.05))
    native = _core.native_localize(world, 0, options=options)
    handle = rt.add_native("localize", "perceptual", 0.1, native)
    rt.start("stepper")
    rt.start("localize")
    world.set_velocity(0, 0.3, 0.0)
    rt.run(12.0)

    def value(key: str) -> Any:
        found = handle.stimulus("localize", key)
        assert found is not None, key
        return found[0]

    x, y, theta = value("pose")
    tx, ty, tt = world.pose(0)
    assert math.hypot(x - tx, y - ty) < 0.3
    assert abs(math.remainder(theta - tt, math.tau)) < 0.1
    covariance = np.asarray(value("covariance"))
    assert covariance.shape == (3, 3) and np.allclose(covariance, covariance.T)
    confidence = value("confidence")
    assert isinstance(confidence, float) and 0.0 <= confidence <= 1.0
    particles = np.asarray(value("particles"))
    assert particles.ndim == 2 and particles.shape[1] == 3 and len(particles) >= 100
    rt.stop()


def test_the_benchmark_repeats_the_same_update_in_numpy(capsys: pytest.CaptureFixture[str]) -> None:
    for model in ("laser", "sonar"):
        run = _core.bench_localize(model=model, particles=200, repeats=3)
        assert len(run["micros"]) == 3 and run["particles"].shape == (200, 3)
        assert bench._agreement(run) < 0.05, model
        update = bench.numpy_update(run, np.random.default_rng(0))
        assert update["particles"].shape == (200, 3)
    assert bench.run(["--particles", "200", "--repeats", "3"]) == 0
    out = capsys.readouterr().out
    assert "181 laser beams" in out and "16 sonar discs" in out and "numpy" in out
