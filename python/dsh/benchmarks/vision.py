"""``dsh bench vision``: what seeing costs, each figure beside a baseline from the same run.

- Colour segmentation of one 320x240 frame of the simulated camera (the ball room's, a blue
  ball in view, so no range wraps round red's hue): the count, centroid and box of the blob,
  by dsh's Rust classifier (``_core.ColourClassifier.blob``: a table of colours, one pass)
  against OpenCV (``cvtColor`` to HSV, ``inRange``, ``moments`` and ``boundingRect``, with
  opencv-python-headless when it is installed) and against numpy (``dsh.behaviors.vision``'s
  ``colour_mask`` and ``blob_of``). Target: faster than OpenCV.
- followball under the virtual clock in the ball room (``dsh.ballroom``): the process's CPU
  per 0.1 s control cycle, stepping the world included, beside gotopoint alone driving across
  the same room; the vision cycle (the blob's turn, which renders and segments, the
  tracker's, followball's and its ACTIVE child's) per control cycle from the trace's wall
  durations (target < 2 ms); and the blob's share of the cycle, what attention saves while
  nobody needs images (asleep, the simulator renders nothing: tests/test_vision.py).
- The same over the paper's servers under the wall clock (``--network``): otos, oculo and
  the simulator in this process (``_core.serve_all``, a ball rolling down the office's
  corridor), followball on a ``NetworkRobot`` against gotopoint alone: the process's CPU (the
  servers' threads, the simulator and the schemas) and the bytes on the wire, otos's counted
  by its client and oculo's as its frames of 230,400 bytes.
"""

from __future__ import annotations

import argparse
import importlib
import time
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

import dsh
from dsh import _core
from dsh.behaviors import followball_schemas, gotopoint_schemas
from dsh.behaviors.vision import ColourRange, blob_of, colour_mask
from dsh.benchmarks._stats import Report, quantile
from dsh.experiments.ballroom import START, ball_room
from dsh.sim import BALL_COLOR

BLUE = (30, 60, 220)
#: Bytes of one 1017 frame's pixels: 320 x 240, B, G, R.
SIF_BYTES = 320 * 240 * 3
#: What gotopoint drives to from the ball room's start: across the room, round the desk.
ACROSS = (14.2, 10.2)
#: The schemas of the vision cycle: what renders and segments, tracks, decides and commands.
VISION_CYCLE = ("blob", "tracker", "followball", "search", "advance", "keep", "followwall")


def _time(f: Callable[[], object], budget: float) -> float:
    """Median seconds per call of ``f`` over ``budget`` s, in batches of 10."""
    f()
    samples: list[float] = []
    end = time.perf_counter() + budget
    while time.perf_counter() < end:
        t0 = time.perf_counter()
        for _ in range(10):
            f()
        samples.append((time.perf_counter() - t0) / 10)
    return quantile(samples, 0.5)


def _opencv(image: npt.NDArray[np.uint8], colour: ColourRange) -> Callable[[], object] | None:
    """OpenCV's segmentation of the same colour (hue in OpenCV's half degrees), or None
    without OpenCV."""
    try:
        # Imported by name: an optional extra, with or without its type stubs.
        cv2 = importlib.import_module("cv2")
    except ImportError:
        return None
    half = colour.hue / 2.0, colour.hue_tolerance / 2.0
    lo = np.array([half[0] - half[1], 255 * colour.min_saturation, 255 * colour.min_value])
    hi = np.array([half[0] + half[1], 255, 255])

    def segment() -> object:
        hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)
        mask = cv2.inRange(hsv, lo, hi)
        m = cv2.moments(mask, binaryImage=True)
        return m["m00"], m["m10"], m["m01"], cv2.boundingRect(mask)

    return segment


