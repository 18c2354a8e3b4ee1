//! Python exceptions of `dsh._core`, and the one map from Rust errors to them.
//!
//! ## Guide
//!
//! Every error the bindings raise is a `dsh.DshError` subclass; those that fit a standard
//! exception also derive from it (`UnknownSchemaError(DshError, KeyError)`), so code written
//! `except KeyError` keeps working. The classes are listed once, in [`CLASSES`]; the Rust
//! errors they stand for are the variants of [`Error`], and `From<Error> for PyErr` is the one
//! place that decides which class each becomes. Binding code never names a Python exception:
//!
//! - a Rust error of another crate (`dsh_core::Error`, `SimError`, `MapError`,
//!   `LocalizeError`, `RecordError`) goes through [`to_py`], a recording's `RecordError`
//!   through [`recording`] (with its file), the Pioneer port's `ServeError` through [`serve`]
//!   (with where it was to listen) and a camera image's `ImageError` through [`image`];
//! - a bad argument is [`invalid`], a use after `stop()`/`close()` is [`closed`], a missing robot
//!   is [`no_robot`], a broken invariant of the bindings is [`internal`];
//! - an I/O error gets its context with [`io`] (what was being done, and the file if any) or
//!   [`listen`] (the address a server was binding, so a busy port is named).
//!
//! To add an error: a variant of [`Error`] (or of the crate's own error type), its arm in
//! `Error::classify`, and, if it needs a class of its own, a [`Class`] with its entry in
//! [`CLASSES`], the stub (`python/dsh/_core.pyi`) and the export in `python/dsh/__init__.py`.
//! Python exceptions raised by user callbacks (`until`, `on_error`) pass through unchanged.
//!
//! The classes are made here, in the extension, rather than in Python and imported: the map and
//! the classes it raises stay in one file, and `dsh._core` is complete on its own (stubtest
//! checks it as it is). pyo3's `create_exception!` takes a single base, so each class is made
//! at module initialisation the way a `class` statement makes one, with `type(name, bases,
//! namespace)`.

use std::fmt;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

use pyo3::exceptions::{
    PyBaseException, PyConnectionError, PyException, PyFileNotFoundError, PyIndexError, PyKeyError,
    PyOSError, PyTimeoutError, PyValueError,
};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

/// The exception classes of `dsh._core`, in the order of [`CLASSES`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Class {
    Dsh,
    InvalidArgument,
    DuplicateSchema,
    UnknownSchema,
    NoSuchRobot,
    FileFormat,
    SchemaBusy,
    NotAllowed,
    Stopped,
    Closed,
    Os,
    PortInUse,
    NotFound,
    TimedOut,
    ConnectionFailed,
}

/// The standard exception a class also derives from.
#[derive(Clone, Copy)]
#[allow(clippy::enum_variant_names)] // Python's own names for them
enum Std {
    ValueError,
    KeyError,
    IndexError,
    OSError,
    FileNotFoundError,
    TimeoutError,
    ConnectionError,
}

