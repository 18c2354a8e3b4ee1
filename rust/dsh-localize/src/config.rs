//! The filter's settings, with defaults after ROS AMCL's where it has one and the reasoning
//! beside each where it does not.

use dsh_sim::{LaserConfig, Pose};

/// Which sensor weighs the particles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SensorModel {
    /// The laser, through a likelihood field ([`LaserModel`]).
    Laser,
    /// The 16 sonar discs alone, through a beam model of their cones ([`SonarModel`]).
    Sonar,
}

impl SensorModel {
    /// `"laser"` or `"sonar"` (any case).
    pub fn by_name(name: &str) -> Option<SensorModel> {
        match name.to_ascii_lowercase().as_str() {
            "laser" => Some(SensorModel::Laser),
            "sonar" => Some(SensorModel::Sonar),
            _ => None,
        }
    }

    /// The name `by_name` reads.
    pub fn name(self) -> &'static str {
        match self {
            SensorModel::Laser => "laser",
            SensorModel::Sonar => "sonar",
        }
    }
}

/// Where the particles start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    /// Around a known map-frame pose: Gaussian with these standard deviations (m, m, rad).
    Pose { pose: Pose, spread: [f64; 3] },
    /// Anywhere in the map's free space, any heading (global localization).
    Global,
}

/// `sample_motion_model_odometry` (Probabilistic Robotics, table 5.6) noise: `alpha[0..4]`
/// are the book's alpha1..alpha4 (rotation from rotation, rotation from translation,
/// translation from translation, translation from rotation). As in AMCL, each sample's
/// standard deviation is `sqrt(alpha_i * a^2 + alpha_j * b^2)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionNoise {
    pub alpha: [f64; 4],
}

impl Default for MotionNoise {
    /// A turn's noise a third of the turn, 0.1 rad per metre driven, a drive's noise a fifth
    /// of it and 0.2 m per radian turned: several times a worn Pioneer's systematic 2%
    /// (travel) and 5% (turns). AMCL's 0.2 for every alpha turns the heading by 0.45 rad per
    /// metre driven, which sonar alone cannot pull back (0.3 m and 0.17 rad off on the
    /// tests' tours, against 0.07 m and 0.04 rad with these).
    fn default() -> Self {
        MotionNoise {
            alpha: [0.1, 0.01, 0.05, 0.05],
        }
    }
}

/// The laser's likelihood field (Probabilistic Robotics 6.4; AMCL's `likelihood_field`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaserModel {
    /// The scanner: readings, field of view, maximum range (readings at it are skipped).
    pub scanner: LaserConfig,
    /// Beams used per update, evenly subsampled from the scan (AMCL's `max_beams`, 30 in
    /// ROS 1, 60 in ROS 2); at most the scan's readings.
    pub max_beams: usize,
    /// Standard deviation of a hit about the nearest wall (m); AMCL's `sigma_hit` 0.2.
    pub sigma_hit: f64,
    /// Weight of the hit component; AMCL's 0.95.
    pub z_hit: f64,
    /// Weight of the random component (uniform over the range); AMCL's 0.05.
    pub z_rand: f64,
    /// Distances to walls are computed up to this (m); beyond, a hit is as unlikely as at it.
    pub max_distance: f64,
}

impl Default for LaserModel {
    fn default() -> Self {
        LaserModel {
            scanner: LaserConfig::default(),
            max_beams: 60,
            sigma_hit: 0.2,
            z_hit: 0.95,
            z_rand: 0.05,
            max_distance: 2.0,
        }
    }
}

/// The sonar's beam model (Probabilistic Robotics 6.3): the expected range of a disc is the
/// nearest surface within its cone, and a reading mixes a hit about it, an unexpected short
/// echo, a miss reported at the maximum range (a specular reflection that never came back)
/// and a random reading (one that came back the long way round).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SonarModel {
    /// The discs' maximum range (m): a reading at it heard nothing (the robot model's 5 m).
    pub max_range: f64,
    /// A disc's cone; `None` is the sensor's own: the [`crate::Tracker`] takes the
    /// simulator's sonar mode (one ray for MobileSim's "single" and "specular", the
    /// simulator's rays for "cone"), and a filter built without a world [`SonarCone::PIONEER`].
    /// The model must match the sonar: with a 15-degree cone over one-ray sonar, the
    /// estimate strays by 0.3 m and 0.15 rad on the tests' tours, and a 30-degree one loses
    /// the robot.
    pub cone: Option<SonarCone>,
    /// Standard deviation of a hit (m).
    pub sigma_hit: f64,
    pub z_hit: f64,
    pub z_short: f64,
    pub z_max: f64,
    pub z_rand: f64,
    /// Rate of the short component's exponential (1/m).
    pub lambda_short: f64,
    /// Cell size of the cone-range table (m); the expected range is looked up from the cell
    /// holding the disc.
    pub table_resolution: f64,
    /// Readings older than this (s) are not used.
    pub max_age: f64,
}

impl Default for SonarModel {
    fn default() -> Self {
        SonarModel {
            max_range: 5.0,
            cone: None,
            sigma_hit: 0.15,
            z_hit: 0.7,
            z_short: 0.1,
            z_max: 0.1,
            z_rand: 0.1,
            lambda_short: 1.0,
            table_resolution: 0.1,
            max_age: 1.0,
        }
    }
}

/// The cone of a sonar disc: the expected range is the nearest of `rays` rays spread evenly
/// over `width` rad (a continuous cone, every 2.5 degrees, when `rays` is 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SonarCone {
    pub width: f64,
    pub rays: usize,
}

