"""``dsh serve`` as a subprocess and ``dsh.robot.NetworkRobot`` in-process, over loopback.

Short wall-clock tests that check values (formats, units, signs, stops), not timing.
"""

from __future__ import annotations

import math
import queue
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from dsh import _core
from dsh.robot import NetworkRobot, SimRobot, open_robot

ADDRESS = re.compile(r"^(sim|robot|camera) \(.*\): ([\d.]+):(\d+)$")


def _reader(stream, lines: queue.Queue[str]) -> None:
    for line in stream:
        lines.put(line)


class Served:
    """A ``dsh serve ...`` subprocess and the addresses it printed, by part."""

    def __init__(self, args: list[str], parts: int) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "dsh.cli", "serve", *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        self.lines: queue.Queue[str] = queue.Queue()
        self.reader = threading.Thread(
            target=_reader, args=(self.proc.stdout, self.lines), daemon=True
        )
        self.reader.start()
        self.addresses: dict[str, tuple[str, int]] = {}
        deadline = time.monotonic() + 60
        while len(self.addresses) < parts:
            try:
                line = self.lines.get(timeout=0.2)
            except queue.Empty:
                if self.proc.poll() is not None:
                    err = self.proc.stderr.read() if self.proc.stderr else ""
                    self.close()
                    pytest.fail(f"dsh serve exited with {self.proc.returncode}: {err}")
                if time.monotonic() > deadline:
                    self.close()
                    pytest.fail("dsh serve printed no addresses within 60 s")
                continue
            m = ADDRESS.match(line.strip())
            if m:
                self.addresses[m.group(1)] = (m.group(2), int(m.group(3)))

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(timeout=10)
        self.reader.join(timeout=5)
        for pipe in (self.proc.stdout, self.proc.stderr):
            if pipe is not None:
                pipe.close()


def serve_process(args: list[str], parts: int) -> Iterator[Served]:
    served = Served(args, parts)
    try:
        yield served
    finally:
        served.close()


@pytest.fixture
def served() -> Iterator[Served]:
    """``dsh serve`` with every port free-picked."""
    yield from serve_process(["--sim-port", "0", "--robot-port", "0", "--camera-port", "0"], 3)


class Lines:
    """A JDE client over a plain socket: the name, then lines; raw bytes for images."""

    def __init__(self, address: tuple[str, int], name: bytes = b"pytest") -> None:
        self.sock = socket.create_connection(address, timeout=5)
        self.sock.sendall(name.ljust(20, b"\0"))
        self.buf = b""

    def send(self, text: str) -> None:
        self.sock.sendall(text.encode() + b"\n")

    def _fill(self) -> None:
        chunk = self.sock.recv(65536)
        if not chunk:
            raise ConnectionError("server closed")
        self.buf += chunk

    def line(self) -> str:
        while b"\n" not in self.buf:
            self._fill()
        line, _, self.buf = self.buf.partition(b"\n")
        return line.decode()

    def line_of(self, code: int) -> list[str]:
        for _ in range(1000):
            fields = self.line().split()
            if fields and fields[0] == str(code):
                return fields
        raise AssertionError(f"no line {code} among 1000")

    def raw(self, n: int) -> bytes:
        while len(self.buf) < n:
            self._fill()
        data, self.buf = self.buf[:n], self.buf[n:]
        return data

    def close(self) -> None:
        self.sock.close()


def test_serve_prints_three_addresses_and_serves_both_protocols(served: Served) -> None:
    assert set(served.addresses) == {"sim", "robot", "camera"}
    assert all(host == "127.0.0.1" for host, _ in served.addresses.values())
    otos = Lines(served.addresses["robot"])
    oculo = Lines(served.addresses["camera"])
    try:
        otos.send("11")
        fields = otos.line_of(10)
        assert len(fields) == 6
        # x, y in mm with one decimal; theta in degrees with five; time in us.
        assert re.fullmatch(r"-?\d+\.\d", fields[2]) and re.fullmatch(r"-?\d+\.\d{5}", fields[4])
        later = otos.line_of(10)
        assert int(later[1]) > int(fields[1]) and int(later[5]) > int(fields[5])
        oculo.send("1017 0")
        header = oculo.line().split()
        assert header[0] == "1018" and header[2:] == ["0", "320", "240", "3"]
        image = np.frombuffer(oculo.raw(230_400), dtype=np.uint8).reshape(240, 320, 3)
        # The simulated floor is brown, R > B: on the wire it is B, G, R.
        assert image[-1, 160, 2] > image[-1, 160, 0]
        # JDE's 180 laser readings by default (the simulator's 181st beam is dropped).
        otos.send("27")
        assert len(otos.line_of(26)) == 2 + 180
        otos.send("0")
        oculo.send("1000")
    finally:
        otos.close()
        oculo.close()
    assert served.proc.poll() is None


