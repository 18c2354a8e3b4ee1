//! The motion guard: whatever advance and followwall want, the robot's body stays off the
//! echoes around it.
//!
//! Forward speed is capped so the robot can stop before its body meets an echo on the arc it
//! is about to drive (gotopoint's regions look along the goal's corridor only, and a robot
//! turning towards the goal sweeps its front corners outside it). Before a turn on the spot
//! that would swing a corner into an echo, it creeps to where the turn is clear; blocked at
//! once, it swerves; with an echo deeper in than it may be, it eases off. The echoes are the
//! collector's, those it heard by the body and holds there ([`Guard::hold`]) and, while
//! navigate keeps them awake, the known walls of its map.
//!
//! This is `dsh.behaviors.guard` (the Python reference) operation for operation, in the same
//! order, so that a seeded run drives the same with either: every comment there on why holds
//! here.

use crate::frames::{from_robot_frame, to_robot_frame};

/// Half length and half width (m) of the rectangle the guard keeps echoes out of: a Pioneer
/// 2-DX's body (0.44 x 0.38 m, symmetric about the centre of rotation) and 3 cm.
pub const BODY: Body = Body {
    half_length: 0.25,
    half_width: 0.22,
};
/// How far (m) the rectangle reaches beyond the body itself.
pub const MARGIN: f64 = 0.03;
/// The deceleration (m/s^2) the guard counts on: under the Pioneer's 0.6 m/s^2, for the
/// control period's delay.
pub const DECEL: f64 = 0.4;
/// Turn rates (rad/s, added to the one asked) of the arcs tried when blocked at once ...
const SWERVE: [f64; 6] = [0.3, -0.3, 0.6, -0.6, 1.0, -1.0];
/// ... and their speed (m/s).
const SWERVE_SPEED: f64 = 0.15;
/// How deep (m) an echo may come inside the rectangle: 1 cm short of the body itself (below
/// it an echo may come 5 mm deeper a turn, odometry's and the arc's jitter).
pub const TOUCH: f64 = 0.02;
/// Creeping speed (m/s) that takes a body corner away from an echo before turning on the spot.
pub const CREEP: f64 = 0.05;
/// How far (cm) the guard looks, back and forward, for a place from where a turn is clear.
const SHIFTS_CM: u32 = 30;
/// How far (m) the guard expects a surface to go on beyond the echoes heard from it.
pub const REACH: f64 = 0.1;
/// The speed (m/s) the guard slows to, at most, for a surface expected but not heard.
pub const WARY: f64 = 0.1;
/// Small moves (v, w) that may take the body off an echo deeper than `TOUCH`, and how far
/// each goes in one look (m, rad).
const EASE: [(f64, f64, f64, f64); 4] = [
    (-CREEP, 0.0, -0.02, 0.0),
    (CREEP, 0.0, 0.02, 0.0),
    (0.0, 0.3, 0.0, 0.05),
    (0.0, -0.3, 0.0, -0.05),
];

/// The rectangle kept clear: half length (x) and half width (y), m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body {
    pub half_length: f64,
    pub half_width: f64,
}

impl Body {
    /// How deep (m) a point lies inside the rectangle (> 0: inside).
    fn depth(&self, x: f64, y: f64) -> f64 {
        (self.half_length - x.abs()).min(self.half_width - y.abs())
    }

    /// How far beyond the rectangle the guard holds an echo: as far as its corners swing out
    /// beyond its sides in a turn on the spot.
    pub fn hold_distance(&self) -> f64 {
        self.half_length.hypot(self.half_width) - self.half_width
    }
}

/// A point (x, y), m.
pub type Point = [f64; 2];

/// Whether, at any of the future poses (x, y, phi) of the robot (current frame), an echo comes
/// inside the body deeper than it is now (an echo already within the margin may stay there:
/// moving along or away from it is allowed; see `TOUCH`).
fn met(points: &[Point], poses: impl IntoIterator<Item = (f64, f64, f64)>, body: &Body) -> bool {
    Echoes::new(points, body).met(poses)
}

/// Echoes with how deep each may come inside the body, for testing many poses.
struct Echoes<'a> {
    points: &'a [Point],
    limits: Vec<f64>,
    body: &'a Body,
}

