"""``ServerProcess``: the viewer's own process (``dsh.viewer.server``), started and spoken to.

A live ``View`` and a ``Replay`` both feed the same server over a pipe: it turns snapshots into
scene and panel updates, and the GIL-heavy work never runs in the program's process.
"""

from __future__ import annotations

import os
import secrets
import subprocess
import sys
import tempfile
import threading
import time
from multiprocessing.connection import Listener
from typing import Any, TypeVar

from dsh.errors import DshOSError

START_TIMEOUT = 60.0


class ServerProcess:
    """Starts the server with ``config`` and waits until it serves; OSError when it cannot
    (a port in use, a process that does not start)."""

    def __init__(self, config: dict[str, Any]) -> None:
        self._dir = tempfile.TemporaryDirectory(prefix="dsh-viewer-")
        authkey = secrets.token_bytes(16)
        address = os.path.join(self._dir.name, "pipe")
        self._listener = Listener(address, family="AF_UNIX", authkey=authkey)
        self._conn: Any = None
        self.host = str(config["host"])
        # The server imports this very dsh, wherever it was imported from.
        root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [root, env.get("PYTHONPATH")]))
        # A session of its own: Ctrl-C at the terminal goes to the program alone, which quits
        # in one line; the server ends when the program closes the pipe (or dies).
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "dsh.viewer.server", address],
            stdin=subprocess.PIPE,
            env=env,
            start_new_session=True,
        )
        try:
            assert self._proc.stdin is not None
            self._proc.stdin.write(authkey.hex().encode() + b"\n")
            self._proc.stdin.close()
            self._conn = _accept(self._listener, self._proc)
            self._conn.send(config)
            if not self._conn.poll(START_TIMEOUT):
                raise DshOSError("the viewer's server did not start")
            kind, value = self._conn.recv()
            if kind != "ready":
                raise DshOSError(value)
            self.port = int(value)
        except BaseException:
            self.close()
            raise

    @property
    def url(self) -> str:
        """Where a browser finds it (a wildcard bind is reached on loopback)."""
        host = "127.0.0.1" if self.host in ("0.0.0.0", "") else self.host
        return f"http://{host}:{self.port}"

    def send(self, message: tuple[Any, ...]) -> None:
        self._conn.send(message)

    def poll(self, timeout: float = 0.0) -> bool:
        return bool(self._conn.poll(timeout))

    def recv(self) -> Any:
        return self._conn.recv()

    def close(self) -> None:
        """Tell the server to close, wait for it (killing it after 10 s) and clean up."""
        if self._conn is not None:
            try:
                self._conn.send(("close",))
            except OSError:
                pass
        try:
            self._proc.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
        if self._conn is not None:
            self._conn.close()
            self._conn = None
        self._listener.close()
        self._dir.cleanup()


def _accept(listener: Listener, proc: subprocess.Popen[bytes]) -> Any:
    """The server process's connection; OSError if it exits before connecting."""
    result: list[Any] = []

    def accept() -> None:
        try:
            result.append(listener.accept())
        except OSError:  # closed below: the process never came
            pass

    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    deadline = time.monotonic() + START_TIMEOUT
    while thread.is_alive() and proc.poll() is None and time.monotonic() < deadline:
        thread.join(0.05)
    if not result:
        listener.close()  # ends the accept
        raise DshOSError("the viewer's server process did not connect")
    return result[0]


_S = TypeVar("_S", bound="Served")


class Served:
    """What ``View`` and ``Replay`` share: their server process, its URL and browsers, and
    waiting for ``close()``. A subclass sets ``_server``, ``_clients`` and ``_stop``, and
    defines ``close``."""

    _server: ServerProcess
    _clients: int
    _stop: threading.Event

    @property
    def url(self) -> str:
        return self._server.url

    @property
    def clients(self) -> int:
        """Browsers connected now."""
        return self._clients

    def wait_closed(self) -> None:
        """Block until ``close()`` (or Ctrl-C, in the main thread)."""
        while not self._stop.wait(0.2):
            pass

    def close(self) -> None:
        raise NotImplementedError

    def __enter__(self: _S) -> _S:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