def test_serve_paces_the_camera_at_rate_and_sends_181_laser_readings_with_laser_181() -> None:
    ports = ["--sim-port", "0", "--robot-port", "0", "--camera-port", "0"]
    for served in serve_process([*ports, "--rate", "10", "--laser-181"], 3):
        otos = Lines(served.addresses["robot"])
        oculo = Lines(served.addresses["camera"])
        try:
            otos.send("27")
            assert len(otos.line_of(26)) == 2 + 181
            tags = []
            start = time.monotonic()
            for _ in range(4):
                oculo.send("1017 0")
                header = oculo.line().split()
                assert header[0] == "1018"
                oculo.raw(230_400)
                tags.append(int(header[1]))
            # Asked for greedily, four frames of a 10 Hz camera come in four periods: the last
            # at least two periods after the first (which may come at the end of its period).
            assert time.monotonic() - start >= 0.19
            assert tags == sorted(set(tags))
        finally:
            otos.close()
            oculo.close()


def test_serve_stops_on_ctrl_c(served: Served) -> None:
    served.proc.send_signal(signal.SIGINT)
    assert served.proc.wait(timeout=10) == 130


def test_serve_robot_alone_against_a_pioneer_port() -> None:
    with _core.PioneerPort(port=0, model="p3dx") as port:
        host, number = port.addresses[0]
        for served in serve_process(["robot", "--robot", f"tcp:{host}:{number}", "--port", "0"], 1):
            otos = Lines(served.addresses["robot"])
            try:
                otos.send("2")
                fields = otos.line_of(1)
                pairs = list(zip(fields[2::2], fields[3::2], strict=True))
                assert pairs and all(0 <= int(i) < 16 and float(mm) > 0 for i, mm in pairs)
                x0 = port.pose(0)[0]
                deadline = time.monotonic() + 10
                while port.pose(0)[0] < x0 + 0.1 and time.monotonic() < deadline:
                    otos.send("22 300.0 0.0")
                    otos.send("23 0.0 0.0")
                    time.sleep(0.1)
                assert port.pose(0)[0] >= x0 + 0.1, "the robot never drove"
            finally:
                otos.close()


def test_serve_camera_alone_serves_a_file(tmp_path) -> None:
    ppm = tmp_path / "two.ppm"
    ppm.write_bytes(b"P6\n2 1\n255\n" + bytes([200, 10, 20, 30, 40, 250]))
    for served in serve_process(["camera", "--source", str(ppm), "--port", "0"], 1):
        oculo = Lines(served.addresses["camera"])
        try:
            for _ in range(2):
                oculo.send("1019 0")
                header = oculo.line().split()
                assert header[0] == "1020" and header[3:] == ["2", "1", "3"]
                assert oculo.raw(6) == bytes([20, 10, 200, 250, 40, 30])
        finally:
            oculo.close()


