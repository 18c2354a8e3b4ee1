//! Coloured balls on the floor, for the camera's perception to find: each a solid disc to the
//! robots' bodies, a circle to the sonar and laser rays, a shaded sphere to the camera. A ball
//! rolls along its looped path at its speed and waits while a robot stands in its way, so a
//! robot touches one only by driving into it.

use parry2d::math::Pose as Isometry;
use parry2d::shape::Ball as Disc;

use crate::crowd::Crowd;
use crate::error::SimError;
use crate::geometry::Vec2;
use crate::shapes::{Convex, isometry, separation};

/// Index of a ball in its world, in the order balls were added (0, 1, ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BallId(pub usize);

/// What a ball is and how it moves.
#[derive(Clone, Debug, PartialEq)]
pub struct BallSpec {
    /// Radius (m); the ball rests on the floor, its centre this high.
    pub radius: f64,
    /// Colour in the camera image (RGB), shaded by the light.
    pub colour: [u8; 3],
    /// Points (m) the ball rolls to in turn, looped; empty for a ball that stays put.
    pub path: Vec<Vec2>,
    /// Speed along the path (m/s).
    pub speed: f64,
}

impl Default for BallSpec {
    fn default() -> Self {
        Self {
            radius: 0.1,
            colour: [230, 40, 30],
            path: Vec::new(),
            speed: 0.0,
        }
    }
}

/// Most points a path may have, so a bad call cannot allocate without bound.
const MAX_PATH: usize = 10_000;

/// How near (m) a ball may come to a robot's body before it waits: the bumpers' reach and a
/// little, so the ball never presses a bumper by rolling into a robot that stands still.
const WAIT_GAP: f64 = 0.02;

/// A ball in the world.
#[derive(Clone, Debug, PartialEq)]
pub struct Ball {
    spec: BallSpec,
    start: Vec2,
    centre: Vec2,
    /// The path point the ball rolls to next.
    next: usize,
}

impl Ball {
    /// A ball at `centre`, checked: finite numbers, a radius of 1 cm to 1 m, a speed of 0 to
    /// 10 m/s, at most `MAX_PATH` path points.
    pub(crate) fn new(centre: Vec2, spec: BallSpec) -> Result<Ball, SimError> {
        let bad = |what, value| Err(SimError::BadValue { what, value });
        if !(centre.x.is_finite() && centre.y.is_finite()) {
            return bad(
                "ball position",
                if centre.x.is_finite() {
                    centre.y
                } else {
                    centre.x
                },
            );
        }
        if !(spec.radius.is_finite() && (0.01..=1.0).contains(&spec.radius)) {
            return bad("ball radius (0.01 to 1 m)", spec.radius);
        }
        if !(spec.speed.is_finite() && (0.0..=10.0).contains(&spec.speed)) {
            return bad("ball speed (0 to 10 m/s)", spec.speed);
        }
        if spec.path.len() > MAX_PATH {
            return bad("ball path length", spec.path.len() as f64);
        }
        if let Some(p) = spec
            .path
            .iter()
            .find(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            return bad("ball path point", if p.x.is_finite() { p.y } else { p.x });
        }
        Ok(Ball {
            spec,
            start: centre,
            centre,
            next: 0,
        })
    }

    /// Where the ball is (m).
    pub fn centre(&self) -> Vec2 {
        self.centre
    }

    /// Its radius (m).
    pub fn radius(&self) -> f64 {
        self.spec.radius
    }

    /// Its colour (RGB).
    pub fn colour(&self) -> [u8; 3] {
        self.spec.colour
    }

    /// Back where it was added, heading for its path's first point.
    pub(crate) fn reset(&mut self) {
        self.centre = self.start;
        self.next = 0;
    }

    /// Rolls the ball `dt` seconds along its path, turning at each point reached, unless the
    /// place it would reach is within `WAIT_GAP` of a robot's body: then it waits this step.
    pub(crate) fn roll(&mut self, dt: f64, crowd: &Crowd, robots: usize) {
        let path = &self.spec.path;
        if path.is_empty() || self.spec.speed == 0.0 {
            return;
        }
        let (mut at, mut next, mut left) = (self.centre, self.next, self.spec.speed * dt);
        // A path of one point (or of repeated points) ends the walk there: bounded by turns.
        for _ in 0..path.len() + 1 {
            let to = path[next];
            let d = (to - at).length();
            if d > left {
                at = at + (to - at) * (left / d);
                break;
            }
            left -= d;
            at = to;
            next = (next + 1) % path.len();
        }
        if !self.meets_robot(at, crowd, robots) {
            self.centre = at;
            self.next = next;
        }
    }

