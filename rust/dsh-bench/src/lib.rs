//! The measurements behind `dsh bench` (benchmarks, not tests), kept out of the library crates:
//! each figure is printed beside a baseline measured in the same run, because these machines
//! are noisy and only ratios mean much.
//!
//! - [`scheduler`] (`dsh bench scheduler`): the runtime's wake latency beside raw park/unpark,
//!   the OS floor of a periodic wake, the cost of a level decision (`dsh-core`).
//! - [`sim`] (`dsh bench sim`): sonar rays, world steps and camera frames through the grids,
//!   beside brute force and parry2d's BVH on the same rays (`dsh-sim`).
//! - [`localize`] (`dsh bench localize`): one Monte Carlo localization update with the laser
//!   and with sonar, with its inputs for the numpy baseline the command times beside it
//!   (`dsh-schemas`).
//! - [`servers`] and [`camera`] (`dsh bench servers`, `dsh bench camera`): reading latency to
//!   many clients, memory per client, frames per second and the camera's pace
//!   (`dsh-robot-server`, `dsh-camera-server`).
//!
//! Only `dsh-py` depends on this crate; it depends on the crates it measures, through their
//! public API. The simulator's benchmark compares private acceleration structures, so it
//! reaches them through `dsh_sim::bench_hooks` (`#[doc(hidden)]`, for this crate only).

pub mod camera;
pub mod localize;
pub mod scheduler;
pub mod servers;
pub mod sim;
