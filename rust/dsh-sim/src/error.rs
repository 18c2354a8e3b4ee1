//! The error type of world operations (bad robot ids, non-finite or out-of-range values).

use std::fmt;

use crate::geometry::{Pose, normalize_angle};

/// Why a world operation was refused. Map loading has its own [`crate::MapError`].
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// No robot has this id in this world.
    NoSuchRobot {
        /// The id that was asked for.
        id: usize,
        /// How many robots the world has.
        count: usize,
    },
    /// A value is not finite or not in its allowed range.
    BadValue {
        /// What the value is (e.g. "translational velocity").
        what: &'static str,
        /// The value given.
        value: f64,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::NoSuchRobot { id, count } => {
                write!(f, "no robot {id}: the world has {count} robots")
            }
            SimError::BadValue { what, value } => write!(f, "invalid {what}: {value}"),
        }
    }
}

impl std::error::Error for SimError {}

/// `value` if it is finite, else a `BadValue` error naming `what`.
pub(crate) fn finite(what: &'static str, value: f64) -> Result<f64, SimError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(SimError::BadValue { what, value })
    }
}

/// `pose` with its heading wrapped into (-pi, pi], if all its parts are finite.
pub(crate) fn checked_pose(pose: Pose) -> Result<Pose, SimError> {
    Ok(Pose::new(
        finite("x", pose.x)?,
        finite("y", pose.y)?,
        normalize_angle(finite("heading", pose.theta)?),
    ))
}
