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
    /// The factors are `trans_error` and `rot_error` themselves, signed: a robot whose drift
    /// is known (a worn wheel, an uncalibrated wheelbase), the same on every run.
    Fixed,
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
    /// The share (0..1) of a blocked motion that odometry still counts while the robot is
    /// stalled or a bumper is pressed: the wheels slip, turning against the obstacle, and the
    /// encoders count it. 0 (MobileSim): odometry counts only the motion that happened.
    pub slip: f64,
}

impl Default for OdometryConfig {
    fn default() -> Self {
        Self {
            mode: OdometryErrorMode::RandomEachUpdate,
            trans_error: 0.0075,
            rot_error: 0.0075,
            slip: 0.0,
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
        match config.mode {
            OdometryErrorMode::RandomInit => o.factors = draw(config, rng),
            OdometryErrorMode::Fixed => o.factors = (config.trans_error, config.rot_error),
            OdometryErrorMode::None | OdometryErrorMode::RandomEachUpdate => {}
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
            OdometryErrorMode::RandomInit | OdometryErrorMode::Fixed => self.factors,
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

    #[test]
    fn fixed_factors_scale_every_motion_by_the_same_signed_error() {
        let worn = OdometryConfig {
            mode: OdometryErrorMode::Fixed,
            trans_error: 0.02,
            rot_error: -0.05,
            ..Default::default()
        };
        let mut rng = Rng::new(1);
        let mut o = Odometry::new(&worn, &mut rng);
        for _ in 0..100 {
            o.integrate(0.01, 0.0, &worn, &mut rng);
        }
        assert!((o.pose().x - 1.02).abs() < 1e-9, "{:?}", o.pose());
        o.integrate(0.0, 1.0, &worn, &mut rng);
        assert!((o.pose().theta - 0.95).abs() < 1e-9, "{:?}", o.pose());
    }
}
