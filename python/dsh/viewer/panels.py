"""The side panels: run controls and goal, camera image, hierarchy, arbitrations, timeline.

Each panel keeps what it last sent and updates its GUI element only when that changes.
"""

from __future__ import annotations

import collections
import math
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
import viser

from dsh.snapshot import Snapshot
from dsh.viewer.hierarchy import Rates, Timeline, arbitrations_html, hierarchy_html
from dsh.viewer.pacing import MAX_SPEED, MIN_SPEED

ARBITRATIONS_SHOWN = 8


class Controls(Protocol):
    """What the run controls drive: a ``Pacer``, or its proxy in the viewer's process."""

    enabled: bool
    speed: float

    def pause(self) -> None: ...
    def resume(self) -> None: ...
    def step(self) -> None: ...
    def seek(self, t: float) -> None: ...


class Panels:
    """GUI elements on ``server``; ``set_goal(text, client_id)`` is called with what a user
    typed as a goal."""

    def __init__(
        self,
        server: viser.ViserServer,
        controls: Controls,
        *,
        set_goal: Callable[[str, int | None], None],
        replay: tuple[float, float] | None = None,
    ) -> None:
        """``replay``: the (start, end) times of a recording, for its time slider."""
        gui = server.gui
        self._sent: dict[str, Any] = {}
        self.rates = Rates()
        self.timeline = Timeline()
        self.arbitrations: collections.deque[dict[str, Any]] = collections.deque(
            maxlen=ARBITRATIONS_SHOWN
        )
        with gui.add_folder("Run"):
            self.status = gui.add_markdown("starting")
            virtual = controls.enabled
            hint = None if virtual else "the wall clock cannot be paused"
            self.pause = gui.add_checkbox("Pause", False, disabled=not virtual, hint=hint)
            self.step = gui.add_button("Step 0.1 s", disabled=not virtual, hint=hint)
            self.speed = gui.add_slider(
                "Speed x", MIN_SPEED, MAX_SPEED, 0.05, controls.speed, disabled=not virtual
            )
            self.pause.on_update(
                lambda _: controls.pause() if self.pause.value else controls.resume()
            )
            self.step.on_click(lambda _: self._step(controls))
            self.speed.on_update(lambda _: setattr(controls, "speed", self.speed.value))
            self.time: Any = None
            if replay is not None:
                start, end = replay
                self.time = gui.add_slider(
                    "Time (s)", start, max(end, start + 0.1), 0.1, start, hint="drag to seek"
                )

                @self.time.on_update
                def _(event: Any) -> None:
                    if event.client is not None:  # a user's drag, not the replay's own update
                        controls.seek(float(self.time.value))

            else:  # a recording takes no goals
                self.goal_text = gui.add_text("Goal x,y", "", hint="or click on the floor")
                go = gui.add_button("Go")
                go.on_click(lambda event: set_goal(self.goal_text.value, event.client_id))
        # Shown with the first frame: a robot may have no camera.
        self.camera_folder = gui.add_folder("Camera", visible=False)
        with self.camera_folder:
            self.camera = gui.add_image(np.zeros((240, 320, 3), dtype=np.uint8), label=None)
            self.blob = gui.add_markdown("", visible=False)
        with gui.add_folder("Hierarchy"):
            self.hierarchy = gui.add_html("")
        with gui.add_folder("Arbitrations"):
            self.arbitration_panel = gui.add_html(arbitrations_html([]))
        with gui.add_folder("Timeline (ACTIVE per level)"):
            self.timeline_panel = gui.add_html("")

    def _step(self, controls: Controls) -> None:
        self.pause.value = True  # type: ignore[misc]  # viser's handles do have a setter
        controls.step()

    def _set(self, key: str, handle: Any, attr: str, value: Any) -> None:
        if self._sent.get(key) != value:
            self._sent[key] = value
            setattr(handle, attr, value)

    def reset(self) -> None:
        """Forget the history (the timeline, arbitrations, rates): a replay jumped in time."""
        self.rates = Rates()
        self.timeline = Timeline()
        self.arbitrations.clear()

    def update(self, snap: Snapshot, clock: str, paused: bool) -> None:
        """Refresh from a snapshot that read the hierarchy (others are ignored)."""
        if self.time is not None:
            self._set("time", self.time, "value", round(snap.t, 1))
        if snap.hierarchy is None:
            return
        self.timeline.learn(snap.hierarchy)
        self.timeline.feed(snap.events, snap.t)
        self.arbitrations.extendleft(e for e in snap.events if e.get("type") == "arbitration")
        rates = {k: round(v, 1) for k, v in self.rates.update(snap.t, snap.hierarchy).items()}
        state = "stopped" if snap.stopped else ("paused" if paused else "running")
        status = f"**t = {snap.t:.1f} s** ({clock} clock, {state})"
        if snap.goal is not None:
            status += f"  \ngoal {snap.goal[0]:.2f}, {snap.goal[1]:.2f}"
        self._set("status", self.status, "content", status)
        self._set("hierarchy", self.hierarchy, "content", hierarchy_html(snap.hierarchy, rates))
        self._set(
            "arbitrations", self.arbitration_panel, "content", arbitrations_html(self.arbitrations)
        )
        self._set(
            "timeline", self.timeline_panel, "content", self.timeline.html(round(snap.t * 4) / 4)
        )
        if snap.camera is not None:
            self._set("camera", self.camera_folder, "visible", True)
            self.camera.image = with_blob(snap.camera, snap.blob)
            self._set("blob", self.blob, "visible", snap.blob is not None)
            if snap.blob is not None:
                _, bearing, distance = snap.blob
                side = "left" if bearing >= 0 else "right"
                text = f"ball {abs(math.degrees(bearing)):.0f}° {side}, {distance:.2f} m"
                self._set("blob text", self.blob, "content", text)


def with_blob(
    image: np.ndarray, blob: tuple[tuple[float, float, float, float], float, float] | None
) -> np.ndarray:
    """The camera image with the colour blob's box drawn on it, in yellow."""
    if blob is None:
        return image
    h, w = image.shape[:2]
    left, top, right, bottom = (int(v) for v in blob[0])
    left, right = max(0, min(left, w - 1)), max(0, min(right - 1, w - 1))
    top, bottom = max(0, min(top, h - 1)), max(0, min(bottom - 1, h - 1))
    out = image.copy()
    yellow = np.array([255, 230, 0], dtype=np.uint8)
    out[top, left : right + 1] = out[bottom, left : right + 1] = yellow
    out[top : bottom + 1, left] = out[top : bottom + 1, right] = yellow
    return out