impl<'a> Echoes<'a> {
    fn new(points: &'a [Point], body: &'a Body) -> Echoes<'a> {
        let limits = (points.iter())
            .map(|&[px, py]| {
                let now = body.depth(px, py);
                ((now + 0.005).min(TOUCH)).max(now + 1e-9)
            })
            .collect();
        Echoes {
            points,
            limits,
            body,
        }
    }

    fn met(&self, poses: impl IntoIterator<Item = (f64, f64, f64)>) -> bool {
        poses
            .into_iter()
            .any(|pose| self.met_by(pose, 0..self.points.len()))
    }

    /// Whether, at `pose`, one of the echoes `ids` comes inside the body deeper than now.
    fn met_by(&self, (x, y, phi): (f64, f64, f64), ids: impl Iterator<Item = usize>) -> bool {
        self.met_at(x, y, phi.sin_cos(), ids)
    }

    /// `met_by` at (`x`, `y`) turned by the angle whose (sine, cosine) is `turned`.
    fn met_at(&self, x: f64, y: f64, (s, c): (f64, f64), ids: impl Iterator<Item = usize>) -> bool {
        ids.into_iter().any(|i| {
            let ([px, py], limit) = (self.points[i], self.limits[i]);
            let (dx, dy) = (px - x, py - y);
            let there = self.body.depth(c * dx + s * dy, -s * dx + c * dy);
            there > 0.0 && there > limit
        })
    }
}

/// How far (m) the robot's centre can drive along the arc of (`v`, `w`) before an echo among
/// `points` (robot frame) comes inside `body`; infinite when nothing is met within `horizon`
/// m, or when not driving forward.
pub fn free_arc(points: &[Point], v: f64, w: f64, body: &Body, horizon: f64) -> f64 {
    if points.is_empty() || v <= 0.0 {
        return f64::INFINITY;
    }
    const STEP: f64 = 0.05;
    // numpy's arange(STEP, horizon + STEP / 2, STEP): start + i * step.
    let n = ((horizon + STEP / 2.0 - STEP) / STEP).ceil().max(0.0) as usize;
    let k = w / v; // the arc's curvature
    // An echo comes inside the body at a pose only if it lies within the body's half diagonal
    // of the pose's centre, so only the echoes that near the arc's path can ever be met: the
    // rest are left out before any pose is tried (most calls then try none).
    let reach = body.half_length.hypot(body.half_width) * (1.0 + 1e-9) + 1e-9;
    let path = Path::new(k, n as f64 * STEP, reach);
    let near: Vec<Point> = points.iter().copied().filter(|p| path.near(p)).collect();
    if near.is_empty() {
        return f64::INFINITY;
    }
    let echoes = Echoes::new(&near, body);
    // Of those, each step tests just the ring whose distance from the robot is within the
    // half diagonal of the pose's own, found among them sorted by squared distance.
    let mut by_range: Vec<(f64, usize)> = (near.iter().enumerate())
        .map(|(i, &[x, y])| (x * x + y * y, i))
        .collect();
    by_range.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    let ring = |x: f64, y: f64| {
        let c = x.hypot(y);
        let (near, far) = ((c - reach).max(0.0).powi(2), (c + reach).powi(2));
        let lo = by_range.partition_point(|e| e.0 < near);
        let hi = by_range.partition_point(|e| e.0 <= far);
        by_range[lo..hi].iter().map(|e| e.1) // near <= far, so lo <= hi
    };
    (0..n)
        .map(|i| STEP + i as f64 * STEP)
        .find(|&s| {
            let ((x, y, _), turned) = arc_pose(k, s);
            echoes.met_at(x, y, turned, ring(x, y))
        })
        .map_or(f64::INFINITY, |s| s - STEP)
}

/// The band around the path of an arc from the origin within which an echo may come inside
/// the body at one of its poses: `reach` (the body's half diagonal) and a margin far above
/// the rounding of the poses either side of the line or circle the arc follows, and no
/// further from the origin than its length and `reach`.
struct Path {
    /// The circle's centre is (0, 1 / k); None for an arc taken as straight (as `arc_pose`).
    inverse_k: Option<f64>,
    band: f64,
    farthest2: f64,
}