    fn meets_robot(&self, at: Vec2, crowd: &Crowd, robots: usize) -> bool {
        let r = self.spec.radius;
        let disc = Disc::new(r as f32);
        (0..robots).any(|j| {
            let (pose, shape, (c, reach)) = crowd.body(j);
            (c - at).length() <= reach + r + WAIT_GAP
                && separation(
                    &isometry(pose, at),
                    Convex::Polygon(shape),
                    &Isometry::IDENTITY,
                    Convex::Disc(&disc),
                ) <= WAIT_GAP
        })
    }

    /// The distance along the unit ray from `origin` to the ball's circle (its outline on the
    /// floor plane, as the sonar and laser see it), when it is met ahead.
    pub fn ray_hit(&self, origin: Vec2, dir: Vec2) -> Option<f64> {
        circle_ray_hit(self.centre, self.spec.radius, origin, dir)
    }
}

/// The distance along the unit ray `dir` from `origin` to the circle of `centre` and `radius`,
/// where it enters it ahead (0 from inside).
pub(crate) fn circle_ray_hit(centre: Vec2, radius: f64, origin: Vec2, dir: Vec2) -> Option<f64> {
    let off = centre - origin;
    let along = off.dot(dir);
    let across2 = off.dot(off) - along * along;
    let r2 = radius * radius;
    if across2 > r2 {
        return None;
    }
    let half = (r2 - across2).sqrt();
    let (near, far) = (along - half, along + half);
    if far < 0.0 { None } else { Some(near.max(0.0)) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_enters_the_circle_where_it_meets_it_and_misses_beside_it() {
        let c = Vec2::new(2.0, 0.0);
        let x = Vec2::new(1.0, 0.0);
        assert!((circle_ray_hit(c, 0.5, Vec2::default(), x).unwrap() - 1.5).abs() < 1e-12);
        assert_eq!(circle_ray_hit(c, 0.5, Vec2::new(0.0, 0.6), x), None);
        assert_eq!(circle_ray_hit(c, 0.5, Vec2::new(3.0, 0.0), x), None);
        assert_eq!(circle_ray_hit(c, 0.5, Vec2::new(2.0, 0.1), x), Some(0.0));
    }

    #[test]
    fn a_ball_rolls_its_looped_path_at_its_speed() {
        let square = [(1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.0, 0.0)];
        let spec = BallSpec {
            path: square.iter().map(|&(x, y)| Vec2::new(x, y)).collect(),
            speed: 0.5,
            ..BallSpec::default()
        };
        let mut ball = Ball::new(Vec2::default(), spec).unwrap();
        let crowd = Crowd::empty();
        for _ in 0..300 {
            ball.roll(0.01, &crowd, 0); // 1.5 m: round the first corner
        }
        assert!(
            (ball.centre() - Vec2::new(1.0, 0.5)).length() < 1e-9,
            "{:?}",
            ball.centre()
        );
        for _ in 0..800 {
            ball.roll(0.01, &crowd, 0); // 4 m more: once round, back to (1, 0.5)
        }
        assert!(
            (ball.centre() - Vec2::new(1.0, 0.5)).length() < 1e-9,
            "{:?}",
            ball.centre()
        );
        ball.reset();
        assert_eq!(ball.centre(), Vec2::default());
    }

    #[test]
    fn bad_balls_are_refused() {
        let bad = |centre, spec| Ball::new(centre, spec).is_err();
        let spec = BallSpec::default;
        assert!(bad(Vec2::new(f64::NAN, 0.0), spec()));
        assert!(bad(
            Vec2::default(),
            BallSpec {
                radius: 0.0,
                ..spec()
            }
        ));
        assert!(bad(
            Vec2::default(),
            BallSpec {
                speed: -1.0,
                ..spec()
            }
        ));
        let path = vec![Vec2::new(f64::INFINITY, 0.0)];
        assert!(bad(Vec2::default(), BallSpec { path, ..spec() }));
        assert!(!bad(Vec2::default(), spec()));
    }
}