def test_serve_reports_bad_options() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "dsh.cli", "serve", "robot", "--port", "0"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 1 and "--robot" in result.stderr
    result = subprocess.run(
        [sys.executable, "-m", "dsh.cli", "serve", "camera", "--source", "/nonexistent.png"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 1 and "dsh serve:" in result.stderr
    result = subprocess.run(
        [sys.executable, "-m", "dsh.cli", "serve", "camera", "--rate", "-1"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2 and "--rate" in result.stderr


def test_bench_camera_prints_the_paced_and_unpaced_figures(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from dsh.benchmarks import camera

    assert camera.run(["--budget", "0.3", "--source", "pattern"]) == 0
    out = capsys.readouterr().out
    assert "1 greedy client" in out and "4 greedy clients" in out
    assert out.count("server CPU") == 2 and "unpaced (rate 0)" in out


@pytest.fixture
def side() -> Iterator[_core.Servers]:
    with _core.serve_all(sim_port=0, robot_port=0, camera_port=0, watchdog=0.5) as s:
        yield s


def _spec(side: _core.Servers) -> str:
    a = side.addresses
    return "otos://{}:{}+oculo://{}:{}".format(*a["robot"], *a["camera"])


def test_network_robot_reads_sensors_in_si_units(side: _core.Servers) -> None:
    with open_robot(_spec(side)) as robot:
        assert isinstance(robot, NetworkRobot)
        odo = robot.odometry()
        assert abs(odo.x) < 0.01 and abs(odo.y) < 0.01
        deadline = time.monotonic() + 5
        while (robot.sonar() >= 5.0).all() and time.monotonic() < deadline:
            time.sleep(0.05)
        sonar = robot.sonar()
        assert sonar.shape == (16,) and ((sonar > 0.1) & (sonar <= 5.0)).all()
        assert (sonar < 5.0).any()
        assert robot.sonar_poses().shape == (16, 3)
        deadline = time.monotonic() + 5
        while robot.laser() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        laser = robot.laser()
        assert laser is not None and laser.shape == (180,)
        assert ((laser > 0.1) & (laser <= 8.0)).all()
        bumpers = robot.bumpers()
        assert bumpers.dtype == bool and bumpers.shape == (10,) and not bumpers.any()
        image = robot.camera()
        assert image is not None and image.shape == (240, 320, 3) and image.dtype == np.uint8
        # RGB again: the brown floor has R > B.
        assert image[-1, 160, 0] > image[-1, 160, 2]
        assert not robot.stalled()


def test_network_robot_drives_and_turns_counter_clockwise(side: _core.Servers) -> None:
    x0, y0, th0 = side.pose()
    with NetworkRobot(*_spec(side).split("+")) as robot:
        robot.set_velocity(0.3, 0.0)
        deadline = time.monotonic() + 10
        while robot.odometry().x < 0.2 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert robot.odometry().x >= 0.2
        assert math.hypot(side.pose()[0] - x0, side.pose()[1] - y0) > 0.15
        # Held well past the 0.5 s watchdog: the network robot resends every 100 ms.
        time.sleep(1.0)
        assert robot.odometry().x > 0.4
        robot.set_velocity(0.0, 0.6)
        deadline = time.monotonic() + 10
        while robot.odometry().theta < 0.5 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert robot.odometry().theta >= 0.5
        assert side.pose()[2] - th0 > 0.4, "positive w turns left"
    # Closing stops the robot.
    time.sleep(1.0)
    p = side.pose()
    time.sleep(0.5)
    assert side.pose() == p
    stats = side.stats()["robot"]
    assert stats["goodbyes"] >= 1 and stats["link"]["connected"]


def test_a_silent_otos_client_is_stopped_by_the_watchdog(side: _core.Servers) -> None:
    a = side.addresses["robot"]
    otos = _core.OtosConnection("{}:{}".format(*a))
    try:
        otos.drive(300.0, 0.0)
        time.sleep(2.0)
        p = side.pose()
        time.sleep(0.5)
        assert side.pose() == p
        assert side.stats()["robot"]["link"]["watchdog_stops"] == 1
    finally:
        otos.close()


def test_open_robot_switches_backend_by_configuration(side: _core.Servers) -> None:
    sim = open_robot("sim")
    try:
        assert isinstance(sim, SimRobot)
    finally:
        sim.close()
    with open_robot(_spec(side).split("+")[0]) as robot:
        assert isinstance(robot, NetworkRobot) and robot.camera() is None
    with pytest.raises(ValueError):
        open_robot("udp://nowhere")
    with pytest.raises(OSError):
        NetworkRobot("otos://127.0.0.1:1", None, timeout=0.5)


def test_the_simulated_camera_pans_with_the_pantilt_unit(side: _core.Servers) -> None:
    a = side.addresses["camera"]
    oculo = _core.OculoConnection("{}:{}".format(*a))
    try:
        _, ahead = oculo.image("sif")
        oculo.pantilt(90.0, 0.0, (150.0, 150.0))
        reading = oculo.pantilt_reading(after=0, timeout=2.0)
        deadline = time.monotonic() + 5
        while reading is not None and reading[1] < 90.0 and time.monotonic() < deadline:
            reading = oculo.pantilt_reading(after=reading[0], timeout=2.0)
        assert reading is not None and reading[1] == 90.0 and reading[2] == 0.0
        _, left = oculo.image("sif")
        assert ahead.shape == left.shape == (240, 320, 3)
        assert np.abs(ahead.astype(int) - left.astype(int)).mean() > 1.0, "the view turned"
        oculo.pantilt(0.0, 0.0)
        deadline = time.monotonic() + 5
        while reading[1] > 0.0 and time.monotonic() < deadline:
            reading = oculo.pantilt_reading(after=reading[0], timeout=2.0) or reading
        _, back = oculo.image("sif")
        # The sensor noise of the simulator does not reach the camera: the same view again.
        assert np.array_equal(back, ahead)
    finally:
        oculo.close()


def test_a_schema_program_runs_on_the_servers_by_configuration(side: _core.Servers) -> None:
    """examples/followwall.py, unchanged, driving the robot behind dsh serve."""
    example = Path(__file__).resolve().parent.parent / "examples" / "followwall.py"
    x0, y0, th0 = side.pose()
    result = subprocess.run(
        [sys.executable, str(example), "--robot", _spec(side), "--duration", "3"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 0, result.stderr
    assert "followed walls for" in result.stdout
    x, y, th = side.pose()
    # Depending on which corridor wall its sonar finds closest, followwall either drives off
    # along it or first turns round on the spot to put it on its left: either moves the robot.
    turned = abs(math.atan2(math.sin(th - th0), math.cos(th - th0)))
    assert math.hypot(x - x0, y - y0) > 0.1 or turned > 0.5, "the behaviour drove the robot"


def _pump(read, write) -> None:
    """Copies bytes until either side fails (the bridge below is torn down by closing both)."""
    try:
        while data := read():
            write(data)
    except OSError:
        pass


def test_the_robot_server_drives_a_robot_on_a_serial_line() -> None:
    """A pseudo-terminal bridged to the simulator's Pioneer port stands in for the robot's
    serial port: otos opens it with ``serial:``, sets it raw and runs the whole P2OS session
    over it."""
    import os
    import pty

    master, slave = pty.openpty()
    tty = os.ttyname(slave)
    with _core.PioneerPort(port=0, model="p3dx") as port:
        link = socket.create_connection(port.addresses[0], timeout=5)
        link.settimeout(None)
        pumps = [
            threading.Thread(target=_pump, args=(lambda: os.read(master, 4096), link.sendall)),
            threading.Thread(
                target=_pump, args=(lambda: link.recv(4096), lambda d: os.write(master, d))
            ),
        ]
        for t in pumps:
            t.start()
        try:
            with _core.serve_robot(f"serial:{tty}:9600", port=0) as servers:
                otos = _core.OtosConnection("{}:{}".format(*servers.addresses["robot"]))
                try:
                    otos.subscribe(["encoders"])
                    assert otos.state(after=0, timeout=5.0)["encoders"] is not None
                    x0 = port.pose(0)[0]
                    deadline = time.monotonic() + 10
                    while port.pose(0)[0] < x0 + 0.1 and time.monotonic() < deadline:
                        otos.drive(300.0, 0.0)
                        time.sleep(0.1)
                    assert port.pose(0)[0] >= x0 + 0.1, "the robot never drove"
                    assert servers.stats()["robot"]["link"]["subclass"] == "p3dx"
                finally:
                    otos.close()
        finally:
            link.shutdown(socket.SHUT_RDWR)
            link.close()
            os.close(master)
            os.close(slave)
            for t in pumps:
                t.join(timeout=5)
