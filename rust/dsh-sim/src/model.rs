//! Pioneer robot models (body, drive limits, sonar ring, sensor mounts) from
//! `reference/simulator.md`: the 2002 Saphira-era P2-DX (default), the ARIA P3-DX and the P3-AT.

use crate::geometry::{Pose, Vec2};

/// One sonar transducer: where it sits on the robot and where it points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SonarDisc {
    /// Mount pose in the robot frame (m, rad), relative to the centre of rotation.
    pub pose: Pose,
}

/// Speed and acceleration limits of the differential drive (SI units, all positive).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionLimits {
    /// Largest translational speed (m/s).
    pub max_trans_vel: f64,
    /// Largest rotational speed (rad/s).
    pub max_rot_vel: f64,
    /// Translational acceleration when speeding up (m/s^2).
    pub trans_accel: f64,
    /// Translational deceleration when slowing down (m/s^2).
    pub trans_decel: f64,
    /// Rotational acceleration when speeding up (rad/s^2).
    pub rot_accel: f64,
    /// Rotational deceleration when slowing down (rad/s^2).
    pub rot_decel: f64,
}

/// The Pioneer protocol's unit conversion factors for this model (ARIA `params/*.p`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConversionFactors {
    /// Radians per angle unit.
    pub angle: f64,
    /// Millimetres per SIP position unit.
    pub dist: f64,
    /// Velocity units per mm/s.
    pub vel: f64,
    /// Millimetres per sonar range unit.
    pub range: f64,
    /// Wheel-speed difference to rotation factor.
    pub diff: f64,
}

/// Everything fixed about one kind of robot.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotModel {
    /// Short name as used on the command line and in ARIA subclass strings ("p2dx", "p3dx", "p3at").
    pub name: String,
    /// Body outline in the robot frame: convex, counter-clockwise, at most 16 vertices (the
    /// Pioneers are octagons).
    pub body: Vec<Vec2>,
    /// The 16 sonar discs, numbered as the firmware numbers them.
    pub sonar: Vec<SonarDisc>,
    /// Firing order of each sonar array (indices into `sonar`); the arrays fire in parallel.
    pub sonar_arrays: Vec<Vec<usize>>,
    /// Shortest sonar reading (m).
    pub sonar_min_range: f64,
    /// Longest sonar reading, also reported when nothing is hit (m).
    pub sonar_max_range: f64,
    /// Drive limits used until a client sets others.
    pub limits: MotionLimits,
    /// Laser mount pose in the robot frame.
    pub laser_pose: Pose,
    /// Camera mount pose in the robot frame.
    pub camera_pose: Pose,
    /// Camera height above the floor (m).
    pub camera_height: f64,
    /// Half the distance between the wheels (m), for wheel velocities.
    pub half_track: f64,
    /// Pioneer protocol conversion factors.
    pub conversion: ConversionFactors,
    /// Battery voltage reported to clients (V); the battery does not drain.
    pub battery_voltage: f64,
}

/// Most body outline vertices the simulator uses (the Pioneer octagons have 8); a stack buffer
/// of this size holds a placed body in the hot loop.
pub const MAX_BODY_VERTICES: usize = 16;

/// Bumper segments per ring (front and rear), as on ARIA's P2-DX/P3-DX.
pub const BUMPERS_PER_RING: usize = 5;

/// A Pioneer octagon: front and rear faces at x = +-`half_length` spanning y = +-`corner`, side
/// faces at y = +-`half_width` spanning x = +-`corner` (AMRISim's `PioneerRobotModels.world.inc`
/// corners), shifted by `x_offset` from the centre of rotation; counter-clockwise.
fn octagon(half_length: f64, half_width: f64, corner: f64, x_offset: f64) -> Vec<Vec2> {
    let (l, w, lc, wc) = (half_length, half_width, corner, corner);
    [
        (l, -wc),
        (l, wc),
        (lc, w),
        (-lc, w),
        (-l, wc),
        (-l, -wc),
        (-lc, -w),
        (lc, -w),
    ]
    .iter()
    .map(|&(x, y)| Vec2::new(x + x_offset, y))
    .collect()
}