impl Std {
    fn get(self, py: Python<'_>) -> Bound<'_, PyType> {
        match self {
            Std::ValueError => py.get_type::<PyValueError>(),
            Std::KeyError => py.get_type::<PyKeyError>(),
            Std::IndexError => py.get_type::<PyIndexError>(),
            Std::OSError => py.get_type::<PyOSError>(),
            Std::FileNotFoundError => py.get_type::<PyFileNotFoundError>(),
            Std::TimeoutError => py.get_type::<PyTimeoutError>(),
            Std::ConnectionError => py.get_type::<PyConnectionError>(),
        }
    }
}

struct Spec {
    class: Class,
    name: &'static str,
    /// The dsh class it derives from (`Exception` for the root).
    parent: Option<Class>,
    mixin: Option<Std>,
    doc: &'static str,
}

/// Every class, each after its parent.
const CLASSES: &[Spec] = &[
    Spec {
        class: Class::Dsh,
        name: "DshError",
        parent: None,
        mixin: None,
        doc: "Base class of every error dsh raises.",
    },
    Spec {
        class: Class::InvalidArgument,
        name: "InvalidArgumentError",
        parent: Some(Class::Dsh),
        mixin: Some(Std::ValueError),
        doc: "An argument is out of range or malformed (a period, a mode, an address ...).",
    },
    Spec {
        class: Class::DuplicateSchema,
        name: "DuplicateSchemaError",
        parent: Some(Class::Dsh),
        mixin: Some(Std::ValueError),
        doc: "A schema with that name is already in the pool.",
    },
    Spec {
        class: Class::UnknownSchema,
        name: "UnknownSchemaError",
        parent: Some(Class::Dsh),
        mixin: Some(Std::KeyError),
        doc: "No schema with that name in the pool.",
    },
    Spec {
        class: Class::NoSuchRobot,
        name: "NoSuchRobotError",
        parent: Some(Class::Dsh),
        mixin: Some(Std::IndexError),
        doc: "No robot with that index in the world.",
    },
    Spec {
        class: Class::FileFormat,
        name: "FileFormatError",
        parent: Some(Class::Dsh),
        mixin: Some(Std::ValueError),
        doc: "A file (an ARIA map, a camera image) is malformed or too large; the message \
              names the line when there is one.",
    },
    Spec {
        class: Class::SchemaBusy,
        name: "SchemaBusyError",
        parent: Some(Class::Dsh),
        mixin: None,
        doc: "A motor schema is already awake under another parent (one level at a time).",
    },
    Spec {
        class: Class::NotAllowed,
        name: "NotAllowedError",
        parent: Some(Class::Dsh),
        mixin: None,
        doc: "The schema may not do this in its current state (e.g. wake others while not \
              ACTIVE).",
    },
    Spec {
        class: Class::Stopped,
        name: "StoppedError",
        parent: Some(Class::Dsh),
        mixin: None,
        doc: "The runtime has been stopped.",
    },
    Spec {
        class: Class::Closed,
        name: "ClosedError",
        parent: Some(Class::Dsh),
        mixin: Some(Std::ValueError),
        doc: "A server, a Pioneer port or a connection used after stop() or close().",
    },
    Spec {
        class: Class::Os,
        name: "DshOSError",
        parent: Some(Class::Dsh),
        mixin: Some(Std::OSError),
        doc: "An operating-system failure (a file, a socket): errno and filename are set when \
              known.",
    },
    Spec {
        class: Class::PortInUse,
        name: "PortInUseError",
        parent: Some(Class::Os),
        mixin: None,
        doc: "The address a server was to listen on is in use: host and port name it.",
    },
    Spec {
        class: Class::NotFound,
        name: "NotFoundError",
        parent: Some(Class::Os),
        mixin: Some(Std::FileNotFoundError),
        doc: "A file (a map, an image) does not exist.",
    },
    Spec {
        class: Class::TimedOut,
        name: "TimedOutError",
        parent: Some(Class::Os),
        mixin: Some(Std::TimeoutError),
        doc: "A connection or a request got no answer in time.",
    },
    Spec {
        class: Class::ConnectionFailed,
        name: "ConnectionFailedError",
        parent: Some(Class::Os),
        mixin: Some(Std::ConnectionError),
        doc: "A connection was refused, reset or closed by the other side.",
    },
];

static TYPES: PyOnceLock<Vec<Py<PyType>>> = PyOnceLock::new();

fn make_types(py: Python<'_>) -> PyResult<Vec<Py<PyType>>> {
    let make_type = py.get_type::<PyType>();
    let mut made: Vec<Py<PyType>> = Vec::with_capacity(CLASSES.len());
    for spec in CLASSES {
        let mut bases = vec![match spec.parent {
            Some(parent) => {
                let i = CLASSES.iter().position(|s| s.class == parent);
                match i.and_then(|i| made.get(i)) {
                    Some(t) => t.bind(py).clone(),
                    None => py.get_type::<PyException>(),
                }
            }
            None => py.get_type::<PyException>(),
        }];
        bases.extend(spec.mixin.map(|m| m.get(py)));
        let namespace = PyDict::new(py);
        namespace.set_item("__module__", "dsh._core")?;
        namespace.set_item("__qualname__", spec.name)?;
        namespace.set_item("__doc__", spec.doc)?;
        if matches!(spec.mixin, Some(Std::KeyError)) {
            // KeyError shows its message quoted (it expects a key); these carry a sentence.
            let plain = py.get_type::<PyBaseException>().getattr("__str__")?;
            namespace.set_item("__str__", plain)?;
        }
        if spec.class == Class::PortInUse {
            namespace.set_item("host", py.None())?;
            namespace.set_item("port", py.None())?;
        }
        let t = make_type.call1((spec.name, PyTuple::new(py, bases)?, namespace))?;
        made.push(t.cast_into::<PyType>()?.unbind());
    }
    Ok(made)
}

impl Class {
    /// The Python class.
    pub fn get(self, py: Python<'_>) -> PyResult<Bound<'_, PyType>> {
        let types = TYPES.get_or_try_init(py, || make_types(py))?;
        let i = CLASSES.iter().position(|s| s.class == self);
        match i.and_then(|i| types.get(i)) {
            Some(t) => Ok(t.bind(py).clone()),
            None => Err(PyException::new_err("dsh: an exception class is missing")),
        }
    }
}

/// What went wrong in a binding call, before it becomes a Python exception.
#[derive(Debug)]
pub enum Error {
    /// A runtime call (a wake, a start, a state ...).
    Runtime(dsh_core::Error),
    /// A simulator call (a robot index, a value out of range).
    Sim(dsh_sim::SimError),
    /// An ARIA map that cannot be read or parsed.
    Map(dsh_sim::MapError),
    /// The simulator's Pioneer port could not start; `listen` is where it was to listen.
    Serve {
        error: dsh_pioneer::ServeError,
        listen: Option<SocketAddr>,
        robots: usize,
    },
    /// A camera image file that cannot be read or decoded.
    Image {
        error: dsh_camera_server::file::ImageError,
        path: PathBuf,
    },
    /// An I/O failure while doing `what`; `path` is the file, `listen` the address being bound.
    Io {
        what: String,
        error: std::io::Error,
        path: Option<PathBuf>,
        listen: Option<SocketAddr>,
    },
    /// The ROS 2 side (a setting, the middleware, a robot that sent nothing in time).
    Ros2(dsh_ros2::Error),
    /// A recording (an option, its file, its threads); `path` is the file, when known.
    Record {
        error: dsh_record::RecordError,
        path: Option<PathBuf>,
    },
    /// Localization's settings or its robot.
    Localize(dsh_localize::LocalizeError),
    /// An argument out of range or malformed.
    Invalid(String),
    /// A server, port or connection used after it was stopped or closed.
    Closed(String),
    /// A handle on a runtime that was stopped and dropped.
    Stopped(String),
    /// No robot with that index.
    NoSuchRobot(String),
    /// An invariant of the bindings does not hold (a bug).
    Internal(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Runtime(e) => write!(f, "{e}"),
            Error::Sim(e) => write!(f, "{e}"),
            Error::Map(e) => write!(f, "{e}"),
            Error::Serve { error, .. } => write!(f, "{error}"),
            // A format error names the file already; an io error's path is its filename.
            Error::Image { error, .. } => write!(f, "{error}"),
            Error::Io { what, error, .. } => write!(f, "{what}: {error}"),
            Error::Ros2(e) => write!(f, "{e}"),
            Error::Record { error, .. } => write!(f, "{error}"),
            Error::Localize(e) => write!(f, "{e}"),
            Error::Invalid(m)
            | Error::Closed(m)
            | Error::Stopped(m)
            | Error::NoSuchRobot(m)
            | Error::Internal(m) => f.write_str(m),
        }
    }
}

impl From<dsh_core::Error> for Error {
    fn from(e: dsh_core::Error) -> Error {
        Error::Runtime(e)
    }
}

impl From<dsh_sim::SimError> for Error {
    fn from(e: dsh_sim::SimError) -> Error {
        Error::Sim(e)
    }
}

impl From<dsh_ros2::Error> for Error {
    fn from(e: dsh_ros2::Error) -> Error {
        Error::Ros2(e)
    }
}

impl From<dsh_record::RecordError> for Error {
    fn from(error: dsh_record::RecordError) -> Error {
        Error::Record { error, path: None }
    }
}

impl From<dsh_localize::LocalizeError> for Error {
    fn from(e: dsh_localize::LocalizeError) -> Error {
        Error::Localize(e)
    }
}

impl From<dsh_sim::MapError> for Error {
    fn from(e: dsh_sim::MapError) -> Error {
        Error::Map(e)
    }
}

/// A Python exception about to be made: its class, message, errno and attributes.
struct Raise {
    class: Class,
    message: String,
    errno: Option<i32>,
    filename: Option<PathBuf>,
    listen: Option<SocketAddr>,
}

impl Raise {
    fn new(class: Class, message: impl Into<String>) -> Raise {
        Raise {
            class,
            message: message.into(),
            errno: None,
            filename: None,
            listen: None,
        }
    }
}

/// An io error's text without Rust's " (os error N)" suffix: the Python exception has the errno.
fn os_text(e: &std::io::Error) -> String {
    let text = e.to_string();
    match e.raw_os_error() {
        Some(n) => text.replace(&format!(" (os error {n})"), ""),
        None => text,
    }
}

/// The class of an io error by its kind: always a `DshOSError`, as io errors were `OSError`s
/// before the map (an address that does not resolve too).
fn io_class(e: &std::io::Error) -> Class {
    use std::io::ErrorKind::*;
    match e.kind() {
        AddrInUse => Class::PortInUse,
        NotFound => Class::NotFound,
        TimedOut | WouldBlock => Class::TimedOut,
        ConnectionRefused | ConnectionReset | ConnectionAborted | NotConnected | BrokenPipe => {
            Class::ConnectionFailed
        }
        _ => Class::Os,
    }
}

fn io_raise(
    what: &str,
    e: &std::io::Error,
    path: Option<&Path>,
    listen: Option<SocketAddr>,
) -> Raise {
    let class = io_class(e);
    let message = match (class, listen) {
        (Class::PortInUse, Some(at)) => format!("{what} cannot listen on {at}: {}", os_text(e)),
        _ => format!("{what}: {}", os_text(e)),
    };
    Raise {
        class,
        message,
        errno: e.raw_os_error(),
        filename: path.map(Path::to_path_buf),
        listen: listen.filter(|_| class == Class::PortInUse),
    }
}

/// Which of the ports from `listen` (one per robot) is taken: the first that cannot be bound.
fn busy_port(listen: SocketAddr, robots: usize) -> SocketAddr {
    if listen.port() == 0 {
        return listen;
    }
    (0..robots.max(1))
        .filter_map(|n| u16::try_from(n).ok())
        .filter_map(|n| listen.port().checked_add(n))
        .map(|p| SocketAddr::new(listen.ip(), p))
        .find(|at| {
            matches!(std::net::TcpListener::bind(at), Err(e) if e.kind() == std::io::ErrorKind::AddrInUse)
        })
        .unwrap_or(listen)
}

fn map_raise(e: &dsh_sim::MapError, message: String) -> Raise {
    match e {
        dsh_sim::MapError::Io { path, source } => {
            io_raise("cannot read the map", source, Some(path), None)
        }
        _ => Raise::new(Class::FileFormat, message),
    }
}

fn record_raise(e: &dsh_record::RecordError, path: Option<&Path>, message: String) -> Raise {
    use dsh_record::RecordError;
    match e {
        RecordError::Invalid(_) => Raise::new(Class::InvalidArgument, message),
        RecordError::Create(e) => io_raise("cannot create the recording", e, path, None),
        RecordError::Thread(e) => io_raise("cannot start a recording thread", e, None, None),
        // The writer's error arrives as text (the mcap crate's), its errno lost: a full disk or
        // a file gone is the system's refusal all the same, not a bug of the bindings. The file
        // goes in the message, as an OSError's filename shows only beside an errno.
        RecordError::Write(_) => match path {
            Some(path) => Raise::new(Class::Os, format!("{message} ({})", path.display())),
            None => Raise::new(Class::Os, message),
        },
    }
}

impl Error {
    /// The one map: which class each error becomes, with what message and attributes.
    fn classify(&self) -> Raise {
        use dsh_core::Error as Core;
        use dsh_pioneer::ServeError;
        use dsh_sim::SimError;
        let message = self.to_string();
        match self {
            Error::Runtime(e) => Raise::new(
                match e {
                    Core::UnknownSchema(_) => Class::UnknownSchema,
                    Core::DuplicateName(_) => Class::DuplicateSchema,
                    Core::Invalid(_) => Class::InvalidArgument,
                    Core::Busy { .. } => Class::SchemaBusy,
                    Core::NotAllowed(_) => Class::NotAllowed,
                    Core::Stopped => Class::Stopped,
                },
                message,
            ),
            Error::Sim(SimError::NoSuchRobot { .. }) => Raise::new(Class::NoSuchRobot, message),
            Error::Sim(SimError::BadValue { .. }) => Raise::new(Class::InvalidArgument, message),
            Error::Map(e) => map_raise(e, message),
            Error::Serve {
                error,
                listen,
                robots,
            } => match error {
                ServeError::Map(e) => map_raise(e, message),
                ServeError::Sim(SimError::NoSuchRobot { .. }) => {
                    Raise::new(Class::NoSuchRobot, message)
                }
                ServeError::Io(e) => {
                    let at = listen
                        .filter(|_| e.kind() == std::io::ErrorKind::AddrInUse)
                        .map(|at| busy_port(at, *robots));
                    io_raise("the simulator's Pioneer port", e, None, at)
                }
                _ => Raise::new(Class::InvalidArgument, message),
            },
            Error::Image { error, path } => match error {
                dsh_camera_server::file::ImageError::Io(e) => {
                    io_raise("cannot read the image", e, Some(path), None)
                }
                dsh_camera_server::file::ImageError::Format(_) => {
                    Raise::new(Class::FileFormat, message)
                }
            },
            Error::Io {
                what,
                error,
                path,
                listen,
            } => io_raise(what, error, path.as_deref(), *listen),
            Error::Ros2(e) => match e {
                dsh_ros2::Error::Sim(e) => Error::Sim(e.clone()).classify(),
                dsh_ros2::Error::Config(_) => Raise::new(Class::InvalidArgument, message),
                // A participant or its sockets could not be made: the system's refusal.
                dsh_ros2::Error::Dds(_) => Raise::new(Class::Os, message),
                dsh_ros2::Error::Closed(_) => Raise::new(Class::Closed, message),
                dsh_ros2::Error::TimedOut(_) => Raise::new(Class::TimedOut, message),
            },
            Error::Record { error, path } => record_raise(error, path.as_deref(), message),
            Error::Localize(e) => match e {
                dsh_localize::LocalizeError::NoRobot(_) => Raise::new(Class::NoSuchRobot, message),
                dsh_localize::LocalizeError::Invalid(_) => {
                    Raise::new(Class::InvalidArgument, message)
                }
            },
            Error::Invalid(_) => Raise::new(Class::InvalidArgument, message),
            Error::Closed(_) => Raise::new(Class::Closed, message),
            Error::Stopped(_) => Raise::new(Class::Stopped, message),
            Error::NoSuchRobot(_) => Raise::new(Class::NoSuchRobot, message),
            Error::Internal(_) => Raise::new(Class::Dsh, message),
        }
    }

