//! The pan-tilt unit of a source that has one: an absolute target (1006) reached at the
//! commanded speed, read back as encoders (1003) and limits (1005). The limits are those of the
//! Directed Perception PTU-46-17.5 that JDE used; the simulated camera pans but does not tilt,
//! so tilt is tracked and reported but not rendered.
use std::time::Instant;

/// PTU-46-17.5: pan ±158°, tilt +30°/−46°, 205.89 deg/s.
pub const MAX_PAN: f64 = 158.0;
pub const MIN_PAN: f64 = -158.0;
pub const MAX_TILT: f64 = 30.0;
pub const MIN_TILT: f64 = -46.0;
pub const MAX_SPEED: f64 = 205.89;

#[derive(Debug, Clone)]
pub struct PanTilt {
    position: (f64, f64),
    target: (f64, f64),
    speed: (f64, f64),
    at: Instant,
}

fn approach(from: f64, to: f64, step: f64) -> f64 {
    if (to - from).abs() <= step {
        to
    } else {
        from + step.copysign(to - from)
    }
}

fn speed(s: f64) -> f64 {
    if s > 0.0 { s.min(MAX_SPEED) } else { MAX_SPEED }
}

impl PanTilt {
    pub fn new(now: Instant) -> Self {
        Self {
            position: (0.0, 0.0),
            target: (0.0, 0.0),
            speed: (MAX_SPEED, MAX_SPEED),
            at: now,
        }
    }

    /// Moves the target (clamped to the limits); speeds of 0 or none mean the maximum.
    pub fn command(&mut self, pan: f64, tilt: f64, speeds: Option<(f64, f64)>, now: Instant) {
        self.advance(now);
        self.target = (pan.clamp(MIN_PAN, MAX_PAN), tilt.clamp(MIN_TILT, MAX_TILT));
        let (ps, ts) = speeds.unwrap_or((0.0, 0.0));
        self.speed = (speed(ps), speed(ts));
    }

    /// (pan, tilt) in degrees at `now`.
    pub fn position(&mut self, now: Instant) -> (f64, f64) {
        self.advance(now);
        self.position
    }

    fn advance(&mut self, now: Instant) {
        let dt = now.saturating_duration_since(self.at).as_secs_f64();
        self.at = now;
        self.position = (
            approach(self.position.0, self.target.0, self.speed.0 * dt),
            approach(self.position.1, self.target.1, self.speed.1 * dt),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn moves_at_the_commanded_speed_and_stops_at_the_clamped_target() {
        let t0 = Instant::now();
        let mut p = PanTilt::new(t0);
        p.command(30.0, -100.0, Some((10.0, 100.0)), t0);
        let (pan, tilt) = p.position(t0 + Duration::from_secs(1));
        assert!((pan - 10.0).abs() < 1e-9 && (tilt - -46.0).abs() < 1e-9);
        assert_eq!(p.position(t0 + Duration::from_secs(10)), (30.0, -46.0));
        p.command(-500.0, 0.0, None, t0 + Duration::from_secs(10));
        assert_eq!(p.position(t0 + Duration::from_secs(20)), (-158.0, 0.0));
    }
}
