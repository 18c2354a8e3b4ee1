//! The expected range of a sonar disc: the nearest surface within its cone, not one ray.
//!
//! Casting a cone for every particle and disc at every update would cost tens of
//! milliseconds, so the ranges are tabulated per grid cell and heading, filled in lazily the
//! first time a particle puts a disc in a cell: `RAYS` rays from the cell's centre (every 2.5
//! degrees, through dsh-sim's ray caster, so over exactly the simulator's walls and boxes),
//! then for each heading the nearest of the rays within the cone. A lookup interpolates
//! between the two nearest headings.
//!
//! The ranges are kept in blocks of `RAYS + 1` (the first heading again at the end, so that
//! interpolating past the last needs no wrap): block 0 for off the grid (all at the maximum
//! range: off-grid discs need no test), block 1 for the cells not filled yet (all at
//! `UNFILLED`, which no range is: a lookup tells them by what it reads, with no test of its
//! own), then one per filled cell.

use dsh_sim::World;
use dsh_sim::geometry::{Aabb, Vec2};

use crate::config::SonarCone;
use crate::field::GridFrame;
use crate::wide;

/// Headings per cell (2.5 degrees apart).
pub const RAYS: usize = 144;

/// A block of ranges: a cell's headings, and the first again.
const BLOCK: usize = RAYS + 1;

/// The range that marks a cell not filled yet (65.5 m; ranges are capped at 65 m).
const UNFILLED: u16 = u16::MAX;

/// Where the blocks of the cells off the grid and not filled yet start.
const OFF_GRID: u32 = 0;
const NOT_FILLED: u32 = BLOCK as u32;

/// Cone ranges (mm) per cell and heading, filled on demand.
pub struct ConeTable {
    frame: GridFrame,
    caster: World,
    max_range: f64,
    /// The table rays (offsets from a heading, in `RAYS` steps) making a cone.
    offsets: Vec<isize>,
    /// Per cell, where its block starts in `ranges` (`NOT_FILLED` until it is filled); then
    /// one more for off the grid (`OFF_GRID`).
    slot: Vec<u32>,
    ranges: Vec<u16>,
}

impl ConeTable {
    /// A table over `bounds` for `cone`, ranges capped at `max_range`, cast in `caster` (a
    /// world over the map, with no robots). A cone's rays are rounded to the table's 2.5
    /// degrees.
    pub fn new(
        caster: World,
        bounds: &Aabb,
        res: f64,
        cone: SonarCone,
        max_range: f64,
    ) -> Result<ConeTable, String> {
        let frame = GridFrame::covering(bounds, res, res)?;
        let step = std::f64::consts::TAU / RAYS as f64;
        let half = cone.width / 2.0 / step;
        let offsets = if cone.rays == 0 {
            let h = (half + 1e-9).floor() as isize;
            (-h..=h).collect()
        } else if cone.rays == 1 {
            vec![0]
        } else {
            let n = cone.rays.min(RAYS);
            let mut o: Vec<isize> = (0..n)
                .map(|i| (-half + 2.0 * half * i as f64 / (n - 1) as f64).round() as isize)
                .collect();
            o.dedup();
            o
        };
        let max_range = max_range.min(65.0);
        let mut slot = vec![NOT_FILLED; frame.cells() + 1];
        slot[frame.cells()] = OFF_GRID;
        let mut ranges = vec![(max_range * 1000.0).round() as u16; BLOCK];
        ranges.resize(2 * BLOCK, UNFILLED);
        Ok(ConeTable {
            frame,
            caster,
            max_range,
            offsets,
            slot,
            ranges,
        })
    }

    /// Cells filled so far.
    pub fn filled(&self) -> usize {
        self.ranges.len() / BLOCK - 2
    }

    fn fill(&mut self, k: usize) -> usize {
        let origin = self.frame.centre(k);
        let step = std::f64::consts::TAU / RAYS as f64;
        let rays: Vec<f64> = (0..RAYS)
            .map(|r| {
                let dir = Vec2::from_angle(r as f64 * step);
                self.caster
                    .cast_ray(origin, dir, self.max_range, None)
                    .map_or(self.max_range, |h| h.distance)
            })
            .collect();
        let start = self.ranges.len();
        for b in 0..BLOCK {
            let nearest = (self.offsets.iter())
                .map(|&o| rays[(b as isize + o).rem_euclid(RAYS as isize) as usize])
                .fold(self.max_range, f64::min);
            self.ranges.push((nearest * 1000.0).round() as u16);
        }
        self.slot[k] = start as u32;
        start
    }

    /// Where cell `k`'s block starts (`frame().cells()`: off the grid), filled first if need be.
    fn block(&mut self, k: usize) -> usize {
        match self.slot[k] {
            NOT_FILLED => self.fill(k),
            s => s as usize,
        }
    }

