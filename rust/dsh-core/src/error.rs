//! Errors of the runtime API and of user callbacks.

use std::fmt;

/// What went wrong in a runtime call (a wake, a release, a start ...).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Error {
    /// No schema with that name was added.
    UnknownSchema(String),
    /// A schema with that name is already in the pool.
    DuplicateName(String),
    /// A motor schema already has a parent; a motor schema belongs to one level at a time.
    Busy { schema: String, parent: String },
    /// The caller may not do this in its current state (e.g. a motor schema that is not ACTIVE).
    NotAllowed(String),
    /// An argument is out of range (a period of zero, an unknown clock ...).
    Invalid(String),
    /// The runtime was stopped.
    Stopped,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::UnknownSchema(name) => write!(f, "no schema named {name:?} in the pool"),
            Error::DuplicateName(name) => {
                write!(f, "a schema named {name:?} is already in the pool")
            }
            Error::Busy { schema, parent } => write!(
                f,
                "motor schema {schema:?} is already awake under {parent:?}; \
                 a motor schema belongs to one level at a time"
            ),
            Error::NotAllowed(why) => f.write_str(why),
            Error::Invalid(why) => f.write_str(why),
            Error::Stopped => f.write_str("the runtime is stopped"),
        }
    }
}

impl std::error::Error for Error {}

pub type Result<T> = std::result::Result<T, Error>;

/// A failure inside a user callback (a Python exception, a Rust error): kept for the trace.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CallbackError {
    /// One line: the exception type and message.
    pub message: String,
    /// The formatted traceback, empty when the host has none.
    pub traceback: String,
}

impl CallbackError {
    pub fn new(message: impl Into<String>) -> CallbackError {
        CallbackError {
            message: message.into(),
            traceback: String::new(),
        }
    }
}

impl fmt::Display for CallbackError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl From<Error> for CallbackError {
    fn from(e: Error) -> CallbackError {
        CallbackError::new(e.to_string())
    }
}
