//! Monte Carlo localization against an ARIA map (issue 14): where the robot is in the map
//! frame, from its odometry and its laser or its sonar alone.
//!
//! - [`Mcl`] is the filter, independent of where the readings come from: `update(odometry,
//!   observation)` moves the particles by the odometry step (`motion`), weighs them by a
//!   laser scan (`field`, `laser`: a likelihood field) or sonar readings (`cone`, `beam`:
//!   Thrun's beam model over the discs' cones) and resamples them with an adaptive count
//!   (`kld`), injecting random particles when the fit degrades (augmented MCL); `estimate()`
//!   is the pose, its covariance and a confidence (`estimate`). Its update's loops are written
//!   to vectorize (`fastmath`), and compiled a second time for AVX2 (`wide`).
//! - [`Tracker`] feeds it from a robot's odometry, laser and sonar ([`Sensors`]: a simulated
//!   world read directly, `sensors`, or an otos robot server's client, `otos`, with the `otos`
//!   feature), and [`Localize`] is the perceptual schema around it (`schema`).
//!
//! The rest (the fields, tables and samplers) is the crate's own; dsh-bench reads some of it
//! through `bench_hooks` (the `bench_hooks` feature) to time an update beside a baseline.

mod beam;
mod bins;
mod cone;
mod config;
mod estimate;
mod fastmath;
mod field;
mod filter;
mod kld;
mod laser;
mod motion;
#[cfg(feature = "otos")]
mod otos;
mod schema;
mod sensors;
mod validate;
mod weights;
mod wide;

// Not API: what dsh-bench's localization benchmark reads of the filter's inner tables, so a
// baseline can repeat an update, with its feature only.
#[cfg(feature = "bench_hooks")]
#[doc(hidden)]
pub mod bench_hooks;

pub use beam::SonarBeam;
pub use config::{
    Kld, LaserModel, LocalizeConfig, MotionNoise, Recovery, SensorModel, SonarCone, SonarModel,
    Start,
};
pub use estimate::Estimate;
pub use filter::{Diagnostics, Mcl, Observation};
pub use laser::LaserBeams;
pub use motion::OdometryStep;
#[cfg(feature = "otos")]
pub use otos::OtosSensors;
pub use schema::{Localize, LocalizeError, Tracker};
pub use sensors::{Reading, Sensors, SimSensors, WorldSensors};

use dsh_sim::Pose;
use dsh_sim::geometry::normalize_angle;

/// `b` in the frame of `a` (`a.compose(&relative(a, b)) == b`).
pub(crate) fn relative(a: &Pose, b: &Pose) -> Pose {
    let (s, c) = a.theta.sin_cos();
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    Pose::new(
        c * dx + s * dy,
        -s * dx + c * dy,
        normalize_angle(b.theta - a.theta),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_undoes_compose() {
        let a = Pose::new(1.0, -2.0, 2.5);
        let b = Pose::new(-0.5, 3.0, -2.9);
        let back = a.compose(&relative(&a, &b));
        assert!((back.x - b.x).abs() < 1e-12 && (back.y - b.y).abs() < 1e-12);
        assert!(normalize_angle(back.theta - b.theta).abs() < 1e-12);
    }
}
