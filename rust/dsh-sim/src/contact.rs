//! One robot's move against what is near it, on parry2d: which solids and robots it can reach in
//! the step, how far it gets before the first contact along the way (its time of impact, found
//! on parry's distances along the path, so a fast robot cannot jump a thin wall between two
//! steps), and which bumper pieces touch where it ends up (intersection tests).
//!
//! parry's own nonlinear time of impact (`cast_shapes_nonlinear`) is not used: in f32 it reports
//! an impact at time 0 for shapes a tenth of a millimetre apart that move apart, which would
//! hold a robot against every wall it touched.
//!
//! Every query is posed in a frame centred on the robot's start position (see [`crate::shapes`]).

use parry2d::bounding_volume::BoundingVolume;
use parry2d::math::Pose as Isometry;
use parry2d::shape::{Ball as Disc, ConvexPolygon, Shape};

use crate::balls::Ball;
use crate::bumpers::{BUMPER_SKIN, BumperRing, Bumpers};
use crate::crowd::{Crowd, Near};
use crate::geometry::{Pose, Vec2, normalize_angle};
use crate::scene::Scene;
use crate::shapes::{Convex, Placed, isometry, separation, separation_beyond};

/// How close (m, along the path) the bisection brings a blocked robot to its first contact:
/// well inside the bumper skin.
const CONTACT_GAP: f64 = 0.0005;

/// How far (m) the fastest body point may travel between two checks of a move's path: far
/// less than any wall a body could slip past (the bodies are 0.38 m wide or more), so a check
/// between two steps' poses catches every wall the path crosses.
const SWEEP_STEP: f64 = 0.02;

/// The least gap (m) a move may leave to an obstacle, far above f32's rounding in the query
/// frame, so no later query mistakes a near miss for a contact or the other way round.
const MIN_GAP: f64 = 0.0001;

/// An obstacle placed in the mover's frame, with its distance from the body at the start.
pub(crate) struct Obstacle<'a> {
    pose: Isometry,
    shape: ObstacleShape<'a>,
    gap: f64,
}

enum ObstacleShape<'a> {
    Solid(Placed),
    Body(&'a ConvexPolygon),
    Ball(Disc),
}

impl Obstacle<'_> {
    fn convex(&self) -> Convex<'_> {
        match &self.shape {
            ObstacleShape::Solid(p) => p.convex(),
            ObstacleShape::Body(b) => Convex::Polygon(b),
            ObstacleShape::Ball(d) => Convex::Disc(d),
        }
    }

    fn shape(&self) -> &dyn Shape {
        match &self.shape {
            ObstacleShape::Solid(p) => p.shape(),
            ObstacleShape::Body(b) => *b,
            ObstacleShape::Ball(d) => d,
        }
    }
}

/// A robot's move in one step: from `start` along the chord to the end pose while turning at a
/// constant rate about the centre of rotation.
pub(crate) struct Move<'a> {
    start: Pose,
    chord: Vec2,
    turn: f64,
    body: &'a ConvexPolygon,
    /// Bounding radius of the body about the centre of rotation.
    radius: f64,
}

/// Where a move ends: the fraction of it made, and whether an obstacle cut it short.
pub(crate) struct Outcome {
    pub(crate) fraction: f64,
    pub(crate) stalled: bool,
}

impl<'a> Move<'a> {
    pub(crate) fn new(
        start: Pose,
        end: &Pose,
        turn: f64,
        body: &'a ConvexPolygon,
        radius: f64,
    ) -> Self {
        Self {
            start,
            chord: end.position() - start.position(),
            turn,
            body,
            radius,
        }
    }

    /// The largest distance any point of the body travels in the whole move.
    fn extent(&self) -> f64 {
        self.chord.length() + self.turn.abs() * self.radius
    }

    /// The world pose after `fraction` of the move.
    pub(crate) fn pose_at(&self, fraction: f64) -> Pose {
        let p = self.start.position() + self.chord * fraction;
        Pose::new(
            p.x,
            p.y,
            normalize_angle(self.start.theta + self.turn * fraction),
        )
    }

    /// The same pose in the query frame.
    fn local_at(&self, fraction: f64) -> Isometry {
        isometry(&self.pose_at(fraction), self.start.position())
    }

    /// The obstacles the body may come within the bumper skin of during the move, out of what
    /// the broad phase found near robot `me`.
    pub(crate) fn gather(
        &self,
        me: usize,
        near: &[Near],
        scene: &'a Scene,
        crowd: &'a Crowd,
        out: &mut Vec<Obstacle<'a>>,
    ) {
        let origin = self.start.position();
        let reach = self.extent() + 2.0 * BUMPER_SKIN;
        let at_start = self.local_at(0.0);
        for n in near {
            // A cheap bound on the distance first, then parry's exact one.
            let obstacle = match *n {
                Near::Solid(s) => {
                    let solid = &scene.solids[s];
                    if solid.distance_bound(origin) > self.radius + reach {
                        continue;
                    }
                    let (pose, placed) = solid.placed(origin);
                    Obstacle {
                        pose,
                        shape: ObstacleShape::Solid(placed),
                        gap: 0.0,
                    }
                }
                Near::Robot(j) if j != me => {
                    let (pose, shape, (c, r)) = crowd.body(j);
                    if (c - origin).length() - r > self.radius + reach {
                        continue;
                    }
                    Obstacle {
                        pose: isometry(pose, origin),
                        shape: ObstacleShape::Body(shape),
                        gap: 0.0,
                    }
                }
                Near::Robot(_) => continue,
            };
            self.keep_within(obstacle, reach, &at_start, out);
        }
    }

