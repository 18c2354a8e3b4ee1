//! Bumper rings: 5 front and 5 rear segments placed as ARIA draws them (centres at +54, +27, 0,
//! -27, -54 degrees, the rear ring turned by 180 degrees), each a thin band just outside the body.

use crate::geometry::{Pose, Vec2, normalize_angle};
use crate::model::{BUMPERS_PER_RING, MAX_BODY_VERTICES};

/// Which bumper segments touch something. Bit i of `front` is front segment i counted from the
/// left (+54 degrees); bit i of `rear` is rear segment i counted from the right (-126 degrees),
/// both as ARIA orders them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Bumpers {
    /// Front segment bits (0..5).
    pub front: u8,
    /// Rear segment bits (0..5).
    pub rear: u8,
}

impl Bumpers {
    /// True when any segment is pressed.
    pub fn any(&self) -> bool {
        self.front != 0 || self.rear != 0
    }
}

/// How far outside the body a bumper still feels an obstacle (m).
pub(crate) const BUMPER_SKIN: f64 = 0.002;

const SEGMENT_WIDTH_DEG: f64 = 27.0;

/// The band pieces (convex quads in the robot frame) of every bumper segment: front 0..5, then
/// rear 0..5.
#[derive(Clone, Debug)]
pub(crate) struct BumperRing {
    segments: Vec<Vec<[Vec2; 4]>>,
    /// The body grown a little beyond the skin: nothing touches a bumper unless it meets this.
    envelope: Vec<Vec2>,
}

impl BumperRing {
    pub(crate) fn new(body: &[Vec2]) -> Self {
        let mut segments = Vec::with_capacity(2 * BUMPERS_PER_RING);
        for ring_offset in [0.0, 180.0] {
            for i in 0..BUMPERS_PER_RING {
                let centre = 54.0 - SEGMENT_WIDTH_DEG * i as f64 + ring_offset;
                let from = (centre - SEGMENT_WIDTH_DEG / 2.0).to_radians();
                segments.push(band(body, from, SEGMENT_WIDTH_DEG.to_radians()));
            }
        }
        let envelope = body
            .iter()
            .map(|&p| push_out(p, 3.0 * BUMPER_SKIN))
            .collect();
        Self { segments, envelope }
    }

    /// The body envelope placed at `pose`: only obstacles meeting it can touch a bumper.
    pub(crate) fn envelope_at(&self, pose: &Pose) -> ([Vec2; MAX_BODY_VERTICES], usize) {
        let mut buf = [Vec2::default(); MAX_BODY_VERTICES];
        for (b, p) in buf.iter_mut().zip(pose.transform_points(&self.envelope)) {
            *b = p;
        }
        (buf, self.envelope.len().min(MAX_BODY_VERTICES))
    }

    /// The pressed segments at `pose`: `touches(quad)` says whether a world-frame bumper quad
    /// meets an obstacle.
    pub(crate) fn pressed(&self, pose: &Pose, mut touches: impl FnMut(&[Vec2]) -> bool) -> Bumpers {
        let mut out = Bumpers::default();
        let placement = pose.placement();
        for (k, pieces) in self.segments.iter().enumerate() {
            let hit = pieces.iter().any(|q| {
                let world = q.map(|p| placement.apply(p));
                touches(&world)
            });
            if hit {
                if k < BUMPERS_PER_RING {
                    out.front |= 1 << k;
                } else {
                    out.rear |= 1 << (k - BUMPERS_PER_RING);
                }
            }
        }
        out
    }
}

/// Where the ray from the origin at angle `a` leaves the convex `body`.
fn outline_point(body: &[Vec2], a: f64) -> Vec2 {
    let dir = Vec2::from_angle(a);
    let n = body.len();
    let mut t = f64::INFINITY;
    for i in 0..n {
        let (p, q) = (body[i], body[(i + 1) % n]);
        let normal = Vec2::new((q - p).y, -(q - p).x);
        let den = normal.dot(dir);
        if den > 1e-15 {
            t = t.min(normal.dot(p) / den);
        }
    }
    dir * if t.is_finite() { t } else { 0.0 }
}

/// The outline between angles `from` and `from + width` (counter-clockwise), as quads of each
/// outline piece and its copy pushed out by the skin.
fn band(body: &[Vec2], from: f64, width: f64) -> Vec<[Vec2; 4]> {
    let mut pts = vec![outline_point(body, from)];
    let mut corners: Vec<(f64, Vec2)> = body
        .iter()
        .map(|v| {
            (
                normalize_angle(v.y.atan2(v.x) - from).rem_euclid(std::f64::consts::TAU),
                *v,
            )
        })
        .filter(|(rel, _)| *rel > 0.0 && *rel < width)
        .collect();
    corners.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts.extend(corners.into_iter().map(|(_, v)| v));
    pts.push(outline_point(body, from + width));
    let out = |p: Vec2| push_out(p, BUMPER_SKIN);
    // Counter-clockwise, as the overlap test needs: out along the skin, back along the body.
    pts.windows(2)
        .map(|w| [out(w[0]), out(w[1]), w[1], w[0]])
        .collect()
}

/// `p` moved `by` metres farther from the robot's centre of rotation.
fn push_out(p: Vec2, by: f64) -> Vec2 {
    let len = p.length();
    if len > 0.0 { p * (1.0 + by / len) } else { p }
}