impl Path {
    fn new(k: f64, length: f64, reach: f64) -> Path {
        let band = reach + 1e-6;
        Path {
            inverse_k: (k.abs() >= 1e-6).then(|| 1.0 / k),
            band,
            farthest2: (length + band).powi(2),
        }
    }

    fn near(&self, &[x, y]: &Point) -> bool {
        let r2 = x * x + y * y;
        if r2 > self.farthest2 {
            return false;
        }
        match self.inverse_k {
            None => y.abs() <= self.band && x >= -self.band,
            // |p - c| - |1 / k| as (|p - c|^2 - 1 / k^2) / (|p - c| + |1 / k|), whose numerator
            // x^2 + y^2 - 2 y / k has no cancellation of 1 / k^2 however straight the arc.
            Some(inverse_k) => {
                let radius = inverse_k.abs();
                let to_centre = (x * x + (y - inverse_k).powi(2)).sqrt();
                ((r2 - 2.0 * y * inverse_k) / (to_centre + radius)).abs() <= self.band
            }
        }
    }
}

/// The pose (x, y, phi) after `s` m along an arc of curvature `k` from the origin, and its
/// heading's (sine, cosine), taken once for both.
fn arc_pose(k: f64, s: f64) -> ((f64, f64, f64), (f64, f64)) {
    let phi = k * s;
    let (sin, cos) = phi.sin_cos();
    let at = if k.abs() < 1e-6 {
        (s, 0.0, phi)
    } else {
        (sin / k, (1.0 - cos) / k, phi)
    };
    (at, (sin, cos))
}

/// The speed (m/s) from which the robot stops within `free` m (and 5 cm to spare).
fn stoppable(free: f64, decel: f64) -> f64 {
    (2.0 * decel * (free - 0.05).max(0.0)).sqrt()
}

/// numpy's linspace(0, stop, n)[1:]: i * (stop / (n - 1)), the last one `stop` itself.
fn linspace_tail(stop: f64, n: usize) -> impl Iterator<Item = f64> {
    let step = stop / (n - 1) as f64;
    (1..n).map(move |i| if i == n - 1 { stop } else { i as f64 * step })
}

/// What the guard is told besides the echoes: which way to creep first (-1 back, 1 forward)
/// and whether it is already creeping that way.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Creep {
    pub prefer: f64,
    pub keep: bool,
}

/// (v, w) made safe (`dsh.behaviors.guard.guarded`): `v` capped so the robot can stop within
/// the free part of its arc; a turn on the spot that would swing a corner into an echo first
/// creeps to where it is clear; blocked at once, a slow swerve. Points `expected` but not
/// heard ahead of the body only slow the robot, down to `WARY`; beside it they count as
/// echoes on the arc (not for a turn on the spot), unless they lie within the body itself.
pub fn guarded(
    v: f64,
    w: f64,
    points: &[Point],
    expected: &[Point],
    body: &Body,
    creep: Creep,
) -> (f64, f64) {
    if points.is_empty() && expected.is_empty() {
        return (v, w);
    }
    if let Some(away) = unpinned(points, body) {
        return away;
    }
    let expected: Vec<Point> = (expected.iter())
        .filter(|&&[x, y]| body.depth(x, y) <= MARGIN)
        .copied()
        .collect();
    let (beside, ahead): (Vec<Point>, Vec<Point>) =
        (expected.iter()).partition(|&&[x, _]| x.abs() <= body.half_length);
    let heard = points;
    let points: Vec<Point> = points.iter().chain(&beside).copied().collect();
    if v.abs() < CREEP && w != 0.0 {
        return turn(v, w, heard, body, creep);
    }
    let wanted = v;
    let mut v = v.min(stoppable(free_arc(&points, v, w, body, 2.0), DECEL));
    if v < CREEP && CREEP <= wanted {
        for dw in SWERVE {
            let slow = stoppable(free_arc(&points, SWERVE_SPEED, w + dw, body, 2.0), DECEL);
            if slow >= CREEP {
                return (SWERVE_SPEED.min(slow), w + dw);
            }
        }
        if w != 0.0 {
            return turn(v, w, heard, body, creep);
        }
    }
    if !ahead.is_empty() && v > WARY {
        let slow = stoppable(free_arc(&ahead, v, w, body, 2.0), DECEL);
        v = v.min(WARY.max(slow));
    }
    (v, w)
}

