//! A synthetic colour camera: one ray per image column over walls and robots, wall spans sized
//! by perpendicular depth (no fisheye), floor and ceiling shaded by row, as an RGB buffer; then
//! the balls, one ray per pixel of each, as shaded spheres behind whatever is nearer.

use crate::balls::Ball;
use crate::error::SimError;
use crate::geometry::Vec2;
use crate::world::{RobotId, World};

/// Camera settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraConfig {
    /// Image width (pixels).
    pub width: usize,
    /// Image height (pixels).
    pub height: usize,
    /// Horizontal field of view (rad). The 2002 webcam's is unknown; 48 degrees is typical of
    /// USB webcams of the time (an assumption).
    pub hfov: f64,
    /// Pan angle of the camera relative to the robot heading (rad, counter-clockwise).
    pub pan: f64,
    /// Walls farther than this are not drawn (m).
    pub max_range: f64,
    /// Height of walls (m).
    pub wall_height: f64,
    /// Height of other robots (m).
    pub robot_height: f64,
    /// Height of the map's solid boxes (m), e.g. tables and crates.
    pub box_height: f64,
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            width: 320,
            height: 240,
            hfov: 48_f64.to_radians(),
            pan: 0.0,
            max_range: 30.0,
            wall_height: 2.5,
            robot_height: 0.25,
            box_height: 0.75,
        }
    }
}

/// An RGB image, row-major, 3 bytes per pixel (H x W x 3).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Image {
    /// Width (pixels).
    pub width: usize,
    /// Height (pixels).
    pub height: usize,
    /// `height * width * 3` bytes, R, G, B per pixel.
    pub data: Vec<u8>,
}

impl Image {
    /// The colour of pixel (row, column), or None outside the image.
    pub fn pixel(&self, row: usize, col: usize) -> Option<[u8; 3]> {
        if row >= self.height || col >= self.width {
            return None;
        }
        let i = (row * self.width + col) * 3;
        self.data.get(i..i + 3).and_then(|p| p.try_into().ok())
    }
}

const CEILING: [f64; 3] = [225.0, 225.0, 215.0];
const FLOOR: [f64; 3] = [120.0, 100.0, 80.0];
const ROBOT_COLOUR: [f64; 3] = [200.0, 30.0, 30.0];
/// Largest image side accepted, so a bad request cannot allocate gigabytes.
const MAX_SIDE: usize = 4096;

/// Rows `[top, bottom)` of one thing seen in a column, its colour and its distance.
#[derive(Clone, Copy)]
struct Span {
    top: usize,
    bottom: usize,
    colour: [u8; 3],
    distance: f64,
}

impl Span {
    fn new((top, bottom): (usize, usize), colour: [u8; 3], distance: f64) -> Self {
        Self {
            top,
            bottom,
            colour,
            distance,
        }
    }

    fn covers(&self, row: usize) -> bool {
        row >= self.top && row < self.bottom
    }
}

impl Column {
    /// What the column shows at `row` (nearest first), None for the floor or the ceiling.
    fn at(&self, row: usize) -> Option<&Span> {
        [&self.near[0], &self.near[1], &self.wall]
            .into_iter()
            .find(|s| s.covers(row))
    }
}

impl Default for Span {
    /// Nothing seen: no rows, infinitely far.
    fn default() -> Self {
        Self {
            top: 0,
            bottom: 0,
            colour: [0; 3],
            distance: f64::INFINITY,
        }
    }
}

/// What one image column shows: the wall that ends the view, and up to two nearer, lower
/// things (a box and a robot), nearest first.
#[derive(Clone, Copy, Default)]
struct Column {
    wall: Span,
    near: [Span; 2],
}

impl World {
    /// Renders robot `id`'s camera view into a new image.
    pub fn camera_image(&self, id: RobotId, config: &CameraConfig) -> Result<Image, SimError> {
        let mut img = Image::default();
        self.render_camera(id, config, &mut img)?;
        Ok(img)
    }

