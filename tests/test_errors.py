"""The bindings' one error map: every error is a ``dsh.DshError`` with a standard mixin where
it fits, and a busy port is a ``PortInUseError`` (an ``OSError``) that names the port."""

from __future__ import annotations

import errno
import inspect
import math
import re
import socket
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

import dsh
from dsh import _core, sim

REPO = Path(__file__).resolve().parent.parent

#: Each class of the map and the standard exception callers may catch it as.
MIXINS = {
    dsh.InvalidArgumentError: ValueError,
    dsh.DuplicateSchemaError: ValueError,
    dsh.UnknownSchemaError: KeyError,
    dsh.NoSuchRobotError: IndexError,
    dsh.FileFormatError: ValueError,
    dsh.ClosedError: ValueError,
    dsh.DshOSError: OSError,
    dsh.PortInUseError: OSError,
    dsh.NotFoundError: FileNotFoundError,
    dsh.TimedOutError: TimeoutError,
    dsh.ConnectionFailedError: ConnectionError,
}


def test_every_exception_of_the_bindings_is_a_dsh_error_exported_from_dsh() -> None:
    classes = [
        obj
        for _, obj in inspect.getmembers(_core, inspect.isclass)
        if issubclass(obj, BaseException)
    ]
    assert len(classes) == 15
    for cls in classes:
        assert issubclass(cls, dsh.DshError), cls
        assert cls.__module__ == "dsh._core"
        assert getattr(dsh, cls.__name__) is cls and cls.__name__ in dsh.__all__
    for cls, std in MIXINS.items():
        assert issubclass(cls, std), (cls, std)
    assert issubclass(dsh.SchemaFailure, dsh.DshError)


def test_the_binding_sources_raise_through_the_map_only() -> None:
    """No binding file but errors.rs names a Python exception: they all go through the map."""
    sources = sorted((REPO / "rust" / "dsh-py" / "src").rglob("*.rs"))
    assert len(sources) > 10
    bypass = re.compile(r"new_err\(|pyo3::exceptions::Py(?!KeyboardInterrupt)|create_exception!")
    offenders = [
        f"{path.relative_to(REPO)}:{n}: {line.strip()}"
        for path in sources
        if path.name != "errors.rs"
        for n, line in enumerate(path.read_text().splitlines(), 1)
        if bypass.search(line)
    ]
    assert offenders == []


def test_runtime_errors_keep_their_standard_classes() -> None:
    class Leaf(dsh.MotorSchema):
        pass

    with dsh.Runtime(clock="virtual") as rt:
        rt.add(Leaf("a"))
        with pytest.raises(dsh.UnknownSchemaError) as unknown:
            rt.start("nope")
        assert isinstance(unknown.value, KeyError)
        message = str(unknown.value)  # with the known names (issue 26)
        assert message == 'no schema named "nope" in the pool (a)', "not quoted as a key"
        with pytest.raises(dsh.DuplicateSchemaError, match="already in the pool") as duplicate:
            rt.add(Leaf("a"))
        assert isinstance(duplicate.value, ValueError)
        with pytest.raises(dsh.InvalidArgumentError, match="duration"):
            rt.run(-1.0)
    with pytest.raises(dsh.InvalidArgumentError, match="clock"):
        dsh.Runtime(clock="lunar")  # type: ignore[arg-type]
    with pytest.raises(dsh.InvalidArgumentError, match="NaN"):
        dsh.below("a", "b", math.nan)


