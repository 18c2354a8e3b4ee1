//! Monte Carlo localization (`dsh-localize`), for `dsh bench localize`: one filter
//! update timed, for a robot in the built-in office (or a map) with a tracking cloud around
//! it and its laser scan or its 16 sonar readings, and the data a baseline needs to repeat the
//! same update (the likelihood field, the cone table, the particles, the beams).

use std::time::Instant;

use dsh_localize::bench_hooks::{CONE_RAYS, GridFrame, Sampler, walls};
use dsh_localize::{
    LaserBeams, LocalizeConfig, Mcl, Observation, OdometryStep, SensorModel, SonarBeam, SonarCone,
    Start,
};
use dsh_sim::geometry::Segment;
use dsh_sim::{Map, Pose, RobotModel, SonarTiming, World, WorldConfig};

/// What one benchmark run measured, and its inputs.
pub struct BenchRun {
    pub model: SensorModel,
    /// Microseconds per update, one per repeat.
    pub micros: Vec<f64>,
    /// CPU microseconds of this thread per update, over `repeats` updates (None where
    /// /proc/thread-self/schedstat cannot be read).
    pub cpu_micros: Option<f64>,
    /// The first update, filling the sonar's cone table from cold (microseconds).
    pub cold_micros: f64,
    /// The particles every timed update starts from, and the odometry step it applies.
    pub particles: Vec<Pose>,
    pub step: OdometryStep,
    pub alpha: [f64; 4],
    /// Each starting particle's log-likelihood of the readings, as the filter computes it
    /// (after no motion), for a baseline to check itself against.
    pub log_likelihood: Vec<f64>,
    /// The power the update raised the likelihood to (1: not tempered).
    pub tempering: f64,
    /// The laser: scanner mount, bearings and ranges of the beams used; the likelihood
    /// field's grid, values (row by row) and off-grid value.
    pub mount: Pose,
    pub bearings: Vec<f64>,
    pub ranges: Vec<f64>,
    pub field: (GridFrame, Vec<f32>, f32),
    /// The sonar: each beam's origin (robot frame) and range; the cone table's grid and
    /// ranges (cells x `CONE_RAYS`, m); the maximum range.
    pub sonar: Vec<SonarBeam>,
    pub cones: (GridFrame, Vec<f32>),
    pub sonar_max_range: f64,
    /// The bearings (rad, from the disc's axis) of the rays whose nearest hit is a disc's
    /// expected range (one, along the axis, for the simulator's one-ray sonar), and the walls
    /// they hit: for a baseline that casts them instead of reading the cone table.
    pub cone_rays: Vec<f64>,
    pub walls: Vec<Segment>,
    pub config: LocalizeConfig,
}