    /// Renders robot `id`'s camera view into `image`, reusing its buffer.
    pub fn render_camera(
        &self,
        id: RobotId,
        config: &CameraConfig,
        image: &mut Image,
    ) -> Result<(), SimError> {
        let r = self.robot(id)?;
        let (w, h) = (config.width, config.height);
        if w == 0 || h == 0 || w > MAX_SIDE || h > MAX_SIDE {
            return Err(SimError::BadValue {
                what: "camera image size",
                value: (w.max(h)) as f64,
            });
        }
        if !(config.hfov.is_finite() && config.hfov > 0.0 && config.hfov < std::f64::consts::PI) {
            return Err(SimError::BadValue {
                what: "camera field of view",
                value: config.hfov,
            });
        }
        if ![
            config.pan,
            config.max_range,
            config.wall_height,
            config.robot_height,
            config.box_height,
        ]
        .iter()
        .all(|v| v.is_finite())
        {
            return Err(SimError::BadValue {
                what: "camera pan, range or heights",
                value: config.pan,
            });
        }
        let mut mount = r.pose.compose(&r.model.camera_pose);
        mount.theta += config.pan;
        let cam_h = r.model.camera_height;
        let f = (w as f64 / 2.0) / (config.hfov / 2.0).tan();
        let cy = h as f64 / 2.0;
        let fwd = Vec2::from_angle(mount.theta);
        let left = fwd.perp();
        let origin = mount.position();
        let span = |z: f64, top_height: f64| {
            let top = (cy - f * (top_height - cam_h) / z).clamp(0.0, h as f64) as usize;
            let bottom = (cy + f * cam_h / z).clamp(0.0, h as f64) as usize;
            (top, bottom.max(top))
        };
        let scene = self.scene();
        let shaded = |s: usize, dir: Vec2, z: f64| {
            let seg = &scene.segments[s];
            let e = seg.b - seg.a;
            let n = e.perp() * (1.0 / e.length().max(1e-12));
            let shade = (0.55 + 0.45 * n.dot(dir).abs()) / (1.0 + 0.04 * z);
            scale(scene.colours[s].map(f64::from), shade)
        };
        let columns: Vec<Column> = (0..w)
            .map(|c| {
                let u = (w as f64 / 2.0 - (c as f64 + 0.5)) / f;
                let ray = fwd + left * u;
                let norm = ray.length();
                let dir = ray * (1.0 / norm);
                let mut col = Column::default();
                // The nearest full-height wall ends the view; lower boxes and robots in front of
                // it are drawn over it, the nearer over the farther.
                let (wall, nearer_box) = scene.cast_wall_and_box(origin, dir, config.max_range);
                let limit = wall.map_or(config.max_range, |(_, t)| t);
                if let Some((s, t)) = wall {
                    let z = t / norm;
                    col.wall = Span::new(span(z, config.wall_height), shaded(s, dir, z), t);
                }
                if let Some((s, t)) = nearer_box {
                    let z = t / norm;
                    col.near[0] = Span::new(span(z, config.box_height), shaded(s, dir, z), t);
                }
                if let Some((_, t)) = self.crowd().cast(origin, dir, limit, Some(id.0)) {
                    let z = t / norm;
                    let colour = scale(ROBOT_COLOUR, 1.0 / (1.0 + 0.04 * z));
                    col.near[1] = Span::new(span(z, config.robot_height), colour, t);
                }
                if col.near[1].distance < col.near[0].distance {
                    col.near.swap(0, 1);
                }
                col
            })
            .collect();
        image.width = w;
        image.height = h;
        image.data.resize(w * h * 3, 0);
        for (row, line) in image.data.chunks_exact_mut(w * 3).enumerate() {
            // Floor and ceiling darken toward the horizon, a cheap depth cue.
            let dist_from_horizon = ((row as f64 + 0.5 - cy).abs() / cy).min(1.0);
            let shade = 0.45 + 0.55 * dist_from_horizon;
            let background = scale(if (row as f64) < cy { CEILING } else { FLOOR }, shade);
            for (px, col) in line.chunks_exact_mut(3).zip(&columns) {
                px.copy_from_slice(&col.at(row).map_or(background, |s| s.colour));
            }
        }
        let lens = Lens {
            origin,
            height: cam_h,
            fwd,
            left,
            f,
            cy,
        };
        // Farthest first, so a nearer ball is painted over one it hides.
        let mut balls: Vec<&Ball> = self.balls().iter().collect();
        balls.sort_by(|a, b| {
            let d = |x: &Ball| (x.centre() - origin).length();
            d(b).total_cmp(&d(a))
        });
        for ball in balls {
            lens.draw(ball, &columns, image);
        }
        Ok(())
    }
}

