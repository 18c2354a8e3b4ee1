//! A uniform grid over item bounding boxes, walked cell by cell along a ray (Amanatides-Woo), used
//! to find the walls and robots along sonar, laser and camera rays without testing them all.
//! Contacts use parry2d's BVH instead; the rays stay here while `dsh bench sim` shows this walk
//! faster than parry2d's BVH on the same rays.

use crate::geometry::{Aabb, Vec2};

/// Most cells a grid may have, so a huge sparse world cannot exhaust memory.
const MAX_CELLS: usize = 1 << 22;
/// Most (item, cell) entries a grid may hold, so many long walls cannot exhaust memory or time.
const MAX_ENTRIES: usize = 1 << 23;

/// Items (by index) bucketed into square cells; a cell lists every item whose box meets it.
#[derive(Clone, Debug)]
pub struct Grid {
    bounds: Aabb,
    cell: f64,
    nx: usize,
    ny: usize,
    /// Cell `c` holds `items[starts[c]..starts[c + 1]]` (compressed rows).
    starts: Vec<u32>,
    items: Vec<u32>,
    item_count: usize,
    /// No cells: every cast visits every item ([`Grid::uncelled`]).
    uncelled: bool,
    /// Benchmark baseline: ignore the cells and visit every item.
    brute_force: bool,
}

impl Grid {
    /// Builds a grid with cells of about `cell` metres over the boxes in `boxes` (item i is
    /// `boxes[i]`); `keep(i, cell_box)` may drop an item from a cell its box meets but it does
    /// not (e.g. a diagonal wall).
    pub fn build(boxes: &[Aabb], cell: f64, keep: impl Fn(usize, &Aabb) -> bool) -> Self {
        let mut grid = Self {
            bounds: Aabb::empty(),
            cell,
            nx: 0,
            ny: 0,
            starts: Vec::new(),
            items: Vec::new(),
            item_count: 0,
            uncelled: false,
            brute_force: false,
        };
        grid.rebuild(boxes, cell, keep);
        grid
    }

    /// [`Grid::build`] again over new boxes, in the buffers of this one (the robots' grid is
    /// rebuilt every step, and allocating it anew was most of that). Keeps brute force as set.
    pub fn rebuild(&mut self, boxes: &[Aabb], cell: f64, keep: impl Fn(usize, &Aabb) -> bool) {
        let mut bounds = Aabb::empty();
        for b in boxes {
            bounds.union(b);
        }
        if !bounds.is_valid() {
            bounds = Aabb::from_points(&[Vec2::new(0.0, 0.0)]);
        }
        self.bounds = bounds.inflated(1e-6);
        self.item_count = boxes.len();
        self.uncelled = false;
        (self.cell, self.nx, self.ny) = choose_cells(boxes, &self.bounds, cell);
        let cells = self.nx * self.ny;
        // Two passes (count, then fill) so the buckets are one flat array. `starts[c + 1]`
        // counts cell c's items, then (summed) is where cell c + 1 starts; filling moves each
        // cell's start to its end, so one shift puts the starts back.
        let mut starts = std::mem::take(&mut self.starts);
        starts.clear();
        starts.resize(cells + 1, 0);
        self.for_each_kept_cell(boxes, &keep, |c, _| starts[c + 1] += 1);
        for c in 0..cells {
            starts[c + 1] += starts[c];
        }
        let mut items = std::mem::take(&mut self.items);
        items.clear();
        items.resize(starts[cells] as usize, 0);
        self.for_each_kept_cell(boxes, &keep, |c, i| {
            items[starts[c] as usize] = i as u32;
            starts[c] += 1;
        });
        // Each cell's start moved to its end, which is the next cell's start.
        starts.copy_within(0..cells, 1);
        starts[0] = 0;
        (self.starts, self.items) = (starts, items);
    }

    fn for_each_kept_cell(
        &self,
        boxes: &[Aabb],
        keep: &impl Fn(usize, &Aabb) -> bool,
        mut f: impl FnMut(usize, usize),
    ) {
        for (i, b) in boxes.iter().enumerate() {
            let Some((x0, y0, x1, y1)) = self.cell_range(b) else {
                continue;
            };
            for cy in y0..=y1 {
                for cx in x0..=x1 {
                    if keep(i, &self.cell_box(cx, cy)) {
                        f(cy * self.nx + cx, i);
                    }
                }
            }
        }
    }

    fn cell_box(&self, cx: usize, cy: usize) -> Aabb {
        let min = Vec2::new(
            self.bounds.min.x + cx as f64 * self.cell,
            self.bounds.min.y + cy as f64 * self.cell,
        );
        Aabb {
            min,
            max: Vec2::new(min.x + self.cell, min.y + self.cell),
        }
    }

