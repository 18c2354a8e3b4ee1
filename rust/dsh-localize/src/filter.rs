//! Monte Carlo localization: the particle set and one update (motion, measurement, augmented
//! MCL's averages, KLD resampling with random particles), independent of where the readings
//! come from.

use dsh_sim::geometry::Aabb;
use dsh_sim::{Map, Pose, World, WorldConfig};

use crate::beam::{self, BeamTable, SonarBeam};
use crate::bins::Binning;
use crate::cone::ConeTable;
use crate::config::{LocalizeConfig, SensorModel, SonarCone, Start};
use crate::estimate::{Estimate, estimate};
use crate::field::{DistanceField, FreeSpace, LikelihoodField, walls};
use crate::kld::Resampler;
use crate::laser::{self, LaserBeams};
use crate::motion::{OdometryStep, Sampler, sample_motion};
use crate::{fastmath, relative, weights, wide};

/// The readings of one update.
#[derive(Clone, Copy, Debug)]
pub enum Observation<'a> {
    Laser(&'a LaserBeams),
    Sonar(&'a [SonarBeam]),
}

impl Observation<'_> {
    fn beams(&self) -> usize {
        match self {
            Observation::Laser(l) => l.ends.len(),
            Observation::Sonar(s) => s.len(),
        }
    }
}

/// Figures about the last update, for tests and a viewer.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Diagnostics {
    /// Sensor updates so far.
    pub updates: u64,
    /// Beams the last update used.
    pub beams: usize,
    /// The last update's measurement fit: the mean over particles of their per-beam
    /// geometric-mean likelihood, relative to a perfect reading (in (0, 1]).
    pub fit: f64,
    /// Augmented MCL's long- and short-term averages of `fit`.
    pub w_slow: f64,
    pub w_fast: f64,
    /// Random particles drawn in the last resampling.
    pub injected: usize,
    /// KLD bins the particle set occupies after the last resampling.
    pub bins: usize,
    /// The power the last update raised its likelihood to (1 unless tempered; see
    /// `LocalizeConfig::min_effective`).
    pub tempering: f64,
}

/// A particle filter over one map.
pub struct Mcl {
    config: LocalizeConfig,
    bounds: Aabb,
    field: DistanceField,
    laser: LikelihoodField,
    beams: BeamTable,
    cones: ConeTable,
    free: FreeSpace,
    sampler: Sampler,
    particles: Vec<Pose>,
    weights: Vec<f64>,
    spare: Vec<Pose>,
    resampler: Resampler,
    /// Which particles the last resampling drew at random.
    injected: Vec<bool>,
    /// Each particle's heading's sine and cosine, computed once per update.
    trig: Vec<(f64, f64)>,
    /// The particles' KLD bins, found once per update.
    bins: Binning,
    log_w: Vec<f64>,
    /// A buffer for the weights' computations, and the sonar update's, kept between updates.
    scratch: Vec<f64>,
    sonar: beam::Buffers,
    odometry: Option<Pose>,
    /// `diag.updates` when the particles were last placed afresh.
    first_update: u64,
    estimate: Estimate,
    diag: Diagnostics,
}

impl Mcl {
    /// A filter over `map` (with its DATA points as walls when `include_points`, as the world
    /// it runs in does), its particles placed as `config.start` says.
    pub fn new(map: &Map, include_points: bool, config: LocalizeConfig) -> Result<Mcl, String> {
        config.validate()?;
        let walls = walls(map, include_points);
        let bounds = map.bounds();
        let field = DistanceField::build(
            &walls,
            &bounds,
            config.field_resolution,
            config.laser.max_distance,
        )?;
        let l = &config.laser;
        let laser =
            LikelihoodField::new(&field, l.sigma_hit, l.z_hit, l.z_rand, l.scanner.max_range);
        let caster = World::new(
            map.clone(),
            WorldConfig {
                include_points,
                ..WorldConfig::default()
            },
        );
        let s = &config.sonar;
        let cone = s.cone.unwrap_or(SonarCone::PIONEER);
        let cones = ConeTable::new(caster, &bounds, s.table_resolution, cone, s.max_range)?;
        let seed = match config.start {
            Start::Pose { pose, .. } => pose.position(),
            Start::Global => map.robot_home().position(),
        };
        let free = FreeSpace::new(&field, &bounds, config.clearance, seed);
        if free.is_empty() && config.start == Start::Global {
            return Err("the map has no free space to localize in".into());
        }
        let mut mcl = Mcl {
            beams: BeamTable::new(s, s.max_range),
            config,
            bounds,
            field,
            laser,
            cones,
            free,
            sampler: Sampler::new(config.seed),
            particles: Vec::new(),
            weights: Vec::new(),
            spare: Vec::new(),
            resampler: Resampler::default(),
            injected: Vec::new(),
            trig: Vec::new(),
            bins: Binning::default(),
            log_w: Vec::new(),
            scratch: Vec::new(),
            sonar: beam::Buffers::default(),
            odometry: None,
            first_update: 0,
            estimate: Estimate::default(),
            diag: Diagnostics::default(),
        };
        mcl.reset(config.start);
        Ok(mcl)
    }

