//! Library schemas written in plain Rust, run by `dsh-core` with no interpreter: the paper's
//! sonar and encoder collector and obstacle distance in a direction (section 4.1), bumper
//! contact, the motor schemas of gotopoint's level with their motion guard ([`motion`],
//! [`guard`]), the stepper that advances an in-process simulated world with the runtime's
//! clock, and vision: a colour blob in the camera's image and a ball tracker on it
//! ([`vision`]). Monte Carlo localization is a crate of its own, `dsh-localize`.
//!
//! They publish the same stimuli, with the same meaning, as the Python versions in
//! `dsh.behaviors.perception` (which stay as examples of perception written by a user).

mod bumpers;
mod collector;
pub mod commands;
pub mod drive;
pub mod echoes;
pub mod frames;
mod gotopoint;
pub mod guard;
pub mod laser_memory;
pub mod motion;
mod obstacle;
pub mod odometer;
pub mod planner;
pub mod points;
pub mod source;
mod stepper;
pub mod vision;
pub mod walls;

pub use bumpers::BumperContact;
pub use collector::SonarEncoders;
pub use drive::{Drive, OtosDrive, SimDrive};
pub use gotopoint::GoToPoint;
pub use motion::{Advance, BackOff, FollowWall, Inputs, SharedGuard, Stop};
pub use obstacle::ObstacleDistance;
pub use source::{OtosSource, SimSource, Source};
pub use stepper::Stepper;
pub use vision::{BallTracker, Camera, ColourBlob, SimCamera};
pub use walls::{KnownWalls, SharedWalls, WallPoints};

/// Reads robot `robot` of `sim` with `f`; an error naming it when it is not in the world.
fn read_robot<T>(
    sim: &dyn dsh_sim::SimWorld,
    robot: dsh_sim::RobotId,
    f: impl FnOnce(&dsh_sim::Robot) -> T,
) -> Result<T, dsh_core::CallbackError> {
    let (mut f, mut out) = (Some(f), None);
    sim.with_world(&mut |w| {
        if let (Ok(r), Some(f)) = (w.robot(robot), f.take()) {
            out = Some(f(r));
        }
    });
    out.ok_or_else(|| dsh_core::CallbackError::new(format!("no robot {} in the world", robot.0)))
}

/// A numeric modulation parameter, or `default` when the parent did not set it.
fn param_f64(cx: &dsh_core::Context, key: &str, default: f64) -> f64 {
    cx.param(key).and_then(|v| v.as_f64()).unwrap_or(default)
}

/// A seeded stream of uniform numbers in [lo, hi), for the tests' random clouds (a 64-bit LCG:
/// no dependency for it).
#[cfg(test)]
fn uniform(mut seed: u64) -> impl FnMut(f64, f64) -> f64 {
    move |lo, hi| {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    }
}
