//! The paper's first perceptual schema: collects sonar and encoder data of a simulated robot.

use std::sync::Arc;

use dsh_core::{CallbackError, CallbackResult, Context, FloatArray, Schema, Value};
use dsh_sim::{Pose, RobotId};

use crate::SimWorld;
use crate::points::sonar_points;

/// Beyond this range a sonar reading means no echo (the Python version's default).
const NO_ECHO: f64 = 4.9;

/// Publishes `sonar` (ranges, m), `points` (echo points in the robot frame, an M x 2 array)
/// and `pose` (odometry, [x, y, theta]).
pub struct SonarEncoders {
    sim: Arc<dyn SimWorld>,
    robot: RobotId,
    mounts: Vec<Pose>,
}

impl SonarEncoders {
    pub fn new(sim: Arc<dyn SimWorld>, robot: RobotId) -> Result<SonarEncoders, String> {
        let mut mounts = Err(format!("no robot {} in the world", robot.0));
        sim.with_world(&mut |w| {
            if let Ok(r) = w.robot(robot) {
                mounts = Ok(r.model().sonar.iter().map(|d| d.pose).collect());
            }
        });
        Ok(SonarEncoders {
            sim,
            robot,
            mounts: mounts?,
        })
    }
}

impl Schema for SonarEncoders {
    fn iteration(&self, cx: &Context) -> CallbackResult<()> {
        let mut read = None;
        self.sim.with_world(&mut |w| {
            read = w
                .robot(self.robot)
                .ok()
                .map(|r| (r.sonar_ranges(), r.odometry()));
        });
        let (ranges, odometry) =
            read.ok_or_else(|| CallbackError::new(format!("robot {} is gone", self.robot.0)))?;
        let points = sonar_points(&ranges, &self.mounts, NO_ECHO);
        let points = FloatArray::matrix(points.len(), 2, points.into_iter().flatten().collect())
            .expect("two columns per point");
        let pose = [odometry.x, odometry.y, odometry.theta].map(Value::Float);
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