/// The camera's geometry, for the balls' per-pixel rays.
struct Lens {
    origin: Vec2,
    height: f64,
    fwd: Vec2,
    left: Vec2,
    /// Focal length (pixels) and the horizon's row.
    f: f64,
    cy: f64,
}

impl Lens {
    /// Paints `ball` into `image` where it is nearer than what `columns` show there: each
    /// pixel of the box around its outline casts a ray at the sphere; a hit is shaded by a light
    /// from above and one at the camera (so its colour's hue stays, only its value varies).
    fn draw(&self, ball: &Ball, columns: &[Column], image: &mut Image) {
        let (w, h) = (image.width, image.height);
        let r = ball.radius();
        let rel = ball.centre() - self.origin;
        let (qx, qy, qz) = (rel.dot(self.fwd), rel.dot(self.left), r - self.height);
        if qx <= r + 0.01 {
            return; // behind the camera, or touching its lens
        }
        // The outline lies within the angle r / (depth - r) of the centre's projection.
        let reach = self.f * r / (qx - r) + 2.0;
        let (cu, cv) = (
            w as f64 / 2.0 - self.f * qy / qx,
            self.cy - self.f * qz / qx,
        );
        let cols = clamp_range(cu - reach, cu + reach, w);
        let rows = clamp_range(cv - reach, cv + reach, h);
        let q2 = qx * qx + qy * qy + qz * qz;
        let colour = ball.colour().map(f64::from);
        for row in rows {
            let v = (self.cy - (row as f64 + 0.5)) / self.f;
            for c in cols.clone() {
                let u = (w as f64 / 2.0 - (c as f64 + 0.5)) / self.f;
                // The ray (1, u, v) in (forward, left, up): where it enters the sphere.
                let (d2, dq) = (1.0 + u * u + v * v, qx + u * qy + v * qz);
                let disc = dq * dq - d2 * (q2 - r * r);
                if disc < 0.0 {
                    continue;
                }
                let s = (dq - disc.sqrt()) / d2;
                // Horizontal distance of the hit, as the columns' spans measure theirs.
                let distance = s * (1.0 + u * u).sqrt();
                if s <= 0.0 || columns[c].at(row).is_some_and(|o| o.distance <= distance) {
                    continue;
                }
                let n = [(s - qx) / r, (s * u - qy) / r, (s * v - qz) / r];
                let toward_camera = -(n[0] + u * n[1] + v * n[2]) / d2.sqrt();
                let shade = (0.3 + 0.4 * n[2].max(0.0) + 0.35 * toward_camera.max(0.0)).min(1.0)
                    / (1.0 + 0.04 * distance);
                let i = (row * w + c) * 3;
                image.data[i..i + 3].copy_from_slice(&scale(colour, shade));
            }
        }
    }
}

/// The whole pixels from `lo` to `hi` within `0..n`.
fn clamp_range(lo: f64, hi: f64, n: usize) -> std::ops::Range<usize> {
    let lo = lo.floor().clamp(0.0, n as f64) as usize;
    let hi = hi.ceil().clamp(0.0, n as f64) as usize;
    lo..hi.max(lo)
}

fn scale(c: [f64; 3], k: f64) -> [u8; 3] {
    c.map(|v| (v * k).clamp(0.0, 255.0) as u8)
}
