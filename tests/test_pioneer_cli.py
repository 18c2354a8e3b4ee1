"""``dsh sim`` as a subprocess, spoken to over loopback with a minimal P2OS client written here."""

from __future__ import annotations

import queue
import re
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Iterator

import pytest

ADDRESS = re.compile(r"robot (\d+) \((\w+)\): ([\d.]+):(\d+)")


def checksum(body: bytes) -> int:
    total = 0
    for i in range(0, len(body) - 1, 2):
        total = (total + (body[i] << 8 | body[i + 1])) & 0xFFFF
    if len(body) % 2:
        total ^= body[-1]
    return total


def packet(command: int, arg: int | None = None) -> bytes:
    body = bytes([command])
    if arg is not None:
        body += bytes([0x3B if arg >= 0 else 0x1B]) + struct.pack("<H", abs(arg))
    return bytes([0xFA, 0xFB, len(body) + 2]) + body + struct.pack(">H", checksum(body))


class P2osClient:
    """Sends commands; reads checked packets (type, payload) with bounded waits."""

    def __init__(self, host: str, port: int) -> None:
        self.sock = socket.create_connection((host, port), timeout=2)
        self.buf = b""

    def send(self, command: int, arg: int | None = None) -> None:
        self.sock.sendall(packet(command, arg))

    def recv(self, timeout: float = 2.0) -> tuple[int, bytes]:
        deadline = time.monotonic() + timeout
        while True:
            start = self.buf.find(b"\xfa\xfb")
            if start >= 0 and len(self.buf) >= start + 3:
                end = start + 3 + self.buf[start + 2]
                if len(self.buf) >= end:
                    body, sent = self.buf[start + 3 : end - 2], self.buf[end - 2 : end]
                    self.buf = self.buf[end:]
                    assert struct.unpack(">H", sent)[0] == checksum(body), "bad checksum"
                    return body[0], body[1:]
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("no packet")
            self.sock.settimeout(left)
            chunk = self.sock.recv(4096)
            if not chunk:
                raise ConnectionError("server closed")
            self.buf += chunk

    def sip(self) -> dict[str, int]:
        for _ in range(100):
            kind, payload = self.recv()
            if kind in (0x32, 0x33):
                x, y, th, left, right = struct.unpack_from("<HHhhh", payload)
                return {"x": x, "y": y, "th": th, "left": left, "right": right}
        raise AssertionError("no SIP among 100 packets")

    def close(self) -> None:
        self.sock.close()


def _reader(stream, lines: queue.Queue[str]) -> None:
    for line in stream:
        lines.put(line)


@pytest.fixture
def sim() -> Iterator[tuple[subprocess.Popen[str], list[tuple[str, int]]]]:
    """``dsh sim`` with two p3dx robots on free ports, and the addresses it printed."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "dsh.cli", "sim", "--port", "0", "--robots", "2", "--model", "p3dx"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    lines: queue.Queue[str] = queue.Queue()
    reader = threading.Thread(target=_reader, args=(proc.stdout, lines), daemon=True)
    reader.start()
    addresses: list[tuple[str, int]] = []
    try:
        deadline = time.monotonic() + 60
        while len(addresses) < 2:
            try:
                line = lines.get(timeout=0.2)
            except queue.Empty:
                if proc.poll() is not None:
                    assert proc.stderr is not None
                    pytest.fail(f"dsh sim exited with {proc.returncode}: {proc.stderr.read()}")
                if time.monotonic() > deadline:
                    pytest.fail("dsh sim printed no addresses within 60 s")
                continue
            m = ADDRESS.match(line)
            if m:
                assert m.group(2) == "p3dx"
                addresses.append((m.group(3), int(m.group(4))))
        yield proc, addresses
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=10)
        reader.join(timeout=5)
        assert proc.stdout is not None and proc.stderr is not None
        proc.stdout.close()
        proc.stderr.close()


def test_sim_serves_each_robot_over_p2os(sim) -> None:
    proc, addresses = sim
    assert addresses[0][0] == "127.0.0.1"
    assert addresses[0][1] != addresses[1][1]
    client = P2osClient(*addresses[1])
    try:
        for k in (0, 1):
            client.send(k)
            assert client.recv() == (k, b"")
        client.send(2)
        kind, payload = client.recv()
        assert kind == 0x02
        assert payload.split(b"\0")[:3] == [b"MobileSim", b"Pioneer", b"p3dx"]
        client.send(1, 1)  # OPEN 1
        client.send(4, 1)  # ENABLE 1
        first = client.sip()
        assert (first["x"], first["y"]) == (0, 0)
        deadline = time.monotonic() + 10
        moving = False
        while time.monotonic() < deadline and not moving:
            client.send(11, 250)  # VEL 250 mm/s, refreshed as ARIA does
            sip = client.sip()
            moving = sip["left"] > 0 and sip["right"] > 0 and 0 < sip["x"] < 0x4000
        assert moving, "robot 1 never drove"
        client.send(4, 0)  # ENABLE 0
        client.send(2, 1)  # CLOSE 1
        with pytest.raises(ConnectionError):
            for _ in range(100):
                client.recv()
    finally:
        client.close()
    assert proc.poll() is None, "dsh sim exited"


def true_pose(client: P2osClient) -> tuple[int, int, int]:
    """SIM_STAT 1 (237) and the SIMSTAT (0x62) answer, read as ARIA's ArSimUtil reads it."""
    client.send(237, 1)
    for _ in range(100):
        kind, payload = client.recv()
        if kind == 0x62:
            _flags, _sim, _real, _last, x, y, _z, th = struct.unpack_from("<xxIHHHiiii", payload)
            return x, y, th
    raise AssertionError("no SIMSTAT among 100 packets")


def test_sim_places_each_robot_on_a_free_spot_and_reports_its_true_pose(sim) -> None:
    _, addresses = sim
    poses = []
    for address in addresses:
        client = P2osClient(*address)
        try:
            for k in (0, 1):
                client.send(k)
                assert client.recv() == (k, b"")
            client.send(2)
            assert client.recv()[0] == 0x02
            client.send(1, 1)  # OPEN 1
            poses.append(true_pose(client))
            client.send(2, 1)  # CLOSE 1
        finally:
            client.close()
    (x0, y0, th0), (x1, y1, th1) = poses
    # The built-in office's RobotHome is (1500, 6000, 0); its north wall is at y = 7000.
    assert (x0, y0, th0) == (1500, 6000, 0)
    assert th1 == th0
    assert ((x1 - x0) ** 2 + (y1 - y0) ** 2) ** 0.5 >= 400, poses
    assert y1 < 7000 - 250, f"robot 1 in the north wall: {poses}"


def test_sim_stops_on_ctrl_c(sim) -> None:
    proc, _ = sim
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=10) == 130


def test_sim_reports_a_missing_map(tmp_path) -> None:
    missing = str(tmp_path / "none.map")
    result = subprocess.run(
        [sys.executable, "-m", "dsh.cli", "sim", "--port", "0", "--map", missing],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 1
    assert "dsh sim:" in result.stderr and "map" in result.stderr
