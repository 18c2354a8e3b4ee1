//! `builtin_interfaces` (Time, Duration) and `rosgraph_msgs/Clock`.
use serde::{Deserialize, Serialize};

/// `builtin_interfaces/msg/Time`: seconds and nanoseconds since the epoch (or since the
/// simulation started, under `/clock`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    /// The time `secs` seconds after the epoch; saturates at the ends of the `i32` range and
    /// gives zero for a NaN, since a stamp is never worth a failure.
    pub fn from_secs(secs: f64) -> Self {
        if !secs.is_finite() {
            return Self::default();
        }
        let whole = secs.floor();
        if whole < f64::from(i32::MIN) {
            return Self {
                sec: i32::MIN,
                nanosec: 0,
            };
        }
        if whole > f64::from(i32::MAX) {
            return Self {
                sec: i32::MAX,
                nanosec: 999_999_999,
            };
        }
        // Both casts are in range: checked above, and the fraction is in [0, 1).
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let nanosec = (((secs - whole) * 1e9) as u32).min(999_999_999);
        #[allow(clippy::cast_possible_truncation)]
        let sec = whole as i32;
        Self { sec, nanosec }
    }

    pub fn as_secs(self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }
}

/// `builtin_interfaces/msg/Duration`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Duration {
    pub sec: i32,
    pub nanosec: u32,
}

/// `rosgraph_msgs/msg/Clock`: the simulated time, on `/clock`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Clock {
    pub clock: Time,
}

crate::ros_name! {
    Time => "builtin_interfaces", "Time";
    Duration => "builtin_interfaces", "Duration";
    Clock => "rosgraph_msgs", "Clock";
}
