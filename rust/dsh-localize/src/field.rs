//! The map as a distance field: on a grid, the exact distance from each cell centre to the
//! nearest wall (capped), the laser's likelihood field derived from it, and the free space
//! where random particles may go.

use std::collections::VecDeque;

use dsh_sim::{Map, Pose};

use crate::motion::Sampler;
use dsh_sim::geometry::{Aabb, Segment, Vec2};

/// The walls the filter localizes against: the map's lines, its solid boxes' sides, and its
/// points when the world counts them as obstacles.
pub fn walls(map: &Map, include_points: bool) -> Vec<Segment> {
    let mut walls = map.lines.clone();
    for q in map.boxes() {
        walls.extend((0..4).map(|i| Segment::new(q[i], q[(i + 1) % 4])));
    }
    if include_points {
        walls.extend(map.points.iter().map(|&p| Segment::new(p, p)));
    }
    walls
}

/// 1.5 * 2^23: adding it to an f32 of magnitude below 2^22 leaves its rounded value in the
/// low bits of the mantissa, an integer conversion with no saturation checks.
const MAGIC: f32 = 12_582_912.0;

/// `v` rounded (half to even) for `0 <= v < 2^22`, vectorizable.
#[inline]
pub(crate) fn round_u32(v: f32) -> u32 {
    (v + MAGIC).to_bits().wrapping_sub(MAGIC.to_bits())
}

/// `floor(v)` for `0 <= v < 2^22`, vectorizable (an exact integer may come out one less: the
/// neighbouring cell). Negative or larger values give garbage: check the range first.
#[inline]
pub(crate) fn floor_u32(v: f32) -> u32 {
    round_u32(v - 0.5)
}

/// `floor(v)` for `0 <= v < 2^22`, as an f32 (same caveat as `floor_u32`).
#[inline]
pub(crate) fn floor_f32(v: f32) -> f32 {
    ((v - 0.5) + MAGIC) - MAGIC
}

/// `floor(v)` for `0 <= v < 2^22` as an integer and as an f32 (same caveat as `floor_u32`):
/// one rounding for both, and no conversion (SSE2 converts only signed integers to floats,
/// and an unsigned conversion takes several instructions).
#[inline]
pub(crate) fn floor_u32_f32(v: f32) -> (u32, f32) {
    let m = (v - 0.5) + MAGIC;
    (m.to_bits().wrapping_sub(MAGIC.to_bits()), m - MAGIC)
}

/// Largest grid accepted (cells): a 250 x 250 m building at 5 cm.
pub(crate) const MAX_CELLS: usize = 25_000_000;

/// A grid over the plane: cell (i, j) covers `[x0 + i res, x0 + (i+1) res)` and the same in y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridFrame {
    pub x0: f64,
    pub y0: f64,
    pub res: f64,
    pub width: usize,
    pub height: usize,
}

impl GridFrame {
    /// A grid covering `bounds` grown by `margin`, or an error when it would be too large.
    pub fn covering(bounds: &Aabb, margin: f64, res: f64) -> Result<GridFrame, String> {
        if !bounds.is_valid() {
            return Err("the map has no walls to localize against".into());
        }
        let b = bounds.inflated(margin);
        let width = ((b.max.x - b.min.x) / res).ceil().max(1.0);
        let height = ((b.max.y - b.min.y) / res).ceil().max(1.0);
        if width * height > MAX_CELLS as f64 || !(width * height).is_finite() {
            return Err(format!(
                "the map ({:.0} x {:.0} m) needs {width} x {height} cells at {res} m, more than \
                 {MAX_CELLS}: use a coarser resolution",
                b.max.x - b.min.x,
                b.max.y - b.min.y
            ));
        }
        Ok(GridFrame {
            x0: b.min.x,
            y0: b.min.y,
            res,
            width: width as usize,
            height: height as usize,
        })
    }

    pub fn cells(&self) -> usize {
        self.width * self.height
    }

    /// The cell holding (x, y), if it is on the grid.
    #[inline]
    pub fn cell(&self, x: f64, y: f64) -> Option<usize> {
        // Truncation is the floor on the grid (both non-negative), with no call into libm.
        let i = (x - self.x0) / self.res;
        let j = (y - self.y0) / self.res;
        (i >= 0.0 && j >= 0.0 && i < self.width as f64 && j < self.height as f64)
            .then(|| j as usize * self.width + i as usize)
    }

    /// The centre of cell `k`.
    pub fn centre(&self, k: usize) -> Vec2 {
        let (i, j) = (k % self.width, k / self.width);
        Vec2::new(
            self.x0 + (i as f64 + 0.5) * self.res,
            self.y0 + (j as f64 + 0.5) * self.res,
        )
    }
}

/// Distance (m) from each cell centre to the nearest wall, exact up to `max`, `max` beyond.
#[derive(Clone, Debug)]
pub(crate) struct DistanceField {
    pub frame: GridFrame,
    pub max: f64,
    dist: Vec<f32>,
}

fn point_segment_distance(p: Vec2, s: &Segment) -> f64 {
    (p - s.closest_point(p)).length()
}

