//! The ROS messages of one simulated robot's state, by REP 103 (x forward, y left, z up,
//! counter-clockwise angles, SI units) and REP 105 (`map` -> `odom` -> `base_link`, sensors
//! fixed under `base_link`). Pure: the state in, the messages out. `dsh serve --ros2`
//! publishes these, and a ROS 2 recording writes them.
use dsh_sim::{LaserConfig, Pose, RobotModel};

use crate::{
    Covariance, Header, Image, LaserScan, Odometry, PoseWithCovariance, Quaternion, Range,
    TfMessage, Time, Transform, TransformStamped, Twist, TwistWithCovariance, Vector3,
};

pub const ODOM: &str = "odom";
pub const BASE_LINK: &str = "base_link";
pub const MAP: &str = "map";
pub const LASER: &str = "laser";
pub const CAMERA: &str = "camera";
/// The camera's optical frame (REP 103's `_optical`: z forward, x right, y down), which
/// images are in.
pub const CAMERA_OPTICAL: &str = "camera_optical";

/// The frame of sonar disc `n`.
pub fn sonar_frame(n: usize) -> String {
    format!("sonar_{n}")
}

/// Sonar cone width of a Pioneer disc (about 15 degrees).
pub const SONAR_FIELD_OF_VIEW: f32 = 0.26;

/// What the bridge reads of one robot in one cycle, under the world's lock.
#[derive(Debug, Clone)]
pub struct RobotState {
    pub pose: Pose,
    pub odometry: Pose,
    /// (v, w): forward m/s, counter-clockwise rad/s.
    pub velocity: (f64, f64),
}

fn transform(parent: &str, child: &str, stamp: Time, p: Pose) -> TransformStamped {
    TransformStamped {
        header: Header::new(stamp, parent),
        child_frame_id: child.into(),
        transform: Transform::planar(p.x, p.y, p.theta),
    }
}

/// `odom`: the dead-reckoned pose in `odom`, the twist in `base_link`. The covariances say the
/// robot is planar (z, roll and pitch unknown, so huge) with centimetre-level odometry.
pub fn odometry(state: &RobotState, stamp: Time) -> Odometry {
    let o = state.odometry;
    let (v, w) = state.velocity;
    Odometry {
        header: Header::new(stamp, ODOM),
        child_frame_id: BASE_LINK.into(),
        pose: PoseWithCovariance {
            pose: crate::Pose::planar(o.x, o.y, o.theta),
            covariance: Covariance::diagonal([1e-4, 1e-4, 1e6, 1e6, 1e6, 1e-3]),
        },
        twist: TwistWithCovariance {
            twist: Twist::planar(v, w),
            covariance: Covariance::diagonal([1e-4, 1e-4, 1e6, 1e6, 1e6, 1e-3]),
        },
    }
}

/// `tf`: `odom` -> `base_link`, and with `map_tf` the simulator's ground truth `map` -> `odom`
/// (the true pose composed with the inverse of the odometry pose), as a perfect localizer
/// would publish it.
pub fn tf(state: &RobotState, stamp: Time, map_tf: bool) -> TfMessage {
    let mut transforms = vec![transform(ODOM, BASE_LINK, stamp, state.odometry)];
    if map_tf {
        transforms.push(transform(
            MAP,
            ODOM,
            stamp,
            compose(state.pose, inverse(state.odometry)),
        ));
    }
    TfMessage { transforms }
}

/// `tf_static`: the laser, the camera (at its height, and its optical frame under it) and
/// every sonar disc under `base_link`.
pub fn tf_static(model: &RobotModel, stamp: Time) -> TfMessage {
    let mut camera = transform(BASE_LINK, CAMERA, stamp, model.camera_pose);
    camera.transform.translation.z = model.camera_height;
    let optical = TransformStamped {
        header: Header::new(stamp, CAMERA),
        child_frame_id: CAMERA_OPTICAL.into(),
        // Roll -90 degrees, then yaw -90 degrees: x right, y down, z forward.
        transform: Transform {
            translation: Vector3::default(),
            rotation: Quaternion {
                x: -0.5,
                y: 0.5,
                z: -0.5,
                w: 0.5,
            },
        },
    };
    let mut transforms = vec![
        transform(BASE_LINK, LASER, stamp, model.laser_pose),
        camera,
        optical,
    ];
    transforms.extend(
        model
            .sonar
            .iter()
            .enumerate()
            .map(|(n, disc)| transform(BASE_LINK, &sonar_frame(n), stamp, disc.pose)),
    );
    TfMessage { transforms }
}

/// `scan` from the simulator's ranges: right to left is ROS's increasing angle. A range at
/// the laser's maximum is no return, which ROS writes as `inf` (REP 117).
pub fn scan(
    ranges: &[f64],
    start_angle: f64,
    step_angle: f64,
    config: &LaserConfig,
    stamp: Time,
) -> LaserScan {
    #[allow(clippy::cast_possible_truncation)]
    let f = |x: f64| x as f32;
    let last = ranges.len().saturating_sub(1) as f64;
    LaserScan {
        header: Header::new(stamp, LASER),
        angle_min: f(start_angle),
        angle_max: f(start_angle + step_angle * last),
        angle_increment: f(step_angle),
        time_increment: 0.0,
        scan_time: f(SCAN_PERIOD_S),
        range_min: 0.02,
        range_max: f(config.max_range),
        ranges: ranges
            .iter()
            .map(|&r| {
                if r.is_finite() && r < config.max_range {
                    f(r)
                } else {
                    f32::INFINITY
                }
            })
            .collect(),
        intensities: Vec::new(),
    }
}

