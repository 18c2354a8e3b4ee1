//! The paper's first perceptual schema: collects sonar and encoder data of a robot (any
//! [`Source`]: the simulator, a robot behind otos), and its laser's echoes on a robot with no
//! sonar ring (or when asked).

use std::sync::{Arc, Mutex};

use dsh_base::lock_ignoring_poison;
use dsh_core::{CallbackResult, Context, FloatArray, Schema, Value};
use dsh_sim::Pose;

use crate::echoes::{ECHO_MEMORY, EchoMemory};
use crate::laser_memory::{Beams, LaserMemory};
use crate::param_f64;
use crate::points::{NO_ECHO, laser_points, sonar_scan};
use crate::source::Source;

/// Publishes `sonar` (ranges, m), `points` (the echo points of this scan and the new echoes
/// heard within the last `memory` m of motion, 0.5, in the robot frame: an M x 2 array; see `EchoMemory`) and `pose`
/// (odometry, [x, y, theta]). With `laser` (a parameter; by default when the robot has no
/// sonar ring) the points of the laser's latest scan within `laser_range` (4.9 m) come after
/// the sonar's, those near the robot remembered out of view for `laser_memory` m of motion
/// (1.0; see `LaserMemory`); `sonar_points` are the sonar's echoes of the last second alone
/// (the guard continues their faces), and `recent_points` those and the laser's (what the
/// robot senses now, which navigate marks on its plan).
/// `link_age` is how long ago the robot's last reading came in, infinite while its link is
/// down (0 for a robot in the process): gotopoint stops the robot when it is stale.
pub struct SonarEncoders {
    source: Arc<dyn Source>,
    mounts: Vec<Pose>,
    laser_mount: Pose,
    memory: Mutex<EchoMemory>,
    laser_memory: Mutex<LaserMemory>,
}

/// Whether `cx`'s collector reads the laser: its `laser` parameter, else when there is no
/// sonar ring to read.
pub fn reads_laser(cx: &Context, sonar_discs: usize) -> bool {
    match cx.param("laser") {
        Some(Value::Bool(on)) => on,
        Some(v) => v.as_f64().map_or(sonar_discs == 0, |x| x != 0.0),
        None => sonar_discs == 0,
    }
}

impl SonarEncoders {
    pub fn new(source: Arc<dyn Source>) -> SonarEncoders {
        SonarEncoders {
            mounts: source.sonar_mounts(),
            laser_mount: source.laser_mount(),
            source,
            memory: Mutex::default(),
            laser_memory: Mutex::default(),
        }
    }
}

impl Schema for SonarEncoders {
    fn on_activate(&self, cx: &Context) -> CallbackResult<()> {
        self.source
            .attend(&cx.name(), reads_laser(cx, self.mounts.len()))
    }

    fn on_deactivate(&self, cx: &Context) -> CallbackResult<()> {
        self.source.ignore(&cx.name())
    }

    fn iteration(&self, cx: &Context) -> CallbackResult<()> {
        let laser = reads_laser(cx, self.mounts.len());
        let Some(reading) = self.source.read(laser)? else {
            return Ok(()); // no odometry yet
        };
        let ranges = reading.sonar;
        let scan = sonar_scan(&ranges, &self.mounts);
        let (pose, link_age) = (reading.odometry, reading.link_age);
        let (mut points, recent) = {
            let mut memory = lock_ignoring_poison(&self.memory);
            let now = cx.now().as_secs_f64();
            let memory_m = param_f64(cx, "memory", ECHO_MEMORY);
            let points = memory.update(now, pose, &ranges, &self.mounts, &scan, memory_m);
            (points, memory.recent_from())
        };
        // The guard continues the faces of the sonar's recent echoes only: a single-ray sonar
        // hears a face where a ray meets it, a laser all along it (continued, a laser's jagged
        // wall came in across the robot's way and held it: triangle.map, seed 424242, run
        // 155); and older echoes, heard from other poses, pointed anywhere (echoes.rs).
        let sonar_points = recent..points.len();
        if let Some(s) = reading.laser {
            let max_range = param_f64(cx, "laser_range", NO_ECHO);
            let seen = laser_points(&s.ranges, &self.laser_mount, s.start, s.step, max_range);
            let beams = Beams {
                ranges: &s.ranges,
                mount: self.laser_mount,
                start: s.start,
                step: s.step,
            };
            let memory = param_f64(cx, "laser_memory", 1.0);
            points.extend(
                lock_ignoring_poison(&self.laser_memory).update(pose, &seen, &beams, memory),
            );
        }
        let matrix = |p: &[[f64; 2]]| {
            FloatArray::matrix(p.len(), 2, p.iter().flatten().copied().collect())
                .expect("two columns per point")
        };
        let sonar = &points[sonar_points.clone()];
        let recent: Vec<[f64; 2]> = (sonar.iter())
            .chain(&points[sonar_points.end..])
            .copied()
            .collect();
        let (sonar, recent, points) = (matrix(sonar), matrix(&recent), matrix(&points));
        let pose = pose.map(Value::Float);
        cx.publish(vec![
            (
                "sonar".into(),
                Value::Array(FloatArray::vector(ranges).into()),
            ),
            ("points".into(), Value::Array(points.into())),
            ("sonar_points".into(), Value::Array(sonar.into())),
            ("recent_points".into(), Value::Array(recent.into())),
            ("pose".into(), Value::List(pose.to_vec().into())),
            ("link_age".into(), Value::Float(link_age)),
        ]);
        Ok(())
    }
}