    fn cell_of(&self, v: f64, lo: f64, n: usize) -> usize {
        (((v - lo) / self.cell).floor().max(0.0) as usize).min(n - 1)
    }

    /// The inclusive cell index range covered by `b`, or None when it is outside the grid.
    fn cell_range(&self, b: &Aabb) -> Option<(usize, usize, usize, usize)> {
        if !b.is_valid() || !b.overlaps(&self.bounds) {
            return None;
        }
        Some((
            self.cell_of(b.min.x, self.bounds.min.x, self.nx),
            self.cell_of(b.min.y, self.bounds.min.y, self.ny),
            self.cell_of(b.max.x, self.bounds.min.x, self.nx),
            self.cell_of(b.max.y, self.bounds.min.y, self.ny),
        ))
    }

    fn cell_items(&self, c: usize) -> &[u32] {
        &self.items[self.starts[c] as usize..self.starts[c + 1] as usize]
    }

    /// Makes it a grid of `count` items with no cells, whose casts test every item (in index
    /// order: of items hit at exactly the same distance, the first wins, where the walk takes
    /// the one it meets first). For a few items that is cheaper than building cells and
    /// walking them: the robots' grid, rebuilt every step, holds one robot in most worlds.
    pub fn uncelled(&mut self, count: usize) {
        self.item_count = count;
        self.uncelled = true;
    }

    /// Switches to visiting every item on every query and cast: the baseline the grid is
    /// measured against.
    pub fn set_brute_force(&mut self, on: bool) {
        self.brute_force = on;
    }

    /// The nearest hit along the unit ray `origin + t * dir` for t in `[0, max_t]`: `hit(i)` gives
    /// the distance to item `i` if the ray meets it. Returns `(item, t)`.
    pub fn cast(
        &self,
        origin: Vec2,
        dir: Vec2,
        max_t: f64,
        mut hit: impl FnMut(usize) -> Option<f64>,
    ) -> Option<(usize, f64)> {
        if self.brute_force || self.uncelled {
            return (0..self.item_count)
                .filter_map(|i| hit(i).filter(|t| *t <= max_t).map(|t| (i, t)))
                .reduce(|a, b| if b.1 < a.1 { b } else { a });
        }
        let (t0, t1) = self.bounds.clip_ray(origin, dir, max_t)?;
        let p = origin + dir * t0;
        let (mut cx, mut cy) = (
            self.cell_of(p.x, self.bounds.min.x, self.nx),
            self.cell_of(p.y, self.bounds.min.y, self.ny),
        );
        let step = |d: f64| if d > 0.0 { 1_isize } else { -1 };
        let (sx, sy) = (step(dir.x), step(dir.y));
        // Ray parameter at which the next vertical / horizontal cell border is crossed.
        let border = |c: usize, s: isize, lo: f64, o: f64, d: f64| {
            if d.abs() < 1e-300 {
                f64::INFINITY
            } else {
                let edge = lo + (c as f64 + if s > 0 { 1.0 } else { 0.0 }) * self.cell;
                (edge - o) / d
            }
        };
        let mut tx = border(cx, sx, self.bounds.min.x, origin.x, dir.x);
        let mut ty = border(cy, sy, self.bounds.min.y, origin.y, dir.y);
        let dtx = if dir.x.abs() < 1e-300 {
            f64::INFINITY
        } else {
            self.cell / dir.x.abs()
        };
        let dty = if dir.y.abs() < 1e-300 {
            f64::INFINITY
        } else {
            self.cell / dir.y.abs()
        };
        let mut best: Option<(usize, f64)> = None;
        loop {
            for &i in self.cell_items(cy * self.nx + cx) {
                if let Some(t) = hit(i as usize)
                    && t <= max_t
                    && best.is_none_or(|(_, b)| t < b)
                {
                    best = Some((i as usize, t));
                }
            }
            let exit = tx.min(ty);
            if best.is_some_and(|(_, b)| b <= exit) || exit > t1 {
                return best;
            }
            if tx < ty {
                tx += dtx;
                match cx.checked_add_signed(sx) {
                    Some(n) if n < self.nx => cx = n,
                    _ => return best,
                }
            } else {
                ty += dty;
                match cy.checked_add_signed(sy) {
                    Some(n) if n < self.ny => cy = n,
                    _ => return best,
                }
            }
        }
    }
}

