//! What can go wrong opening or using the ROS 2 side.
use std::fmt;

/// An error of the ROS 2 side.
#[derive(Debug)]
pub enum Error {
    /// A setting (an environment variable, a namespace, a domain) is malformed.
    Config(String),
    /// The DDS middleware could not create a participant, node, topic, reader or writer.
    Dds(String),
    /// A robot or thread the call needs has gone (the bridge was stopped).
    Closed(String),
    /// Nothing arrived in time (the robot's first odometry).
    TimedOut(String),
    /// The simulator refused a request.
    Sim(dsh_sim::SimError),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Config(m) => write!(f, "ROS 2 setting: {m}"),
            Self::Dds(m) => write!(f, "DDS: {m}"),
            Self::Closed(m) => write!(f, "closed: {m}"),
            Self::TimedOut(m) => write!(f, "timed out: {m}"),
            Self::Sim(e) => write!(f, "simulator: {e}"),
        }
    }
}

impl std::error::Error for Error {}

impl From<dsh_sim::SimError> for Error {
    fn from(e: dsh_sim::SimError) -> Self {
        Self::Sim(e)
    }
}

/// Any middleware error, by its message: the crate's error types differ per call and carry
/// nothing a caller could act on beyond the text.
pub(crate) fn dds<E: fmt::Display>(what: &str) -> impl FnOnce(E) -> Error + '_ {
    move |e| Error::Dds(format!("{what}: {e}"))
}

pub type Result<T> = std::result::Result<T, Error>;