    pub fn config(&self) -> &LocalizeConfig {
        &self.config
    }

    /// Places the particles afresh (a new initial pose, or global), forgetting the
    /// averages; the next `update` weighs them at once, moved or not.
    pub fn reset(&mut self, start: Start) {
        let c = &self.config;
        if let Start::Pose { pose, .. } = start
            && !self.free.contains(pose.x, pose.y)
        {
            self.free = FreeSpace::new(&self.field, &self.bounds, c.clearance, pose.position());
        }
        let n = match start {
            Start::Global => c.max_particles,
            Start::Pose { .. } => c.max_particles.min(2000).max(c.min_particles),
        };
        self.particles.clear();
        for _ in 0..n {
            let p = match start {
                Start::Global => self
                    .free
                    .random_pose(&self.estimate.pose, &mut self.sampler),
                Start::Pose { pose, spread } => {
                    let s = &mut self.sampler;
                    Pose::new(
                        pose.x + spread[0] * s.normal(),
                        pose.y + spread[1] * s.normal(),
                        dsh_sim::geometry::normalize_angle(pose.theta + spread[2] * s.normal()),
                    )
                }
            };
            self.particles.push(p);
        }
        self.weights = vec![1.0 / n as f64; n];
        self.injected = vec![false; n];
        self.odometry = None;
        self.diag = Diagnostics {
            updates: self.diag.updates,
            ..Diagnostics::default()
        };
        self.first_update = self.diag.updates;
        self.update_trig();
        self.bin_and_estimate(1.0, Pose::default());
    }

    /// Whether `update` at odometry pose `odometry` would update (moved or turned enough
    /// since the last update, or none yet): a caller can skip reading a sensor otherwise.
    pub fn due(&self, odometry: Pose) -> bool {
        self.odometry.is_none_or(|last| {
            let (d, a) = OdometryStep::between(&last, &odometry).size();
            d >= self.config.update_min_d || a >= self.config.update_min_a
        })
    }

    /// One step of the filter at odometry pose `odometry` with `observation`: when the
    /// odometry moved at least `update_min_d` or turned `update_min_a` since the last update
    /// (or this is the first), the particles move by that odometry step, are weighed by the
    /// readings and resampled. Returns whether it updated.
    pub fn update(&mut self, odometry: Pose, observation: &Observation) -> bool {
        if !self.due(odometry) {
            return false;
        }
        match self.odometry {
            Some(last) => self.update_by(
                &OdometryStep::between(&last, &odometry),
                odometry,
                observation,
            ),
            None => {
                self.odometry = Some(odometry);
                wide::run(
                    #[inline(always)]
                    || self.correct(observation, odometry),
                );
            }
        }
        true
    }

    /// One update with the odometry step given, whatever its size, ending at odometry pose
    /// `odometry`: the motion update, the measurement update and resampling.
    pub fn update_by(&mut self, step: &OdometryStep, odometry: Pose, observation: &Observation) {
        wide::run(
            #[inline(always)]
            || self.update_by_here(step, odometry, observation),
        )
    }

    /// `update_by`, compiled where it is called (into `wide::run`'s copies).
    #[inline(always)]
    fn update_by_here(&mut self, step: &OdometryStep, odometry: Pose, observation: &Observation) {
        sample_motion(
            &mut self.particles,
            step,
            &self.config.motion,
            &mut self.sampler,
        );
        self.odometry = Some(odometry);
        self.correct(observation, odometry);
    }

