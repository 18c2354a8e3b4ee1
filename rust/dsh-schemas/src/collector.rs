//! The paper's first perceptual schema: collects sonar and encoder data of a simulated robot,
//! and its laser's echoes on a robot with no sonar ring (or when asked).

use std::sync::{Arc, Mutex};

use dsh_base::lock_ignoring_poison;
use dsh_core::{CallbackResult, Context, FloatArray, Schema, Value};
use dsh_sim::{LaserConfig, Pose, RobotId};

use crate::echoes::EchoMemory;
use crate::laser_memory::{Beams, LaserMemory};
use crate::points::{NO_ECHO, laser_points, sonar_point};
use crate::{SimWorld, param_f64, read_robot};

/// Publishes `sonar` (ranges, m), `points` (the echo points of this scan and the new echoes of
/// the last `memory` s, 1.0, in the robot frame: an M x 2 array; see `EchoMemory`) and `pose`
/// (odometry, [x, y, theta]). With `laser` (a parameter; by default when the robot has no
/// sonar ring) the points of the laser's latest scan within `laser_range` (4.9 m) come after
/// the sonar's, those near the robot remembered out of view for `laser_memory` m of motion
/// (1.0; see `LaserMemory`).
pub struct SonarEncoders {
    sim: Arc<dyn SimWorld>,
    robot: RobotId,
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
    pub fn new(sim: Arc<dyn SimWorld>, robot: RobotId) -> Result<SonarEncoders, String> {
        let (mounts, laser_mount) = read_robot(&*sim, robot, |r| {
            let m = r.model();
            (m.sonar.iter().map(|d| d.pose).collect(), m.laser_pose)
        })
        .map_err(|e| e.message)?;
        Ok(SonarEncoders {
            sim,
            robot,
            mounts,
            laser_mount,
            memory: Mutex::default(),
            laser_memory: Mutex::default(),
        })
    }
}

impl SonarEncoders {
    /// The echo points of a laser scan taken now, with those remembered near the robot.
    fn laser(&self, pose: [f64; 3], max_range: f64, memory: f64) -> CallbackResult<Vec<[f64; 2]>> {
        let mut scan = Err(format!("no robot {} in the world", self.robot.0));
        self.sim.with_world(&mut |w| {
            scan = (w.laser_scan(self.robot, &LaserConfig::default())).map_err(|e| e.to_string());
        });
        let scan = scan.map_err(dsh_core::CallbackError::new)?;
        let beams = Beams {
            ranges: &scan.ranges,
            mount: self.laser_mount,
            start: scan.start_angle,
            step: scan.step_angle,
        };
        let seen = laser_points(
            &scan.ranges,
            &self.laser_mount,
            beams.start,
            beams.step,
            max_range,
        );
        Ok(lock_ignoring_poison(&self.laser_memory).update(pose, &seen, &beams, memory))
    }
}

impl Schema for SonarEncoders {
    fn iteration(&self, cx: &Context) -> CallbackResult<()> {
        let (ranges, odometry) =
            read_robot(&*self.sim, self.robot, |r| (r.sonar_ranges(), r.odometry()))?;
        let scan: Vec<_> = (ranges.iter().zip(&self.mounts))
            .map(|(&r, m)| sonar_point(r, m, NO_ECHO))
            .collect();
        let pose = [odometry.x, odometry.y, odometry.theta];
        let mut points = lock_ignoring_poison(&self.memory).update(
            cx.now().as_secs_f64(),
            pose,
            &ranges,
            &scan,
            param_f64(cx, "memory", 1.0),
        );
        if reads_laser(cx, self.mounts.len()) {
            let (range, memory) = (
                param_f64(cx, "laser_range", NO_ECHO),
                param_f64(cx, "laser_memory", 1.0),
            );
            points.extend(self.laser(pose, range, memory)?);
        }
        let points = FloatArray::matrix(points.len(), 2, points.into_iter().flatten().collect())
            .expect("two columns per point");
        let pose = pose.map(Value::Float);
        cx.publish(vec![
            (
                "sonar".into(),
                Value::Array(FloatArray::vector(ranges).into()),
            ),
            ("points".into(), Value::Array(points.into())),
            ("pose".into(), Value::List(pose.to_vec().into())),
        ]);
        Ok(())
    }
}