impl SonarCone {
    /// One ray along the axis (MobileSim's sonar).
    pub const RAY: SonarCone = SonarCone {
        width: 0.0,
        rays: 1,
    };
    /// A real Pioneer's Polaroid transducer: a main lobe about 30 degrees wide (Stage models
    /// it at 15; MobileSim draws 30).
    pub const PIONEER: SonarCone = SonarCone {
        width: 30.0 * std::f64::consts::PI / 180.0,
        rays: 0,
    };

    /// The cone the simulator's sonar mode has.
    pub fn of(mode: &dsh_sim::SonarMode) -> SonarCone {
        match *mode {
            dsh_sim::SonarMode::Cone { rays, fov } if rays > 1 => SonarCone { width: fov, rays },
            _ => SonarCone::RAY,
        }
    }
}

/// KLD sampling (Fox 2003): enough particles that, with probability `1 - delta`, the
/// Kullback-Leibler distance between the sample and the posterior stays under `epsilon`,
/// counting occupied bins of size `bin`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kld {
    /// AMCL's `kld_err`, 0.01, needs about 400 particles for two bins; 0.05 about 80.
    pub epsilon: f64,
    /// The upper `1 - delta` quantile of the standard normal (2.326 for delta 0.01).
    pub z: f64,
    /// Bin size (m, m, rad); AMCL's 0.5 m, 0.5 m, 10 degrees.
    pub bin: [f64; 3],
}

impl Default for Kld {
    fn default() -> Self {
        Kld {
            epsilon: 0.05,
            z: 2.326,
            bin: [0.5, 0.5, 10f64.to_radians()],
        }
    }
}

/// Augmented MCL (Probabilistic Robotics table 8.3): short- and long-term averages of the
/// measurement likelihood; random particles are injected with probability
/// `max(0, 1 - w_fast / (tolerance w_slow))`. Both alphas zero turn recovery off.
///
/// The book's rule is `tolerance` 1: any dip of the short-term average injects. But the
/// fit of a right pose varies from place to place (sonar in a corridor with open doors fits
/// half as well as in a room), and injecting there only dilutes a good particle set, so by
/// default the fit must fall by a quarter first (a right pose's stayed above 0.87 of its
/// average on the tests' tours; a kidnapped robot's falls to a third).
///
/// Each random particle is the best, for the readings of the update, of `candidates`
/// particles drawn uniformly over the free space (1: the book's uniform draw): a cheap
/// stand-in for Mixture-MCL's sampling from the sensor model, which finds a kidnapped robot
/// several times sooner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Recovery {
    pub alpha_slow: f64,
    pub alpha_fast: f64,
    pub tolerance: f64,
    pub candidates: usize,
}

impl Default for Recovery {
    fn default() -> Self {
        // The values AMCL's documentation suggests when enabling it.
        Recovery {
            alpha_slow: 0.001,
            alpha_fast: 0.1,
            tolerance: 0.75,
            candidates: 10,
        }
    }
}

/// Everything the filter needs to know besides the map and the sensor geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalizeConfig {
    pub model: SensorModel,
    /// KLD's bounds on the particle count (AMCL's 100 and 5000).
    pub min_particles: usize,
    pub max_particles: usize,
    pub start: Start,
    /// Seed of the filter's own random stream: the same seed and inputs give the same run.
    pub seed: u64,
    pub motion: MotionNoise,
    pub laser: LaserModel,
    pub sonar: SonarModel,
    pub kld: Kld,
    pub recovery: Recovery,
    /// A sensor update runs once the odometry moved this far (m) or turned this much (rad)
    /// since the last one (AMCL's `update_min_d` 0.2, `update_min_a` pi/6): updates from a
    /// robot standing still would count the same readings again and over-trust them.
    pub update_min_d: f64,
    pub update_min_a: f64,
    /// Resample every this many sensor updates (AMCL's `resample_interval`).
    pub resample_interval: usize,
    /// When the likelihood would leave fewer effective particles (`1 / sum w^2`) than this
    /// share of them, it is tempered (raised to the power in (0, 1) that leaves that many).
    /// A laser's 60 beams make the likelihood so sharp that the first update of a global
    /// cloud would keep copies of one or two particles, likely wrong ones; tracking is
    /// seldom tempered. 0 never tempers.
    pub min_effective: f64,
    /// Cell size of the distance field (m).
    pub field_resolution: f64,
    /// Random particles go where the nearest wall is at least this far (m), in the part of
    /// the map connected to the start.
    pub clearance: f64,
}

impl Default for LocalizeConfig {
    fn default() -> Self {
        LocalizeConfig {
            model: SensorModel::Laser,
            min_particles: 100,
            max_particles: 5000,
            start: Start::Global,
            seed: 0,
            motion: MotionNoise::default(),
            laser: LaserModel::default(),
            sonar: SonarModel::default(),
            kld: Kld::default(),
            recovery: Recovery::default(),
            update_min_d: 0.1,
            update_min_a: 0.1,
            resample_interval: 1,
            min_effective: 0.1,
            field_resolution: 0.05,
            clearance: 0.2,
        }
    }
}

impl LocalizeConfig {
    /// A configuration starting around `pose` with standard deviations `spread`.
    pub fn at(model: SensorModel, pose: Pose, spread: [f64; 3]) -> LocalizeConfig {
        LocalizeConfig {
            model,
            start: Start::Pose { pose, spread },
            ..LocalizeConfig::default()
        }
    }
}