/// An octagon of the given half sizes with the P3-DX's proportions (AMRISim's 0.511 x 0.4 m body
/// with corners at 0.12 m): the front and rear faces span 60 % of the width, the side faces 47 %
/// of the length.
fn octagon_scaled(half_length: f64, half_width: f64) -> Vec<Vec2> {
    let (l, w) = (half_length, half_width);
    let (lc, wc) = (0.12 / 0.2555 * l, 0.12 / 0.2 * w);
    [
        (l, -wc),
        (l, wc),
        (lc, w),
        (-lc, w),
        (-l, wc),
        (-l, -wc),
        (-lc, -w),
        (lc, -w),
    ]
    .iter()
    .map(|&(x, y)| Vec2::new(x, y))
    .collect()
}

fn sonar_ring(table: &[(f64, f64, f64); 16]) -> Vec<SonarDisc> {
    table
        .iter()
        .map(|&(x, y, deg)| SonarDisc {
            pose: Pose::new(x / 1000.0, y / 1000.0, deg.to_radians()),
        })
        .collect()
}

fn two_arrays() -> Vec<Vec<usize>> {
    vec![(0..8).collect(), (8..16).collect()]
}

/// MobileSim's Pioneer drive limits (AMRISim `PioneerRobotModels.world.inc`), with its accel/decel.
fn mobilesim_limits(max_trans_vel: f64, max_rot_vel: f64) -> MotionLimits {
    MotionLimits {
        max_trans_vel,
        max_rot_vel,
        trans_accel: 0.3,
        trans_decel: 0.6,
        rot_accel: 1.74,
        rot_decel: 1.74,
    }
}

const SAPHIRA_P2DX_SONAR: [(f64, f64, f64); 16] = [
    (115.0, 130.0, 90.0),
    (155.0, 115.0, 50.0),
    (190.0, 80.0, 30.0),
    (210.0, 25.0, 10.0),
    (210.0, -25.0, -10.0),
    (190.0, -80.0, -30.0),
    (155.0, -115.0, -50.0),
    (115.0, -130.0, -90.0),
    (-115.0, -130.0, -90.0),
    (-155.0, -115.0, -130.0),
    (-190.0, -80.0, -150.0),
    (-210.0, -25.0, -170.0),
    (-210.0, 25.0, 170.0),
    (-190.0, 80.0, 150.0),
    (-155.0, 115.0, 130.0),
    (-115.0, 130.0, 90.0),
];

const ARIA_P3DX_SONAR: [(f64, f64, f64); 16] = [
    (69.0, 136.0, 90.0),
    (114.0, 119.0, 50.0),
    (148.0, 78.0, 30.0),
    (166.0, 27.0, 10.0),
    (166.0, -27.0, -10.0),
    (148.0, -78.0, -30.0),
    (114.0, -119.0, -50.0),
    (69.0, -136.0, -90.0),
    (-157.0, -136.0, -90.0),
    (-203.0, -119.0, -130.0),
    (-237.0, -78.0, -150.0),
    (-255.0, -27.0, -170.0),
    (-255.0, 27.0, 170.0),
    (-237.0, 78.0, 150.0),
    (-203.0, 119.0, 130.0),
    (-157.0, 136.0, 90.0),
];

const ARIA_P3AT_SONAR: [(f64, f64, f64); 16] = [
    (147.0, 136.0, 90.0),
    (193.0, 119.0, 50.0),
    (227.0, 79.0, 30.0),
    (245.0, 27.0, 10.0),
    (245.0, -27.0, -10.0),
    (227.0, -79.0, -30.0),
    (193.0, -119.0, -50.0),
    (147.0, -136.0, -90.0),
    (-144.0, -136.0, -90.0),
    (-189.0, -119.0, -130.0),
    (-223.0, -79.0, -150.0),
    (-241.0, -27.0, -170.0),
    (-241.0, 27.0, 170.0),
    (-223.0, 79.0, 150.0),
    (-189.0, 119.0, 130.0),
    (-144.0, 136.0, 90.0),
];