/// Cells along x and y for `bounds` at cell size `cell`, or None when there would be too many.
fn dims(bounds: &Aabb, cell: f64) -> Option<(usize, usize)> {
    let nx = ((bounds.max.x - bounds.min.x) / cell).ceil().max(1.0);
    let ny = ((bounds.max.y - bounds.min.y) / cell).ceil().max(1.0);
    (nx * ny <= MAX_CELLS as f64).then_some((nx as usize, ny as usize))
}

/// The cell size (starting from `wanted`, doubling) and grid size: the first that keeps both the
/// cell count and the (item, cell) entries within their limits. Worlds too large for any finite
/// cell get one cell, which degrades to testing every item but stays correct.
fn choose_cells(boxes: &[Aabb], bounds: &Aabb, wanted: f64) -> (f64, usize, usize) {
    let mut cell = if wanted.is_finite() && wanted > 0.0 {
        wanted
    } else {
        1.0
    };
    while cell < f64::MAX / 4.0 {
        if let Some((nx, ny)) = dims(bounds, cell) {
            let span = |lo: f64, hi: f64, origin: f64| {
                ((hi - origin) / cell).floor() - ((lo - origin) / cell).floor() + 1.0
            };
            let entries: f64 = boxes
                .iter()
                .filter(|b| b.is_valid())
                .map(|b| {
                    span(b.min.x, b.max.x, bounds.min.x) * span(b.min.y, b.max.y, bounds.min.y)
                })
                .sum();
            if entries <= MAX_ENTRIES as f64 {
                return (cell, nx, ny);
            }
        }
        cell *= 2.0;
    }
    (f64::MAX, 1, 1)
}

/// True when segment `a`-`b` meets box `bx` (a slab test), used to keep diagonal walls out of
/// cells their bounding box covers but the wall itself does not.
pub fn segment_meets_box(a: Vec2, b: Vec2, bx: &Aabb) -> bool {
    let d = b - a;
    let len = d.length();
    if len <= 0.0 {
        return bx.overlaps(&Aabb::from_points(&[a]));
    }
    bx.clip_ray(a, d * (1.0 / len), len).is_some()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Segment;

    #[test]
    fn grid_cast_matches_brute_force() {
        let mut rng = crate::rng::Rng::new(7);
        let segs: Vec<Segment> = (0..300)
            .map(|_| {
                let a = Vec2::new(rng.uniform(-10.0, 10.0), rng.uniform(-10.0, 10.0));
                let b = a + Vec2::new(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0));
                Segment::new(a, b)
            })
            .collect();
        let boxes: Vec<Aabb> = segs.iter().map(Segment::aabb).collect();
        let keep = |i: usize, c: &Aabb| segment_meets_box(segs[i].a, segs[i].b, c);
        let built = Grid::build(&boxes, 0.7, keep);
        // A grid rebuilt over these boxes, in the buffers of one over fewer, bigger ones.
        let mut rebuilt = Grid::build(&boxes[..40], 3.0, |_, _| true);
        rebuilt.rebuild(&boxes, 0.7, keep);
        assert_eq!(
            (rebuilt.starts.clone(), rebuilt.items.clone()),
            (built.starts.clone(), built.items.clone())
        );
        for grid in [built, rebuilt] {
            cast_matches_brute_force(&grid, &segs, &mut rng);
        }
        // A grid without cells, and one that goes from none to cells and back.
        let mut few = Grid::build(&boxes[..4], 0.7, keep);
        few.uncelled(4);
        cast_matches_brute_force(&few, &segs[..4], &mut rng);
        few.rebuild(&boxes, 0.7, keep);
        cast_matches_brute_force(&few, &segs, &mut rng);
        few.uncelled(2);
        cast_matches_brute_force(&few, &segs[..2], &mut rng);
    }

    fn cast_matches_brute_force(grid: &Grid, segs: &[Segment], rng: &mut crate::rng::Rng) {
        for _ in 0..2000 {
            let o = Vec2::new(rng.uniform(-12.0, 12.0), rng.uniform(-12.0, 12.0));
            let d = Vec2::from_angle(rng.uniform(-3.2, 3.2));
            let fast = grid
                .cast(o, d, 8.0, |i| segs[i].ray_hit(o, d))
                .map(|(_, t)| t);
            let slow = segs
                .iter()
                .filter_map(|s| s.ray_hit(o, d))
                .filter(|t| *t <= 8.0)
                .reduce(f64::min);
            assert_eq!(fast.is_some(), slow.is_some());
            if let (Some(f), Some(s)) = (fast, slow) {
                assert!((f - s).abs() < 1e-9, "{f} vs {s}");
            }
        }
    }
}
