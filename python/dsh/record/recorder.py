"""``Recorder``: one run written to an MCAP file, off the schemas' path.

The recording itself is Rust (``rust/dsh-record``, bound as ``dsh._core.Recorder``): a
sample only copies the robot's readings, the trace events since the last sample and, less
often, the hierarchy, navigate's plan and a camera frame; a thread of the recorder's own
encodes them and writes the file, so a slow disk never delays a schema turn (when it falls
``backlog`` samples behind, samples are dropped and counted). A simulated robot is read in
Rust; any other robot (``NetworkRobot``, one of yours) through its ``dsh.Robot`` methods.

Samples are taken by the runtime itself (the recorder is a ``dsh_core::Observer``): under
the wall clock by its lane, when the lane is about to sleep, with no thread of the
recorder's own to wake and no interpreter involved for a simulated robot; under the virtual
clock each time the clock passes a sample's time, so the samples fall at the same simulated
times in every run and two recordings of a program compare. ``close()``
(``Runtime.stop()`` calls it, as does leaving the runtime's ``with`` block by an exception
or Ctrl-C) writes the file's index, so that even an interrupted run leaves a complete file.
"""

from __future__ import annotations

import json
import os
import time
from typing import TYPE_CHECKING, Any

from dsh import _core
from dsh.robot import Robot, robot_of
from dsh.robot.native import SimSource, source_of

if TYPE_CHECKING:
    from dsh.pool import Pool

#: The encodings a recording is written in: JSON (the default), or the MCAP ``ros2`` profile.
PROFILES = ("json", "ros2")


class Recorder:
    """Records ``runtime`` and ``robot`` (by default the robot its schemas use) into ``path``.

    ``rate`` (Hz) is how often the robot's readings are sampled (10: the Pioneer's cycle);
    laser scans go at ``laser_rate`` (None: ``rate``; 0: none), the hierarchy and navigate's
    plan at ``hierarchy_rate`` and camera frames (JPEG) at ``camera_rate`` (0: none). ``world``
    (a ``dsh.sim.World``; by default the robot's) gives the map, written once. ``profile`` is
    ``"json"`` (JSON messages, Foxglove's schemas) or ``"ros2"`` (the MCAP ``ros2`` profile:
    CDR messages with ``ros2msg`` schemas on the topics of ``dsh serve --ros2``, which
    ``ros2 bag`` and rosbags read; docs/recording.md). Raises OSError when the file cannot be
    created and ValueError (``InvalidArgumentError``) for rates out of range or an unknown
    profile."""

    def __init__(
        self,
        runtime: Pool,
        path: str | os.PathLike[str],
        robot: Robot | None = None,
        *,
        world: Any = None,
        rate: float = 10.0,
        laser_rate: float | None = None,
        hierarchy_rate: float = 2.5,
        camera_rate: float = 0.2,
        navigate: str = "navigate",
        backlog: int = 1000,
        profile: str = "json",
    ) -> None:
        if profile not in PROFILES:
            raise _core.InvalidArgumentError(
                f"profile must be one of {', '.join(PROFILES)}, not {profile!r}"
            )
        self.path = os.fspath(path)
        self.profile = profile
        self.runtime = runtime
        self._options: dict[str, Any] = dict(
            rate=rate,
            laser_rate=laser_rate,
            hierarchy_rate=hierarchy_rate,
            camera_rate=camera_rate,
            navigate=navigate,
            backlog=backlog,
            profile=profile,
        )
        self._robot, self._world = robot, world
        self._native: _core.Recorder | None = None
        self._closed = False
        if robot is not None or robot_of(runtime) is not None:
            self._begin()
        else:
            # The schemas that hold the robot are added later: begin at the first run, but
            # let a path that cannot be written fail here, at once.
            open(self.path, "wb").close()  # noqa: SIM115 - only a check

    def _begin(self) -> _core.Recorder:
        if self._native is not None:
            return self._native
        robot = self._robot if self._robot is not None else robot_of(self.runtime)
        world = self._world if self._world is not None else getattr(robot, "world", None)
        metadata = {
            "clock": self.runtime.clock,
            "seed": str(self.runtime.seed),
            "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "sonar_poses": "null" if robot is None else json.dumps(robot.sonar_poses().tolist()),
            "true_pose": json.dumps(callable(getattr(robot, "true_pose", None))),
            "profile": self.profile,
        }
        source: Any = robot
        core = None if world is None else world.core
        # A robot of the simulator (of this world) is recorded in Rust, by its index.
        native = source_of(robot)
        if isinstance(native, SimSource) and (core is None or core is native.world):
            source, core = native.index, native.world
        self._native = _core.Recorder(
            self.path,
            self.runtime._core,  # type: ignore[attr-defined]
            source,
            world=core,
            metadata=metadata,
            **self._options,
        )
        return self._native

    @property
    def counts(self) -> dict[str, int]:
        """Messages written per topic so far."""
        return {} if self._native is None else self._native.counts()

    @property
    def dropped(self) -> int:
        """Samples dropped because the writer fell behind (a slow disk)."""
        return 0 if self._native is None else self._native.dropped

    @property
    def busy(self) -> float:
        """CPU seconds spent so far taking samples and encoding and writing them: what recording
        costs the process (``dsh bench record`` reports it as a share of the run's CPU)."""
        return 0.0 if self._native is None else self._native.busy

    @property
    def errors(self) -> int:
        """Readings or messages that could not be read, encoded or written."""
        return 0 if self._native is None else self._native.errors

    # -- as the runtime's observer (``Runtime.observe``): the runtime's core takes the samples

    #: No calls between steps: a wall-clock run keeps its rare wake-ups.
    polls = False

    def before_run(self) -> None:
        if not self._closed:
            self._begin()

    def between_steps(self) -> bool:
        return False

    def stopped(self) -> None:
        self.close()

    def close(self) -> None:
        """Finish the file: what is queued, then its summary and index; idempotent."""
        if self._closed:
            return
        self._closed = True
        if self._native is not None:
            self._native.close()
