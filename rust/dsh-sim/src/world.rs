//! The world: map geometry, robots, the fixed-step update (drive, collision, bumpers, odometry,
//! sonar firing) and ray casts against walls and robots.

use std::sync::Arc;

use parry2d::math::Pose as Isometry;

use crate::balls::{Ball, BallId, BallSpec};
use crate::bumpers::Bumpers;
use crate::contact::Move;
use crate::crowd::Crowd;
use crate::error::{SimError, checked_pose};
use crate::geometry::{Pose, Vec2, normalize_angle};
use crate::map::Map;
use crate::model::RobotModel;
use crate::odometry::OdometryConfig;
use crate::rng::{Rng, mix_seed};
use crate::robot::{Robot, Stall};
use crate::scene::Scene;
use crate::shapes::{Convex, separation};
use crate::sonar::{SonarConfig, SonarMode, SonarTiming, ray_offsets};

/// Index of a robot in its world, in the order robots were added (0, 1, ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RobotId(pub usize);

/// World settings; `WorldConfig::default()` is a 10 ms step, seed 0, MobileSim-like sensors.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldConfig {
    /// Seed of every random stream (sonar noise, odometry error, laser noise).
    pub seed: u64,
    /// Step length (s).
    pub dt: f64,
    /// Sonar settings.
    pub sonar: SonarConfig,
    /// Odometry error settings.
    pub odometry: OdometryConfig,
    /// Treat the map's DATA points as obstacles (as MobileSim does); off by default because the
    /// LINES already outline real maps and points multiply the geometry.
    pub include_points: bool,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            dt: 0.01,
            sonar: SonarConfig::default(),
            odometry: OdometryConfig::default(),
            include_points: false,
        }
    }
}

/// What a ray hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HitTarget {
    /// A static segment, by index: the map's `LINES` first (so index i < `map.lines.len()` is
    /// `map.lines[i]`), then the sides of the solid boxes, then the DATA point crosses.
    Wall(usize),
    /// Another robot.
    Robot(RobotId),
    /// A ball.
    Ball(BallId),
}

/// The nearest hit of a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayHit {
    /// Distance from the ray origin (m).
    pub distance: f64,
    /// What was hit.
    pub target: HitTarget,
}

/// A simulated world: one map and any number of robots, advanced by `step`.
#[derive(Clone, Debug)]
pub struct World {
    map: Map,
    config: WorldConfig,
    /// Shared with the laser shots taken of it (`LaserShot`), which outlive a borrow.
    scene: Arc<Scene>,
    robots: Vec<Robot>,
    crowd: Crowd,
    balls: Vec<Ball>,
    /// The camera colour of each of `map.boxes()`, as far as any was given.
    box_colours: Vec<[u8; 3]>,
    steps: u64,
}

impl World {
    /// A world over `map` with no robots. A non-positive or non-finite `dt` becomes 10 ms, and
    /// a sonar cycle is kept within the firmware's 2..120 ms.
    pub fn new(map: Map, mut config: WorldConfig) -> Self {
        if !(config.dt.is_finite() && config.dt > 0.0) {
            config.dt = WorldConfig::default().dt;
        }
        if let SonarTiming::Firmware { cycle } = &mut config.sonar.timing {
            *cycle = if cycle.is_finite() {
                cycle.clamp(0.002, 0.12)
            } else {
                0.04
            };
        }
        let scene = Arc::new(Scene::new(&map, config.include_points, &[]));
        Self {
            map,
            config,
            scene,
            robots: Vec::new(),
            crowd: Crowd::empty(),
            balls: Vec::new(),
            box_colours: Vec::new(),
            steps: 0,
        }
    }

    /// A world over the built-in office map (see [`crate::default_world::office`]).
    pub fn office(config: WorldConfig) -> Self {
        Self::new(crate::default_world::office(), config)
    }

    /// The map this world was built from.
    pub fn map(&self) -> &Map {
        &self.map
    }

    /// The settings.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    /// The step length (s).
    pub fn dt(&self) -> f64 {
        self.config.dt
    }

