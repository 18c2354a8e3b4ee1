"""The viewer's own process: the viser server, the scene and the panels, fed over a pipe.

It runs apart from the robot program so that building and sending the browser's updates never
holds the program's GIL. ``View`` starts it with ``python -m dsh.viewer.server ADDRESS``
(the authentication key on standard input) and they exchange tuples:

- to the server: ``("snap", Snapshot, clock, paused)``, ``("notify", client_id, text)``,
  ``("reset",)`` (a replay jumped in time: forget the trail and the panels' history),
  ``("close",)``;
- from it: ``("ready", port)`` or ``("failed", message)`` once, then ``("clients", n)``,
  ``("error", text)``, the controls ``("pause",)``, ``("resume",)``, ``("step",)``,
  ``("speed", x)``, a replay's ``("seek", t)``, and goals ``("goal_text", text, client_id)``,
  ``("goal_xy", x, y, client_id)``.
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import threading
import traceback
from multiprocessing.connection import Client, Connection
from typing import Any

MAX_ERRORS_REPORTED = 3


class Sender:
    """Sends on the connection from any thread: viser runs callbacks on a pool of its own."""

    def __init__(self, conn: Connection) -> None:
        self._conn = conn
        self._lock = threading.Lock()

    def __call__(self, message: tuple[Any, ...]) -> None:
        with self._lock:
            self._conn.send(message)


class RemoteControls:
    """The run controls as the panels see them: each change is sent to the program."""

    def __init__(self, send: Sender, enabled: bool, speed: float) -> None:
        self._send = send
        self.enabled = enabled
        self._speed = speed

    @property
    def speed(self) -> float:
        return self._speed

    @speed.setter
    def speed(self, value: float) -> None:
        self._speed = value
        self._send(("speed", float(value)))

    def pause(self) -> None:
        self._send(("pause",))

    def resume(self) -> None:
        self._send(("resume",))

    def step(self) -> None:
        self._send(("step",))

    def seek(self, t: float) -> None:
        self._send(("seek", float(t)))


def serve(conn: Connection, config: dict[str, Any]) -> None:
    """Build the server from ``config`` and serve until told to close or the program goes."""
    import viser

    from dsh.viewer.geometry import floor_hit
    from dsh.viewer.panels import Panels
    from dsh.viewer.scene import Scene

    send = Sender(conn)
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # viser's banner: View prints the url
            server = viser.ViserServer(host=config["host"], port=config["port"], verbose=False)
    except OSError as e:
        send(("failed", f"cannot serve on {config['host']}:{config['port']}: {e}"))
        return
    try:
        cam = server.initial_camera
        cam.look_at, cam.position, cam.up = config["camera"]
        scene = Scene(server, **config["scene"])
        controls = RemoteControls(send, config["virtual"], config["speed"])
        panels = Panels(
            server,
            controls,
            set_goal=lambda text, cid: send(("goal_text", text, cid)),
            replay=config.get("replay"),
        )

        @server.scene.on_click()
        def _(event: Any) -> None:
            hit = floor_hit(event.ray_origin, event.ray_direction)
            if hit is None:
                event.client.add_notification("Goal", "not set: the click missed the floor")
            else:
                send(("goal_xy", hit[0], hit[1], event.client_id))

        send(("ready", server.get_port()))
        _loop(conn, send, server, scene, panels)
    finally:
        with contextlib.redirect_stdout(io.StringIO()):
            server.stop()


def _loop(conn: Connection, send: Sender, server: Any, scene: Any, panels: Any) -> None:
    clients = 0
    errors = 0
    while True:
        now = len(server.get_clients())
        if now != clients:
            clients = now
            send(("clients", clients))
        if not conn.poll(0.05):
            continue
        message = conn.recv()
        kind = message[0]
        if kind == "close":
            return
        try:
            if kind == "snap":
                _, snap, clock, paused = message
                with server.atomic():
                    scene.update(snap)
                    panels.update(snap, clock, paused)
            elif kind == "reset":
                scene.clear_trail()
                panels.reset()
            elif kind == "notify":
                _, client_id, text = message
                client = server.get_clients().get(client_id)
                if client is not None:
                    client.add_notification("Goal", text, auto_close_seconds=4.0)
        except Exception:  # one bad update must not end the view
            errors += 1
            if errors <= MAX_ERRORS_REPORTED:
                send(("error", traceback.format_exc()))


def main(argv: list[str]) -> int:
    # The robot program comes first: on a busy machine the view is the one to lag.
    os.nice(10)
    address = argv[0]
    authkey = bytes.fromhex(sys.stdin.readline().strip())
    try:
        conn = Client(address, authkey=authkey)
    except OSError as e:
        print(f"dsh viewer: cannot reach the program at {address}: {e}", file=sys.stderr)
        return 1
    with conn:
        try:
            config = conn.recv()
            serve(conn, config)
        except (EOFError, BrokenPipeError, ConnectionResetError):
            pass  # the program ended: so does its view
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
