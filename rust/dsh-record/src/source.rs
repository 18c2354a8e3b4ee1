//! Where a recording's robot readings come from: a `Source` gives the robot at one instant as
//! plain data (`Reading`). `SimSource` reads the in-process simulator directly (no
//! interpreter involved); other robots (over the network, or written in Python) are sources
//! of the bindings'.

use std::sync::Arc;

use dsh_sim::model::BUMPERS_PER_RING;
use dsh_sim::{
    CameraConfig, Image, LaserConfig, LaserShot, Pose, RobotId, RobotModel, RotCommand, SimWorld,
    TransCommand, Vec2,
};

/// The robot at one instant: what its schemas could read.
#[derive(Clone, Debug, Default)]
pub struct Reading {
    pub odometry: Pose,
    /// Known only to a simulator.
    pub true_pose: Option<Pose>,
    /// The latest range (m) of each sonar disc.
    pub sonar: Vec<f64>,
    /// Ranges (m) from right to left over 180 degrees, when the robot has a laser.
    pub laser: Option<Vec<f64>>,
    /// A simulated robot's laser scan, still to be cast: the writer's thread casts it, so the
    /// sample on the lane only copies what the scan needs.
    pub laser_shot: Option<LaserShot>,
    /// Front then rear segments.
    pub bumpers: Vec<bool>,
    pub stalled: bool,
    /// The last commanded (v, w), when the robot keeps it.
    pub command: Option<(f64, f64)>,
    /// The robot's own (v, w), when the source knows it (odometry's twist).
    pub velocity: Option<(f64, f64)>,
    /// Only when asked for.
    pub camera: Option<Image>,
    /// True poses of the world's other robots.
    pub others: Vec<Pose>,
    /// True positions of the world's balls (heading 0).
    pub balls: Vec<Pose>,
}

/// The map's walls, boxes and points, recorded once.
#[derive(Clone, Debug, Default)]
pub struct MapGeometry {
    pub lines: Vec<(Vec2, Vec2)>,
    pub boxes: Vec<[Vec2; 4]>,
    /// The obstacle points of the map file's `DATA` section (in the ROS 2 profile's grid).
    pub points: Vec<Vec2>,
}

/// Which of the costlier readings a sample takes (the recorder's rates decide).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Want {
    pub laser: bool,
    pub camera: bool,
}

/// A robot to record.
pub trait Source: Send + 'static {
    /// The robot now, with a laser scan and a camera frame as `want` says (when it has
    /// them); an error when it cannot be read.
    fn read(&mut self, want: Want) -> Result<Reading, String>;
    /// The sonar mounts (robot frame), to turn ranges into echo points.
    fn sonar_mounts(&mut self) -> Vec<Pose>;
    /// The map, when the source knows it.
    fn map(&mut self) -> Option<MapGeometry>;
    /// The robot's model (its sensors' mounts, for the ROS 2 profile's static frames), when
    /// the source knows it.
    fn model(&mut self) -> Option<RobotModel> {
        None
    }
}

/// Robot `robot` of an in-process simulated world.
pub struct SimSource {
    world: Arc<dyn SimWorld>,
    robot: RobotId,
    laser: LaserConfig,
    camera: CameraConfig,
}

impl SimSource {
    /// Reads the robot's laser and camera as the Python API does by default.
    pub fn new(world: Arc<dyn SimWorld>, robot: RobotId) -> SimSource {
        SimSource {
            world,
            robot,
            laser: LaserConfig::default(),
            camera: CameraConfig::default(),
        }
    }
}

/// What a robot is told to do, as a velocity: a distance or heading command reads as the speed
/// the robot has now.
fn commanded(r: &dsh_sim::Robot) -> (f64, f64) {
    let (v_now, w_now) = r.velocity();
    let (trans, rot) = r.commands();
    let v = match trans {
        TransCommand::Velocity(v) => v,
        TransCommand::Distance(_) => v_now,
    };
    let w = match rot {
        RotCommand::Velocity(w) => w,
        RotCommand::Heading(_) => w_now,
    };
    (v, w)
}

fn bits(mask: u8) -> impl Iterator<Item = bool> {
    (0..BUMPERS_PER_RING).map(move |i| mask >> i & 1 == 1)
}

impl Source for SimSource {
    fn read(&mut self, want: Want) -> Result<Reading, String> {
        let (id, laser, camera_config) = (self.robot, self.laser, self.camera);
        let mut out = Err(format!("no robot {} in the world", id.0));
        self.world.with_world(&mut |w| {
            let Ok(r) = w.robot(id) else { return };
            let b = r.bumpers();
            out = Ok(Reading {
                odometry: r.odometry(),
                true_pose: Some(r.pose()),
                sonar: r.sonar_ranges(),
                laser: None,
                laser_shot: if want.laser {
                    w.laser_shot(id, &laser).ok()
                } else {
                    None
                },
                bumpers: bits(b.front).chain(bits(b.rear)).collect(),
                stalled: r.stall().any(),
                command: Some(commanded(r)),
                velocity: Some(r.velocity()),
                camera: if want.camera {
                    w.camera_image(id, &camera_config).ok()
                } else {
                    None
                },
                others: w
                    .robots()
                    .iter()
                    .enumerate()
                    .filter(|&(i, _)| i != id.0)
                    .map(|(_, o)| o.pose())
                    .collect(),
                balls: (w.balls().iter())
                    .map(|b| Pose::new(b.centre().x, b.centre().y, 0.0))
                    .collect(),
            });
        });
        out
    }

    fn sonar_mounts(&mut self) -> Vec<Pose> {
        let mut out = Vec::new();
        let id = self.robot;
        self.world.with_world(&mut |w| {
            if let Ok(r) = w.robot(id) {
                out = r.model().sonar.iter().map(|d| d.pose).collect();
            }
        });
        out
    }

    fn map(&mut self) -> Option<MapGeometry> {
        world_map(&*self.world)
    }

    fn model(&mut self) -> Option<RobotModel> {
        let (mut out, id) = (None, self.robot);
        self.world.with_world(&mut |w| {
            out = w.robot(id).ok().map(|r| r.model().clone());
        });
        out
    }
}

/// The walls, boxes and points of a simulated world (boxes dropped into it since it was built
/// too).
pub fn world_map(world: &dyn SimWorld) -> Option<MapGeometry> {
    let mut out = None;
    world.with_world(&mut |w| {
        let map = w.map();
        out = Some(MapGeometry {
            lines: map.lines.iter().map(|s| (s.a, s.b)).collect(),
            boxes: map.boxes(),
            points: map.points.clone(),
        });
    });
    out
}
