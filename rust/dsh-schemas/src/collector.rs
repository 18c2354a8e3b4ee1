//! The paper's first perceptual schema: collects sonar and encoder data of a simulated robot.

use std::sync::Arc;

use dsh_core::{CallbackResult, Context, FloatArray, Schema, Value};
use dsh_sim::{Pose, RobotId};

use crate::points::sonar_points;
use crate::{SimWorld, read_robot};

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
        let mounts = read_robot(&*sim, robot, |r| {
            r.model().sonar.iter().map(|d| d.pose).collect()
        })
        .map_err(|e| e.message)?;
        Ok(SonarEncoders { sim, robot, mounts })
    }
}

impl Schema for SonarEncoders {
    fn iteration(&self, cx: &Context) -> CallbackResult<()> {
        let (ranges, odometry) =
            read_robot(&*self.sim, self.robot, |r| (r.sonar_ranges(), r.odometry()))?;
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