impl DistanceField {
    /// The field of `walls` (points count as walls of no length) over a grid covering
    /// `bounds` and a margin of `max`.
    pub fn build(walls: &[Segment], bounds: &Aabb, res: f64, max: f64) -> Result<Self, String> {
        let frame = GridFrame::covering(bounds, max, res)?;
        let mut dist = vec![max as f32; frame.cells()];
        let cells = |lo: f64, hi: f64, origin: f64, n: usize| {
            let a = ((lo - max - origin) / res).floor().max(0.0) as usize;
            let b = (((hi + max - origin) / res).ceil().max(0.0) as usize).min(n);
            a..b
        };
        // Each wall updates the cells within `max` of its box: linear in the walls.
        for s in walls {
            let bb = s.aabb();
            for j in cells(bb.min.y, bb.max.y, frame.y0, frame.height) {
                let row = j * frame.width;
                for i in cells(bb.min.x, bb.max.x, frame.x0, frame.width) {
                    let d = point_segment_distance(frame.centre(row + i), s) as f32;
                    let slot = &mut dist[row + i];
                    if d < *slot {
                        *slot = d;
                    }
                }
            }
        }
        Ok(DistanceField { frame, max, dist })
    }

    /// The distance at (x, y): its cell's, or `max` off the grid.
    #[cfg(test)]
    pub fn at(&self, x: f64, y: f64) -> f64 {
        self.frame
            .cell(x, y)
            .map_or(self.max, |k| self.dist[k] as f64)
    }
}

/// Bytes after the likelihood field's table.
const PAD: usize = 3;

/// The laser's likelihood field: for each cell, `ln(p / p_max)` of a beam ending there, with
/// `p = z_hit exp(-d^2 / 2 sigma^2) + z_rand / max_range` (AMCL leaves the Gaussian
/// unnormalized, so `p_max` is `z_hit + z_rand / max_range`): 0 on a wall, negative away.
///
/// Kept as a byte per cell (in steps of `far / 255`, about 0.025): a quarter of the f32
/// table, so that the cells a cloud of particles reads stay in the cache.
#[derive(Clone, Debug)]
pub struct LikelihoodField {
    pub frame: GridFrame,
    /// The steps, row by row, then `PAD` more (for `wide::sum_bytes`' four-byte reads).
    steps: Vec<u8>,
    /// `ln(p / p_max)` of one step.
    pub step: f32,
    /// The value off the grid (and at the distance cap): 255 steps.
    pub far: f32,
}

impl LikelihoodField {
    pub(crate) fn new(
        field: &DistanceField,
        sigma: f64,
        z_hit: f64,
        z_rand: f64,
        max_range: f64,
    ) -> Self {
        let floor = z_rand / max_range;
        let p_max = z_hit + floor;
        let f = |d: f64| ((z_hit * (-d * d / (2.0 * sigma * sigma)).exp() + floor) / p_max).ln();
        let far = f(field.max).min(-1e-6);
        let step = far / 255.0;
        let mut steps: Vec<u8> = (field.dist.iter())
            .map(|&d| (f(d as f64) / step).round().clamp(0.0, 255.0) as u8)
            .collect();
        steps.extend([255; PAD]);
        LikelihoodField {
            frame: field.frame,
            steps,
            step: step as f32,
            far: (255.0 * step) as f32,
        }
    }

    /// `ln(p / p_max)` of a beam ending at (x, y).
    #[inline]
    pub fn at(&self, x: f64, y: f64) -> f32 {
        self.frame
            .cell(x, y)
            .map_or(self.far, |k| self.steps[k] as f32 * self.step)
    }

    /// The table in steps, row by row.
    pub fn steps(&self) -> &[u8] {
        &self.steps[..self.steps.len() - PAD]
    }

    /// The table in steps and the padding after it, for `wide::sum_bytes`.
    pub fn padded_steps(&self) -> &[u8] {
        &self.steps
    }

    /// The table's values, row by row, for a baseline implementation.
    pub fn values(&self) -> Vec<f32> {
        self.steps().iter().map(|&q| q as f32 * self.step).collect()
    }
}

/// The cells a random particle may be put in: at least `clearance` from every wall, inside
/// the map's bounds, and connected to `seed` (the start: so not outside the building).
#[derive(Clone, Debug)]
pub(crate) struct FreeSpace {
    frame: GridFrame,
    cells: Vec<u32>,
}