/// Times `repeats` updates of `particles` particles with `model` on `map` (the built-in
/// office when `None`), the robot at the map's home, the cloud 0.15 m behind it (0.2 m and
/// 0.1 rad of spread) and moved onto it by the update's odometry step. The count is fixed
/// (KLD's bounds both `particles`).
pub fn bench_update(
    map: Option<Map>,
    model: SensorModel,
    particles: usize,
    repeats: usize,
    seed: u64,
) -> Result<BenchRun, String> {
    let map = map.unwrap_or_else(dsh_sim::default_world::office);
    let mut world = World::new(
        map,
        WorldConfig {
            seed,
            sonar: dsh_sim::SonarConfig {
                timing: SonarTiming::EveryStep,
                ..Default::default()
            },
            ..WorldConfig::default()
        },
    );
    let id = world
        .add_robot_at_home(RobotModel::default())
        .map_err(|e| e.to_string())?;
    world.step();
    let robot = world.robot(id).map_err(|e| e.to_string())?;
    let truth = robot.pose();
    let step = OdometryStep {
        rot1: 0.0,
        trans: 0.15,
        rot2: 0.0,
    };
    let behind = truth.compose(&Pose::new(-0.15, 0.0, 0.0));
    let particles = particles.max(1);
    let config = LocalizeConfig {
        model,
        min_particles: particles,
        max_particles: particles,
        start: Start::Pose {
            pose: behind,
            spread: [0.2, 0.2, 0.1],
        },
        seed,
        ..LocalizeConfig::default()
    };
    let mut config = config;
    config.sonar.max_range = robot.model().sonar_max_range;
    config.sonar.cone = Some(SonarCone::of(&world.config().sonar.mode));
    config.laser.max_beams = config.laser.scanner.readings;
    let mut mcl = Mcl::new(world.map(), false, config)?;
    let cone = config.sonar.cone.unwrap_or(SonarCone::PIONEER);
    let cone_rays = match cone.rays {
        0 => {
            let step = std::f64::consts::TAU / CONE_RAYS as f64;
            let half = (cone.width / 2.0 / step + 1e-9).floor() as i64;
            (-half..=half).map(|k| k as f64 * step).collect()
        }
        1 => vec![0.0],
        n => (0..n)
            .map(|i| -cone.width / 2.0 + cone.width * i as f64 / (n - 1) as f64)
            .collect(),
    };
    let walls = walls(world.map(), false);
    let mut s = Sampler::new(seed ^ 0x5EED);
    let start: Vec<Pose> = (0..particles)
        .map(|_| {
            Pose::new(
                behind.x + 0.2 * s.normal(),
                behind.y + 0.2 * s.normal(),
                behind.theta + 0.1 * s.normal(),
            )
        })
        .collect();
    let scan = world
        .laser_scan(id, &config.laser.scanner)
        .map_err(|e| e.to_string())?;
    let mount = robot.model().laser_pose;
    let laser = LaserBeams::select(
        mount,
        scan.start_angle,
        scan.step_angle,
        &scan.ranges,
        config.laser.scanner.max_range,
        config.laser.max_beams,
    );
    let (mut bearings, mut ranges) = (vec![], vec![]);
    for (k, &r) in scan.ranges.iter().enumerate() {
        if r.is_finite() && r > 0.0 && r < config.laser.scanner.max_range {
            bearings.push(scan.start_angle + scan.step_angle * k as f64);
            ranges.push(r);
        }
    }
    let sonar: Vec<SonarBeam> = (robot.sonar().iter().zip(&robot.model().sonar))
        .filter_map(|(r, disc)| {
            r.map(|r| SonarBeam {
                origin: disc.pose,
                range: r.range,
            })
        })
        .collect();
    let observation = match model {
        SensorModel::Laser => Observation::Laser(&laser),
        SensorModel::Sonar => Observation::Sonar(&sonar),
    };
    mcl.set_particles(start.clone());
    let log_likelihood = mcl.log_likelihoods(&observation);
    let time = |mcl: &mut Mcl| {
        mcl.set_particles(start.clone());
        let t0 = Instant::now();
        mcl.update_by(&step, truth, &observation);
        t0.elapsed().as_secs_f64() * 1e6
    };
    let cold_micros = time(&mut mcl);
    let micros = (0..repeats).map(|_| time(&mut mcl)).collect();
    // CPU time (not wall time: these machines are shared) of the same updates, less that of
    // restoring the particles before each.
    let cpu = |f: &mut dyn FnMut()| {
        let t0 = thread_cpu_ns()?;
        for _ in 0..repeats.max(1) {
            f();
        }
        Some((thread_cpu_ns()? - t0) as f64 / 1e3 / repeats.max(1) as f64)
    };
    let updates = cpu(&mut || {
        mcl.set_particles(start.clone());
        mcl.update_by(&step, truth, &observation);
    });
    let restores = cpu(&mut || mcl.set_particles(start.clone()));
    let cpu_micros = updates.zip(restores).map(|(u, r)| (u - r).max(0.0));
    let tempering = mcl.diagnostics().tempering;
    let field = mcl.likelihood_field();
    let field = (field.frame, field.values(), field.far);
    let cones = mcl.cone_table();
    let cones = (cones.frame(), cones.fill_all());
    Ok(BenchRun {
        model,
        micros,
        cpu_micros,
        cold_micros,
        particles: start,
        step,
        alpha: config.motion.alpha,
        log_likelihood,
        tempering,
        mount,
        bearings,
        ranges,
        field,
        sonar,
        cones,
        sonar_max_range: config.sonar.max_range,
        cone_rays,
        walls,
        config,
    })
}

/// This thread's time on a CPU (ns), from the scheduler's statistics.
pub fn thread_cpu_ns() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bench_run_times_each_update_and_hands_over_its_inputs() {
        for model in [SensorModel::Laser, SensorModel::Sonar] {
            let run = bench_update(None, model, 200, 3, 1).unwrap();
            assert_eq!(run.micros.len(), 3);
            assert_eq!(run.particles.len(), 200);
            assert_eq!(run.log_likelihood.len(), 200);
            assert!(run.ranges.len() > 150 && run.sonar.len() == 16);
            let (frame, values, _) = &run.field;
            assert_eq!(values.len(), frame.cells());
            assert_eq!(run.cones.1.len(), run.cones.0.cells() * CONE_RAYS);
        }
    }
}