    fn to_py_err(&self, py: Python<'_>) -> PyResult<PyErr> {
        let r = self.classify();
        let class = r.class.get(py)?;
        let value = match r.errno {
            // OSError(errno, strerror) sets .errno and .strerror, and shows "[Errno N] ...".
            Some(errno) => class.call1((errno, &r.message))?,
            None => class.call1((&r.message,))?,
        };
        if let Some(path) = &r.filename {
            value.setattr("filename", path.to_string_lossy())?;
        }
        if let Some(at) = r.listen {
            value.setattr("host", at.ip().to_string())?;
            value.setattr("port", at.port())?;
        }
        Ok(PyErr::from_value(value))
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        // Attaching is cheap when the caller holds the interpreter, and lets an error made in a
        // call that released it (`py.detach`) become an exception all the same.
        Python::attach(|py| e.to_py_err(py).unwrap_or_else(|failed| failed))
    }
}

/// A Rust error of the runtime, the simulator or the maps as its Python exception.
pub fn to_py(e: impl Into<Error>) -> PyErr {
    e.into().into()
}

/// A bad argument: `InvalidArgumentError` (a `ValueError`).
pub fn invalid(message: impl Into<String>) -> PyErr {
    Error::Invalid(message.into()).into()
}

/// A use after `stop()` or `close()`: `ClosedError` (a `ValueError`).
pub fn closed(message: impl Into<String>) -> PyErr {
    Error::Closed(message.into()).into()
}

/// A handle on a runtime that no longer exists: `StoppedError`.
pub fn stopped(message: impl Into<String>) -> PyErr {
    Error::Stopped(message.into()).into()
}

/// No such robot: `NoSuchRobotError` (an `IndexError`).
pub fn no_robot(message: impl Into<String>) -> PyErr {
    Error::NoSuchRobot(message.into()).into()
}

/// A broken invariant of the bindings: `DshError`.
/// Ctrl-C that came out of a schema's callback, raised again from `run`.
pub fn interrupted() -> PyErr {
    pyo3::exceptions::PyKeyboardInterrupt::new_err(())
}

pub fn internal(what: &str, e: impl fmt::Display) -> PyErr {
    Error::Internal(format!("{what}: {e}")).into()
}

/// An io error while doing `what` (on `path`, if given), by its kind: a `DshOSError`
/// (`NotFoundError`, `TimedOutError`, `ConnectionFailedError` ...).
pub fn io<W: fmt::Display>(
    what: W,
    path: Option<&Path>,
) -> impl FnOnce(std::io::Error) -> PyErr + use<W> {
    let (what, path) = (what.to_string(), path.map(Path::to_path_buf));
    move |error| {
        Error::Io {
            what,
            error,
            path,
            listen: None,
        }
        .into()
    }
}

/// An io error of `server` starting to listen on `at`: a busy address is a `PortInUseError`
/// naming it; anything else as [`io`].
pub fn listen(server: &str, at: SocketAddr) -> impl FnOnce(std::io::Error) -> PyErr + use<> {
    let what = server.to_string();
    move |error| {
        Error::Io {
            what,
            error,
            path: None,
            listen: Some(at),
        }
        .into()
    }
}

/// The Pioneer port could not start serving `robots` robots from `listen`.
pub fn serve(
    listen: SocketAddr,
    robots: usize,
) -> impl FnOnce(dsh_pioneer::ServeError) -> PyErr + use<> {
    move |error| {
        Error::Serve {
            error,
            listen: Some(listen),
            robots,
        }
        .into()
    }
}

/// A recording of the file at `path` that could not be made, written or finished.
pub fn recording(path: &Path) -> impl FnOnce(dsh_record::RecordError) -> PyErr + use<> {
    let path = path.to_path_buf();
    move |error| {
        Error::Record {
            error,
            path: Some(path),
        }
        .into()
    }
}

/// A camera image file that could not be loaded.
pub fn image(path: &Path) -> impl FnOnce(dsh_camera_server::file::ImageError) -> PyErr + use<> {
    let path = path.to_path_buf();
    move |error| Error::Image { error, path }.into()
}

/// A Python exception as a callback error: its one-line message and its formatted traceback.
pub fn callback_error(py: Python<'_>, err: &PyErr) -> dsh_core::CallbackError {
    let value = err.value(py);
    let type_name = value
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "Exception".into());
    let message = format!("{type_name}: {value}");
    let traceback = py
        .import("traceback")
        .and_then(|tb| {
            tb.call_method1(
                "format_exception",
                (value.get_type(), value, err.traceback(py)),
            )
        })
        .and_then(|lines| lines.extract::<Vec<String>>())
        .map(|lines| lines.concat())
        .unwrap_or_default();
    dsh_core::CallbackError { message, traceback }
}

/// Adds every exception class to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    for spec in CLASSES {
        m.add(spec.name, spec.class.get(py)?)?;
    }
    Ok(())
}