def _segmentation(report: Report, budget: float) -> bool:
    robot, ball = ball_room(color=BLUE)
    image = robot.camera()
    assert image is not None
    colour = ColourRange.around(BLUE)
    classifier = _core.ColourClassifier(colour.hue)
    found = classifier.blob(image)
    if found is None:
        report.note("the ball is not in view: no benchmark")
        return False
    ours = _time(lambda: classifier.blob(image), budget)
    numpy = _time(lambda: blob_of(colour_mask(image, colour)), budget)
    opencv = _opencv(image, colour)
    report.header(f"colour segmentation, 320x240 frame ({found[0]} ball pixels)", "OpenCV")
    if opencv is not None:
        theirs = _time(opencv, budget)
        report.row(
            "blob: count, centroid, box (us per frame)",
            f"{ours * 1e6:.0f}",
            f"{theirs * 1e6:.0f}",
            f"{ours / theirs:.2f}",
            figures={"segment_us": ours * 1e6, "opencv_us": theirs * 1e6},
        )
        report.row("target: faster than OpenCV", "met" if ours < theirs else "not met")
    else:
        report.note("  (OpenCV: pip install opencv-python-headless for its figure)")
    report.row(
        "numpy (dsh.behaviors.vision), us per frame",
        f"{ours * 1e6:.0f}",
        f"{numpy * 1e6:.0f}",
        f"{ours / numpy:.3f}",
        figures={"numpy_us": numpy * 1e6},
    )
    return True


def _run_cpu(kind: str, seconds: float) -> tuple[float, dict[str, float], int]:
    """CPU seconds per 0.1 s cycle of ``kind`` (followball or gotopoint) in the ball room
    under the virtual clock, the wall seconds per cycle of each schema's turns (the median
    turn times the turns per cycle: the other engineers' processes on this machine preempt
    some turns, which a mean would count), and the frames its camera rendered."""
    robot, _ = ball_room()
    with dsh.Runtime(clock="virtual") as rt:
        robot.attach(rt)
        if kind == "followball":
            schemas = followball_schemas(robot)
            args: dict[str, object] = {}
        else:
            schemas = gotopoint_schemas(robot)
            args = {"target": list(ACROSS)}
        for s in schemas:
            rt.add(s)
        rt.start(kind, **args)
        cpu0 = time.process_time()
        rt.run(seconds)
        cpu = time.process_time() - cpu0
        cycles = rt.now / 0.1
        turns: dict[str, list[float]] = {}
        for e in rt.trace():
            if e["type"] == "iteration" and "wall" in e:
                turns.setdefault(e["schema"], []).append(e["wall"]["duration"])
        frames = next((s.camera.frames for s in schemas if hasattr(s, "camera")), 0)
    per_cycle = {k: quantile(v, 0.5) * len(v) / cycles for k, v in turns.items()}
    return cpu / cycles, per_cycle, frames


def _behaviour(report: Report, seconds: float) -> None:
    follow, turns, frames = _run_cpu("followball", seconds)
    alone, _, _ = _run_cpu("gotopoint", seconds)
    report.header(
        f"followball in the ball room, {seconds:g} s simulated (virtual clock)", "gotopoint"
    )
    report.row(
        "CPU per 0.1 s cycle, all schemas (us)",
        f"{follow * 1e6:.0f}",
        f"{alone * 1e6:.0f}",
        f"{follow / alone:.2f}",
        figures={"followball_cpu_us": follow * 1e6, "gotopoint_cpu_us": alone * 1e6},
    )
    # The children's turns count only while ACTIVE (a motor schema's body), one at a time.
    vision = sum(turns.get(k, 0.0) for k in VISION_CYCLE)
    blob = turns.get("blob", 0.0)
    report.row(
        "vision cycle, blob to command (us)",
        f"{vision * 1e6:.0f}",
        figures={"vision_cycle_us": vision * 1e6},
    )
    report.row("target: the vision cycle < 2 ms", "met" if vision < 2e-3 else "not met")
    report.row(
        "blob's turn: render and segment (us per cycle)",
        f"{blob * 1e6:.0f}",
        figures={"blob_us": blob * 1e6, "frames": frames},
    )
    report.row(
        "saved while no schema needs images",
        f"{blob / follow:.0%}",
        figures={"camera_share": blob / follow},
    )
    report.note(f"  frames rendered: {frames} in {seconds:g} s (robot at {START[:2]})")