    /// The measurement update and resampling, the particles being where they are.
    #[inline(always)]
    fn correct(&mut self, observation: &Observation, odometry: Pose) {
        let n = self.particles.len();
        let beams = observation.beams();
        self.diag.beams = beams;
        if beams == 0 {
            self.update_trig();
            self.bin_and_estimate(self.fit_ratio(), odometry);
            return;
        }
        self.log_w.clear();
        self.log_w.resize(n, 0.0);
        self.update_trig();
        match observation {
            Observation::Laser(l) => {
                laser::log_likelihoods(&self.laser, &self.particles, &self.trig, l, &mut self.log_w)
            }
            Observation::Sonar(s) => beam::log_likelihoods(
                &self.beams,
                &mut self.cones,
                &self.particles,
                &self.trig,
                s,
                &mut self.log_w,
                &mut self.sonar,
            ),
        }
        let fit = weights::tracked_fit(&self.log_w, &self.injected, beams, &mut self.scratch);
        let d = &mut self.diag;
        d.updates += 1;
        d.fit = fit;
        // Exponential averages that start as running means (a rate of at least 1 / updates
        // since the start), so that neither is stuck at the first, unconverged, fit.
        let r = &self.config.recovery;
        let k = (d.updates - self.first_update) as f64;
        let (slow, fast) = (r.alpha_slow.max(1.0 / k), r.alpha_fast.max(1.0 / k));
        d.w_slow += slow * (fit - d.w_slow);
        d.w_fast += fast * (fit - d.w_fast);
        // New weights: old ones times the likelihood (tempered, see `min_effective`).
        let guess = d.tempering;
        let beta = weights::update(
            &mut self.weights,
            &self.log_w,
            self.config.min_effective,
            guess,
            &mut self.scratch,
        );
        d.tempering = beta;
        let updates = d.updates;
        self.bin_and_estimate(self.fit_ratio(), odometry);
        if updates.is_multiple_of(self.config.resample_interval as u64) {
            self.resample(observation);
        }
    }

    /// The particles' bins, and the estimate from them.
    #[inline(always)]
    fn bin_and_estimate(&mut self, fit: f64, odometry: Pose) {
        let (p, t, w) = (&self.particles, &self.trig, &self.weights);
        self.bins.rebuild(p, w, t, &self.config.kld.bin);
        self.estimate = estimate(p, t, w, &self.bins, fit, odometry);
    }

    /// `min(1, min(fit, w_fast) / w_slow)`: below one as soon as the readings fit worse than
    /// they used to, back to one only once they have fitted well for a while.
    fn fit_ratio(&self) -> f64 {
        let d = &self.diag;
        if d.w_slow > 0.0 {
            (d.fit.min(d.w_fast) / d.w_slow).min(1.0)
        } else {
            1.0
        }
    }

    fn resample(&mut self, observation: &Observation) {
        let r = self.config.recovery;
        let inject = if r.alpha_slow > 0.0 && r.alpha_fast > 0.0 && !self.free.is_empty() {
            (1.0 - self.diag.w_fast / (r.tolerance * self.diag.w_slow)).max(0.0)
        } else {
            0.0
        };
        let (free, est) = (&self.free, &self.estimate);
        let (field, table, cones) = (&self.laser, &self.beams, &mut self.cones);
        let sonar = &mut self.sonar;
        // A random particle is the best of `candidates` uniform ones for these readings.
        let mut random = |s: &mut Sampler| {
            let mut best = (free.random_pose(&est.pose, s), f64::NEG_INFINITY);
            if r.candidates == 1 {
                return best.0;
            }
            for i in 0..r.candidates {
                let p = if i == 0 {
                    best.0
                } else {
                    free.random_pose(&est.pose, s)
                };
                let (mut score, trig) = ([0.0], [p.theta.sin_cos()]);
                match observation {
                    Observation::Laser(l) => {
                        laser::log_likelihoods(field, &[p], &trig, l, &mut score)
                    }
                    Observation::Sonar(b) => {
                        beam::log_likelihoods(table, cones, &[p], &trig, b, &mut score, sonar)
                    }
                }
                if score[0] > best.1 {
                    best = (p, score[0]);
                }
            }
            best.0
        };
        self.diag.bins = self.resampler.resample(
            &self.particles,
            &self.weights,
            &self.bins,
            &mut self.spare,
            &mut self.injected,
            (self.config.min_particles, self.config.max_particles),
            &self.config.kld,
            inject,
            &mut random,
            &mut self.sampler,
        );
        self.diag.injected = self.injected.iter().filter(|&&i| i).count();
        std::mem::swap(&mut self.particles, &mut self.spare);
        let n = self.particles.len();
        self.weights.clear();
        self.weights.resize(n, 1.0 / n as f64);
    }

    /// The particles' headings' sines and cosines: the headings first, so that the sines and
    /// cosines are a loop over one column (which vectorizes).
    #[inline(always)]
    fn update_trig(&mut self) {
        wide::map_into(&mut self.scratch, &self.particles, |p| p.theta);
        wide::map_into(&mut self.trig, &self.scratch, |&a| fastmath::sin_cos(a));
        fastmath::sin_cos_fix(self.scratch.iter().copied(), &mut self.trig);
    }

