//! Dead-reckoned odometry with MobileSim's seeded multiplicative error, kept apart from the true
//! pose.

use crate::geometry::{Pose, normalize_angle};
use crate::rng::Rng;

/// When the odometry error factors are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OdometryErrorMode {
    /// No error: odometry follows the true motion exactly.
    None,
    /// Factors drawn once when the robot is created or reset (Stage's and MobileSim's
    /// `random_init`), so the drift is systematic.
    RandomInit,
    /// Factors drawn anew on every step (MobileSim's `random_each_update`, its README default).
    RandomEachUpdate,
}

/// Odometry error settings shared by all robots of a world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OdometryConfig {
    /// When the factors are drawn.
    pub mode: OdometryErrorMode,
    /// Largest relative error of travelled distance (m per m); MobileSim uses 0.0075.
    pub trans_error: f64,
    /// Largest relative error of turned angle (rad per rad); MobileSim uses 0.0075.
    pub rot_error: f64,
}

impl Default for OdometryConfig {
    fn default() -> Self {
        Self {
            mode: OdometryErrorMode::RandomEachUpdate,
            trans_error: 0.0075,
            rot_error: 0.0075,
        }
    }
}

/// One robot's odometry estimate.
#[derive(Clone, Debug)]
pub(crate) struct Odometry {
    pose: Pose,
    factors: (f64, f64),
}

impl Odometry {
    pub(crate) fn new(config: &OdometryConfig, rng: &mut Rng) -> Self {
        let mut o = Self {
            pose: Pose::default(),
            factors: (0.0, 0.0),
        };
        if config.mode == OdometryErrorMode::RandomInit {
            o.factors = draw(config, rng);
        }
        o
    }

    pub(crate) fn pose(&self) -> Pose {
        self.pose
    }

    pub(crate) fn set_pose(&mut self, pose: Pose) {
        self.pose = Pose::new(pose.x, pose.y, normalize_angle(pose.theta));
    }

    /// Adds a motion of `ds` metres forward and `dth` radians of turn, with error.
    pub(crate) fn integrate(&mut self, ds: f64, dth: f64, config: &OdometryConfig, rng: &mut Rng) {
        if ds == 0.0 && dth == 0.0 {
            return;
        }
        let (ex, eth) = match config.mode {
            OdometryErrorMode::None => (0.0, 0.0),
            OdometryErrorMode::RandomInit => self.factors,
            OdometryErrorMode::RandomEachUpdate => draw(config, rng),
        };
        let (mx, mth) = (ds * (1.0 + ex), dth * (1.0 + eth));
        // Midpoint heading integrates an arc better than the start heading at the same cost.
        let mid = self.pose.theta + mth / 2.0;
        self.pose.x += mx * mid.cos();
        self.pose.y += mx * mid.sin();
        self.pose.theta = normalize_angle(self.pose.theta + mth);
    }
}

fn draw(config: &OdometryConfig, rng: &mut Rng) -> (f64, f64) {
    (
        rng.uniform(-config.trans_error, config.trans_error),
        rng.uniform(-config.rot_error, config.rot_error),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_free_odometry_follows_motion_and_noisy_one_drifts_within_bounds() {
        let exact = OdometryConfig {
            mode: OdometryErrorMode::None,
            ..Default::default()
        };
        let noisy = OdometryConfig::default();
        let mut rng = Rng::new(5);
        let (mut a, mut b) = (
            Odometry::new(&exact, &mut rng),
            Odometry::new(&noisy, &mut rng),
        );
        for _ in 0..1000 {
            a.integrate(0.01, 0.0, &exact, &mut rng);
            b.integrate(0.01, 0.0, &noisy, &mut rng);
        }
        assert!((a.pose().x - 10.0).abs() < 1e-9);
        let err = (b.pose().x - 10.0).abs();
        assert!(err > 0.0 && err < 10.0 * 0.0075, "err {err}");
    }
}