def test_simulator_errors_keep_their_standard_classes(tmp_path: Path) -> None:
    with pytest.raises(dsh.NotFoundError, match="nope.map") as missing:
        sim.World(tmp_path / "nope.map")
    assert isinstance(missing.value, FileNotFoundError)
    assert missing.value.errno == errno.ENOENT
    assert missing.value.filename == str(tmp_path / "nope.map")
    bad = tmp_path / "bad.map"
    bad.write_text("hello\n")
    with pytest.raises(dsh.FileFormatError, match="line 1"):
        sim.World(bad)
    world = sim.World()
    with pytest.raises(dsh.NoSuchRobotError) as no_robot:
        world._core.pose(3)
    assert isinstance(no_robot.value, IndexError)
    with pytest.raises(dsh.InvalidArgumentError, match="robot model"):
        world.add_robot("roomba")
    with pytest.raises(dsh.NoSuchRobotError):
        _core.native_sonar_encoders(world._core, 7)


@pytest.fixture
def busy() -> Iterator[int]:
    """A loopback port something else listens on."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        yield s.getsockname()[1]


def _free(port: int) -> bool:
    with socket.socket() as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def _in_use(start: Callable[[], object], port: int) -> dsh.PortInUseError:
    with pytest.raises(dsh.PortInUseError) as caught:
        start()
    e = caught.value
    assert isinstance(e, OSError) and e.errno == errno.EADDRINUSE
    assert (e.host, e.port) == ("127.0.0.1", port)
    assert f"127.0.0.1:{port}" in str(e)
    return e


def test_a_busy_port_is_an_os_error_naming_it_from_every_server(busy: int) -> None:
    """It used to be a ValueError from serve_all and an OSError from PioneerPort."""
    assert "simulator" in str(_in_use(lambda: _core.serve_all(sim_port=busy), busy))
    e = _in_use(lambda: _core.serve_all(sim_port=0, robot_port=busy, camera_port=0), busy)
    assert "otos" in str(e)
    e = _in_use(lambda: _core.serve_all(sim_port=0, robot_port=0, camera_port=busy), busy)
    assert "oculo" in str(e)
    _in_use(lambda: _core.serve_camera(port=busy), busy)
    _in_use(lambda: _core.PioneerPort(port=busy), busy)
    # Robots 0 and 1 would get free ports; robot 2's is the busy one, and is the one named.
    if _free(busy - 2) and _free(busy - 1):
        _in_use(lambda: _core.PioneerPort(port=busy - 2, robots=3), busy)
    with _core.PioneerPort(port=0) as robot:
        host, number = robot.addresses[0]
        _in_use(lambda: _core.serve_robot(f"tcp:{host}:{number}", port=busy), busy)


def test_connections_and_stopped_servers_raise_dsh_errors(busy: int) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        closed_port = s.getsockname()[1]  # bound, never listening: connections are refused
        with pytest.raises(dsh.ConnectionFailedError) as refused:
            _core.OtosConnection(f"127.0.0.1:{closed_port}", timeout=1.0)
    assert isinstance(refused.value, ConnectionError)
    assert refused.value.errno == errno.ECONNREFUSED
    with pytest.raises(dsh.InvalidArgumentError, match="timeout"):
        _core.OtosConnection(f"127.0.0.1:{busy}", timeout=-1.0)
    servers = _core.serve_camera(port=0)
    servers.stop()
    with pytest.raises(dsh.ClosedError) as closed:
        servers.stats()
    assert isinstance(closed.value, ValueError)
    port = _core.PioneerPort(port=0)
    port.stop()
    with pytest.raises(dsh.ClosedError, match="stopped"):
        port.pose(0)
    with pytest.raises(dsh.NotFoundError):
        _core.serve_camera("/nonexistent/frame.ppm", port=0)
    with pytest.raises(dsh.InvalidArgumentError, match="rate"):
        _core.serve_camera(port=0, rate=-1.0)


def test_holding_parameters_of_an_unknown_schema_is_an_unknown_schema_error() -> None:
    with dsh.Runtime(clock="virtual") as rt:
        with pytest.raises(dsh.UnknownSchemaError, match="no schema 'ghost'"):
            rt.fix_params("ghost", speed=0.3)
        with pytest.raises(KeyError):  # and still a KeyError, for callers that catch that
            rt.fix_params("ghost", speed=0.3)