    /// Simulated time since creation or the last `reset` (s).
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.config.dt
    }

    /// Number of steps taken since creation or the last `reset`.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Number of static segments (walls, box sides, points) the sensors see.
    pub fn segment_count(&self) -> usize {
        self.scene.segments.len()
    }

    /// Drops a solid axis-aligned box with opposite corners (x1, y1) and (x2, y2) (m) into the
    /// world, as a `Sim.BoxObstacle` of the map: the sensors see it and the robots meet it from
    /// the next step on. For obstacles that a plan made from the original map does not know.
    pub fn add_box(&mut self, x1: f64, y1: f64, x2: f64, y2: f64) -> Result<(), SimError> {
        self.add_coloured_box(x1, y1, x2, y2, crate::scene::BOX_COLOUR)
    }

    /// [`World::add_box`] with the box's colour in the camera image (RGB), so that a colour
    /// schema can tell it from the rest.
    pub fn add_coloured_box(
        &mut self,
        x1: f64,
        y1: f64,
        x2: f64,
        y2: f64,
        colour: [u8; 3],
    ) -> Result<(), SimError> {
        for (what, value) in [
            ("box x1", x1),
            ("box y1", y1),
            ("box x2", x2),
            ("box y2", y2),
        ] {
            if !value.is_finite() {
                return Err(SimError::BadValue { what, value });
            }
        }
        for (what, size) in [
            ("box width", (x2 - x1).abs()),
            ("box depth", (y2 - y1).abs()),
        ] {
            if size.is_nan() || size <= 1e-3 {
                return Err(SimError::BadValue { what, value: size });
            }
        }
        self.map.objects.push(crate::map::MapObject {
            kind: crate::map::BOX_OBSTACLE.to_string(),
            pose: Pose::new((x1 + x2) / 2.0, (y1 + y2) / 2.0, 0.0),
            name: String::new(),
            label: String::new(),
            params: vec![x1, y1, x2, y2],
        });
        let boxes = self.map.boxes().len();
        // The boxes before this one keep their colours (the map's have the default).
        self.box_colours
            .resize(boxes.saturating_sub(1), crate::scene::BOX_COLOUR);
        self.box_colours.push(colour);
        let scene = Scene::new(&self.map, self.config.include_points, &self.box_colours);
        self.scene = Arc::new(scene);
        Ok(())
    }

    /// Adds a ball at `centre` (m) and returns its id: from the next step on the camera draws
    /// it, the sonar and laser hear it, the robots meet it, and it rolls along its path.
    pub fn add_ball(&mut self, centre: Vec2, spec: BallSpec) -> Result<BallId, SimError> {
        self.balls.push(Ball::new(centre, spec)?);
        Ok(BallId(self.balls.len() - 1))
    }

    /// The balls, indexed by `BallId.0`.
    pub fn balls(&self) -> &[Ball] {
        &self.balls
    }

    /// Adds a robot of `model` at `pose` and returns its id. A robot placed in contact with
    /// something may still move, so it can get free.
    pub fn add_robot(&mut self, model: RobotModel, pose: Pose) -> Result<RobotId, SimError> {
        let pose = checked_pose(pose)?;
        let id = self.robots.len();
        let rng = Rng::new(mix_seed(&[self.config.seed, id as u64]));
        self.robots
            .push(Robot::new(model, pose, &self.config.odometry, rng));
        self.rebuild_crowd();
        Ok(RobotId(id))
    }

    /// Adds a robot at the map's home (first `RobotHome`, else `Dock`, else the origin); when
    /// that spot is taken by a wall or another robot, at the nearest free spot on rings around
    /// it (every 0.25 m out to 5 m), with the same heading.
    pub fn add_robot_at_home(&mut self, model: RobotModel) -> Result<RobotId, SimError> {
        let pose = self.free_pose_near(&model, self.map.robot_home());
        self.add_robot(model, pose)
    }

    fn free_pose_near(&self, model: &RobotModel, pose: Pose) -> Pose {
        let body = crate::shapes::body_polygon(&model.body);
        let radius = model.bounding_radius();
        let free = |p: &Pose| self.is_free(&body, radius, p, None);
        let candidates = (1..=20_u32).flat_map(|ring| {
            let n = 6 * ring;
            (0..n).map(move |k| {
                let a = pose.theta + std::f64::consts::TAU * f64::from(k) / f64::from(n);
                let r = 0.25 * f64::from(ring);
                Pose::new(pose.x + r * a.cos(), pose.y + r * a.sin(), pose.theta)
            })
        });
        std::iter::once(pose)
            .chain(candidates)
            .find(free)
            .unwrap_or(pose)
    }

    /// True when `body` (robot frame, bounding radius `radius` about its origin) placed at
    /// `pose` meets no solid and no robot.
    pub(crate) fn is_free(
        &self,
        body: &parry2d::shape::ConvexPolygon,
        radius: f64,
        pose: &Pose,
        exclude: Option<RobotId>,
    ) -> bool {
        let origin = pose.position();
        let at = Isometry::new(parry2d::math::Vector::ZERO, pose.theta as f32);
        let meets = |other: &Isometry, shape: Convex<'_>| {
            separation(&at, Convex::Polygon(body), other, shape) <= 0.0
        };
        let bounds = crate::shapes::parry_aabb(&crate::geometry::Aabb {
            min: origin - Vec2::new(radius, radius),
            max: origin + Vec2::new(radius, radius),
        });
        let wall = self.scene.bvh.intersect_aabb(&bounds).any(|s| {
            let (p, placed) = self.scene.solids[s as usize].placed(origin);
            meets(&p, placed.convex())
        });
        let robot = (0..self.robots.len()).any(|j| {
            if Some(RobotId(j)) == exclude {
                return false;
            }
            let (p, shape, (c, r)) = self.crowd.body(j);
            (c - origin).length() <= r + radius
                && meets(&crate::shapes::isometry(p, origin), Convex::Polygon(shape))
        });
        !wall && !robot
    }

    /// Number of robots.
    pub fn robot_count(&self) -> usize {
        self.robots.len()
    }

    /// All robots, indexed by `RobotId.0`.
    pub fn robots(&self) -> &[Robot] {
        &self.robots
    }

    /// The robot with this id.
    pub fn robot(&self, id: RobotId) -> Result<&Robot, SimError> {
        let count = self.robots.len();
        self.robots
            .get(id.0)
            .ok_or(SimError::NoSuchRobot { id: id.0, count })
    }

    /// The robot with this id, for commands.
    pub fn robot_mut(&mut self, id: RobotId) -> Result<&mut Robot, SimError> {
        let count = self.robots.len();
        self.robots
            .get_mut(id.0)
            .ok_or(SimError::NoSuchRobot { id: id.0, count })
    }

    /// Commands a robot's speeds (m/s, rad/s); shorthand for `robot_mut(id)?.set_velocity(v, w)`.
    pub fn set_velocity(&mut self, id: RobotId, v: f64, w: f64) -> Result<(), SimError> {
        self.robot_mut(id)?.set_velocity(v, w)
    }

    /// Moves a robot's true pose (odometry is untouched, as MobileSim's SIM_SET_POSE), stops
    /// its wheels and clears its stall and bumper flags.
    pub fn teleport(&mut self, id: RobotId, pose: Pose) -> Result<(), SimError> {
        let pose = checked_pose(pose)?;
        let r = self.robot_mut(id)?;
        r.pose = pose;
        r.drive.v = 0.0;
        r.drive.w = 0.0;
        r.stall = Stall::default();
        r.bumpers = Default::default();
        self.rebuild_crowd();
        Ok(())
    }

    /// Puts one robot back at its start pose, stopped, with odometry at zero.
    pub fn reset_robot(&mut self, id: RobotId) -> Result<(), SimError> {
        let start = self.robot(id)?.start_pose;
        self.teleport(id, start)?;
        let r = self.robot_mut(id)?;
        r.stop();
        r.reset_odometry();
        Ok(())
    }

    /// Restores the whole world to its state just after the robots were added: time zero, every
    /// robot at its start pose with fresh sensors and re-seeded noise, so a run replays exactly.
    pub fn reset(&mut self) {
        self.steps = 0;
        let seed = self.config.seed;
        for (i, r) in self.robots.iter_mut().enumerate() {
            *r = Robot::new(
                r.model.clone(),
                r.start_pose,
                &self.config.odometry,
                Rng::new(mix_seed(&[seed, i as u64])),
            );
        }
        self.balls.iter_mut().for_each(Ball::reset);
        self.rebuild_crowd();
    }

    /// Re-places every robot body (after robots were added, teleported or reset).
    fn rebuild_crowd(&mut self) {
        self.crowd.place_all(
            self.robots
                .iter()
                .map(|r| (r.pose, r.model.body.as_slice())),
        );
        self.regrid_crowd();
    }

    /// Re-buckets the robots for the coming step, each padded by how far it can move in it (a
    /// robot over a lowered speed limit is still slowing down, so its current speed counts too).
    fn regrid_crowd(&mut self) {
        let dt = self.config.dt;
        self.crowd.regrid(
            self.robots.iter().map(|r| {
                let speed = r.limits.max_trans_vel.max(r.drive.v.abs());
                (
                    r.pose.position(),
                    r.radius + speed * dt + 2.0 * crate::bumpers::BUMPER_SKIN,
                )
            }),
            &self.scene,
        );
    }

    /// Advances the world by one step: every robot moves (in id order, each seeing the others
    /// where they are at that moment) unless blocked, then the balls roll (each waiting while a
    /// robot is in its way), then the sonar discs due in this step fire from the robots' new
    /// poses, stamped with their own firing times.
    pub fn step(&mut self) {
        let dt = self.config.dt;
        self.regrid_crowd();
        for i in 0..self.robots.len() {
            self.move_robot(i, dt);
        }
        for ball in &mut self.balls {
            ball.roll(dt, &self.crowd, self.robots.len());
        }
        self.steps += 1;
        let t_end = self.time();
        for i in 0..self.robots.len() {
            self.fire_sonar(i, t_end);
        }
    }

    /// Runs `n` steps.
    pub fn step_n(&mut self, n: u64) {
        for _ in 0..n {
            self.step();
        }
    }

    /// Moves robot `i` by its drive over `dt`, as far as the obstacles let it (a blocked robot
    /// stops just short of the first contact and stalls), and sets its bumpers.
    fn move_robot(&mut self, i: usize, dt: f64) {
        let r = &mut self.robots[i];
        let (v, w) = r.drive.update(&r.limits, r.odometry.pose().theta, dt);
        let start = r.pose;
        let target = advance(&start, v * dt, w * dt);
        let (scene, crowd, r) = (&self.scene, &self.crowd, &self.robots[i]);
        let near = crowd.near(i);
        // A ball within a metre of the body's reach is handed to the exact test.
        let ball_near = self
            .balls
            .iter()
            .any(|b| (b.centre() - start.position()).length() < r.radius + b.radius() + 1.0);
        // Fast path: the broad phase found nothing within reach; most robot-steps end here.
        let (fraction, stalled, bumpers) = if near.is_empty() && !ball_near {
            (1.0, false, Bumpers::default())
        } else {
            let (_, body, _) = crowd.body(i);
            let motion = Move::new(start, &target, w * dt, body, r.radius);
            let mut obstacles = Vec::new();
            motion.gather(i, near, scene, crowd, &mut obstacles);
            motion.gather_balls(&self.balls, &mut obstacles);
            let outcome = motion.resolve(&obstacles);
            let bumpers = if obstacles.is_empty() {
                Bumpers::default()
            } else {
                motion.bumpers(outcome.fraction, &r.bumper_ring, &obstacles)
            };
            (outcome.fraction, outcome.stalled, bumpers)
        };
        let new_pose = if fraction == 1.0 {
            target
        } else {
            let p = start.position() + (target.position() - start.position()) * fraction;
            Pose::new(p.x, p.y, normalize_angle(start.theta + w * dt * fraction))
        };
        let config = self.config.odometry;
        let r = &mut self.robots[i];
        r.pose = new_pose;
        // Blocked, the wheels slip: the encoders count some of the motion that did not happen.
        let counted = if stalled || bumpers.any() {
            fraction + config.slip * (1.0 - fraction)
        } else {
            fraction
        };
        r.odometry
            .integrate(v * dt * counted, w * dt * counted, &config, &mut r.rng);
        r.drive.travelled(v * dt * fraction);
        r.drive.check_heading(r.odometry.pose().theta);
        if stalled {
            r.drive.v = 0.0;
            r.drive.w = 0.0;
        }
        r.stall = Stall {
            left: stalled,
            right: stalled,
        };
        r.bumpers = bumpers;
        self.crowd.update(i, &new_pose, &self.robots[i].model.body);
    }

    fn fire_sonar(&mut self, i: usize, t_end: f64) {
        let timing = self.config.sonar.timing;
        let due = {
            let r = &mut self.robots[i];
            r.sonar.due(timing, &r.model.sonar_arrays, t_end)
        };
        if due.is_empty() {
            return;
        }
        let offsets = ray_offsets(self.config.sonar.mode);
        let noise = self.config.sonar.noise;
        for (time, disc) in due {
            let r = &self.robots[i];
            let Some(mount) = r.model.sonar.get(disc) else {
                continue;
            };
            let (min, max) = (r.model.sonar_min_range, r.model.sonar_max_range);
            let origin = r.pose.compose(&mount.pose);
            let nearest = offsets
                .iter()
                .filter_map(|off| {
                    let dir = Vec2::from_angle(origin.theta + off);
                    let hit = self.cast_from(origin.position(), dir, max, Some(i))?;
                    self.echoes(origin.position(), dir, &hit)
                        .then_some(hit.distance)
                })
                .reduce(f64::min);
            let r = &mut self.robots[i];
            let range = match nearest {
                Some(d) => (d + r.rng.uniform(-noise, noise)).clamp(min, max),
                None => max,
            };
            r.sonar.record(disc, range, time);
        }
    }

    /// Whether a sonar ray's hit returns an echo under the sonar mode (only the specular mode
    /// loses echoes, on oblique surfaces).
    fn echoes(&self, origin: Vec2, dir: Vec2, hit: &RayHit) -> bool {
        let SonarMode::Specular { max_incidence } = self.config.sonar.mode else {
            return true;
        };
        let point = origin + dir * hit.distance;
        let normal = match hit.target {
            HitTarget::Wall(s) => self.scene.segments.get(s).map(|s| (s.b - s.a).perp()),
            HitTarget::Robot(r) => self
                .crowd
                .edge_near(r.0, point)
                .map(|(a, b)| (b - a).perp()),
            HitTarget::Ball(b) => self.balls.get(b.0).map(|b| point - b.centre()),
        };
        match normal {
            // |cos| of the angle between the ray and the normal, against the threshold's.
            Some(n) if n.length() > 0.0 => n.dot(dir).abs() / n.length() >= max_incidence.cos(),
            _ => true,
        }
    }

    /// The nearest wall or robot (other than `exclude`) hit by a ray from `origin` along the unit
    /// vector `dir`, within `max_range` metres.
    pub fn cast_ray(
        &self,
        origin: Vec2,
        dir: Vec2,
        max_range: f64,
        exclude: Option<RobotId>,
    ) -> Option<RayHit> {
        self.cast_from(origin, dir, max_range, exclude.map(|r| r.0))
    }

    pub(crate) fn cast_from(
        &self,
        origin: Vec2,
        dir: Vec2,
        max_t: f64,
        exclude: Option<usize>,
    ) -> Option<RayHit> {
        let wall = self.scene.cast(origin, dir, max_t);
        let limit = wall.map_or(max_t, |(_, t)| t);
        let nearest = match self.crowd.cast(origin, dir, limit, exclude) {
            Some((j, t)) if wall.is_none_or(|(_, tw)| t < tw) => Some(RayHit {
                distance: t,
                target: HitTarget::Robot(RobotId(j)),
            }),
            _ => wall.map(|(s, t)| RayHit {
                distance: t,
                target: HitTarget::Wall(s),
            }),
        };
        let limit = nearest.map_or(max_t, |h| h.distance);
        let ball = (self.balls.iter().enumerate())
            .filter_map(|(k, b)| Some((k, b.ray_hit(origin, dir)?)))
            .filter(|&(_, t)| t < limit)
            .min_by(|a, b| a.1.total_cmp(&b.1));
        match ball {
            Some((k, t)) => Some(RayHit {
                distance: t,
                target: HitTarget::Ball(BallId(k)),
            }),
            None => nearest,
        }
    }

    /// Switches every ray cast and collision test between the grids (the default) and loops
    /// over all segments and robots: the baseline the benchmark prints beside the fast path.
    pub fn set_brute_force(&mut self, on: bool) {
        Arc::make_mut(&mut self.scene).set_brute_force(on);
        self.crowd.set_brute_force(on);
    }

    /// Robot `id`'s body outline placed at `pose` (empty for an unknown id).
    pub fn body_polygon(&self, id: RobotId, pose: &Pose) -> Vec<Vec2> {
        self.robots
            .get(id.0)
            .map_or_else(Vec::new, |r| pose.transform_points(&r.model.body).collect())
    }

    pub(crate) fn scene(&self) -> &Arc<Scene> {
        &self.scene
    }

    pub(crate) fn crowd(&self) -> &Crowd {
        &self.crowd
    }
}

/// The pose after driving `ds` metres and turning `dth` radians along an arc.
fn advance(p: &Pose, ds: f64, dth: f64) -> Pose {
    let mid = p.theta + dth / 2.0;
    Pose::new(
        p.x + ds * mid.cos(),
        p.y + ds * mid.sin(),
        normalize_angle(p.theta + dth),
    )
}