    /// Fills every cell of the grid (for a baseline that cannot fill lazily); returns the
    /// table as `cells x RAYS` ranges in metres.
    pub fn fill_all(&mut self) -> Vec<f32> {
        let mut out = Vec::with_capacity(self.frame.cells() * RAYS);
        for k in 0..self.frame.cells() {
            let s = self.block(k);
            out.extend(
                self.ranges[s..s + RAYS]
                    .iter()
                    .map(|&mm| mm as f32 / 1000.0),
            );
        }
        out
    }

    pub fn frame(&self) -> GridFrame {
        self.frame
    }

    /// For many discs at once, the two tabulated ranges (mm) `expected` interpolates between:
    /// for a disc in `cells[i]` (a cell of `frame()`, or `frame().cells()` off the grid)
    /// heading between table headings `bins[i]` and the next (`bins[i] < RAYS`), `out[i]` is
    /// the range at `bins[i]` in its low 16 bits and the next one's in its high 16.
    ///
    /// Two lookups (by AVX2's gathers where the CPU has them: `wide::gather_add`,
    /// `wide::gather_pairs`), then a check: a cell not filled yet reads `UNFILLED`, and the
    /// lookups are made again once the cells are.
    pub fn range_pairs(&mut self, cells: &[u32], bins: &[u32], out: &mut [u32]) {
        loop {
            wide::gather_add(&self.slot, cells, bins, out);
            wide::gather_pairs(&self.ranges, out);
            let unfilled = (out.iter()).fold(false, |u, &p| u | (p & 0xFFFF == UNFILLED as u32));
            if !unfilled {
                return;
            }
            for &k in cells {
                self.block(k as usize);
            }
        }
    }

    /// The nearest surface (m) within the cone of a disc at (x, y) looking along `heading`;
    /// the maximum range off the grid.
    #[inline]
    pub fn expected(&mut self, x: f64, y: f64, heading: f64) -> f64 {
        let Some(k) = self.frame.cell(x, y) else {
            return self.max_range;
        };
        let s = self.block(k);
        // Headings come as a particle's plus a mount's, within +-2 pi: shifted by 4 pi they
        // are positive, and truncation is their floor.
        let mut f = (heading + 2.0 * std::f64::consts::TAU) * (RAYS as f64 / std::f64::consts::TAU);
        if !(0.0..(4 * RAYS) as f64).contains(&f) {
            f = heading.rem_euclid(std::f64::consts::TAU) * (RAYS as f64 / std::f64::consts::TAU);
        }
        let whole = f as usize;
        let t = f - whole as f64;
        let b = s + whole % RAYS;
        let (a, c) = (self.ranges[b] as f64, self.ranges[b + 1] as f64);
        (a + (c - a) * t) * 0.001
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dsh_sim::geometry::Segment;
    use dsh_sim::{Map, WorldConfig};

    fn wall_world() -> (World, Aabb) {
        let map = Map {
            lines: vec![Segment::new(Vec2::new(2.0, -5.0), Vec2::new(2.0, 5.0))],
            ..Map::default()
        };
        let b = map.bounds();
        let mut b2 = b;
        b2.include(Vec2::new(-1.0, 0.0));
        (World::new(map, WorldConfig::default()), b2)
    }

    #[test]
    fn one_ray_sees_a_wall_ahead_and_a_cone_sees_it_nearer_when_oblique() {
        let (w, b) = wall_world();
        let mut ray = ConeTable::new(w.clone(), &b, 0.1, SonarCone::RAY, 5.0).unwrap();
        let mut cone = ConeTable::new(w.clone(), &b, 0.1, SonarCone::PIONEER, 5.0).unwrap();
        let five = SonarCone {
            width: 30f64.to_radians(),
            rays: 5,
        };
        let mut rays = ConeTable::new(w, &b, 0.1, five, 5.0).unwrap();
        assert_eq!(rays.offsets, [-6, -3, 0, 3, 6]);
        assert!((rays.expected(0.0, 0.0, 0.0) - 1.95).abs() < 0.002);
        // The cell centre nearest (0, 0) is (0.05, 0.05): 1.95 m from the wall.
        let straight = ray.expected(0.0, 0.0, 0.0);
        assert!((straight - 1.95).abs() < 0.002, "{straight}");
        assert!((cone.expected(0.0, 0.0, 0.0) - 1.95).abs() < 0.002);
        // 45 degrees off the normal: one ray 1.95 / cos 45, the cone's edge 1.95 / cos 30.
        let q = std::f64::consts::FRAC_PI_4;
        assert!((ray.expected(0.0, 0.0, q) - 1.95 / q.cos()).abs() < 0.01);
        let edge = 1.95 / 30f64.to_radians().cos();
        assert!(
            (cone.expected(0.0, 0.0, q) - edge).abs() < 0.01,
            "{}",
            cone.expected(0.0, 0.0, q)
        );
        // Looking away: nothing within 5 m.
        assert_eq!(cone.expected(0.0, 0.0, std::f64::consts::PI), 5.0);
        assert_eq!(cone.filled(), 1);
        assert_eq!(cone.expected(-40.0, 0.0, 0.0), 5.0);
    }
}
