"""Pacing a virtual-clock run for a human: speed factor x real time, pause and step.

``Pacer.until`` is passed as ``Runtime.run(until=...)``: the runtime calls it each time the
virtual clock advances, and it sleeps there until real time catches up, or while paused.
Under the wall clock it never waits (real time cannot be paused). Nothing here is needed by a
headless run, which stays as fast as the callbacks allow.
"""

from __future__ import annotations

import threading
import time

from dsh.errors import InvalidArgumentError
from dsh.runtime import Runtime

MIN_SPEED = 0.05
MAX_SPEED = 50.0


class Pacer:
    """Holds the run at ``speed`` x real time; ``pause()``, ``resume()``, ``step(seconds)``."""

    def __init__(self, runtime: Runtime, speed: float = 1.0, step: float = 0.1) -> None:
        self.runtime = runtime
        self.step_length = step
        self._cond = threading.Condition()
        self._speed = _check_speed(speed)
        self._paused = False
        self._step_to: float | None = None
        self._closed = False
        self._origin: tuple[float, float] | None = None  # (monotonic, runtime time)

    @property
    def enabled(self) -> bool:
        return self.runtime.clock == "virtual"

    @property
    def speed(self) -> float:
        return self._speed

    @speed.setter
    def speed(self, value: float) -> None:
        with self._cond:
            self._speed = _check_speed(value)
            self._origin = None
            self._cond.notify_all()

    @property
    def paused(self) -> bool:
        return self._paused

    def pause(self) -> None:
        with self._cond:
            if not self._paused:
                self._paused = True
                self._step_to = None

    def resume(self) -> None:
        with self._cond:
            self._paused = False
            self._step_to = None
            self._origin = None
            self._cond.notify_all()

    def step(self, seconds: float | None = None) -> None:
        """While paused, let the clock run ``seconds`` (default ``step``) more, then hold."""
        with self._cond:
            self._paused = True
            base = max(self.runtime.now, self._step_to or 0.0)
            self._step_to = base + (self.step_length if seconds is None else seconds)
            self._cond.notify_all()

    def close(self) -> None:
        """Stop pacing for good: the run goes on as fast as it can."""
        with self._cond:
            self._closed = True
            self._cond.notify_all()

    def until(self) -> bool:
        """The ``until`` callback: waits as needed and returns False (never ends the run)."""
        if not self.enabled:
            return False
        with self._cond:
            while not self._closed:
                now = self.runtime.now
                if self._paused:
                    if self._step_to is not None and now < self._step_to:
                        return False
                    self._cond.wait(0.05)
                    continue
                wall = time.monotonic()
                if self._origin is None:
                    self._origin = (wall, now)
                ahead = (now - self._origin[1]) / self._speed - (wall - self._origin[0])
                if ahead <= 0:
                    if ahead < -0.5:  # far behind (slow callbacks): do not race to catch up
                        self._origin = None
                    return False
                self._cond.wait(min(ahead, 0.05))
        return False


def _check_speed(value: float) -> float:
    try:
        speed = float(value)
    except (TypeError, ValueError):
        raise InvalidArgumentError(f"speed must be a number, not {value!r}") from None
    if not MIN_SPEED <= speed <= MAX_SPEED:
        raise InvalidArgumentError(
            f"speed must be between {MIN_SPEED} and {MAX_SPEED}, not {speed}"
        )
    return speed
