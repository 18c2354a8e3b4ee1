"""dsh.sim: the in-process simulator through its Python bindings."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from dsh import _core, sim
from dsh.benchmarks import sim as sim_bench


def write_map(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "test.map"
    path.write_text("2D-Map\n" + body)
    return path


def exact_world(map_path: Path | None = None) -> sim.World:
    """No sensor noise, no odometry error, every disc fires each step."""
    return sim.World(map_path, sonar_noise=0.0, sonar_timing="every_step", odometry_error="none")


def test_default_world_has_home_goals_and_walls() -> None:
    world = sim.World()
    assert world.home == sim.Pose(1.5, 6.0, 0.0)
    names = [g.name for g in world.goals()]
    assert {"Kitchen", "Lab bench", "Far office", "Printer", "Dock"} <= set(names)
    assert world.goal("Far office").has_heading
    with pytest.raises(KeyError, match="Nowhere"):
        world.goal("Nowhere")
    assert "0 robots" in repr(world)
    lines = world.lines()
    assert lines.shape[1] == 4 and len(lines) > 10
    assert world.boxes().shape[1:] == (4, 2)
    # The straight line from home to the lab bench is blocked (the goal needs a detour).
    lab = world.goal("Lab bench").pose
    home = world.home
    heading = math.atan2(lab.y - home.y, lab.x - home.x)
    hit = world.cast_ray((home.x, home.y), heading, math.hypot(lab.x - home.x, lab.y - home.y))
    assert hit is not None and hit.kind == "wall"


def test_robot_drives_and_odometry_tracks_the_true_pose() -> None:
    world = sim.World(seed=3)
    robot = world.add_robot()
    assert robot.pose == world.home
    robot.set_velocity(0.3, 0.0)
    world.run(3.0)
    assert world.time == pytest.approx(3.0)
    moved = robot.pose.x - world.home.x
    assert 0.5 < moved < 0.9  # 0.3 m/s after a 1 s ramp at 0.3 m/s^2
    assert robot.odometry.x == pytest.approx(moved, rel=0.02)
    assert robot.odometry.x != moved, "odometry carries seeded error"
    assert robot.velocity[0] == pytest.approx(0.3)
    robot.set_odometry((1.0, 2.0, 0.5))
    assert robot.odometry == pytest.approx((1.0, 2.0, 0.5))


def test_sonar_and_laser_against_a_wall(tmp_path: Path) -> None:
    world = exact_world(write_map(tmp_path, "LINES\n2000 -10000 2000 10000\n"))
    robot = world.add_robot("p2dx", (0.0, 0.0, 0.0))
    world.step()
    sonar = robot.sonar()
    assert sonar.shape == (16,) and sonar.dtype == np.float64
    # Disc 3 sits at (0.21, 0.025) facing 10 degrees.
    assert sonar[3] == pytest.approx(1.79 / math.cos(math.radians(10)))
    assert sonar[0] == 5.0 and sonar[8] == 5.0
    poses = robot.sonar_poses()
    assert poses.shape == (16, 3)
    assert poses[3] == pytest.approx((0.21, 0.025, math.radians(10)))
    scan = robot.laser(noise=0.0)
    assert scan.shape == (181,)
    assert scan[90] == pytest.approx(2.0 - 0.019)


def test_specular_sonar_loses_oblique_echoes(tmp_path: Path) -> None:
    wall = write_map(tmp_path, "LINES\n2000 -10000 2000 10000\n")

    def ranges(mode: str) -> np.ndarray:
        world = sim.World(wall, sonar_mode=mode, sonar_noise=0.0, sonar_timing="every_step")
        robot = world.add_robot("p2dx", (0.0, 0.0, 0.0))
        world.step()
        return robot.sonar()

    single, specular = ranges("single"), ranges("specular")
    assert specular[3] == single[3] < 5.0  # 10 degrees off the wall's normal
    assert single[1] < 5.0 and specular[1] == 5.0  # 50 degrees off: the echo is lost
    with pytest.raises(ValueError, match="specular"):
        sim.World(sonar_mode="specular", specular_incidence=3.0)


def test_fresh_sonar_follows_the_firmware_timing() -> None:
    world = sim.World()
    robot = world.add_robot()
    world.run(0.1)  # firings at 0.04 s and 0.08 s, two discs each
    fresh = robot.sonar_fresh()
    assert list(fresh.discs) == [0, 1, 8, 9]
    assert fresh.times == pytest.approx([0.04, 0.08, 0.04, 0.08])
    assert len(robot.sonar_fresh()) == 0
    world.run(0.04)
    assert list(robot.sonar_fresh().discs) == [2, 10]


def test_stall_and_bumpers_on_a_wall(tmp_path: Path) -> None:
    world = exact_world(write_map(tmp_path, "LINES\n2000 -10000 2000 10000\n"))
    robot = world.add_robot("p2dx", (1.0, 0.0, 0.0))
    robot.set_velocity(0.5, 0.0)
    world.run(6.0)
    assert robot.pose.x == pytest.approx(2.0 - 0.22, abs=0.002)
    assert robot.pose.x <= 2.0 - 0.22
    assert robot.stall == sim.Stall(True, True)
    assert robot.bumpers.front == (False, True, True, True, False)
    assert not any(robot.bumpers.rear)
    robot.set_velocity(-0.2, 0.0)
    world.run(1.0)
    assert not robot.stall.any and not robot.bumpers.any


def test_robots_see_and_block_each_other() -> None:
    world = exact_world(None)
    a = world.add_robot(pose=(2.0, 6.0, 0.0))
    b = world.add_robot(pose=(3.2, 6.0, math.pi))
    world.step()
    hit = world.cast_ray((2.0, 6.0), 0.0, exclude=a)
    assert hit == sim.RayHit(pytest.approx(0.98), "robot", b.index)
    assert a.sonar()[3] < 1.0 and b.sonar()[3] < 1.0
    a.set_velocity(0.4, 0.0)
    world.run(4.0)
    assert a.stall.any and any(a.bumpers.front) and any(b.bumpers.front)
    assert b.pose == sim.Pose(3.2, 6.0, pytest.approx(math.pi))


def test_camera_image_shape_and_content() -> None:
    world = sim.World()
    robot = world.add_robot(pose=(1.0, 6.0, 0.0))
    corridor = robot.camera()
    assert corridor.shape == (240, 320, 3) and corridor.dtype == np.uint8
    robot.teleport((1.0, 6.0, math.pi))  # facing the west wall, 1 m away
    wall = robot.camera()
    assert np.count_nonzero(np.any(wall != corridor, axis=2)) > 320 * 100
    small = robot.camera(width=80, height=60, pan=0.5)
    assert small.shape == (60, 80, 3)
    with pytest.raises(ValueError, match="camera"):
        robot.camera(width=0)


def test_same_seed_same_run_and_reset_replays() -> None:
    def run(seed: int) -> tuple[sim.Pose, sim.Pose, list[float]]:
        world = sim.World(seed=seed)
        robot = world.add_robot()
        robot.set_velocity(0.4, 0.3)
        world.run(3.0)
        return robot.pose, robot.odometry, list(robot.sonar())

    assert run(5) == run(5)
    assert run(5)[1] != run(6)[1]
    world = sim.World(seed=5)
    robot = world.add_robot()
    robot.set_velocity(0.4, 0.3)
    world.run(3.0)
    first = (robot.pose, list(robot.sonar()))
    world.reset()
    assert world.time == 0.0 and robot.pose == world.home
    robot.set_velocity(0.4, 0.3)
    world.run(3.0)
    assert (robot.pose, list(robot.sonar())) == first


def test_heading_and_move_targets() -> None:
    world = exact_world(None)
    robot = world.add_robot(pose=(2.0, 6.0, 0.0))
    robot.set_heading(1.0)
    world.run(3.0)
    assert robot.pose.theta == pytest.approx(1.0, abs=0.01)
    robot.set_heading(0.0)
    world.run(3.0)
    robot.move_by(1.0)
    world.run(8.0)
    assert robot.pose.x == pytest.approx(3.0, abs=0.01)
    robot.set_limits(max_trans_vel=0.1)
    assert robot.limits["max_trans_vel"] == 0.1
    with pytest.raises(ValueError):
        robot.set_limits(trans_accel=-1.0)


def test_errors_are_python_exceptions(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="nope.map"):
        sim.World(tmp_path / "nope.map")
    with pytest.raises(ValueError, match="line 3"):
        sim.World(write_map(tmp_path, "LINES\n0 0 1000\n"))
    not_a_map = tmp_path / "x.map"
    not_a_map.write_text("hello\n")
    with pytest.raises(ValueError, match="line 1"):
        sim.World(not_a_map)
    with pytest.raises(ValueError, match="robot model"):
        sim.World().add_robot("roomba")
    with pytest.raises(ValueError, match="dt"):
        sim.World(dt=0.0)
    with pytest.raises(ValueError, match="sonar mode"):
        sim.World(sonar_mode="laser")
    world = sim.World()
    robot = world.add_robot()
    with pytest.raises(ValueError, match="velocity"):
        robot.set_velocity(math.nan, 0.0)
    with pytest.raises(ValueError):
        robot.teleport((math.inf, 0.0, 0.0))
    with pytest.raises(IndexError):
        world.robot(3)
    with pytest.raises(IndexError):
        world._core.pose(3)


def test_robots_added_at_home_do_not_pile_up() -> None:
    world = sim.World()
    robots = [world.add_robot() for _ in range(4)]
    assert robots[0].pose == world.home
    assert len({(r.pose.x, r.pose.y) for r in robots}) == 4
    for r in robots:
        assert math.hypot(r.pose.x - world.home.x, r.pose.y - world.home.y) < 2.0
    world.robot(0).set_velocity(0.2, 0.0)
    world.run(0.5)
    assert not world.robot(0).stall.any


def test_cone_mode_and_many_robots() -> None:
    world = sim.World(sonar_mode="cone", cone_rays=5)
    robots = [world.add_robot(pose=(1.0 + 0.7 * k, 6.0, 0.0)) for k in range(20)]
    for r in robots:
        r.set_velocity(0.3, 0.2)
    world.run(2.0)
    assert all(np.all((r.sonar() >= 0.1) & (r.sonar() <= 5.0)) for r in robots)
    assert len({r.pose for r in robots}) == 20
    poses = world.poses()
    assert poses.shape == (20, 3)
    assert tuple(poses[7]) == robots[7].pose


def test_every_shared_map_loads(shared_maps: Path) -> None:
    for path in sorted(shared_maps.glob("*.map")):
        world = sim.World(path, include_points=True)
        robot = world.add_robot()
        robot.set_velocity(0.2, 0.1)
        world.run(0.5)
        assert len(world.lines()) > 0, path.name
        assert robot.sonar().shape == (16,)
    columbia = sim.World(shared_maps / "columbia.map")
    assert "Lobby door" in [g.name for g in columbia.goals()]


def test_bench_figures_and_command(capsys: pytest.CaptureFixture[str]) -> None:
    report = _core.sim_bench(budget=0.01, robot_counts=(3,), step_lengths=(0.1,))
    (rays,) = report["rays"]
    assert rays["rays_per_s"] > 0 and rays["brute_rays_per_s"] > 0 and rays["mismatches"] == 0
    assert rays["laser_scans_per_s"] > 0 and rays["laser_ray_by_ray_scans_per_s"] > 0
    assert rays["laser_mismatches"] == 0
    (steps,) = report["steps"]
    assert steps["robots"] == 3 and steps["real_time_factor"] > 0
    assert report["cameras"][0]["frames_per_s"] > 0
    assert "rays/s" in report["text"]
    assert sim_bench.run(["--budget", "0.01", "--robots", "2", "--dt", "0.1"]) == 0
    out = capsys.readouterr().out
    assert "brute" in out and "frames/s" in out
    assert sim_bench.run(["/nonexistent/map.map", "--budget", "0.01"]) == 1


def test_the_simulator_s_api_has_no_benchmark_and_its_old_name_warns() -> None:
    assert "bench" not in sim.__all__
    with pytest.warns(DeprecationWarning, match="dsh bench sim"):
        bench = sim.bench
    report = bench(budget=0.01, robot_counts=(1,), step_lengths=(0.1,))
    assert "rays/s" in report["text"]


def test_missing_shared_maps_fail_under_ci(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from conftest import need_shared_maps

    missing = tmp_path / "no-maps"
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="CI must read the shared maps"):
        need_shared_maps(missing)
    monkeypatch.setenv("CI", "false")
    with pytest.raises(pytest.skip.Exception):
        need_shared_maps(missing)
    assert need_shared_maps(tmp_path) == tmp_path


def test_a_worn_pioneer_drifts_systematically_and_fixed_factors_are_exact() -> None:
    def drive(**odometry: object) -> tuple[float, float]:
        world = sim.World(seed=3, **odometry)
        robot = world.add_robot("p2dx", (3.0, 6.0, 0.0))
        robot.set_odometry(robot.pose)
        robot.set_velocity(0.3, 0.0)
        world.step(500)  # 5 s of 10 ms steps
        true, odo = robot.pose, robot.odometry
        return true.x - 3.0, odo.x - 3.0

    moved, counted = drive(odometry_error="worn_pioneer")
    assert moved > 1.0 and counted == pytest.approx(moved * 1.02, rel=1e-6), "2% over-counted"
    moved, counted = drive(odometry_error="fixed", trans_error=-0.03, rot_error=0.0)
    assert counted == pytest.approx(moved * 0.97, rel=1e-6)
    assert sim.ODOMETRY_PRESETS["worn_pioneer"] == (0.02, 0.05, 0.33)
    with pytest.raises(ValueError, match="odometry"):
        sim.World(odometry_error="fixed", trans_error=-1.5)
    with pytest.raises(ValueError, match="slip"):
        sim.World(odometry_slip=2.0)