def _network_run(kind: str, seconds: float) -> tuple[float, float, float]:
    """CPU share of a core, otos bytes/s and oculo bytes/s of ``kind`` (followball or
    gotopoint) on a robot behind in-process servers, under the wall clock."""
    from dsh.robot import NetworkRobot, open_robot

    ball = (3.3, 6.0, 0.1, BALL_COLOR, [(5.0, 6.0), (3.3, 6.0)], 0.2)
    servers = _core.serve_all(sim_port=0, robot_port=0, camera_port=0, balls=[ball])
    try:
        (rh, rp), (ch, cp) = servers.addresses["robot"], servers.addresses["camera"]
        robot = open_robot(f"otos://{rh}:{rp}+oculo://{ch}:{cp}")
        assert isinstance(robot, NetworkRobot)
        try:
            with dsh.Runtime(clock="wall") as rt:
                robot.attach(rt)
                schemas = (
                    followball_schemas(robot) if kind == "followball" else gotopoint_schemas(robot)
                )
                for s in schemas:
                    rt.add(s)
                args = {"target": [robot.odometry().x + 3.0, 0.0]} if kind == "gotopoint" else {}
                rt.start(kind, **args)
                rt.run(1.0)
                blob = next((s for s in schemas if hasattr(s, "camera")), None)
                frames0 = 0 if blob is None else blob.camera.frames
                bytes0, cpu0, t0 = robot.bytes_received, time.process_time(), time.perf_counter()
                rt.run(seconds)
                wall = time.perf_counter() - t0
                cpu = (time.process_time() - cpu0) / wall
                otos = (robot.bytes_received - bytes0) / wall
                frames = 0 if blob is None else blob.camera.frames - frames0
        finally:
            robot.close()
    finally:
        servers.stop()
    return cpu, otos, frames * SIF_BYTES / wall


def _network(report: Report, seconds: float) -> None:
    follow = _network_run("followball", seconds)
    alone = _network_run("gotopoint", seconds)
    report.header(f"over otos and oculo, {seconds:g} s (wall clock)", "gotopoint")
    report.row(
        "process CPU (servers, simulator, schemas)",
        f"{follow[0]:.1%}",
        f"{alone[0]:.1%}",
        f"{follow[0] / alone[0]:.2f}",
        figures={"net_followball_cpu": follow[0], "net_gotopoint_cpu": alone[0]},
    )
    report.row("otos bytes/s", f"{follow[1]:.0f}", f"{alone[1]:.0f}")
    report.row(
        "oculo bytes/s (frames x 230,400)",
        f"{follow[2]:.0f}",
        f"{alone[2]:.0f}",
        figures={"net_followball_oculo_bps": follow[2], "net_gotopoint_oculo_bps": alone[2]},
    )


def run(argv: list[str]) -> int:
    """Parses ``argv`` (``[--budget 1] [--seconds 30] [--json]``), runs the benchmark and
    prints its figures."""
    p = argparse.ArgumentParser(prog="dsh bench vision", description=__doc__)
    p.add_argument("--budget", type=float, default=1.0, help="seconds per segmentation (1)")
    p.add_argument("--seconds", type=float, default=30.0, help="simulated seconds per run")
    p.add_argument("--json", action="store_true", help="one JSON object with every figure")
    p.add_argument("--network", type=float, default=5.0, help="wall seconds over the servers")
    args = p.parse_args(argv)
    report = Report("dsh bench vision", args.json)
    if not _segmentation(report, args.budget):
        return 1
    _behaviour(report, args.seconds)
    if args.network > 0:
        _network(report, args.network)
    report.finish()
    return 0
