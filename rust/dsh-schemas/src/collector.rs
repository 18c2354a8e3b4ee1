//! The paper's first perceptual schema: collects sonar and encoder data of a simulated robot.

use std::sync::{Arc, Mutex};

use dsh_base::lock_ignoring_poison;
use dsh_core::{CallbackResult, Context, FloatArray, Schema, Value};
use dsh_sim::{Pose, RobotId};

use crate::echoes::EchoMemory;
use crate::points::{NO_ECHO, sonar_point};
use crate::{SimWorld, param_f64, read_robot};

/// Publishes `sonar` (ranges, m), `points` (the echo points of this scan and the new echoes of
/// the last `memory` s, 1.0, in the robot frame: an M x 2 array; see `EchoMemory`) and `pose`
/// (odometry, [x, y, theta]).
pub struct SonarEncoders {
    sim: Arc<dyn SimWorld>,
    robot: RobotId,
    mounts: Vec<Pose>,
    memory: Mutex<EchoMemory>,
}

impl SonarEncoders {
    pub fn new(sim: Arc<dyn SimWorld>, robot: RobotId) -> Result<SonarEncoders, String> {
        let mounts = read_robot(&*sim, robot, |r| {
            r.model().sonar.iter().map(|d| d.pose).collect()
        })
        .map_err(|e| e.message)?;
        Ok(SonarEncoders {
            sim,
            robot,
            mounts,
            memory: Mutex::default(),
        })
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
        let points = lock_ignoring_poison(&self.memory).update(
            cx.now().as_secs_f64(),
            pose,
            &ranges,
            &scan,
            param_f64(cx, "memory", 1.0),
        );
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