impl RobotModel {
    /// The 2002 Pioneer 2-DX with its Saphira-era sonar ring (Player `robot_params.cc`@2002,
    /// JDE `pioneer.c`): body 0.44 x 0.38 m, symmetric about the centre of rotation.
    pub fn p2dx_saphira() -> Self {
        Self {
            name: "p2dx".into(),
            // Stage's 0.44 x 0.38 m P2-DX; its chamfers are not published, so they keep the
            // P3-DX's proportions (corners at 47 % of the length, 60 % of the width).
            body: octagon_scaled(0.22, 0.19),
            sonar: sonar_ring(&SAPHIRA_P2DX_SONAR),
            sonar_arrays: two_arrays(),
            sonar_min_range: 0.1,
            sonar_max_range: 5.0,
            limits: mobilesim_limits(0.75, 1.74),
            laser_pose: Pose::new(0.019, 0.0, 0.0),
            camera_pose: Pose::new(0.19, 0.0, 0.0),
            camera_height: 0.40,
            half_track: 0.1585,
            conversion: ConversionFactors {
                angle: 0.001534,
                dist: 0.840,
                vel: 1.0,
                range: 0.268,
                diff: 0.0056,
            },
            battery_voltage: 12.5,
        }
    }

    /// The ARIA/MobileSim Pioneer 3-DX: 0.511 x 0.40 m octagon, centre of rotation 45 mm ahead of
    /// the body centre, ARIA sonar ring.
    pub fn p3dx() -> Self {
        Self {
            name: "p3dx".into(),
            body: octagon(0.2555, 0.2, 0.12, -0.04465),
            sonar: sonar_ring(&ARIA_P3DX_SONAR),
            limits: mobilesim_limits(1.0, 1.74),
            laser_pose: Pose::new(0.018, 0.0, 0.0),
            conversion: ConversionFactors {
                angle: 0.00153,
                dist: 0.485,
                vel: 1.0,
                range: 1.0,
                diff: 0.0056,
            },
            ..Self::p2dx_saphira()
        }
    }

    /// The ARIA/MobileSim Pioneer 3-AT: 0.626 x 0.505 m octagon with corners at 0.18 m,
    /// skid-steer treated as differential.
    pub fn p3at() -> Self {
        Self {
            name: "p3at".into(),
            body: octagon(0.313, 0.2525, 0.18, 0.0),
            sonar: sonar_ring(&ARIA_P3AT_SONAR),
            limits: mobilesim_limits(0.6, 0.75),
            half_track: 0.20,
            conversion: ConversionFactors {
                angle: 0.00153,
                dist: 0.465,
                vel: 1.0,
                range: 1.0,
                diff: 0.0034,
            },
            ..Self::p3dx()
        }
    }

    /// The model called `name` ("p2dx", "p2dx-saphira", "p3dx" or "p3at", any case).
    pub fn by_name(name: &str) -> Option<Self> {
        match name.to_ascii_lowercase().as_str() {
            "p2dx" | "p2dx-saphira" => Some(Self::p2dx_saphira()),
            "p3dx" => Some(Self::p3dx()),
            "p3at" => Some(Self::p3at()),
            _ => None,
        }
    }

    /// The same robot with no sonar ring: a robot that senses by its laser alone, as most
    /// robots do today.
    pub fn without_sonar(mut self) -> Self {
        self.sonar.clear();
        self.sonar_arrays.clear();
        self
    }

    /// Radius of the circle about the centre of rotation that holds the whole body.
    pub fn bounding_radius(&self) -> f64 {
        self.body.iter().map(|v| v.length()).fold(0.0, f64::max)
    }
}