/// A turn on the spot made safe: as asked where it swings no corner into an echo, else a
/// creep to the nearest place, back or forward (every centimetre up to 30 cm), from where it
/// does not; already creeping (`keep`), any such place the way it creeps comes first.
fn turn(v: f64, w: f64, points: &[Point], body: &Body, creep: Creep) -> (f64, f64) {
    let spin = |points: &[Point]| {
        met(
            points,
            linspace_tail(0.5 * w, 6).map(|a| (0.0, 0.0, a)),
            body,
        )
    };
    if !spin(points) {
        return (v, w);
    }
    let (prefer, keep) = (creep.prefer, creep.keep);
    let ways: &[&[f64]] = if keep {
        &[&[prefer], &[-prefer]]
    } else {
        &[&[prefer, -prefer]]
    };
    for group in ways {
        for cm in 1..=SHIFTS_CM {
            let shift = f64::from(cm) / 100.0;
            for &way in *group {
                let path = linspace_tail(way * shift, 4).map(|x| (x, 0.0, 0.0));
                if met(points, path, body) {
                    continue;
                }
                let moved: Vec<Point> = (points.iter())
                    .map(|&[x, y]| [x - way * shift, y])
                    .collect();
                if !spin(&moved) {
                    return (way * CREEP, 0.0);
                }
            }
        }
    }
    (v, w)
}

/// The small move that eases the body off echoes deeper than `TOUCH`, or None when none is
/// that deep (moving along such an echo is no cure: the real body is wider further in).
fn unpinned(points: &[Point], body: &Body) -> Option<(f64, f64)> {
    if !(points.iter()).any(|&[x, y]| body.depth(x, y) > TOUCH) {
        return None; // as almost always: nothing to split
    }
    let (pinned, free): (Vec<Point>, Vec<Point>) =
        points.iter().partition(|&&[x, y]| body.depth(x, y) > TOUCH);
    let mut deepest = (pinned.iter()).fold(f64::NEG_INFINITY, |m, &[x, y]| m.max(body.depth(x, y)));
    let mut best = None;
    for (v, w, dx, dphi) in EASE {
        let (c, s) = (dphi.cos(), dphi.sin());
        let there = (pinned.iter()).fold(f64::NEG_INFINITY, |m, &[x, y]| {
            let px = x - dx;
            m.max(body.depth(c * px + s * y, -s * px + c * y))
        });
        if there < deepest && !met(&free, [(dx, 0.0, dphi)], body) {
            (best, deepest) = (Some((v, w)), there);
        }
    }
    best
}

/// For every two of `points` (robot frame) in front of the body's rear and under `near` m
/// apart (not the same spot), a point `reach` m beyond them along the line through them,
/// ahead of the robot's centre, where that line comes in towards the robot's way: a
/// single-ray sonar hears a face that crosses the robot's way only where a ray meets it
/// (`dsh.behaviors.guard.continued` says more).
pub fn continued(points: &[Point], reach: f64, near: f64) -> Vec<Point> {
    let mut ahead: Vec<Point> = (points.iter())
        .filter(|p| p[0] > -BODY.half_length)
        .copied()
        .collect();
    let mut out = Vec::new();
    if ahead.len() < 2 {
        return out;
    }
    // Pairs plainly outside (0.04, near) are left out, with a margin far above rounding,
    // before the exact test on hypot: those further apart in x than `near`, by walking only
    // the window of the points sorted by x, and the rest by their squared distance. (Whoever
    // reads the continued points takes them as a set: their order is of no account.)
    let (low, high) = (
        (0.04_f64 * (1.0 - 1e-6)).powi(2),
        (near * (1.0 + 1e-6)).powi(2),
    );
    let apart = near * (1.0 + 1e-6);
    // A continued point comes in (|p.y| < |pj.y| - reach / 2) only beyond a `pj` further than
    // reach / 2 from the way, along a line from `pi` that heads towards the way more steeply
    // than 30 degrees (dy / r beyond 1/2): the pairs that cannot are left out before the hypot,
    // as a wall alongside the robot's way is. (So for a positive `reach`: any other gets every
    // pair tested.)
    let forward = reach > 0.0;
    let off_the_way = if forward {
        0.5 * reach * (1.0 - 1e-9)
    } else {
        f64::NEG_INFINITY
    };
    let comes_in = |pj: &Point, dx: f64, dy: f64| {
        !forward || (dy * pj[1] < 0.0 && 3.0 * dy * dy > dx * dx * (1.0 - 1e-6))
    };
    ahead.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]));
    for pi in &ahead {
        let from = ahead.partition_point(|p| p[0] < pi[0] - apart);
        for pj in ahead[from..].iter().take_while(|p| p[0] <= pi[0] + apart) {
            if pj[1].abs() <= off_the_way {
                continue;
            }
            let (dx, dy) = (pj[0] - pi[0], pj[1] - pi[1]);
            let r2 = dx * dx + dy * dy;
            if r2 < low || r2 > high || !comes_in(pj, dx, dy) {
                continue;
            }
            let r = dx.hypot(dy);
            if !(r > 0.04 && r < near) {
                continue;
            }
            let p = [pj[0] + dx / r * reach, pj[1] + dy / r * reach];
            if p[1].abs() < pj[1].abs() - 0.5 * reach && p[0] > 0.0 {
                out.push(p);
            }
        }
    }
    out
}

