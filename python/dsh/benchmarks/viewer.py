"""``dsh bench viewer``: the demo's period jitter under the wall clock with and without a
connected browser, in one run.

One wall-clock demo run with the viewer up alternates phases of equal length: no client, a
headless chromium showing the page, ..., no client. The figures are the p50 and p99 lateness
of every schema iteration (the trace's ``wall`` field), pooled over the phases with the
browser and over those without (the baseline), so drift over the run cancels out.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import threading
import time
from typing import Any

from dsh.benchmarks._stats import header, quantile, row
from dsh.experiments.demo import run_demo

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
]


class _Phases:
    """Runs beside the demo: switches the browser on and off and splits the trace."""

    def __init__(self, phase: float, settle: float, cycles: int, nice: int, rate: float) -> None:
        self.nice = nice
        self.rate = rate
        self.order = ["off", "on"] * cycles + ["off"]
        self.phase = phase
        self.settle = settle
        self.lateness: dict[str, list[float]] = {"off": [], "on": []}
        self.gil_wait: dict[str, list[float]] = {"off": [], "on": []}
        self.error: str | None = None
        self.frames = 0
        self._rt: Any = None
        self._view: Any = None
        self._seq = 0
        self.thread = threading.Thread(target=self._main, name="bench-viewer", daemon=True)

    def start(self, rt: Any, robot: Any) -> None:
        from dsh.viewer import View

        self._rt = rt
        self._view = View(rt, robot, port=0, rate=self.rate)
        self.thread.start()

    def _collect(self, into: str | None) -> None:
        events = self._rt.trace(self._seq)
        if events:
            self._seq = events[-1]["seq"] + 1
        if into is not None:
            walls = [e["wall"] for e in events if e["type"] == "iteration" and "wall" in e]
            self.lateness[into] += [w["lateness"] for w in walls]
            self.gil_wait[into] += [w["gil_wait"] for w in walls]

    def _main(self) -> None:
        try:
            from playwright.sync_api import sync_playwright
        except ImportError:
            self.error = "playwright is not installed"
            return
        try:
            with sync_playwright() as p, tempfile.TemporaryDirectory() as profile:
                executable = CHROMIUM
                if self.nice:
                    # The browser at a lower priority, as if it ran on another machine.
                    executable = os.path.join(profile, "chromium-niced")
                    with open(executable, "w") as f:
                        f.write(f'#!/bin/sh\nexec nice -n {self.nice} {CHROMIUM} "$@"\n')
                    os.chmod(executable, 0o755)
                browser = p.chromium.launch_persistent_context(
                    os.path.join(profile, "user-data"),
                    executable_path=executable,
                    headless=True,
                    args=CHROMIUM_ARGS,
                )
                try:
                    self._phases(browser)
                finally:
                    browser.close()
        except Exception as e:  # noqa: BLE001 - reported, and the figures say what is missing
            self.error = f"browser: {e}"
        finally:
            self._view.close()

    def _phases(self, browser: Any) -> None:
        page = None
        for kind in self.order:
            if kind == "on" and page is None:
                page = browser.new_page()
                page.goto(self._view.url)
                page.wait_for_selector("canvas", timeout=30_000)
            elif kind == "off" and page is not None:
                self.frames += page.evaluate(
                    "() => window.__viserTestpoints.rendererInfo.render.frame"
                )
                page.close()
                page = None
            time.sleep(self.settle)  # connecting sends the whole scene: not a steady state
            self._collect(None)
            time.sleep(self.phase)
            self._collect(kind)
        # Done: end the demo's run (its loop ends when navigate's result is not "running").
        self._rt["navigate"].result = "measured"


def run(argv: list[str]) -> int:
    """Parses ``argv`` (see ``dsh bench viewer --help``), runs the benchmark and prints its
    figures; returns the exit status."""
    p = argparse.ArgumentParser(prog="dsh bench viewer", description=__doc__)
    p.add_argument("--phase", type=float, default=6.0, help="seconds per phase (default 6)")
    p.add_argument("--cycles", type=int, default=3, help="off/on cycles (default 3)")
    p.add_argument("--goal", default="Far office", help="the demo's goal (default: Far office)")
    p.add_argument(
        "--nice", type=int, default=0, help="run the browser at this niceness (default 0)"
    )
    p.add_argument("--rate", type=float, default=20.0, help="the viewer's rate (default 20 Hz)")
    args = p.parse_args(argv)
    settle = 2.0
    phases = _Phases(args.phase, settle, max(1, args.cycles), args.nice, args.rate)
    total = len(phases.order) * (args.phase + settle) + 60.0  # and pages to open
    run_demo(
        goal=args.goal,
        clock="wall",
        limit=total,
        out=None,
        on_start=phases.start,
        # A goal reached before the phases end: keep the clock running until they do.
        again=lambda r: r.result != "measured" and phases.thread.is_alive(),
    )
    phases.thread.join(timeout=60)
    off, on = phases.lateness["off"], phases.lateness["on"]
    header("viewer: iteration lateness of the demo's schemas, wall clock", "no client")
    figures = [("lateness", phases.lateness, 0.5), ("lateness", phases.lateness, 0.99)]
    figures.append(("GIL wait", phases.gil_wait, 0.99))
    for name, samples, q in figures:
        a, b = quantile(samples["on"], q) * 1e3, quantile(samples["off"], q) * 1e3
        ratio = f"{a / b:.2f}x" if b > 0 else ""
        row(f"p{q * 100:g} {name}, browser connected (ms)", f"{a:.3f}", f"{b:.3f}", ratio)
    row("iterations measured", str(len(on)), str(len(off)))
    row("frames the browser drew", str(phases.frames))
    if phases.error or not on or not off:
        print(f"  incomplete: {phases.error or 'the demo ended before the phases did'}")
        return 1
    return 0