impl FreeSpace {
    pub fn new(field: &DistanceField, bounds: &Aabb, clearance: f64, seed: Vec2) -> FreeSpace {
        let frame = field.frame;
        let clear = |k: usize| {
            let c = frame.centre(k);
            field.dist[k] as f64 >= clearance
                && c.x >= bounds.min.x
                && c.x <= bounds.max.x
                && c.y >= bounds.min.y
                && c.y <= bounds.max.y
        };
        // The clear cell nearest the seed, then every clear cell 4-connected to it.
        let start = (0..frame.cells()).filter(|&k| clear(k)).min_by(|&a, &b| {
            let (da, db) = (
                (frame.centre(a) - seed).length(),
                (frame.centre(b) - seed).length(),
            );
            da.total_cmp(&db)
        });
        let mut seen = vec![false; frame.cells()];
        let mut cells = Vec::new();
        let mut queue = VecDeque::from_iter(start);
        if let Some(s) = start {
            seen[s] = true;
        }
        while let Some(k) = queue.pop_front() {
            cells.push(k as u32);
            let (i, j) = (k % frame.width, k / frame.width);
            let neighbours = [
                (i > 0).then(|| k - 1),
                (i + 1 < frame.width).then(|| k + 1),
                (j > 0).then(|| k - frame.width),
                (j + 1 < frame.height).then(|| k + frame.width),
            ];
            for n in neighbours.into_iter().flatten() {
                if !seen[n] && clear(n) {
                    seen[n] = true;
                    queue.push_back(n);
                }
            }
        }
        cells.sort_unstable();
        FreeSpace { frame, cells }
    }

    /// Number of free cells (zero when the map has no free space).
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// Free area (m^2).
    #[cfg(test)]
    pub fn area(&self) -> f64 {
        self.cells.len() as f64 * self.frame.res * self.frame.res
    }

    /// A point uniformly within free cell number `n` (0..len), given two uniforms in [0, 1).
    pub fn point(&self, n: usize, u: f64, v: f64) -> Vec2 {
        let c = self.frame.centre(self.cells[n] as usize);
        Vec2::new(
            c.x + (u - 0.5) * self.frame.res,
            c.y + (v - 0.5) * self.frame.res,
        )
    }

    /// A pose anywhere in the free space with any heading; around `fallback` when there is
    /// no free space.
    pub fn random_pose(&self, fallback: &Pose, s: &mut Sampler) -> Pose {
        let theta = s.range(-std::f64::consts::PI, std::f64::consts::PI);
        if self.is_empty() {
            return Pose::new(fallback.x + s.normal(), fallback.y + s.normal(), theta);
        }
        let n = s.index(self.len());
        let Vec2 { x, y } = self.point(n, s.uniform(), s.uniform());
        Pose::new(x, y, theta)
    }

    /// Whether (x, y) is in a free cell.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        self.frame
            .cell(x, y)
            .is_some_and(|k| self.cells.binary_search(&(k as u32)).is_ok())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> (Vec<Segment>, Aabb) {
        let c = [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 3.0)];
        let walls: Vec<Segment> = (0..4)
            .map(|i| {
                let (a, b) = (c[i], c[(i + 1) % 4]);
                Segment::new(Vec2::new(a.0, a.1), Vec2::new(b.0, b.1))
            })
            .collect();
        let mut b = Aabb::empty();
        walls.iter().for_each(|s| b.union(&s.aabb()));
        (walls, b)
    }

    #[test]
    fn distances_are_exact_at_cell_centres_and_capped() {
        let (walls, bounds) = square();
        let f = DistanceField::build(&walls, &bounds, 0.05, 1.0).unwrap();
        // The centre of the cell holding (1.0, 0.7) is at (1.025, 0.725): 0.725 from y = 0.
        assert!((f.at(1.0, 0.7) - 0.725).abs() < 1e-6, "{}", f.at(1.0, 0.7));
        assert!(
            (f.at(2.0, 1.5) - 1.0).abs() < 1e-6,
            "capped: {}",
            f.at(2.0, 1.5)
        );
        assert_eq!(f.at(-50.0, 0.0), 1.0);
        assert!(f.at(0.01, 1.5) < 0.03);
    }

    #[test]
    fn the_likelihood_field_peaks_on_walls() {
        let (walls, bounds) = square();
        let f = DistanceField::build(&walls, &bounds, 0.05, 2.0).unwrap();
        let l = LikelihoodField::new(&f, 0.2, 0.95, 0.05, 30.0);
        assert!(l.at(0.01, 1.5) > -0.01);
        assert!(l.at(0.3, 1.5) < l.at(0.1, 1.5));
        assert!((l.at(100.0, 0.0) - l.far).abs() < 1e-9 && l.far < -5.0);
    }

    #[test]
    fn free_space_is_inside_the_walls_and_clear_of_them() {
        let (walls, bounds) = square();
        let f = DistanceField::build(&walls, &bounds, 0.05, 1.0).unwrap();
        let free = FreeSpace::new(&f, &bounds, 0.3, Vec2::new(2.0, 1.5));
        // (4 - 0.6) x (3 - 0.6) m, to a cell.
        assert!((free.area() - 3.4 * 2.4).abs() < 0.3, "{}", free.area());
        assert!(free.contains(2.0, 1.5) && !free.contains(0.1, 1.5) && !free.contains(-0.5, 1.0));
        let p = free.point(0, 0.99, 0.0);
        assert!(free.contains(p.x, p.y));
    }

    #[test]
    fn an_absurd_map_is_refused_not_allocated() {
        let walls = [Segment::new(Vec2::new(0.0, 0.0), Vec2::new(1e6, 1e6))];
        assert!(DistanceField::build(&walls, &walls[0].aabb(), 0.05, 1.0).is_err());
        assert!(DistanceField::build(&[], &Aabb::empty(), 0.05, 1.0).is_err());
    }
}