/// The guard of one body, shared by the motor schemas that drive it: it keeps creeping the
/// way it crept last (two places from where a turn is clear, one each way, do not make it
/// rock), and it holds the echoes heard by the body.
#[derive(Clone, Debug)]
pub struct Guard {
    pub body: Body,
    prefer: f64,
    creeping: bool,
    /// The echoes held by the body (odometry frame).
    held: Vec<Point>,
}

impl Default for Guard {
    fn default() -> Guard {
        Guard::new(BODY)
    }
}

impl Guard {
    pub fn new(body: Body) -> Guard {
        Guard {
            body,
            prefer: -1.0,
            creeping: false,
            held: Vec::new(),
        }
    }

    /// `points` (the collector's, robot frame at the odometry `pose`) and the echoes held by
    /// the body: one that came within the hold distance of the rectangle is held, however long
    /// ago it was heard, until the body has left it or come over it (deeper than `MARGIN`).
    /// By the body no ray may hear it again, and the collector's memory forgets it.
    pub fn hold(&mut self, points: &[Point], pose: [f64; 3]) -> Vec<Point> {
        let held = to_robot_frame(&self.held, pose);
        let hold = self.body.hold_distance();
        let by_body = |&[x, y]: &Point| {
            let depth = self.body.depth(x, y);
            depth > -hold && depth <= MARGIN
        };
        let near: Vec<Point> = points
            .iter()
            .chain(&held)
            .filter(|p| by_body(p))
            .copied()
            .collect();
        // One echo a centimetre (numpy's round half to even, as the reference's np.unique of
        // rounded points): the collector gives its remembered echoes every iteration.
        let mut keys = std::collections::HashSet::with_capacity(near.len());
        let kept: Vec<Point> = from_robot_frame(&near, pose)
            .iter()
            .zip(&near)
            .filter(|(w, _)| {
                keys.insert((
                    (w[0] * 100.0).round_ties_even() as i64,
                    (w[1] * 100.0).round_ties_even() as i64,
                ))
            })
            .map(|(_, &p)| p)
            .collect();
        self.held = from_robot_frame(&kept, pose);
        points
            .iter()
            .copied()
            .chain(held.into_iter().filter(|p| by_body(p)))
            .collect()
    }

    /// (v, w) made safe for this body ([`guarded`]), remembering which way it crept.
    pub fn command(&mut self, v: f64, w: f64, points: &[Point], expected: &[Point]) -> (f64, f64) {
        let creep = Creep {
            prefer: self.prefer,
            keep: self.creeping,
        };
        let (v_out, w_out) = guarded(v, w, points, expected, &self.body, creep);
        self.creeping = w != 0.0 && w_out == 0.0 && v_out.abs() == CREEP;
        if self.creeping {
            self.prefer = 1.0_f64.copysign(v_out);
        }
        (v_out, w_out)
    }

    /// How many echoes the body holds.
    pub fn held(&self) -> usize {
        self.held.len()
    }
}

#[cfg(test)]
mod tests;
