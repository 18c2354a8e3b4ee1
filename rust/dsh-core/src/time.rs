//! Runtime time: nanoseconds since the runtime started, the same type under both clocks.

use std::time::{Duration, Instant};

/// A point in runtime time, in nanoseconds since the runtime was created.
///
/// Integer nanoseconds (not `f64` seconds) so that virtual-clock schedules add up exactly and
/// two runs of the same program produce identical timestamps.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Time(pub u64);

impl Time {
    pub const ZERO: Time = Time(0);

    pub fn from_secs_f64(secs: f64) -> Time {
        Time((secs.max(0.0) * 1e9).round() as u64)
    }

    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 * 1e-9
    }

    /// The wall clock's time now, for a runtime whose time zero was `origin`.
    pub fn wall_since(origin: Instant) -> Time {
        Time(u64::try_from(origin.elapsed().as_nanos()).unwrap_or(u64::MAX))
    }

    /// The time span from `earlier` to `self`, zero if `earlier` is later.
    pub fn since(self, earlier: Time) -> Duration {
        Duration::from_nanos(self.0.saturating_sub(earlier.0))
    }
}

impl std::ops::Add<Duration> for Time {
    type Output = Time;
    fn add(self, rhs: Duration) -> Time {
        Time(
            self.0
                .saturating_add(u64::try_from(rhs.as_nanos()).unwrap_or(u64::MAX)),
        )
    }
}

/// Converts a user-given period in seconds, rejecting values that cannot schedule anything.
pub fn period_from_secs(secs: f64) -> Option<Duration> {
    (secs.is_finite() && secs > 0.0 && secs < 1e9).then(|| Duration::from_secs_f64(secs))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adding_periods_is_exact() {
        let p = Duration::from_millis(100);
        let mut t = Time::ZERO;
        for _ in 0..10 {
            t = t + p;
        }
        assert_eq!(t, Time::from_secs_f64(1.0));
        assert_eq!(t.since(Time(500_000_000)), Duration::from_millis(500));
        assert_eq!(Time(5).since(Time(10)), Duration::ZERO);
    }

    #[test]
    fn bad_periods_are_rejected() {
        assert!(period_from_secs(0.0).is_none());
        assert!(period_from_secs(-1.0).is_none());
        assert!(period_from_secs(f64::NAN).is_none());
        assert_eq!(period_from_secs(0.05), Some(Duration::from_millis(50)));
    }
}