    /// Adds the balls the body may come within the bumper skin of during the move to `out`.
    pub(crate) fn gather_balls(&self, balls: &[Ball], out: &mut Vec<Obstacle<'a>>) {
        let origin = self.start.position();
        let reach = self.extent() + 2.0 * BUMPER_SKIN;
        let at_start = self.local_at(0.0);
        for ball in balls {
            if (ball.centre() - origin).length() - ball.radius() > self.radius + reach {
                continue;
            }
            let obstacle = Obstacle {
                pose: Isometry::from_translation(crate::shapes::vector(ball.centre(), origin)),
                shape: ObstacleShape::Ball(Disc::new(ball.radius() as f32)),
                gap: 0.0,
            };
            self.keep_within(obstacle, reach, &at_start, out);
        }
    }

    /// Keeps `obstacle` in `out` when its gap to the body at the start is within `reach`.
    fn keep_within(
        &self,
        mut obstacle: Obstacle<'a>,
        reach: f64,
        at_start: &Isometry,
        out: &mut Vec<Obstacle<'a>>,
    ) {
        obstacle.gap = separation_beyond(
            at_start,
            Convex::Polygon(self.body),
            &obstacle.pose,
            obstacle.convex(),
            reach,
        )
        .max(0.0);
        if obstacle.gap <= reach {
            out.push(obstacle);
        }
    }

    /// The smallest gap between the body after `fraction` of the move and the obstacles.
    fn gap_at(&self, fraction: f64, obstacles: &[Obstacle<'_>]) -> f64 {
        let pose = self.local_at(fraction);
        obstacles
            .iter()
            .map(|o| gap(&pose, self.body, o))
            .fold(f64::INFINITY, f64::min)
    }

    /// How far the robot gets: all the way unless the body would meet an obstacle on the way
    /// (come within the least gap of one), then to just short of the first contact. The path
    /// is checked every `SWEEP_STEP` of the fastest body point's travel, so a fast robot cannot
    /// jump a wall, however thin, between two steps; then bisection closes in on the contact.
    /// A robot that starts in contact moves freely, so it can get out.
    pub(crate) fn resolve(&self, obstacles: &[Obstacle<'_>]) -> Outcome {
        let extent = self.extent();
        let start_gap = obstacles
            .iter()
            .map(|o| o.gap)
            .fold(f64::INFINITY, f64::min);
        if obstacles.is_empty() || extent == 0.0 || start_gap <= 0.0 {
            return Outcome {
                fraction: 1.0,
                stalled: false,
            };
        }
        // A robot already closer than the least gap (placed there) may not get closer still;
        // the micrometre allows for the rounding of a different query frame.
        let needed = MIN_GAP.min(start_gap) - 1e-6;
        let samples = (extent / SWEEP_STEP).ceil().clamp(1.0, 10_000.0) as u32;
        let mut free = 0.0;
        for k in 1..=samples {
            let f = f64::from(k) / f64::from(samples);
            if self.gap_at(f, obstacles) >= needed {
                free = f;
                continue;
            }
            let (mut lo, mut hi) = (free, f);
            let halvings = (extent * (hi - lo) / CONTACT_GAP)
                .log2()
                .ceil()
                .clamp(1.0, 30.0) as u32;
            for _ in 0..halvings {
                let mid = (lo + hi) / 2.0;
                if self.gap_at(mid, obstacles) < needed {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return Outcome {
                fraction: lo,
                stalled: true,
            };
        }
        Outcome {
            fraction: 1.0,
            stalled: false,
        }
    }

    /// The bumper segments touching an obstacle after `fraction` of the move.
    pub(crate) fn bumpers(
        &self,
        fraction: f64,
        ring: &BumperRing,
        obstacles: &[Obstacle<'_>],
    ) -> Bumpers {
        let pose = self.local_at(fraction);
        // Only obstacles within the skin can touch a bumper; each in the robot frame.
        let touching: Vec<(Isometry, &Obstacle<'_>)> = obstacles
            .iter()
            .filter(|o| gap(&pose, self.body, o) <= BUMPER_SKIN * 1.01)
            .map(|o| (pose.inv_mul(&o.pose), o))
            .collect();
        if touching.is_empty() {
            return Bumpers::default();
        }
        let boxes: Vec<_> = touching
            .iter()
            .map(|(rel, o)| o.shape().compute_aabb(rel))
            .collect();
        ring.pressed(|piece| {
            touching.iter().zip(&boxes).any(|((rel, o), b)| {
                piece.bounds.intersects(b)
                    && separation(
                        &Isometry::IDENTITY,
                        Convex::Polygon(&piece.shape),
                        rel,
                        o.convex(),
                    ) <= 0.0
            })
        })
    }
}

/// The gap from the body at `pose` to the obstacle (at most 0 when they touch or overlap).
fn gap(pose: &Isometry, body: &ConvexPolygon, o: &Obstacle<'_>) -> f64 {
    separation(pose, Convex::Polygon(body), &o.pose, o.convex()).max(0.0)
}
