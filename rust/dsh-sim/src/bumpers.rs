//! Bumper rings: 5 front and 5 rear segments placed as ARIA draws them (centres at +54, +27, 0,
//! -27, -54 degrees, the rear ring turned by 180 degrees), each a thin band just outside the body,
//! made of convex parry2d polygons.

use parry2d::bounding_volume::Aabb as ParryAabb;
use parry2d::shape::{ConvexPolygon, Shape};

use crate::geometry::{Vec2, normalize_angle};
use crate::model::BUMPERS_PER_RING;
use crate::shapes;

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

/// One piece of a bumper's band: a convex quad in the robot frame, with its box for a cheap
/// rejection before parry's exact test.
#[derive(Clone, Debug)]
pub(crate) struct Piece {
    pub(crate) shape: ConvexPolygon,
    pub(crate) bounds: ParryAabb,
}

/// The band pieces of every bumper segment: front 0..5, then rear 0..5.
#[derive(Clone, Debug)]
pub(crate) struct BumperRing {
    segments: Vec<Vec<Piece>>,
}

impl BumperRing {
    pub(crate) fn new(body: &[Vec2]) -> Self {
        let mut segments = Vec::with_capacity(2 * BUMPERS_PER_RING);
        for ring_offset in [0.0, 180.0] {
            for i in 0..BUMPERS_PER_RING {
                let centre = 54.0 - SEGMENT_WIDTH_DEG * i as f64 + ring_offset;
                let from = (centre - SEGMENT_WIDTH_DEG / 2.0).to_radians();
                let pieces = band(body, from, SEGMENT_WIDTH_DEG.to_radians())
                    .iter()
                    // A piece of no area (a corner on the sector's edge) touches nothing.
                    .filter_map(|quad| shapes::polygon(quad, Vec2::default()))
                    .map(|shape| Piece {
                        bounds: shape.compute_local_aabb(),
                        shape,
                    })
                    .collect();
                segments.push(pieces);
            }
        }
        Self { segments }
    }

    /// The pressed segments: `touches(piece)` says whether a piece (in the robot frame) meets
    /// an obstacle.
    pub(crate) fn pressed(&self, mut touches: impl FnMut(&Piece) -> bool) -> Bumpers {
        let mut out = Bumpers::default();
        for (k, pieces) in self.segments.iter().enumerate() {
            if pieces.iter().any(&mut touches) {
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