impl Default for RobotModel {
    fn default() -> Self {
        Self::p2dx_saphira()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_robot_without_sonar_hears_nothing_and_still_scans() {
        let mut world = crate::World::office(crate::WorldConfig::default());
        let id = world
            .add_robot(
                RobotModel::p3dx().without_sonar(),
                crate::Pose::new(2.0, 6.0, 0.0),
            )
            .expect("a free spot");
        world.step_n(50);
        let robot = world.robot(id).expect("the robot");
        assert!(robot.sonar_ranges().is_empty());
        let scan = world
            .laser_scan(id, &crate::LaserConfig::default())
            .expect("a scan");
        assert_eq!(scan.ranges.len(), 181);
    }

    #[test]
    fn models_have_sixteen_sonar_inside_their_bodies() {
        for m in [
            RobotModel::p2dx_saphira(),
            RobotModel::p3dx(),
            RobotModel::p3at(),
        ] {
            assert_eq!(m.sonar.len(), 16);
            let fired: Vec<usize> = m.sonar_arrays.iter().flatten().copied().collect();
            assert_eq!(fired.len(), 16);
            for d in &m.sonar {
                let p = d.pose.position();
                assert!(
                    crate::geometry::convex_overlap(&m.body, &[p, p]),
                    "{} disc at {p:?}",
                    m.name
                );
            }
        }
        assert_eq!(
            RobotModel::by_name("P3AT").map(|m| m.name),
            Some("p3at".to_string())
        );
        assert!(RobotModel::by_name("roomba").is_none());
    }

    /// The body's extent along x and y and its vertices, rounded to the millimetre.
    fn outline_mm(m: &RobotModel) -> (f64, f64, Vec<(i64, i64)>) {
        let xs = m.body.iter().map(|v| v.x);
        let ys = m.body.iter().map(|v| v.y);
        let span = |it: &mut dyn Iterator<Item = f64>| {
            let v: Vec<f64> = it.collect();
            v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - v.iter().copied().fold(f64::INFINITY, f64::min)
        };
        let mut mm: Vec<(i64, i64)> = m
            .body
            .iter()
            .map(|v| ((v.x * 1000.0).round() as i64, (v.y * 1000.0).round() as i64))
            .collect();
        mm.sort_unstable();
        (span(&mut xs.clone()), span(&mut ys.clone()), mm)
    }

    fn sorted(mut v: Vec<(i64, i64)>) -> Vec<(i64, i64)> {
        v.sort_unstable();
        v
    }

    #[test]
    fn each_model_polygon_matches_its_published_dimensions() {
        // P3-DX: AMRISim's octagon (+-255.5, +-120), (+-120, +-200) mm, shifted so the centre of
        // rotation is 210 mm behind the front (ARIA RobotLengthFront 210, Rear 301).
        let (len, wid, pts) = outline_mm(&RobotModel::p3dx());
        assert!((len - 0.511).abs() < 1e-9 && (wid - 0.4).abs() < 1e-9);
        let p3dx = [(256, 120), (120, 200)]
            .iter()
            .flat_map(|&(x, y)| [(x, y), (x, -y), (-x, y), (-x, -y)])
            .map(|(x, y)| (((x as f64 - 44.65).round()) as i64, y))
            .collect();
        let p3dx: Vec<(i64, i64)> = sorted(p3dx);
        assert_eq!(pts.len(), 8);
        for ((x, y), (ex, ey)) in pts.iter().zip(&p3dx) {
            assert!((x - ex).abs() <= 1 && y == ey, "{pts:?} vs {p3dx:?}");
        }
        let front = RobotModel::p3dx()
            .body
            .iter()
            .map(|v| v.x)
            .fold(0.0, f64::max);
        assert!((front - 0.210).abs() < 0.001, "front {front}");
        // P3-AT: (+-313, +-180), (+-180, +-252.5) mm about the centre of rotation.
        let (len, wid, pts) = outline_mm(&RobotModel::p3at());
        assert!((len - 0.626).abs() < 1e-9 && (wid - 0.505).abs() < 1e-9);
        let p3at = sorted(
            [(313, 180), (180, 253)]
                .iter()
                .flat_map(|&(x, y)| [(x, y), (x, -y), (-x, y), (-x, -y)])
                .collect(),
        );
        assert_eq!(pts, p3at);
        // P2-DX: Stage's 0.44 x 0.38 m, symmetric about the centre of rotation, and ARIA's
        // RobotRadius of 250 mm holds it.
        let m = RobotModel::p2dx_saphira();
        let (len, wid, _) = outline_mm(&m);
        assert!((len - 0.44).abs() < 1e-9 && (wid - 0.38).abs() < 1e-9);
        assert!(m.bounding_radius() <= 0.25 && m.bounding_radius() > 0.245);
        // The parry2d polygons are these outlines.
        for m in [
            RobotModel::p2dx_saphira(),
            RobotModel::p3dx(),
            RobotModel::p3at(),
        ] {
            let poly = crate::shapes::body_polygon(&m.body);
            assert_eq!(poly.points().len(), 8, "{}", m.name);
            for v in &m.body {
                let near = |p: &&parry2d::math::Vector| {
                    (f64::from(p.x) - v.x).abs() < 1e-6 && (f64::from(p.y) - v.y).abs() < 1e-6
                };
                assert!(poly.points().iter().any(|p| near(&p)), "{} {v:?}", m.name);
            }
        }
    }
}
