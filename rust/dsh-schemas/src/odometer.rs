//! How far the robot has moved, for the memories that forget by motion (the sonar's echoes,
//! the laser's near points): odometry drifts with the way driven, not with the time spent, so
//! what the robot heard a metre of driving ago is as uncertain as its pose then; a robot that
//! stands still loses nothing it heard.

use crate::commands::wrap;

/// How far (m) the body's corners swing per radian of turning on the spot: a turn counts as
/// that much motion.
pub const TURN_REACH: f64 = 0.33;

/// The way driven so far (m, turns counted by [`TURN_REACH`]), from the poses it is given.
#[derive(Clone, Debug, Default)]
pub struct Odometer {
    moved: f64,
    last: Option<[f64; 3]>,
}

impl Odometer {
    /// Takes the robot's pose now ([x, y, theta], odometry) and gives the way driven so far.
    pub fn advance(&mut self, pose: [f64; 3]) -> f64 {
        let [x, y, theta] = pose;
        if let Some([px, py, pt]) = self.last {
            self.moved += (x - px).hypot(y - py) + TURN_REACH * wrap(theta - pt).abs();
        }
        self.last = Some(pose);
        self.moved
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn driving_and_turning_count_standing_does_not() {
        let mut o = Odometer::default();
        assert_eq!(o.advance([0.0; 3]), 0.0);
        assert_eq!(o.advance([0.0; 3]), 0.0);
        assert!((o.advance([0.3, 0.4, 0.0]) - 0.5).abs() < 1e-12);
        let turned = o.advance([0.3, 0.4, FRAC_PI_2]);
        assert!((turned - 0.5 - TURN_REACH * FRAC_PI_2).abs() < 1e-12);
        // Across the wrap: a small turn, not nearly a whole one.
        let mut o = Odometer::default();
        o.advance([0.0, 0.0, 3.1]);
        assert!(o.advance([0.0, 0.0, -3.1]) < TURN_REACH * 0.1);
    }
}
