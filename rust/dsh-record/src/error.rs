//! What can go wrong when recording.

use std::fmt;

#[derive(Debug)]
pub enum RecordError {
    /// A bad option (a rate out of range ...).
    Invalid(String),
    /// The file cannot be created.
    Create(std::io::Error),
    /// A thread of the recorder's cannot be started.
    Thread(std::io::Error),
    /// The file cannot be written or finished (a full disk ...).
    Write(String),
}

impl RecordError {
    pub(crate) fn write(e: impl fmt::Display) -> RecordError {
        RecordError::Write(e.to_string())
    }
}

impl fmt::Display for RecordError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RecordError::Invalid(m) => f.write_str(m),
            RecordError::Create(e) => write!(f, "cannot create the recording: {e}"),
            RecordError::Thread(e) => write!(f, "cannot start a recording thread: {e}"),
            RecordError::Write(m) => write!(f, "cannot write the recording: {m}"),
        }
    }
}

impl std::error::Error for RecordError {}