/// `camera/image_raw`: the simulated camera's RGB image, in the optical frame.
pub fn image(image: dsh_sim::Image, stamp: Time) -> Image {
    let as_u32 = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
    Image {
        header: Header::new(stamp, CAMERA_OPTICAL),
        height: as_u32(image.height),
        width: as_u32(image.width),
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: as_u32(image.width * 3),
        data: image.data,
    }
}

/// The period of scans, odometry and tf (MobileSim's SIP cycle, 10 Hz).
pub const SCAN_PERIOD_S: f64 = 0.1;

/// `sonar`: one `Range` per reading (`range` metres from disc `disc`), in the disc's own
/// frame. A reading at the model's maximum is no echo: `inf`, as REP 117 has it.
pub fn sonar(disc: usize, range: f64, model: &RobotModel, stamp: Time) -> Range {
    #[allow(clippy::cast_possible_truncation)]
    let f = |x: f64| x as f32;
    Range {
        header: Header::new(stamp, sonar_frame(disc)),
        radiation_type: Range::ULTRASOUND,
        field_of_view: SONAR_FIELD_OF_VIEW,
        min_range: f(model.sonar_min_range),
        max_range: f(model.sonar_max_range),
        range: if range < model.sonar_max_range {
            f(range)
        } else {
            f32::INFINITY
        },
        variance: 0.0,
    }
}

fn compose(a: Pose, b: Pose) -> Pose {
    let (s, c) = a.theta.sin_cos();
    Pose {
        x: a.x + c * b.x - s * b.y,
        y: a.y + s * b.x + c * b.y,
        theta: (a.theta + b.theta).sin().atan2((a.theta + b.theta).cos()),
    }
}

fn inverse(p: Pose) -> Pose {
    let (s, c) = p.theta.sin_cos();
    Pose {
        x: -(c * p.x + s * p.y),
        y: s * p.x - c * p.y,
        theta: -p.theta,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(x: f64, y: f64, theta: f64) -> Pose {
        Pose { x, y, theta }
    }

    #[test]
    fn map_to_odom_puts_the_odometry_pose_on_the_true_pose() {
        let state = RobotState {
            pose: pose(5.0, 2.0, 1.0),
            odometry: pose(0.5, -0.2, 0.3),
            velocity: (0.1, 0.0),
        };
        let tf = tf(&state, Time::default(), true);
        assert_eq!(tf.transforms.len(), 2);
        let m = tf.transforms[1].transform;
        let map_odom = pose(m.translation.x, m.translation.y, m.rotation.yaw());
        let back = compose(map_odom, state.odometry);
        assert!((back.x - 5.0).abs() < 1e-9 && (back.y - 2.0).abs() < 1e-9);
        assert!((back.theta - 1.0).abs() < 1e-9);
        assert_eq!(
            super::tf(&state, Time::default(), false).transforms.len(),
            1
        );
    }

    #[test]
    fn a_scan_goes_right_to_left_and_no_return_is_inf() {
        let config = LaserConfig::default();
        let s = scan(
            &[1.0, config.max_range, f64::INFINITY],
            -1.0,
            1.0,
            &config,
            Time::default(),
        );
        assert_eq!(
            (s.angle_min, s.angle_max, s.angle_increment),
            (-1.0, 1.0, 1.0)
        );
        assert_eq!(s.ranges, [1.0, f32::INFINITY, f32::INFINITY]);
        assert_eq!(s.header.frame_id, "laser");
    }

    #[test]
    fn the_optical_frame_looks_along_the_camera() {
        // The optical z axis (0, 0, 1) rotated by the quaternion is the camera's x axis.
        let q = tf_static(&RobotModel::default(), Time::default()).transforms[2]
            .transform
            .rotation;
        let (x, y, z, w) = (q.x, q.y, q.z, q.w);
        let forward = (
            2.0 * (x * z + w * y),
            2.0 * (y * z - w * x),
            1.0 - 2.0 * (x * x + y * y),
        );
        assert!(
            (forward.0 - 1.0).abs() < 1e-12 && forward.1.abs() < 1e-12 && forward.2.abs() < 1e-12
        );
        // And optical y (down) is the camera's -z.
        let down = (
            2.0 * (x * y - w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z + w * x),
        );
        assert!(down.0.abs() < 1e-12 && down.1.abs() < 1e-12 && (down.2 + 1.0).abs() < 1e-12);
    }

    #[test]
    fn static_frames_name_every_sonar_disc() {
        let model = RobotModel::default();
        let t = tf_static(&model, Time::default());
        assert_eq!(t.transforms.len(), 3 + model.sonar.len());
        let under_base = t
            .transforms
            .iter()
            .filter(|t| t.header.frame_id == BASE_LINK);
        assert_eq!(under_base.count(), 2 + model.sonar.len());
        assert_eq!(t.transforms[2].child_frame_id, CAMERA_OPTICAL);
        assert_eq!(t.transforms[3].child_frame_id, "sonar_0");
        assert_eq!(t.transforms[1].transform.translation.z, model.camera_height);
    }
}