    /// The belief after the last update.
    pub fn estimate(&self) -> &Estimate {
        &self.estimate
    }

    /// The estimate carried along by the odometry from the last update to `odometry`.
    pub fn pose_at(&self, odometry: Pose) -> Pose {
        let e = &self.estimate;
        e.pose.compose(&relative(&e.odometry, &odometry))
    }

    /// The particles (map frame) as of the last update, and their weights.
    pub fn particles(&self) -> &[Pose] {
        &self.particles
    }

    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    pub fn diagnostics(&self) -> &Diagnostics {
        &self.diag
    }

    /// The laser's likelihood field.
    pub fn likelihood_field(&self) -> &LikelihoodField {
        &self.laser
    }

    /// The sonar's cone-range table.
    pub fn cone_table(&mut self) -> &mut ConeTable {
        &mut self.cones
    }

    /// The log-likelihood of `observation` for each particle, without changing the filter
    /// (for a baseline to compare against).
    pub fn log_likelihoods(&mut self, observation: &Observation) -> Vec<f64> {
        let mut out = vec![0.0; self.particles.len()];
        self.update_trig();
        match observation {
            Observation::Laser(l) => {
                laser::log_likelihoods(&self.laser, &self.particles, &self.trig, l, &mut out)
            }
            Observation::Sonar(s) => {
                let (table, cones) = (&self.beams, &mut self.cones);
                let (p, t, buffers) = (&self.particles, &self.trig, &mut self.sonar);
                beam::log_likelihoods(table, cones, p, t, s, &mut out, buffers)
            }
        }
        out
    }

    /// Replaces the particles (equal weights), for tests and benchmarks.
    pub fn set_particles(&mut self, mut particles: Vec<Pose>) {
        let n = particles.len().max(1);
        for p in &mut particles {
            p.theta = dsh_sim::geometry::normalize_angle(p.theta);
        }
        self.particles = particles;
        self.weights = vec![1.0 / n as f64; self.particles.len()];
        self.injected = vec![false; self.particles.len()];
    }

    /// Which sensor this filter was configured for.
    pub fn model(&self) -> SensorModel {
        self.config.model
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SensorModel;
    use dsh_sim::{RobotModel, SonarConfig, SonarTiming};

    /// Updates through `wide::run` (AVX2 where the CPU has it) and compiled as built give the
    /// very same particles and weights.
    #[test]
    fn the_wide_update_computes_the_same_floats() {
        let mut world = World::office(WorldConfig {
            sonar: SonarConfig {
                timing: SonarTiming::EveryStep,
                ..SonarConfig::default()
            },
            ..WorldConfig::default()
        });
        let id = world.add_robot_at_home(RobotModel::default()).unwrap();
        world.step();
        let robot = world.robot(id).unwrap();
        let home = robot.pose();
        let scanner = LocalizeConfig::default().laser.scanner;
        let scan = world.laser_scan(id, &scanner).unwrap();
        let laser = LaserBeams::select(
            robot.model().laser_pose,
            scan.start_angle,
            scan.step_angle,
            &scan.ranges,
            scanner.max_range,
            scanner.readings,
        );
        let sonar: Vec<SonarBeam> = (robot.sonar().iter().zip(&robot.model().sonar))
            .filter_map(|(r, disc)| {
                r.map(|r| SonarBeam {
                    origin: disc.pose,
                    range: r.range,
                })
            })
            .collect();
        let step = OdometryStep {
            rot1: 0.05,
            trans: 0.15,
            rot2: -0.02,
        };
        for (model, observation) in [
            (SensorModel::Laser, Observation::Laser(&laser)),
            (SensorModel::Sonar, Observation::Sonar(&sonar)),
        ] {
            let start = home.compose(&Pose::new(-0.15, 0.0, 0.0));
            let config = LocalizeConfig::at(model, start, [0.3, 0.3, 0.2]);
            let mut filters = [0, 1].map(|_| Mcl::new(world.map(), false, config).unwrap());
            for _ in 0..5 {
                filters[0].update_by(&step, home, &observation);
                filters[1].update_by_here(&step, home, &observation);
            }
            let [wide, plain] = &filters;
            assert_eq!(wide.particles(), plain.particles(), "{model:?}");
            assert_eq!(wide.weights(), plain.weights(), "{model:?}");
            assert_eq!(wide.estimate(), plain.estimate(), "{model:?}");
        }
    }
}
